//! Integration tests of the detector crate.

mod boxes;
mod conv;
mod data;
mod loss;
mod metrics;
mod net;
mod target;

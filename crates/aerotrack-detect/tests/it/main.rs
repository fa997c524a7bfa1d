//! Integration tests of the detector crate.

mod boxes;
mod calibrate;
mod conv;
mod data;
mod loss;
mod metrics;
mod net;
mod target;

//! Integration tests of the detector crate.

mod conv;
mod loss;
mod net;

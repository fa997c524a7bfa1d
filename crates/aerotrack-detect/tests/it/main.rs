//! Integration tests of the detector crate.

mod boxes;
mod calibrate;
mod checkpoint;
mod classical;
mod conv;
mod data;
mod loss;
mod metrics;
mod net;
mod pyramid;
mod sensor;
mod target;
mod train;

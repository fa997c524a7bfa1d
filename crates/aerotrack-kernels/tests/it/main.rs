//! Integration tests of `aerotrack-kernels` (one binary).

mod frozen;
mod gemm;
mod ops;

//! The scalar functions the detector's ops share: σ and softplus on the `libm` crate (the
//! same bits everywhere). Their operands' `f32` data come from the kernels' accessors
//! (`aerotrack_kernels::ops::{f32_slice, with_f32}`).

/// σ(x), from one exponential of a non-positive number.
pub fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + libm::exp(-x))
    } else {
        let e = libm::exp(x);
        e / (1.0 + e)
    }
}

/// log(1 + eˣ) without overflow.
pub fn softplus(x: f64) -> f64 {
    x.max(0.0) + libm::log1p(libm::exp(-x.abs()))
}

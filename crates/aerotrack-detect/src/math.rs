//! The few scalar functions and tensor accessors the detector's ops share: σ and softplus on
//! the `libm` crate (the same bits everywhere), and the contiguous `f32` data of a candle
//! storage or tensor, with an error that names the op and the operand.

use candle_core::{CpuStorage, Layout, Result as CResult, Storage, Tensor, bail};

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

/// The contiguous `f32` values of a CPU storage, or an error naming `op` and `what`.
pub(crate) fn f32_slice<'a>(
    s: &'a CpuStorage,
    l: &Layout,
    op: &str,
    what: &str,
) -> CResult<&'a [f32]> {
    let CpuStorage::F32(v) = s else {
        bail!("{op}: expected {what} in f32")
    };
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&v[a..b]),
        None => bail!("{op}: expected {what} contiguous"),
    }
}

/// Runs `f` on the contiguous `f32` values of a CPU tensor.
pub(crate) fn on_f32<R>(
    t: &Tensor,
    op: &str,
    what: &str,
    f: impl FnOnce(&[f32]) -> R,
) -> CResult<R> {
    let t = t.contiguous()?;
    let (st, l) = t.storage_and_layout();
    match &*st {
        Storage::Cpu(cs) => Ok(f(f32_slice(cs, l, op, what)?)),
        _ => bail!("{op}: runs on the CPU only"),
    }
}

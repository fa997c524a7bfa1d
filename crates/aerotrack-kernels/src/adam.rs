//! Adam (Kingma & Ba 2015) with weight decay 0 and per-network gradient-norm clipping, on
//! flat `f32` state we can checkpoint (candle-nn's `AdamW` keeps its moments private and
//! defaults to weight decay 0.01).

use candle_core::{Tensor, Var, backprop::GradStore};

use crate::error::Result;

/// One optimiser's hyperparameters and state.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    /// Learning rate.
    pub lr: f64,
    /// β₁.
    pub beta1: f64,
    /// β₂.
    pub beta2: f64,
    /// ε.
    pub eps: f64,
    /// Steps taken.
    pub t: u64,
    /// First moments, one flat vector per variable.
    pub m: Vec<Vec<f32>>,
    /// Second moments.
    pub v: Vec<Vec<f32>>,
}

impl Adam {
    /// Fresh state for `vars`.
    pub fn new(vars: &[Var], lr: f64, beta1: f64, beta2: f64, eps: f64) -> Self {
        let zeros: Vec<Vec<f32>> = vars
            .iter()
            .map(|v| vec![0.0; v.as_tensor().elem_count()])
            .collect();
        Self {
            lr,
            beta1,
            beta2,
            eps,
            t: 0,
            m: zeros.clone(),
            v: zeros,
        }
    }

    /// One step on `vars` from `grads`, after scaling the gradients so that their global
    /// L2 norm is at most `max_norm`. Returns the norm before clipping; a non-finite norm
    /// changes nothing and is returned as is (the caller stops training).
    pub fn step(&mut self, vars: &[Var], grads: &GradStore, max_norm: f64) -> Result<f64> {
        let gs: Vec<Option<Tensor>> = vars
            .iter()
            .map(|v| grads.get(v.as_tensor()).map(Tensor::contiguous).transpose())
            .collect::<candle_core::Result<_>>()?;
        let mut sq = 0.0f64;
        for g in gs.iter().flatten() {
            sq += read(g, sum_of_squares)?;
        }
        let norm = sq.sqrt();
        if !norm.is_finite() {
            return Ok(norm);
        }
        let scale = if norm > max_norm {
            (max_norm / (norm + 1e-6)) as f32
        } else {
            1.0
        };
        self.t += 1;
        let bc1 = 1.0 - self.beta1.powi(self.t as i32);
        let bc2 = 1.0 - self.beta2.powi(self.t as i32);
        let h = Hyper {
            scale,
            b1: self.beta1 as f32,
            b2: self.beta2 as f32,
            step: (self.lr / bc1) as f32,
            bc2_sqrt: bc2.sqrt() as f32,
            eps: self.eps as f32,
        };
        for (k, var) in vars.iter().enumerate() {
            let t = var.as_tensor();
            let mut p = read(t, <[f32]>::to_vec)?;
            let (m, v) = (&mut self.m[k], &mut self.v[k]);
            match &gs[k] {
                Some(g) => read(g, |g| adam_update(&mut p, g, m, v, h))?,
                None => adam_update(&mut p, &vec![0.0; m.len()], m, v, h),
            }
            var.set(&Tensor::from_vec(p, t.dims(), t.device())?)?;
        }
        Ok(norm)
    }
}

/// The step's constants.
#[derive(Clone, Copy)]
struct Hyper {
    scale: f32,
    b1: f32,
    b2: f32,
    step: f32,
    bc2_sqrt: f32,
    eps: f32,
}

/// Runs `f` on a CPU tensor's contiguous `f32` data without copying it.
fn read<R>(t: &Tensor, f: impl FnOnce(&[f32]) -> R) -> Result<R> {
    let t = t.contiguous()?;
    let (st, l) = t.storage_and_layout();
    match (&*st, l.contiguous_offsets()) {
        (candle_core::Storage::Cpu(candle_core::CpuStorage::F32(v)), Some((a, b))) => {
            Ok(f(&v[a..b]))
        }
        _ => Err(crate::error::KernelError::Layout(
            "Adam: expected contiguous f32 CPU tensors".into(),
        )),
    }
}

/// Σ x² in f64, in eight interleaved partial sums (a fixed order, so the same bits every
/// run, and one the compiler can vectorise).
fn sum_of_squares(x: &[f32]) -> f64 {
    let mut acc = [0.0f64; 8];
    let mut chunks = x.chunks_exact(8);
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += f64::from(*v) * f64::from(*v);
        }
    }
    let tail: f64 = chunks
        .remainder()
        .iter()
        .map(|v| f64::from(*v) * f64::from(*v))
        .sum();
    acc.iter().sum::<f64>() + tail
}

/// The Adam update of one variable, elementwise over equal-length slices.
fn adam_update(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], h: Hyper) {
    let n = p.len();
    let (g, m, v) = (&g[..n], &mut m[..n], &mut v[..n]);
    for i in 0..n {
        let gi = g[i] * h.scale;
        m[i] = h.b1 * m[i] + (1.0 - h.b1) * gi;
        v[i] = h.b2 * v[i] + (1.0 - h.b2) * gi * gi;
        p[i] -= h.step * m[i] / (v[i].sqrt() / h.bc2_sqrt + h.eps);
    }
}

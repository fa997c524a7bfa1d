//! The centre heatmap's loss as one candle op with its own backward: the penalty-reduced
//! focal loss of CornerNet and CenterNet (Law & Deng 2018; Zhou et al. 2019) on logits,
//! summed in a fixed order with the `libm` crate's functions, so its value and gradient are
//! the same bits on every machine (candle's `log` calls the system's, whose last bit
//! depends on the CPU).
//!
//! With p = σ(z) the predicted heat of a cell and y its target (1 at an object's centre,
//! a Gaussian bump around it, 0 elsewhere):
//!
//! - at a centre (y = 1): −(1 − p)^α · log p;
//! - elsewhere: −(1 − y)^β · p^α · log(1 − p);
//!
//! with α = 2 and β = 4, summed over the cells (the caller divides by the number of
//! centres). log p = −softplus(−z) and log(1 − p) = −softplus(z), computed stably.

use candle_core::{CpuStorage, CustomOp2, Layout, Shape, Tensor};

use aerotrack_kernels::ops::{f32_slice, with_f32};

use crate::math::{sigmoid, softplus};

/// The op's name in errors.
const OP: &str = "focal loss";
use candle_core::{Result as CResult, bail};

/// The focusing exponent α.
pub const ALPHA: i32 = 2;
/// The exponent β that reduces the penalty near a centre.
pub const BETA: i32 = 4;

/// The loss of one cell and its derivative with respect to the logit.
pub fn cell(z: f32, y: f32) -> (f64, f64) {
    let (z, y) = (f64::from(z), f64::from(y));
    let p = sigmoid(z);
    if y >= 1.0 {
        let log_p = -softplus(-z);
        let q = 1.0 - p;
        let loss = -q.powi(ALPHA) * log_p;
        // d/dz = α·p·(1 − p)^α·log p − (1 − p)^(α + 1)
        let grad = f64::from(ALPHA) * p * q.powi(ALPHA) * log_p - q.powi(ALPHA + 1);
        (loss, grad)
    } else {
        let w = (1.0 - y).powi(BETA);
        let log_q = -softplus(z);
        let loss = -w * p.powi(ALPHA) * log_q;
        // d/dz = −w·(α·p^α·(1 − p)·log(1 − p) − p^(α + 1))
        let grad = -w * (f64::from(ALPHA) * p.powi(ALPHA) * (1.0 - p) * log_q - p.powi(ALPHA + 1));
        (loss, grad)
    }
}

/// The summed focal loss of logits against targets of the same shape.
struct Focal;

impl CustomOp2 for Focal {
    fn name(&self) -> &'static str {
        "aerotrack-focal"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> CResult<(CpuStorage, Shape)> {
        if l1.dims() != l2.dims() {
            bail!(
                "focal loss: logits {:?} and targets {:?} differ in shape",
                l1.dims(),
                l2.dims()
            )
        }
        let (z, y) = (
            f32_slice(s1, l1, OP, "the logits")?,
            f32_slice(s2, l2, OP, "the targets")?,
        );
        let total: f64 = z.iter().zip(y).map(|(&z, &y)| cell(z, y).0).sum();
        Ok((CpuStorage::F32(vec![total as f32]), Shape::from(())))
    }

    fn bwd(
        &self,
        z: &Tensor,
        y: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> CResult<(Option<Tensor>, Option<Tensor>)> {
        let scale = f64::from(g.to_scalar::<f32>()?);
        let d: Vec<f32> = with_f32(z, OP, "the logits", |zv| {
            with_f32(y, OP, "the targets", |yv| {
                zv.iter()
                    .zip(yv)
                    .map(|(&z, &y)| (scale * cell(z, y).1) as f32)
                    .collect()
            })
        })??;
        Ok((Some(Tensor::from_vec(d, z.dims(), z.device())?), None))
    }
}

/// The focal loss of `logits` against `targets` (the same shape), summed: a rank-0 tensor.
/// The targets get no gradient.
///
/// # Errors
/// Shapes that differ, a non-f32 or non-CPU tensor.
pub fn focal_loss(logits: &Tensor, targets: &Tensor) -> CResult<Tensor> {
    logits
        .contiguous()?
        .apply_op2(&targets.contiguous()?, Focal)
}

//! A 2-D convolution as a candle op on our fixed-order matrix product
//! ([`aerotrack_kernels::gemm`]), forward and backward, so that a network of convolutions
//! trains to the same bits at every SIMD level and on every x86-64 (candle's own CPU
//! convolution runs on a matrix product whose summation order depends on the machine).
//!
//! Layout as candle's and PyTorch's: the input `(N, C, H, W)`, the weight `(O, C, kh, kw)`,
//! the bias `(O)`, the output `(N, O, Ho, Wo)` with `Ho = (H + 2·pad − kh) / stride + 1`
//! (and the same across). Cross-correlation, as every deep-learning library calls
//! convolution; no dilation, no groups.
//!
//! Each image is unrolled into its patch matrix (`im2col`: row `(c·kh + i)·kw + j`, column
//! `oy·Wo + ox`, zeros in the padding), and
//!
//! - forward: `Y = W·cols`, each output's chain of fused multiply-adds started from its
//!   channel's bias;
//! - weight gradient: `dW = Σₙ G·colsᵀ`, one chain per weight running over the images in
//!   order and, within an image, over the output positions in order;
//! - input gradient: `dcols = Wᵀ·G`, folded back (`col2im`) in the patch matrix's order;
//! - bias gradient: per channel, the images in order, then the positions in order.
//!
//! Every product goes through [`sgemm_at`], whose bits do not depend on the SIMD level, and
//! every other sum runs in one written order, so the whole op gives the same bits at every
//! level ([`Conv2d::at_level`] forces one; the tests compare them).

use aerotrack_kernels::SimdLevel;
use aerotrack_kernels::gemm::{Start, sgemm_at};
use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Tensor};

use aerotrack_kernels::ops::{f32_slice, with_f32};

/// The op's name in errors.
const OP: &str = "conv2d";
use candle_core::{Result as CResult, bail};

/// The geometry of one convolution: its stride and zero padding (the same along both axes),
/// and the SIMD level its products run at (`None`: the active one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Conv2d {
    /// Step between two output positions, in input pixels (≥ 1).
    pub stride: usize,
    /// Zeros added on every side of the input.
    pub pad: usize,
    /// The products' register tile; `None` runs at [`SimdLevel::active`].
    pub level: Option<SimdLevel>,
}

/// The sizes of one convolution, read from its operands' shapes.
#[derive(Clone, Copy, Debug)]
struct Dims {
    n: usize,
    c: usize,
    h: usize,
    w: usize,
    o: usize,
    kh: usize,
    kw: usize,
    ho: usize,
    wo: usize,
}

impl Dims {
    /// Rows of the patch matrix (C·kh·kw).
    fn k(&self) -> usize {
        self.c * self.kh * self.kw
    }

    /// Columns of the patch matrix, the output positions (Ho·Wo).
    fn p(&self) -> usize {
        self.ho * self.wo
    }
}

impl Conv2d {
    /// A convolution with this stride and padding at the active SIMD level.
    pub fn new(stride: usize, pad: usize) -> Self {
        Conv2d {
            stride,
            pad,
            level: None,
        }
    }

    /// The same convolution with its products at `level` (the same bits at every level).
    pub fn at_level(self, level: SimdLevel) -> Self {
        Conv2d {
            level: Some(level),
            ..self
        }
    }

    fn level(&self) -> SimdLevel {
        self.level.unwrap_or_else(SimdLevel::active)
    }

    /// The output size along one axis of `size` input pixels for a kernel of `k`, or `None`
    /// when the kernel does not fit the padded input.
    pub fn out_size(&self, size: usize, k: usize) -> Option<usize> {
        let padded = size + 2 * self.pad;
        (self.stride >= 1 && k >= 1 && padded >= k).then(|| (padded - k) / self.stride + 1)
    }

    fn dims(&self, x: &[usize], w: &[usize], b: usize) -> CResult<Dims> {
        let (&[n, c, h, wd], &[o, cw, kh, kw]) = (x, w) else {
            bail!("conv2d: expected x (N, C, H, W) and weight (O, C, kh, kw), got {x:?} and {w:?}")
        };
        if cw != c || b != o {
            bail!("conv2d: x has {c} channels, the weight ({o}, {cw}, {kh}, {kw}), the bias {b}")
        }
        let (Some(ho), Some(wo)) = (self.out_size(h, kh), self.out_size(wd, kw)) else {
            bail!(
                "conv2d: a {kh} × {kw} kernel at stride {} does not fit a {h} × {wd} input padded by {}",
                self.stride,
                self.pad
            )
        };
        Ok(Dims {
            n,
            c,
            h,
            w: wd,
            o,
            kh,
            kw,
            ho,
            wo,
        })
    }

    /// The patch matrix of one image `x` (C × H × W) into `cols` (K × P), zeros where a
    /// patch reaches into the padding.
    fn im2col(&self, d: &Dims, x: &[f32], cols: &mut [f32]) {
        let (s, pad) = (self.stride, self.pad);
        let p = d.p();
        for c in 0..d.c {
            let plane = &x[c * d.h * d.w..(c + 1) * d.h * d.w];
            for i in 0..d.kh {
                for j in 0..d.kw {
                    let row = ((c * d.kh + i) * d.kw + j) * p;
                    let out = &mut cols[row..row + p];
                    for oy in 0..d.ho {
                        let line = &mut out[oy * d.wo..(oy + 1) * d.wo];
                        let y = (oy * s + i).wrapping_sub(pad);
                        if y >= d.h {
                            line.fill(0.0);
                            continue;
                        }
                        let src = &plane[y * d.w..(y + 1) * d.w];
                        for (ox, v) in line.iter_mut().enumerate() {
                            let xx = (ox * s + j).wrapping_sub(pad);
                            *v = if xx < d.w { src[xx] } else { 0.0 };
                        }
                    }
                }
            }
        }
    }

    /// Adds the patch matrix's gradient `cols` (K × P) back onto one image's gradient `dx`
    /// (C × H × W), in the patch matrix's order.
    fn col2im(&self, d: &Dims, cols: &[f32], dx: &mut [f32]) {
        let (s, pad) = (self.stride, self.pad);
        let p = d.p();
        for c in 0..d.c {
            let plane = &mut dx[c * d.h * d.w..(c + 1) * d.h * d.w];
            for i in 0..d.kh {
                for j in 0..d.kw {
                    let row = ((c * d.kh + i) * d.kw + j) * p;
                    let grad = &cols[row..row + p];
                    for oy in 0..d.ho {
                        let y = (oy * s + i).wrapping_sub(pad);
                        if y >= d.h {
                            continue;
                        }
                        let dst = &mut plane[y * d.w..(y + 1) * d.w];
                        for (ox, g) in grad[oy * d.wo..(oy + 1) * d.wo].iter().enumerate() {
                            let xx = (ox * s + j).wrapping_sub(pad);
                            if xx < d.w {
                                dst[xx] += g;
                            }
                        }
                    }
                }
            }
        }
    }

    /// The forward pass on plain slices: `y` (N × O × P) from `x`, `w` and `b`.
    fn forward(&self, d: &Dims, x: &[f32], w: &[f32], b: &[f32]) -> Vec<f32> {
        let (k, p, o) = (d.k(), d.p(), d.o);
        let level = self.level();
        let mut cols = vec![0.0f32; k * p];
        let mut y = vec![0.0f32; d.n * o * p];
        let image = d.c * d.h * d.w;
        for (xn, yn) in x.chunks_exact(image).zip(y.chunks_exact_mut(o * p)) {
            self.im2col(d, xn, &mut cols);
            for (row, &bias) in yn.chunks_exact_mut(p).zip(b) {
                row.fill(bias);
            }
            // Y (O × P) = bias + W (O × K) · cols (K × P)
            sgemm_at(level, (o, p, k), yn, p, Start::C, w, (k, 1), &cols, (p, 1));
        }
        y
    }

    /// The backward pass on plain slices: the gradients of x, w and b for the output
    /// gradient `g` (N × O × P).
    fn backward(&self, d: &Dims, x: &[f32], w: &[f32], g: &[f32]) -> Grads {
        let (k, p, o) = (d.k(), d.p(), d.o);
        let level = self.level();
        let image = d.c * d.h * d.w;
        let mut cols = vec![0.0f32; k * p];
        let mut dcols = vec![0.0f32; k * p];
        let mut dx = vec![0.0f32; x.len()];
        let mut dw = vec![0.0f32; o * k];
        let mut db = vec![0.0f32; o];
        for (n, (xn, gn)) in x.chunks_exact(image).zip(g.chunks_exact(o * p)).enumerate() {
            self.im2col(d, xn, &mut cols);
            // dW (O × K) [+]= G (O × P) · colsᵀ (P × K)
            let start = if n == 0 { Start::Zero } else { Start::C };
            sgemm_at(
                level,
                (o, k, p),
                &mut dw,
                k,
                start,
                gn,
                (p, 1),
                &cols,
                (1, p),
            );
            // dcols (K × P) = Wᵀ (K × O) · G (O × P)
            sgemm_at(
                level,
                (k, p, o),
                &mut dcols,
                p,
                Start::Zero,
                w,
                (1, k),
                gn,
                (p, 1),
            );
            self.col2im(d, &dcols, &mut dx[n * image..(n + 1) * image]);
            for (acc, row) in db.iter_mut().zip(gn.chunks_exact(p)) {
                for v in row {
                    *acc += v;
                }
            }
        }
        Grads { dx, dw, db }
    }
}

/// The three gradients of one backward pass.
struct Grads {
    dx: Vec<f32>,
    dw: Vec<f32>,
    db: Vec<f32>,
}

impl CustomOp3 for Conv2d {
    fn name(&self) -> &'static str {
        "aerotrack-conv2d"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> CResult<(CpuStorage, Shape)> {
        let (x, w, b) = (
            f32_slice(s1, l1, OP, "the input")?,
            f32_slice(s2, l2, OP, "the weight")?,
            f32_slice(s3, l3, OP, "the bias")?,
        );
        let d = self.dims(l1.dims(), l2.dims(), b.len())?;
        let y = self.forward(&d, x, w, b);
        Ok((CpuStorage::F32(y), Shape::from((d.n, d.o, d.ho, d.wo))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        b: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> CResult<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let d = self.dims(x.dims(), w.dims(), b.elem_count())?;
        let grads = with_f32(x, OP, "the input", |xv| {
            with_f32(w, OP, "the weight", |wv| {
                with_f32(g, OP, "the gradient", |gv| self.backward(&d, xv, wv, gv))
            })
        })???;
        let dev = x.device();
        Ok((
            Some(Tensor::from_vec(grads.dx, x.dims(), dev)?),
            Some(Tensor::from_vec(grads.dw, w.dims(), dev)?),
            Some(Tensor::from_vec(grads.db, b.dims(), dev)?),
        ))
    }
}

/// `conv(x, w) + b` for x `(N, C, H, W)`, w `(O, C, kh, kw)`, b `(O)`: one op with its own
/// backward, on our fixed-order products.
///
/// # Errors
/// Shapes that do not match (the message names them), a kernel larger than the padded
/// input, a non-f32 or non-CPU tensor.
pub fn conv2d(x: &Tensor, w: &Tensor, b: &Tensor, op: Conv2d) -> CResult<Tensor> {
    if op.stride == 0 {
        bail!("conv2d: stride must be at least 1, got 0")
    }
    x.contiguous()?
        .apply_op3(&w.contiguous()?, &b.contiguous()?, op)
}

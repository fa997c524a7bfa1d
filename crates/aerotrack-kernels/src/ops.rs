//! Fused candle operations for the networks' hot paths, each a [`CustomOp`](candle_core::CustomOp1)
//! with a hand-written forward and backward:
//!
//! - [`linear`]: x·Wᵀ + b as one op (candle's `matmul` + `broadcast_add` is three nodes and
//!   two full-size temporaries on the backward pass);
//! - [`mish`]: x·tanh(softplus(x)) with one exponential per element and a stable softplus
//!   (candle's `mish` overflows to NaN gradients above x ≈ 89);
//! - [`tanh`]: 1 − 2/(e²ˣ + 1) with one exponential (candle calls libm's `tanhf` per element);
//! - [`gru`]: a whole GRU layer over whole sequences (PyTorch's gate order r, z, n), so the backward pass runs the recurrence once instead of one
//!   `narrow` (each allocating a full-size zero gradient) per step;
//! - [`exp_op`], [`sigmoid_op`]: elementwise with our own exponential;
//! - [`sum_all`], [`mean_all`]: reductions in a fixed order ([`fixed_sum`]);
//! - [`policy_terms`]: a multi-discrete policy's heads (H groups of C logits), the taken
//!   actions' summed log-probability and the summed entropy, as one `(N, 2)` result.
//!
//! Every matrix product goes through [`crate::gemm`] on the calling thread only: each
//! output element one fused multiply-add chain in a fixed order, so the results are the
//! same bits at every SIMD level and on every machine, and the network path never wakes a
//! thread pool. The exponential is the vectorisable [`crate::math::exp`]
//! (relative error < 2e-7). The gradient tests compare each op with finite differences and
//! with the plain candle composition.
//!
//! The ops run on the CPU with contiguous `f32` inputs (the wrappers make them
//! contiguous); anything else is an error, not a panic.

use candle_core::{CpuStorage, CustomOp1, CustomOp2, CustomOp3, Layout, Shape, Storage, Tensor};
use candle_core::{Result as CResult, bail};

use crate::cpu::dispatched;
use crate::gemm::{PackedB, Start, gemm_packed, sgemm};
use crate::math::{exp, gru_unit, mish_parts, sigmoid, tanh as tanh_f32};

/// The contiguous `f32` values of a CPU storage (a custom op's operand), or an error naming
/// the op and the operand.
///
/// # Errors
/// A storage of another type, or a layout that is not contiguous.
pub fn f32_slice<'a>(s: &'a CpuStorage, l: &Layout, op: &str, what: &str) -> CResult<&'a [f32]> {
    let CpuStorage::F32(v) = s else {
        bail!("{op}: expected {what} in f32")
    };
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&v[a..b]),
        None => bail!("{op}: expected {what} contiguous"),
    }
}

/// Runs `f` on the contiguous `f32` values of a CPU tensor (a custom op's operand in its
/// backward pass), or an error naming the op and the operand.
///
/// # Errors
/// A tensor that is not an `f32` tensor on the CPU.
pub fn with_f32<R>(t: &Tensor, op: &str, what: &str, f: impl FnOnce(&[f32]) -> R) -> CResult<R> {
    let t = t.contiguous()?;
    let (st, l) = t.storage_and_layout();
    match &*st {
        Storage::Cpu(cs) => Ok(f(f32_slice(cs, l, op, what)?)),
        _ => bail!("{op}: runs on the CPU only"),
    }
}

fn tensor(v: Vec<f32>, dims: &[usize]) -> CResult<Tensor> {
    Tensor::from_vec(v, dims, &candle_core::Device::Cpu)
}

fn dims2(l: &Layout, op: &str) -> CResult<(usize, usize)> {
    match l.dims() {
        [a, b] => Ok((*a, *b)),
        d => bail!("{op}: expected a 2-D tensor, got shape {d:?}"),
    }
}

// ------------------------------------------------------------------------ scratch pool

thread_local! {
    /// Buffers of this thread's earlier backward passes, for reuse.
    static POOL: std::cell::RefCell<Vec<Vec<f32>>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A buffer of `n` values for the caller to overwrite whole: a recycled one when the pool
/// has one large enough (its old values are left in place), else a fresh zeroed one.
fn scratch(n: usize) -> Vec<f32> {
    let reused = POOL.with(|p| {
        let mut p = p.borrow_mut();
        let i = p.iter().position(|v| v.capacity() >= n)?;
        Some(p.swap_remove(i))
    });
    match reused {
        Some(mut v) => {
            v.truncate(n);
            v.resize(n, 0.0);
            v
        }
        None => vec![0.0; n],
    }
}

/// Returns a buffer to this thread's pool (which keeps at most eight).
fn recycle(v: Vec<f32>) {
    POOL.with(|p| {
        let mut p = p.borrow_mut();
        if p.len() < 8 {
            p.push(v);
        }
    });
}

// ------------------------------------------------------------------------------- linear

struct Linear;

impl CustomOp3 for Linear {
    fn name(&self) -> &'static str {
        "aerotrack-linear"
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
            f32_slice(s1, l1, "linear", "x")?,
            f32_slice(s2, l2, "linear", "weight")?,
            f32_slice(s3, l3, "linear", "bias")?,
        );
        let (n, k) = dims2(l1, "linear x")?;
        let (o, kw) = dims2(l2, "linear weight")?;
        if kw != k || b.len() != o {
            bail!(
                "linear: x is (N, {k}), weight ({o}, {kw}), bias {}",
                b.len()
            );
        }
        let mut y = vec![0.0f32; n * o];
        sgemm((n, o, k), &mut y, o, Start::Row(b), x, (k, 1), w, (1, k));
        Ok((CpuStorage::F32(y), Shape::from((n, o))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _b: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> CResult<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (n, k) = x.dims2()?;
        let (o, _) = w.dims2()?;
        let (mut dx, mut dw, mut db) = (vec![0.0; n * k], vec![0.0; o * k], vec![0.0; o]);
        with_f32(g, "linear", "grad", |g| {
            with_f32(w, "linear", "weight", |w| {
                sgemm((n, k, o), &mut dx, k, Start::Zero, g, (o, 1), w, (k, 1));
            })?;
            with_f32(x, "linear", "x", |x| {
                sgemm((o, k, n), &mut dw, k, Start::Zero, g, (1, o), x, (k, 1));
            })?;
            for row in g.chunks_exact(o) {
                for (d, v) in db.iter_mut().zip(row) {
                    *d += v;
                }
            }
            Ok::<(), candle_core::Error>(())
        })??;
        Ok((
            Some(tensor(dx, &[n, k])?),
            Some(tensor(dw, &[o, k])?),
            Some(tensor(db, &[o])?),
        ))
    }
}

/// x·Wᵀ + b for x `(N, k)`, W `(o, k)` (PyTorch's layout), b `(o)`: one fused op.
pub fn linear(x: &Tensor, w: &Tensor, b: &Tensor) -> CResult<Tensor> {
    x.contiguous()?
        .apply_op3(&w.contiguous()?, &b.contiguous()?, Linear)
}

// --------------------------------------------------------------------- mish and tanh

dispatched! {
    /// y = mish(x).
    fn mish_fwd(x: &[f32], y: &mut [f32]) {
        for (y, &x) in y.iter_mut().zip(x) {
            *y = mish_parts(x).0;
        }
    }
}

dispatched! {
    /// d = g·mish'(x), with mish'(x) = t + x·(1 − t²)·σ(x) for t = tanh(softplus(x))
    /// (softplus' = σ).
    fn mish_bwd(x: &[f32], g: &[f32], d: &mut [f32]) {
        for ((d, &x), &g) in d.iter_mut().zip(x).zip(g) {
            let (_, t, s) = mish_parts(x);
            *d = g * (t + x * (1.0 - t * t) * s);
        }
    }
}

dispatched! {
    /// y = tanh(x).
    fn tanh_fwd(x: &[f32], y: &mut [f32]) {
        for (y, &x) in y.iter_mut().zip(x) {
            *y = tanh_f32(x);
        }
    }
}

dispatched! {
    /// y = eˣ.
    fn exp_fwd(x: &[f32], y: &mut [f32]) {
        for (y, &x) in y.iter_mut().zip(x) {
            *y = exp(x);
        }
    }
}

dispatched! {
    /// y = σ(x).
    fn sigmoid_fwd(x: &[f32], y: &mut [f32]) {
        for (y, &x) in y.iter_mut().zip(x) {
            *y = sigmoid(x);
        }
    }
}

/// An elementwise activation with its own backward.
#[derive(Clone, Copy)]
enum Activation {
    /// x·tanh(softplus(x)); the backward reads x.
    Mish,
    /// tanh(x); the backward reads y (tanh' = 1 − y²).
    Tanh,
    /// eˣ; the backward reads y.
    Exp,
    /// σ(x); the backward reads y (σ' = y·(1 − y)).
    Sigmoid,
}

impl CustomOp1 for Activation {
    fn name(&self) -> &'static str {
        match self {
            Activation::Mish => "aerotrack-mish",
            Activation::Tanh => "aerotrack-tanh",
            Activation::Exp => "aerotrack-exp",
            Activation::Sigmoid => "aerotrack-sigmoid",
        }
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> CResult<(CpuStorage, Shape)> {
        let x = f32_slice(s, l, self.name(), "the input")?;
        let mut y = vec![0.0f32; x.len()];
        match self {
            Activation::Mish => mish_fwd(x, &mut y),
            Activation::Tanh => tanh_fwd(x, &mut y),
            Activation::Exp => exp_fwd(x, &mut y),
            Activation::Sigmoid => sigmoid_fwd(x, &mut y),
        }
        Ok((CpuStorage::F32(y), l.shape().clone()))
    }

    fn bwd(&self, x: &Tensor, res: &Tensor, g: &Tensor) -> CResult<Option<Tensor>> {
        let d = with_f32(g, self.name(), "the gradient", |g| {
            let mut d = vec![0.0f32; g.len()];
            match self {
                Activation::Mish => with_f32(x, "mish", "the input", |x| mish_bwd(x, g, &mut d)),
                Activation::Tanh => with_f32(res, "tanh", "the output", |y| {
                    for ((d, &y), &gv) in d.iter_mut().zip(y).zip(g) {
                        *d = gv * (1.0 - y * y);
                    }
                }),
                Activation::Exp => with_f32(res, "exp", "the output", |y| {
                    for ((d, &y), &gv) in d.iter_mut().zip(y).zip(g) {
                        *d = gv * y;
                    }
                }),
                Activation::Sigmoid => with_f32(res, "sigmoid", "the output", |y| {
                    for ((d, &y), &gv) in d.iter_mut().zip(y).zip(g) {
                        *d = gv * (y * (1.0 - y));
                    }
                }),
            }
            .map(|()| d)
        })??;
        Ok(Some(tensor(d, x.dims())?))
    }
}

/// Mish, x·tanh(softplus(x)), elementwise: exact for every finite input, one exponential
/// per element, and its own backward.
pub fn mish(x: &Tensor) -> CResult<Tensor> {
    x.contiguous()?.apply_op1(Activation::Mish)
}

/// tanh(x) = 1 − 2/(e²ˣ + 1) elementwise (absolute error ≈ 1e-7), backward 1 − y².
pub fn tanh(x: &Tensor) -> CResult<Tensor> {
    x.contiguous()?.apply_op1(Activation::Tanh)
}

/// eˣ elementwise with [`crate::math::exp`] (relative error < 2e-7; libm's `expf`, which
/// candle calls, may differ between machines), backward g·eˣ.
pub fn exp_op(x: &Tensor) -> CResult<Tensor> {
    x.contiguous()?.apply_op1(Activation::Exp)
}

/// σ(x) = 1/(1 + e⁻ˣ) elementwise with [`crate::math::sigmoid`], backward g·σ·(1 − σ).
pub fn sigmoid_op(x: &Tensor) -> CResult<Tensor> {
    x.contiguous()?.apply_op1(Activation::Sigmoid)
}

// -------------------------------------------------------------------------------- sum

/// The sum of all elements in a fixed order: sixteen running sums (element i goes to sum
/// i mod 16, in order), then halved pairwise, 16 → 8 → 4 → 2 → 1. The order is the
/// algorithm's, not the vector width's, so every build gives the same bits (candle's own
/// sum switches to an AVX2 kernel at run time).
#[inline(always)]
pub fn fixed_sum(x: &[f32]) -> f32 {
    const LANES: usize = 16;
    let mut acc = [0.0f32; LANES];
    let chunks = x.chunks_exact(LANES);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    for (a, v) in acc.iter_mut().zip(rest) {
        *a += v;
    }
    let mut w = LANES;
    while w > 1 {
        w /= 2;
        for j in 0..w {
            acc[j] += acc[j + w];
        }
    }
    acc[0]
}

dispatched! {
    /// The fixed-order sum, written to `out[0]`.
    fn sum_fwd(x: &[f32], out: &mut [f32]) {
        out[0] = fixed_sum(x);
    }
}

/// The sum of all elements, as a scalar.
struct SumAll;

impl CustomOp1 for SumAll {
    fn name(&self) -> &'static str {
        "aerotrack-sum"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> CResult<(CpuStorage, Shape)> {
        let x = f32_slice(s, l, "sum", "the input")?;
        let mut out = [0.0f32];
        sum_fwd(x, &mut out);
        Ok((CpuStorage::F32(vec![out[0]]), Shape::from(())))
    }

    fn bwd(&self, x: &Tensor, _res: &Tensor, g: &Tensor) -> CResult<Option<Tensor>> {
        let g = with_f32(g, "sum", "grad", |g| g.first().copied())?;
        let Some(g) = g else {
            bail!("sum: empty gradient")
        };
        Ok(Some(tensor(vec![g; x.elem_count()], x.dims())?))
    }
}

/// The sum of every element of `x` as a rank-0 tensor, in [`fixed_sum`]'s order; its
/// gradient is the incoming one broadcast.
pub fn sum_all(x: &Tensor) -> CResult<Tensor> {
    x.contiguous()?.apply_op1(SumAll)
}

/// The mean of every element of `x` ([`sum_all`] / the count) as a rank-0 tensor.
pub fn mean_all(x: &Tensor) -> CResult<Tensor> {
    let n = x.elem_count().max(1);
    sum_all(x)? / n as f64
}

// ------------------------------------------------------------------------------ GRU

dispatched! {
    /// One step's gates for one sequence: from gi and gh (3h each) and h_prev, writes h and
    /// the saved r, z, n and W_hn·h + b_hn.
    fn gru_gates_fwd(
        gi: &[f32],
        gh: &[f32],
        hp: &[f32],
        out: &mut [f32],
        sr: &mut [f32],
        sz: &mut [f32],
        sn: &mut [f32],
        sg: &mut [f32],
    ) {
        let h = out.len();
        let (gir, giz, gin) = (&gi[..h], &gi[h..2 * h], &gi[2 * h..3 * h]);
        let (ghr, ghz, ghn) = (&gh[..h], &gh[h..2 * h], &gh[2 * h..3 * h]);
        let (hp, sr, sz, sn, sg) = (&hp[..h], &mut sr[..h], &mut sz[..h], &mut sn[..h], &mut sg[..h]);
        for j in 0..h {
            let (r, z, n, hn) = gru_unit([gir[j], giz[j], gin[j]], [ghr[j], ghz[j], ghn[j]], hp[j]);
            out[j] = hn;
            sr[j] = r;
            sz[j] = z;
            sn[j] = n;
            sg[j] = ghn[j];
        }
    }
}

dispatched! {
    /// [`gru_gates_fwd`] without the saved values, for a forward pass that no backward
    /// pass will follow: the same arithmetic, so the same h.
    fn gru_gates_fwd_unsaved(gi: &[f32], gh: &[f32], hp: &[f32], out: &mut [f32]) {
        let h = out.len();
        let (gir, giz, gin) = (&gi[..h], &gi[h..2 * h], &gi[2 * h..3 * h]);
        let (ghr, ghz, ghn) = (&gh[..h], &gh[h..2 * h], &gh[2 * h..3 * h]);
        let hp = &hp[..h];
        for j in 0..h {
            out[j] = gru_unit([gir[j], giz[j], gin[j]], [ghr[j], ghz[j], ghn[j]], hp[j]).3;
        }
    }
}

dispatched! {
    /// One step's gate gradients for one sequence: from dL/dh (`go` plus the carried `c`)
    /// and the saved gates, writes dL/dgi and dL/dgh (3h each) and sets `c` to the direct
    /// part of dL/dh_prev (z·dh; the W_hh part is added by the caller's matrix product).
    fn gru_gates_bwd(
        saved: &[f32],
        hp: &[f32],
        go: &[f32],
        c: &mut [f32],
        di: &mut [f32],
        dg: &mut [f32],
    ) {
        let h = c.len();
        let (sr, sz, sn, sg) = (&saved[..h], &saved[h..2 * h], &saved[2 * h..3 * h], &saved[3 * h..4 * h]);
        let (hp, go) = (&hp[..h], &go[..h]);
        let (dir, rest) = di[..3 * h].split_at_mut(h);
        let (diz, din) = rest.split_at_mut(h);
        let (dgr, rest) = dg[..3 * h].split_at_mut(h);
        let (dgz, dgn) = rest.split_at_mut(h);
        for j in 0..h {
            let dh = go[j] + c[j];
            let (r, z, n) = (sr[j], sz[j], sn[j]);
            // h = n + z·(h_prev − n)
            let dn = dh * (1.0 - z);
            let dz = dh * (hp[j] - n);
            c[j] = dh * z;
            // n = tanh(gi_n + r·ghn), r = σ(·), z = σ(·)
            let dpn = dn * (1.0 - n * n);
            let dpr = dpn * sg[j] * r * (1.0 - r);
            let dpz = dz * z * (1.0 - z);
            dir[j] = dpr;
            diz[j] = dpz;
            din[j] = dpn;
            dgr[j] = dpr;
            dgz[j] = dpz;
            dgn[j] = dpn * r;
        }
    }
}

/// The recurrence of one GRU layer over whole sequences. Inputs: the input projections
/// gi = x·W_ihᵀ + b_ih of every step `(B·L, 3h)` (sample `b·L + t`, as [`linear`] gives
/// them), h0 `(B, h)` and b_hh `(3h)` flat in one vector, and W_hh `(3h, h)`. Output: every
/// hidden state `(B·L, h)` in the same order. The forward keeps r, z, n and W_hn·h + b_hn
/// of every step for the backward pass. Taking W_hh and W_ih as they are (the input
/// projection is a [`linear`] before it) leaves candle no copy of the weights to make in
/// either pass.
struct GruRecurrence {
    batch: usize,
    steps: usize,
    hidden: usize,
    /// Whether a backward pass can follow (some input tracks gradients): only then are the
    /// gates saved.
    save: bool,
    /// Whether h0 tracks a gradient; when it does not, the backward pass leaves its
    /// gradient zero and skips the first step's recurrent product, which only it needs.
    h0_grad: bool,
    saved: std::sync::Mutex<Vec<f32>>,
}

impl GruRecurrence {
    fn check(&self, l1: &Layout, l2: &Layout, l3: &Layout) -> CResult<()> {
        let (b, l, h) = (self.batch, self.steps, self.hidden);
        if h == 0
            || l1.dims() != [b * l, 3 * h]
            || l2.dims() != [b * h + 3 * h]
            || l3.dims() != [3 * h, h]
        {
            bail!(
                "gru: input projections {:?}, initial states and bias {:?} and W_hh {:?} do not \
                 agree with B = {b}, L = {l}, h = {h}",
                l1.dims(),
                l2.dims(),
                l3.dims()
            );
        }
        Ok(())
    }

    fn lock(&self) -> CResult<std::sync::MutexGuard<'_, Vec<f32>>> {
        self.saved
            .lock()
            .map_err(|_| candle_core::Error::Msg("gru: poisoned lock".into()))
    }
}

impl CustomOp3 for GruRecurrence {
    fn name(&self) -> &'static str {
        "aerotrack-gru"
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
        self.check(l1, l2, l3)?;
        let (b, l, h) = (self.batch, self.steps, self.hidden);
        let (gi, hb, whh) = (
            f32_slice(s1, l1, "gru", "the input projections")?,
            f32_slice(s2, l2, "gru", "the initial states and bias")?,
            f32_slice(s3, l3, "gru", "W_hh")?,
        );
        let (h0, bhh) = hb.split_at(b * h);
        // both written whole below
        let mut hs = scratch(b * l * h);
        let mut saved = if self.save {
            scratch(b * l * 4 * h)
        } else {
            Vec::new()
        };
        let mut gh = scratch(b * 3 * h);
        // W_hhᵀ (h × 3h), packed once for the L steps
        let whh_t = PackedB::new(h, 3 * h, whh, (1, h));
        for t in 0..l {
            // gh = h_{t−1}·W_hhᵀ + b_hh for all B sequences (rows at stride L·h in hs),
            // written whole
            if t == 0 {
                gemm_packed(b, &mut gh, 3 * h, Start::Row(bhh), h0, (h, 1), &whh_t);
            } else {
                let prev = &hs[(t - 1) * h..];
                gemm_packed(b, &mut gh, 3 * h, Start::Row(bhh), prev, (l * h, 1), &whh_t);
            }
            for s in 0..b {
                let row = s * l + t;
                let (before, after) = hs.split_at_mut(row * h);
                let hp: &[f32] = if t == 0 {
                    &h0[s * h..(s + 1) * h]
                } else {
                    &before[(row - 1) * h..]
                };
                let (gi_row, gh_row) = (
                    &gi[row * 3 * h..(row + 1) * 3 * h],
                    &gh[s * 3 * h..(s + 1) * 3 * h],
                );
                if !self.save {
                    gru_gates_fwd_unsaved(gi_row, gh_row, hp, &mut after[..h]);
                    continue;
                }
                let sv = &mut saved[row * 4 * h..(row + 1) * 4 * h];
                let (sr, rest) = sv.split_at_mut(h);
                let (sz, rest) = rest.split_at_mut(h);
                let (sn, sg) = rest.split_at_mut(h);
                gru_gates_fwd(gi_row, gh_row, hp, &mut after[..h], sr, sz, sn, sg);
            }
        }
        *self.lock()? = saved;
        recycle(gh);
        Ok((CpuStorage::F32(hs), Shape::from((b * l, h))))
    }

    fn bwd(
        &self,
        _gi: &Tensor,
        hb: &Tensor,
        whh: &Tensor,
        res: &Tensor,
        grad: &Tensor,
    ) -> CResult<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (b, l, h) = (self.batch, self.steps, self.hidden);
        // taken out of the op, to be recycled at the end (a second backward pass through
        // the same graph is an error)
        let saved = std::mem::take(&mut *self.lock()?);
        if saved.len() != b * l * 4 * h {
            bail!("gru: backward without a forward, or a second backward through the same graph");
        }
        // read the inputs in place: hold their storages for the whole backward pass
        let held = [
            hb.contiguous()?,
            res.contiguous()?,
            grad.contiguous()?,
            whh.contiguous()?,
        ];
        let guards: Vec<_> = held.iter().map(Tensor::storage_and_layout).collect();
        let mut data: Vec<&[f32]> = Vec::with_capacity(guards.len());
        for (st, l) in &guards {
            match &**st {
                Storage::Cpu(cs) => data.push(f32_slice(cs, l, "gru backward", "an operand")?),
                _ => bail!("gru: runs on the CPU only"),
            }
        }
        let (hb, hs, gout, whh) = (data[0], data[1], data[2], data[3]);
        let h0 = &hb[..b * h];
        // h_{t−1} of every (sequence, step), row-major (B·L, h); it and the gate gradient
        // of the recurrent product are written whole, so they come from the scratch pool
        // unzeroed
        let hprev = previous_states(h0, hs, (b, l, h));
        let mut dgi = vec![0.0f32; b * l * 3 * h];
        let mut dgh = scratch(b * l * 3 * h);
        // dh0, then db_hh
        let mut dhb = vec![0.0f32; b * h + 3 * h];
        let (carry, dbhh) = dhb.split_at_mut(b * h);
        // W_hh (3h × h), packed once for the L steps
        let whh_p = PackedB::new(3 * h, h, whh, (h, 1));
        for t in (0..l).rev() {
            for s in 0..b {
                let row = s * l + t;
                gru_gates_bwd(
                    &saved[row * 4 * h..(row + 1) * 4 * h],
                    &hprev[row * h..(row + 1) * h],
                    &gout[row * h..(row + 1) * h],
                    &mut carry[s * h..(s + 1) * h],
                    &mut dgi[row * 3 * h..(row + 1) * 3 * h],
                    &mut dgh[row * 3 * h..(row + 1) * 3 * h],
                );
            }
            // carry += dgh_t·W_hh, (B × 3h)·(3h × h), rows of dgh at stride L·3h; at
            // t = 0 the carry is dh0
            if t > 0 || self.h0_grad {
                let d = &dgh[t * 3 * h..];
                gemm_packed(b, carry, h, Start::C, d, (l * 3 * h, 1), &whh_p);
            } else {
                carry.fill(0.0);
            }
        }
        // dW_hh = dghᵀ·h_prev, db_hh the column sums of dgh
        let n = b * l;
        let mut dwhh = vec![0.0f32; 3 * h * h];
        sgemm(
            (3 * h, h, n),
            &mut dwhh,
            h,
            Start::Zero,
            &dgh,
            (1, 3 * h),
            &hprev,
            (h, 1),
        );
        for row in dgh.chunks_exact(3 * h) {
            for (d, v) in dbhh.iter_mut().zip(row) {
                *d += v;
            }
        }
        for v in [hprev, dgh, saved] {
            recycle(v);
        }
        Ok((
            Some(tensor(dgi, &[n, 3 * h])?),
            Some(tensor(dhb, &[b * h + 3 * h])?),
            Some(tensor(dwhh, &[3 * h, h])?),
        ))
    }
}

/// h_{t−1} of every (sequence, step) of a GRU layer's `(B·L, h)` states `hs` from `h0`,
/// row-major (B·L, h), in an unzeroed scratch buffer (every entry is written).
fn previous_states(h0: &[f32], hs: &[f32], (b, l, h): (usize, usize, usize)) -> Vec<f32> {
    let mut hprev = scratch(b * l * h);
    for s in 0..b {
        hprev[s * l * h..(s * l + 1) * h].copy_from_slice(&h0[s * h..(s + 1) * h]);
        hprev[(s * l + 1) * h..(s + 1) * l * h]
            .copy_from_slice(&hs[s * l * h..((s + 1) * l - 1) * h]);
    }
    hprev
}

/// Every hidden state of a GRU layer (PyTorch's `nn.GRU` layout and gate order r, z, n)
/// run over `B` sequences of `L` steps whose inputs x are given row by row `(B·L, k)`
/// (sample `b·L + t`), from h0 `(B, h)`: r = σ(W_ir·x + b_ir + W_hr·h + b_hr),
/// z = σ(W_iz·x + b_iz + W_hz·h + b_hz), n = tanh(W_in·x + b_in + r·(W_hn·h + b_hn)),
/// h' = (1 − z)·n + z·h. Output `(B·L, h)` in the same order. Two ops: the input
/// projection of every step as one [`linear`], and the recurrence, whose backward pass runs
/// once over the sequence. When no input tracks a gradient (a forward pass with detached
/// weights, as in evaluation) the gates are not saved for one.
pub fn gru_rows(
    x: &Tensor,
    h0: &Tensor,
    steps: usize,
    (w_ih, b_ih, w_hh, b_hh): (&Tensor, &Tensor, &Tensor, &Tensor),
) -> CResult<Tensor> {
    let (batch, hidden) = h0.dims2()?;
    let rows = x.dims2()?.0;
    if steps == 0 || rows != batch * steps {
        bail!(
            "gru: {rows} input rows are not {batch} sequences of {steps} steps (h0 {:?})",
            h0.dims()
        );
    }
    let gi = linear(x, w_ih, b_ih)?;
    let hb = Tensor::cat(&[&h0.flatten_all()?, &b_hh.flatten_all()?], 0)?;
    let whh = w_hh.contiguous()?;
    let save = gi.track_op() || hb.track_op() || whh.track_op();
    gi.apply_op3(
        &hb,
        &whh,
        GruRecurrence {
            batch,
            steps,
            hidden,
            save,
            h0_grad: h0.track_op(),
            saved: std::sync::Mutex::new(Vec::new()),
        },
    )
}

/// [`gru_rows`] on x `(B, L, k)`, every hidden state as `(B, L, h)`.
pub fn gru(
    x: &Tensor,
    h0: &Tensor,
    weights: (&Tensor, &Tensor, &Tensor, &Tensor),
) -> CResult<Tensor> {
    let (b, l, k) = x.dims3()?;
    let h = h0.dim(1)?;
    gru_rows(&x.reshape((b * l, k))?, h0, l, weights)?.reshape((b, l, h))
}

// ---------------------------------------------------------------------- policy head

/// `H` heads of `C` choices each.
struct PolicyTerms<const H: usize, const C: usize>;

/// Log-probabilities of one group of `C` logits, and its entropy.
#[inline(always)]
fn log_softmax_group<const C: usize>(x: &[f32]) -> ([f32; C], f32) {
    let m = x.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
    let mut e = [0.0f32; C];
    let mut s = 0.0f32;
    for (ei, &xi) in e.iter_mut().zip(x) {
        *ei = exp(xi - m);
        s += *ei;
    }
    // libm's logf in plain Rust (the system's may differ between machines)
    let lse = m + libm::logf(s);
    let mut lp = [0.0f32; C];
    let mut ent = 0.0f32;
    for (j, l) in lp.iter_mut().enumerate() {
        *l = x[j] - lse;
        ent -= (e[j] / s) * *l;
    }
    (lp, ent)
}

impl<const H: usize, const C: usize> CustomOp2 for PolicyTerms<H, C> {
    fn name(&self) -> &'static str {
        "aerotrack-policy-terms"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> CResult<(CpuStorage, Shape)> {
        let x = f32_slice(s1, l1, "policy_terms", "logits")?;
        let (n, w) = dims2(l1, "policy_terms logits")?;
        let a = actions::<H, C>(s2, l2, n)?;
        if w != H * C {
            bail!("policy_terms: logits must be (N, {}), got (N, {w})", H * C);
        }
        let mut out = vec![0.0f32; n * 2];
        for i in 0..n {
            let (mut lp, mut ent) = (0.0f32, 0.0f32);
            for g in 0..H {
                let off = i * w + g * C;
                let (l, e) = log_softmax_group::<C>(&x[off..off + C]);
                lp += l[a[i * H + g] as usize];
                ent += e;
            }
            out[2 * i] = lp;
            out[2 * i + 1] = ent;
        }
        Ok((CpuStorage::F32(out), Shape::from((n, 2))))
    }

    fn bwd(
        &self,
        logits: &Tensor,
        acts: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> CResult<(Option<Tensor>, Option<Tensor>)> {
        let (n, w) = logits.dims2()?;
        let a: Vec<u32> = acts.flatten_all()?.to_vec1::<u32>()?;
        let g = with_f32(grad, "policy_terms", "grad", <[f32]>::to_vec)?;
        let d = with_f32(logits, "policy_terms", "logits", |x| {
            let mut d = vec![0.0f32; n * w];
            for i in 0..n {
                let (gl, ge) = (g[2 * i], g[2 * i + 1]);
                for h in 0..H {
                    let off = i * w + h * C;
                    let (lp, ent) = log_softmax_group::<C>(&x[off..off + C]);
                    let taken = a[i * H + h] as usize;
                    for j in 0..C {
                        let p = exp(lp[j]);
                        // ∂ log p_a/∂x_j = 1[j = a] − p_j; ∂H/∂x_j = −p_j·(log p_j + H)
                        let one = if j == taken { 1.0 } else { 0.0 };
                        d[off + j] = gl * (one - p) - ge * p * (lp[j] + ent);
                    }
                }
            }
            d
        })?;
        Ok((Some(tensor(d, &[n, w])?), None))
    }
}

fn actions<'a, const H: usize, const C: usize>(
    s: &'a CpuStorage,
    l: &Layout,
    n: usize,
) -> CResult<&'a [u32]> {
    let CpuStorage::U32(v) = s else {
        bail!("policy_terms: actions must be u32")
    };
    let Some((a, b)) = l.contiguous_offsets() else {
        bail!("policy_terms: actions must be contiguous")
    };
    let v = &v[a..b];
    if v.len() != n * H || v.iter().any(|&x| x as usize >= C) {
        bail!("policy_terms: actions must be (N, {H}) indices below {C}");
    }
    Ok(v)
}

/// A multi-discrete policy's head in one op: from logits `(N, H·C)` (`H` groups of `C`)
/// and the taken actions `(N, H)` (u32 indices below `C`), returns `(N, 2)`: column 0 the
/// log-probability of the taken actions summed over the heads, column 1 the entropy summed
/// over the heads. Each group's log-softmax is computed once, stably (max-shifted).
pub fn policy_terms<const H: usize, const C: usize>(
    logits: &Tensor,
    actions: &Tensor,
) -> CResult<Tensor> {
    logits
        .contiguous()?
        .apply_op2(&actions.contiguous()?, PolicyTerms::<H, C>)
}

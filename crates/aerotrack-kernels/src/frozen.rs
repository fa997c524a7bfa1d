//! The candle-free frozen forward of the recurrent body FC(n→h) → FC(h→h) + Mish →
//! GRU(h) + Mish → head(h→o): the same network as the candle ops compute, in plain `f32`,
//! with no allocation per call. Rollouts and deployment use it; a learner rebuilds it from
//! its candle weights after each update.
//!
//! Weights are stored transposed (input-major) and packed in output panels, so each layer
//! is a sequence of `y += x_i · W[i, :]` row updates that the compiler vectorises, with
//! each output element one fused multiply-add chain in input order (see `affine_batch`).
//! A batch of [`PRODUCT_ROWS`] rows or more runs each layer as a matrix product instead
//! ([`crate::gemm`], with the same weights packed for its register tile): the same chain
//! per element, with each weight load shared by more rows. So a batch gives bitwise the
//! results of one sample at a time, and every SIMD build (baseline, AVX2, AVX-512) the
//! same bits.

use crate::cpu::SimdLevel;
use crate::error::{Result, shape};
use crate::gemm::{PackedB, Start, gemm_packed};
use crate::math::{gru_unit, mish_f32};

/// The widths of one recurrent network: `input` observations, `hidden` units in the two
/// dense layers and the GRU, `out` head outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NetShape {
    /// Input width n.
    pub input: usize,
    /// Hidden width h.
    pub hidden: usize,
    /// Head width o.
    pub out: usize,
}

impl NetShape {
    /// The parameter names and shapes, in the fixed order that initialisation, checkpoints,
    /// the candle network and the frozen copy all follow (PyTorch's layout: a weight is
    /// `[out, in]`; the GRU's gates are stacked r, z, n).
    pub fn parameter_specs(&self) -> Vec<(&'static str, Vec<usize>)> {
        let (n, h, o) = (self.input, self.hidden, self.out);
        vec![
            ("fc1.weight", vec![h, n]),
            ("fc1.bias", vec![h]),
            ("fc2.weight", vec![h, h]),
            ("fc2.bias", vec![h]),
            ("gru.weight_ih", vec![3 * h, h]),
            ("gru.weight_hh", vec![3 * h, h]),
            ("gru.bias_ih", vec![3 * h]),
            ("gru.bias_hh", vec![3 * h]),
            ("head.weight", vec![o, h]),
            ("head.bias", vec![o]),
        ]
    }
}

/// One network's weights, transposed and packed for the row-update layout.
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenNet {
    shape: NetShape,
    w1t: Vec<f32>,
    b1: Vec<f32>,
    w2t: Vec<f32>,
    b2: Vec<f32>,
    wiht: Vec<f32>,
    bih: Vec<f32>,
    whht: Vec<f32>,
    bhh: Vec<f32>,
    wht: Vec<f32>,
    bh: Vec<f32>,
    /// The layers' weights again (fc1, fc2, GRU input, GRU recurrent, head), packed for
    /// the matrix-product kernel, which batches of [`PRODUCT_ROWS`] rows or more run on:
    /// its register tile shares each weight load among 6 (AVX2) or 8 (AVX-512) rows.
    products: [PackedB; 5],
    /// The widest instructions it runs with.
    simd: SimdLevel,
    /// Whether it uses AVX-512's wider register blocks.
    wide: bool,
}

/// The batch from which the layers run as matrix products ([`crate::gemm`]) instead of
/// row updates. Both compute every output as the same fused multiply-add chain from its
/// bias over the inputs in order, so the choice changes no bit; it only picks the faster
/// blocking (one row at a time keeps the 64-wide panels of the row updates).
pub const PRODUCT_ROWS: usize = 8;

/// Working memory for [`FrozenNet::step_batch`] up to its batch size, allocated once.
#[derive(Clone, Debug)]
pub struct Scratch {
    batch: usize,
    a1: Vec<f32>,
    a2: Vec<f32>,
    gi: Vec<f32>,
    gh: Vec<f32>,
    m: Vec<f32>,
}

impl Scratch {
    /// Scratch for width `hidden` and one sample at a time.
    pub fn new(hidden: usize) -> Self {
        Self::with_batch(hidden, 1)
    }

    /// Scratch for width `hidden` and batches of up to `batch` samples.
    pub fn with_batch(hidden: usize, batch: usize) -> Self {
        let b = batch.max(1);
        Self {
            batch: b,
            a1: vec![0.0; b * hidden],
            a2: vec![0.0; b * hidden],
            gi: vec![0.0; b * 3 * hidden],
            gh: vec![0.0; b * 3 * hidden],
            m: vec![0.0; b * hidden],
        }
    }

    /// The largest batch it holds.
    pub fn batch(&self) -> usize {
        self.batch
    }
}

fn transpose(w: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut t = vec![0.0; w.len()];
    for r in 0..rows {
        for c in 0..cols {
            t[c * rows + r] = w[r * cols + c];
        }
    }
    t
}

/// The widths of the output panels, widest first: a layer of `no` outputs is cut into
/// panels of 64 while they fit, then 16, 8 and 1.
const PANELS: [usize; 4] = [64, 16, 8, 1];

/// An input-major weight matrix (`ni` rows of `no`) stored panel by panel: each panel of
/// `w` outputs holds its `ni × w` weights contiguously, so a layer streams through memory
/// in one pass.
fn pack(wt: &[f32], ni: usize, no: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(ni * no);
    let mut j = 0;
    for w in PANELS {
        while j + w <= no {
            for i in 0..ni {
                out.extend_from_slice(&wt[i * no + j..i * no + j + w]);
            }
            j += w;
        }
    }
    out
}

/// `batch` rows of y (each `no` wide) = b + x·W for `batch` rows of x (each `ni` wide),
/// with W packed by [`pack`]. Every output element is one fused multiply-add chain over
/// the inputs in order, started from its bias, whatever the blocking: so any batch size
/// gives the same bits as one row at a time, and the baseline build (libm's exactly
/// rounded `fmaf`) the same bits as the AVX2/FMA build. One row at a time runs a 64-wide
/// panel at once, so that eight independent accumulators hide the multiply-add latency;
/// blocks of four rows share each weight load 16 outputs at a time.
#[inline(always)]
fn affine_batch<const WIDE: bool>(
    x: &[f32],
    ni: usize,
    packed: &[f32],
    b: &[f32],
    y: &mut [f32],
    no: usize,
    batch: usize,
) {
    let mut r = 0;
    while r + 4 <= batch {
        affine_rows::<4, WIDE>(&x[r * ni..], ni, packed, b, &mut y[r * no..], no);
        r += 4;
    }
    while r < batch {
        affine_rows::<1, WIDE>(&x[r * ni..], ni, packed, b, &mut y[r * no..], no);
        r += 1;
    }
}

#[inline(always)]
fn affine_rows<const R: usize, const WIDE: bool>(
    x: &[f32],
    ni: usize,
    packed: &[f32],
    b: &[f32],
    y: &mut [f32],
    no: usize,
) {
    let (mut j, mut start) = (0, 0);
    for w in PANELS {
        while j + w <= no {
            let panel = &packed[start..start + ni * w];
            match (R, w) {
                (1, 64) => affine_block::<R, 64>(x, ni, panel, 64, 0, b, y, no, j),
                // 16 zmm accumulators with AVX-512
                (_, 64) if WIDE => affine_block::<R, 64>(x, ni, panel, 64, 0, b, y, no, j),
                (_, 64) => {
                    for sub in 0..4 {
                        affine_block::<R, 16>(x, ni, panel, 64, 16 * sub, b, y, no, j + 16 * sub)
                    }
                }
                (_, 16) => affine_block::<R, 16>(x, ni, panel, 16, 0, b, y, no, j),
                (_, 8) => affine_block::<R, 8>(x, ni, panel, 8, 0, b, y, no, j),
                _ => affine_block::<R, 1>(x, ni, panel, 1, 0, b, y, no, j),
            }
            j += w;
            start += ni * w;
        }
    }
}

/// Outputs `j0..j0 + W` of `R` rows, accumulated in registers, from columns
/// `off..off + W` of a panel `pw` wide.
#[inline(always)]
#[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
fn affine_block<const R: usize, const W: usize>(
    x: &[f32],
    ni: usize,
    panel: &[f32],
    pw: usize,
    off: usize,
    b: &[f32],
    y: &mut [f32],
    no: usize,
    j0: usize,
) {
    let mut acc = [[0.0f32; W]; R];
    for a in acc.iter_mut() {
        a.copy_from_slice(&b[j0..j0 + W]);
    }
    for i in 0..ni {
        let w = &panel[i * pw + off..][..W];
        for r in 0..R {
            let xv = x[r * ni + i];
            for jj in 0..W {
                acc[r][jj] = xv.mul_add(w[jj], acc[r][jj]);
            }
        }
    }
    for r in 0..R {
        y[r * no + j0..][..W].copy_from_slice(&acc[r]);
    }
}

impl FrozenNet {
    /// From flat row-major values in [`NetShape::parameter_specs`] order.
    ///
    /// # Errors
    /// [`crate::KernelError::Shape`] when the count or a size is not the shape's.
    pub fn from_values(net: NetShape, v: &[Vec<f32>]) -> Result<Self> {
        let specs = net.parameter_specs();
        if v.len() != specs.len() {
            return Err(shape(
                "weights",
                format!("{} tensors", specs.len()),
                v.len(),
            ));
        }
        for ((name, dims), x) in specs.iter().zip(v) {
            let n: usize = dims.iter().product();
            if x.len() != n {
                return Err(shape(*name, format!("{n} values"), x.len()));
            }
        }
        let (ni, h, out) = (net.input, net.hidden, net.out);
        let level = SimdLevel::active();
        // W is [out, in] row-major, so B = Wᵀ (in × out) has strides (1, in)
        let product =
            |w: &[f32], no: usize, ni: usize| PackedB::at_level(level, ni, no, w, (1, ni));
        Ok(Self {
            products: [
                product(&v[0], h, ni),
                product(&v[2], h, h),
                product(&v[4], 3 * h, h),
                product(&v[5], 3 * h, h),
                product(&v[8], out, h),
            ],
            shape: net,
            w1t: pack(&transpose(&v[0], h, ni), ni, h),
            b1: v[1].clone(),
            w2t: pack(&transpose(&v[2], h, h), h, h),
            b2: v[3].clone(),
            wiht: pack(&transpose(&v[4], 3 * h, h), h, 3 * h),
            whht: pack(&transpose(&v[5], 3 * h, h), h, 3 * h),
            bih: v[6].clone(),
            bhh: v[7].clone(),
            wht: pack(&transpose(&v[8], out, h), h, out),
            bh: v[9].clone(),
            simd: level,
            wide: level == SimdLevel::Avx512,
        })
    }

    /// The same network run with the register blocks of `level` and the widest
    /// instructions the CPU has up to it (a level the CPU lacks keeps its blocking in
    /// narrower instructions): for tests that every level gives the same bits.
    pub fn at_level(mut self, level: SimdLevel) -> Self {
        self.simd = level.min(SimdLevel::detect());
        self.wide = level == SimdLevel::Avx512;
        for p in &mut self.products {
            *p = p.repacked(level);
        }
        self
    }

    /// The widths.
    pub fn shape(&self) -> NetShape {
        self.shape
    }

    /// The hidden width.
    pub fn hidden(&self) -> usize {
        self.shape.hidden
    }

    /// The head's width.
    pub fn out(&self) -> usize {
        self.shape.out
    }

    /// One step: reads `obs` and the hidden state `h` (updated in place), writes the head's
    /// output to `out` (`self.out()` values): [`FrozenNet::step_batch`] with one sample.
    pub fn step<const N: usize>(
        &self,
        obs: &[f32; N],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
    ) {
        self.step_batch(std::slice::from_ref(obs), h, s, out)
    }
}

impl FrozenNet {
    /// [`FrozenNet::step`] for `obs.len()` samples at once (≤ the scratch's batch): `h` holds
    /// their hidden states row by row (updated), `out` their head outputs row by row. Gives
    /// bitwise the results of one `step` per sample. Runs the AVX-512 or AVX2/FMA build of
    /// the same code when the CPU has it: the arithmetic per element is the same in every
    /// build (exactly rounded fused multiply-adds, no reassociation), so all give the same
    /// bits; AVX-512 only widens the register blocks.
    pub fn step_batch<const N: usize>(
        &self,
        obs: &[[f32; N]],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
    ) {
        assert_eq!(N, self.shape.input, "observation width");
        self.step_rows(obs.as_flattened(), h, s, out)
    }

    /// [`FrozenNet::step_batch`] on inputs laid out row by row in one slice (`x.len()` a
    /// multiple of the input width, one row per sample), for callers whose input width is
    /// chosen at run time. The same bits as `step_batch` on the same rows.
    pub fn step_rows(&self, x: &[f32], h: &mut [f32], s: &mut Scratch, out: &mut [f32]) {
        let ni = self.shape.input;
        assert!(
            ni > 0 && x.len().is_multiple_of(ni),
            "input of {} values is not rows of {ni}",
            x.len()
        );
        #[cfg(target_arch = "x86_64")]
        match (self.simd, self.wide) {
            (SimdLevel::Avx512, _) => {
                // SAFETY: `simd` never exceeds `SimdLevel::detect` (set at construction by
                // `SimdLevel::active`, narrowed by `at_level`), so the CPU reported
                // AVX-512F, AVX2 and FMA, all `step_rows_avx512` requires.
                #[allow(unsafe_code)]
                unsafe {
                    self.step_rows_avx512(x, h, s, out)
                };
                return;
            }
            (SimdLevel::Avx2, wide) => {
                // SAFETY: as above, the CPU reported AVX2 and FMA.
                #[allow(unsafe_code)]
                unsafe {
                    if wide {
                        self.step_rows_avx2_wide(x, h, s, out)
                    } else {
                        self.step_rows_avx2(x, h, s, out)
                    }
                };
                return;
            }
            (SimdLevel::Baseline, _) => {}
        }
        if self.wide {
            self.step_rows_body::<true>(x, h, s, out)
        } else {
            self.step_rows_body::<false>(x, h, s, out)
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_rows_avx2(&self, x: &[f32], h: &mut [f32], s: &mut Scratch, out: &mut [f32]) {
        self.step_rows_body::<false>(x, h, s, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_rows_avx2_wide(&self, x: &[f32], h: &mut [f32], s: &mut Scratch, out: &mut [f32]) {
        self.step_rows_body::<true>(x, h, s, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn step_rows_avx512(&self, x: &[f32], h: &mut [f32], s: &mut Scratch, out: &mut [f32]) {
        self.step_rows_body::<true>(x, h, s, out)
    }

    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn step_rows_body<const WIDE: bool>(
        &self,
        x: &[f32],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
    ) {
        let ni = self.shape.input;
        let n = self.shape.hidden;
        let bsz = x.len() / ni;
        assert!(
            bsz <= s.batch,
            "batch {bsz} exceeds the scratch's {}",
            s.batch
        );
        let [p1, p2, pih, phh, ph] = &self.products;
        layer::<WIDE>(bsz, x, ni, &self.w1t, p1, &self.b1, &mut s.a1, n);
        layer::<WIDE>(bsz, &s.a1, n, &self.w2t, p2, &self.b2, &mut s.a2, n);
        for v in s.a2[..bsz * n].iter_mut() {
            *v = mish_f32(*v);
        }
        layer::<WIDE>(bsz, &s.a2, n, &self.wiht, pih, &self.bih, &mut s.gi, 3 * n);
        layer::<WIDE>(bsz, h, n, &self.whht, phh, &self.bhh, &mut s.gh, 3 * n);
        for r in 0..bsz {
            let gi = &s.gi[r * 3 * n..(r + 1) * 3 * n];
            let gh = &s.gh[r * 3 * n..(r + 1) * 3 * n];
            let (gir, giz, gin) = (&gi[..n], &gi[n..2 * n], &gi[2 * n..3 * n]);
            let (ghr, ghz, ghn) = (&gh[..n], &gh[n..2 * n], &gh[2 * n..3 * n]);
            let hr = &mut h[r * n..(r + 1) * n];
            let m = &mut s.m[r * n..(r + 1) * n];
            for j in 0..n {
                hr[j] = gru_unit([gir[j], giz[j], gin[j]], [ghr[j], ghz[j], ghn[j]], hr[j]).3;
                m[j] = mish_f32(hr[j]);
            }
        }
        layer::<WIDE>(bsz, &s.m, n, &self.wht, ph, &self.bh, out, self.shape.out);
    }
}

impl FrozenNet {
    /// One sample's sequence of `x.len() / input` steps from the hidden state `h` (updated
    /// to the state after the last step): `out` receives every step's head output row by
    /// row, and `before(t, h)` sees the hidden state before step `t`. Bitwise one
    /// [`FrozenNet::step_rows`] call per step: the layers before the recurrence and the head
    /// run on blocks of up to the scratch's batch of steps (a row's chain of fused
    /// multiply-adds is the same in any batch), only the recurrent product goes step by
    /// step, so a long sequence reads the other weights once a block instead of once a
    /// step.
    pub fn sequence(
        &self,
        x: &[f32],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
        before: &mut dyn FnMut(usize, &[f32]),
    ) {
        let ni = self.shape.input;
        assert!(
            ni > 0 && x.len().is_multiple_of(ni),
            "input of {} values is not rows of {ni}",
            x.len()
        );
        assert_eq!(h.len(), self.shape.hidden, "one hidden state");
        assert_eq!(
            out.len(),
            x.len() / ni * self.shape.out,
            "one output row a step"
        );
        #[cfg(target_arch = "x86_64")]
        match (self.simd, self.wide) {
            (SimdLevel::Avx512, _) => {
                // SAFETY: as in `step_rows`, the CPU reported AVX-512F, AVX2 and FMA.
                #[allow(unsafe_code)]
                unsafe {
                    self.sequence_avx512(x, h, s, out, before)
                };
                return;
            }
            (SimdLevel::Avx2, wide) => {
                // SAFETY: as in `step_rows`, the CPU reported AVX2 and FMA.
                #[allow(unsafe_code)]
                unsafe {
                    if wide {
                        self.sequence_avx2_wide(x, h, s, out, before)
                    } else {
                        self.sequence_avx2(x, h, s, out, before)
                    }
                };
                return;
            }
            (SimdLevel::Baseline, _) => {}
        }
        if self.wide {
            self.sequence_body::<true>(x, h, s, out, before)
        } else {
            self.sequence_body::<false>(x, h, s, out, before)
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn sequence_avx2(
        &self,
        x: &[f32],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
        before: &mut dyn FnMut(usize, &[f32]),
    ) {
        self.sequence_body::<false>(x, h, s, out, before)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn sequence_avx2_wide(
        &self,
        x: &[f32],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
        before: &mut dyn FnMut(usize, &[f32]),
    ) {
        self.sequence_body::<true>(x, h, s, out, before)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn sequence_avx512(
        &self,
        x: &[f32],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
        before: &mut dyn FnMut(usize, &[f32]),
    ) {
        self.sequence_body::<true>(x, h, s, out, before)
    }

    #[inline(always)]
    fn sequence_body<const WIDE: bool>(
        &self,
        x: &[f32],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
        before: &mut dyn FnMut(usize, &[f32]),
    ) {
        let (ni, n, no) = (self.shape.input, self.shape.hidden, self.shape.out);
        let [p1, p2, pih, phh, ph] = &self.products;
        let mut t0 = 0;
        for block in x.chunks(s.batch * ni) {
            let bsz = block.len() / ni;
            layer::<WIDE>(bsz, block, ni, &self.w1t, p1, &self.b1, &mut s.a1, n);
            layer::<WIDE>(bsz, &s.a1, n, &self.w2t, p2, &self.b2, &mut s.a2, n);
            for v in s.a2[..bsz * n].iter_mut() {
                *v = mish_f32(*v);
            }
            layer::<WIDE>(bsz, &s.a2, n, &self.wiht, pih, &self.bih, &mut s.gi, 3 * n);
            for r in 0..bsz {
                before(t0 + r, h);
                layer::<WIDE>(1, h, n, &self.whht, phh, &self.bhh, &mut s.gh, 3 * n);
                let gi = &s.gi[r * 3 * n..(r + 1) * 3 * n];
                let m = &mut s.m[r * n..(r + 1) * n];
                for j in 0..n {
                    let (gx, gh) = (
                        [gi[j], gi[n + j], gi[2 * n + j]],
                        [s.gh[j], s.gh[n + j], s.gh[2 * n + j]],
                    );
                    h[j] = gru_unit(gx, gh, h[j]).3;
                    m[j] = mish_f32(h[j]);
                }
            }
            let y = &mut out[t0 * no..(t0 + bsz) * no];
            layer::<WIDE>(bsz, &s.m, n, &self.wht, ph, &self.bh, y, no);
            t0 += bsz;
        }
    }
}

/// One layer of `bsz` rows: row updates ([`affine_batch`]) below [`PRODUCT_ROWS`] rows,
/// the matrix-product kernel from there on; the same bits either way.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn layer<const WIDE: bool>(
    bsz: usize,
    x: &[f32],
    ni: usize,
    panels: &[f32],
    product: &PackedB,
    b: &[f32],
    y: &mut [f32],
    no: usize,
) {
    if bsz >= PRODUCT_ROWS {
        product_rows(x, ni, product, b, y, no, bsz)
    } else {
        affine_batch::<WIDE>(x, ni, panels, b, y, no, bsz)
    }
}

/// [`affine_batch`]'s product on the matrix-product kernel: each row of y starts as the
/// bias and takes its chain of fused multiply-adds over the inputs in order, the same
/// chain as the row updates'.
fn product_rows(
    x: &[f32],
    ni: usize,
    product: &PackedB,
    b: &[f32],
    y: &mut [f32],
    no: usize,
    batch: usize,
) {
    gemm_packed(batch, y, no, Start::Row(&b[..no]), x, (ni, 1), product);
}

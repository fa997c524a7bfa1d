//! The candle-free frozen forward: the same networks in plain `f32`, row-major, with no
//! allocation per call. Rollouts and the [`crate::PpoController`] use it; it is rebuilt from
//! the candle weights after each update and agrees with the candle forward to ≈ 1e-6
//! (tested to 1e-5).
//!
//! Weights are stored transposed (input-major), so each layer is a sequence of
//! `y += x_i · W[i, :]` row updates that the compiler vectorises, with each output element
//! one fused multiply-add chain in input order (see `affine_batch`).

use crate::error::{Result, invalid};
use crate::net::{CHOICES, HEADS, Net, OBS_DIM, Role};

/// One network's weights, transposed for the row-update layout.
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenNet {
    hidden: usize,
    out: usize,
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
    simd: Simd,
}

/// Which build of the frozen step this CPU runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Simd {
    None,
    Avx2,
    Avx512,
}

impl Simd {
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if crate::ops::avx2_fma() {
                return if crate::ops::avx512() {
                    Simd::Avx512
                } else {
                    Simd::Avx2
                };
            }
        }
        Simd::None
    }
}

/// Working memory for [`FrozenNet::step`] (and for [`FrozenPolicy::step_batch`] up to its
/// batch size), allocated once.
#[derive(Clone, Debug)]
pub struct Scratch {
    batch: usize,
    head_a: Vec<f32>,
    head_c: Vec<f32>,
    a1: Vec<f32>,
    a2: Vec<f32>,
    gi: Vec<f32>,
    gh: Vec<f32>,
    m: Vec<f32>,
    hp: Vec<f32>,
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
            head_a: vec![0.0; b * HEADS * CHOICES],
            head_c: vec![0.0; b],
            a1: vec![0.0; b * hidden],
            a2: vec![0.0; b * hidden],
            gi: vec![0.0; b * 3 * hidden],
            gh: vec![0.0; b * 3 * hidden],
            m: vec![0.0; b * hidden],
            hp: vec![0.0; hidden],
        }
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

/// eˣ in plain arithmetic that the compiler can vectorise (libm's `expf` is a call per
/// element): x = k·ln 2 + r with |r| ≤ ln 2 / 2, e^r by its degree-6 Taylor polynomial
/// (relative error < 2e-7), 2^k by building the float's exponent. Inputs are clamped to
/// [−87, 88], where eˣ is a normal f32; NaN stays NaN. k is rounded to nearest by adding
/// 1.5·2²³ (whose float then holds k in its low mantissa bits), so no float-to-integer
/// conversion, which the compiler would do lane by lane, is needed.
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    const SHIFT: f32 = 12_582_912.0; // 1.5·2²³
    let x = x.clamp(-87.0, 88.0);
    let kf = x * std::f32::consts::LOG2_E + SHIFT;
    let k = kf - SHIFT;
    // ln 2 split in two so that k·ln2_hi is exact
    let r = x - k * 0.693_145_75 - k * 1.428_606_8e-6;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    // kf's bits are SHIFT's plus k; the exponent field of 2^k is k + 127
    let two_k = f32::from_bits(kf.to_bits().wrapping_sub(SHIFT.to_bits() - 127) << 23);
    p * two_k
}

/// Mish, x·tanh(softplus(x)), with one exponential: for n = eˣ,
/// tanh(ln(1 + n)) = n(n + 2) / (n(n + 2) + 2), exact algebra and free of overflow (above
/// x = 20 it is x to f32 precision).
#[inline(always)]
pub fn mish_f32(x: f32) -> f32 {
    mish_parts(x).0
}

/// [`mish_f32`] with the parts its derivative needs: (mish(x), t = tanh(softplus(x)),
/// σ(x)), so that mish'(x) = t + x·(1 − t²)·σ(x). The fused op `ops::mish` uses the same.
#[inline(always)]
pub(crate) fn mish_parts(x: f32) -> (f32, f32, f32) {
    if x > 20.0 {
        return (x, 1.0, 1.0);
    }
    let n = exp(x);
    let q = n * (n + 2.0);
    let t = q / (q + 2.0);
    (x * t, t, n / (1.0 + n))
}

#[inline(always)]
pub(crate) fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

/// tanh as 1 − 2/(e^{2x} + 1) (one exponential; libm's `tanhf` goes through `expm1f` and
/// costs ≈ 3× more). Absolute error ≈ 1e-7.
#[inline(always)]
pub(crate) fn tanh(x: f32) -> f32 {
    1.0 - 2.0 / (exp(2.0 * x) + 1.0)
}

impl FrozenNet {
    /// A frozen copy of `net`'s current weights.
    pub fn from_net(net: &Net) -> Result<Self> {
        Self::from_values(net.role(), net.hidden(), &net.values()?)
    }

    /// From flat values in [`crate::net::parameter_specs`] order.
    pub fn from_values(role: Role, hidden: usize, v: &[Vec<f32>]) -> Result<Self> {
        let out = role.out();
        let specs = crate::net::parameter_specs(hidden, out);
        if v.len() != specs.len() {
            return Err(invalid(
                "weights",
                format!("{} tensors", specs.len()),
                v.len(),
            ));
        }
        for ((name, shape), x) in specs.iter().zip(v) {
            let n: usize = shape.iter().product();
            if x.len() != n {
                return Err(invalid(*name, format!("{n} values"), x.len()));
            }
        }
        let h = hidden;
        Ok(Self {
            hidden,
            out,
            w1t: pack(&transpose(&v[0], h, OBS_DIM), OBS_DIM, h),
            b1: v[1].clone(),
            w2t: pack(&transpose(&v[2], h, h), h, h),
            b2: v[3].clone(),
            wiht: pack(&transpose(&v[4], 3 * h, h), h, 3 * h),
            whht: pack(&transpose(&v[5], 3 * h, h), h, 3 * h),
            bih: v[6].clone(),
            bhh: v[7].clone(),
            wht: pack(&transpose(&v[8], out, h), h, out),
            bh: v[9].clone(),
            simd: Simd::detect(),
        })
    }

    /// The hidden width.
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// The head's width (20 or 1).
    pub fn out(&self) -> usize {
        self.out
    }

    /// One step: reads `obs` and the hidden state `h` (updated in place), writes the head's
    /// output to `out` (`self.out()` values): [`FrozenNet::step_batch`] with one sample.
    pub fn step(&self, obs: &[f32; OBS_DIM], h: &mut [f32], s: &mut Scratch, out: &mut [f32]) {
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
    pub fn step_batch(
        &self,
        obs: &[[f32; OBS_DIM]],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
    ) {
        #[cfg(target_arch = "x86_64")]
        match self.simd {
            Simd::Avx512 => {
                // SAFETY: `Avx512` is set only when the CPU reported AVX-512F, AVX2 and FMA
                // at construction (`Simd::detect`), all `step_batch_avx512` requires.
                #[allow(unsafe_code)]
                unsafe {
                    self.step_batch_avx512(obs, h, s, out)
                };
                return;
            }
            Simd::Avx2 => {
                // SAFETY: `Avx2` is set only when the CPU reported AVX2 and FMA.
                #[allow(unsafe_code)]
                unsafe {
                    self.step_batch_avx2(obs, h, s, out)
                };
                return;
            }
            Simd::None => {}
        }
        self.step_batch_body::<false>(obs, h, s, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_batch_avx2(
        &self,
        obs: &[[f32; OBS_DIM]],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
    ) {
        self.step_batch_body::<false>(obs, h, s, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn step_batch_avx512(
        &self,
        obs: &[[f32; OBS_DIM]],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
    ) {
        self.step_batch_body::<true>(obs, h, s, out)
    }

    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn step_batch_body<const WIDE: bool>(
        &self,
        obs: &[[f32; OBS_DIM]],
        h: &mut [f32],
        s: &mut Scratch,
        out: &mut [f32],
    ) {
        let n = self.hidden;
        let bsz = obs.len();
        assert!(
            bsz <= s.batch,
            "batch {bsz} exceeds the scratch's {}",
            s.batch
        );
        let x = obs.as_flattened();
        affine_batch::<WIDE>(x, OBS_DIM, &self.w1t, &self.b1, &mut s.a1, n, bsz);
        affine_batch::<WIDE>(&s.a1, n, &self.w2t, &self.b2, &mut s.a2, n, bsz);
        for v in s.a2[..bsz * n].iter_mut() {
            *v = mish_f32(*v);
        }
        affine_batch::<WIDE>(&s.a2, n, &self.wiht, &self.bih, &mut s.gi, 3 * n, bsz);
        affine_batch::<WIDE>(h, n, &self.whht, &self.bhh, &mut s.gh, 3 * n, bsz);
        for r in 0..bsz {
            let gi = &s.gi[r * 3 * n..(r + 1) * 3 * n];
            let gh = &s.gh[r * 3 * n..(r + 1) * 3 * n];
            let (gir, giz, gin) = (&gi[..n], &gi[n..2 * n], &gi[2 * n..3 * n]);
            let (ghr, ghz, ghn) = (&gh[..n], &gh[n..2 * n], &gh[2 * n..3 * n]);
            let hr = &mut h[r * n..(r + 1) * n];
            let m = &mut s.m[r * n..(r + 1) * n];
            for j in 0..n {
                let rg = sigmoid(gir[j] + ghr[j]);
                let z = sigmoid(giz[j] + ghz[j]);
                let c = tanh(gin[j] + rg * ghn[j]);
                hr[j] = c + z * (hr[j] - c);
                m[j] = mish_f32(hr[j]);
            }
        }
        affine_batch::<WIDE>(&s.m, n, &self.wht, &self.bh, out, self.out, bsz);
    }
}

/// Log-softmax of each head of five, in place on 20 logits.
pub fn log_softmax_heads(logits: &mut [f32; HEADS * CHOICES]) {
    for head in logits.chunks_exact_mut(CHOICES) {
        let m = head.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let lse = m + head.iter().map(|v| (v - m).exp()).sum::<f32>().ln();
        for v in head.iter_mut() {
            *v -= lse;
        }
    }
}

/// The frozen actor and critic.
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenPolicy {
    /// The policy.
    pub actor: FrozenNet,
    /// The value function.
    pub critic: FrozenNet,
}

/// The outcome of one frozen step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolicyOut {
    /// Log-probabilities, head-major (pitch, yaw, roll, zoom) × (−2..=2).
    pub log_probs: [f32; HEADS * CHOICES],
    /// The critic's value.
    pub value: f32,
}

impl FrozenPolicy {
    /// Frozen copies of both networks.
    pub fn from_nets(ac: &crate::net::ActorCritic) -> Result<Self> {
        Ok(Self {
            actor: FrozenNet::from_net(&ac.actor)?,
            critic: FrozenNet::from_net(&ac.critic)?,
        })
    }

    /// The hidden width.
    pub fn hidden(&self) -> usize {
        self.actor.hidden
    }

    /// Actor and critic on one observation; `ha`, `hc` are their hidden states (updated).
    pub fn step(
        &self,
        obs: &[f32; OBS_DIM],
        ha: &mut [f32],
        hc: &mut [f32],
        s: &mut Scratch,
    ) -> PolicyOut {
        let mut log_probs = [0.0; HEADS * CHOICES];
        self.actor.step(obs, ha, s, &mut log_probs);
        log_softmax_heads(&mut log_probs);
        let mut v = [0.0];
        self.critic.step(obs, hc, s, &mut v);
        PolicyOut {
            log_probs,
            value: v[0],
        }
    }

    /// The actor alone on one observation (deployment needs no value): the log-probabilities,
    /// bitwise those of [`FrozenPolicy::step`], at half its cost.
    pub fn act(
        &self,
        obs: &[f32; OBS_DIM],
        ha: &mut [f32],
        s: &mut Scratch,
    ) -> [f32; HEADS * CHOICES] {
        let mut log_probs = [0.0; HEADS * CHOICES];
        self.actor.step(obs, ha, s, &mut log_probs);
        log_softmax_heads(&mut log_probs);
        log_probs
    }

    /// Actor and critic on a batch of observations (≤ the scratch's batch): `ha`, `hc` hold
    /// the hidden states row by row (updated), `out[i]` receives sample i's result. Bitwise
    /// the same as [`FrozenPolicy::step`] per sample.
    pub fn step_batch(
        &self,
        obs: &[[f32; OBS_DIM]],
        ha: &mut [f32],
        hc: &mut [f32],
        s: &mut Scratch,
        out: &mut [PolicyOut],
    ) {
        let b = obs.len();
        let mut head_a = std::mem::take(&mut s.head_a);
        let mut head_c = std::mem::take(&mut s.head_c);
        self.actor.step_batch(obs, ha, s, &mut head_a);
        self.critic.step_batch(obs, hc, s, &mut head_c);
        for (i, o) in out.iter_mut().take(b).enumerate() {
            let mut lp = [0.0; HEADS * CHOICES];
            lp.copy_from_slice(&head_a[i * HEADS * CHOICES..(i + 1) * HEADS * CHOICES]);
            log_softmax_heads(&mut lp);
            *o = PolicyOut {
                log_probs: lp,
                value: head_c[i],
            };
        }
        s.head_a = head_a;
        s.head_c = head_c;
    }

    /// The critic alone on one observation, leaving `hc` untouched (a bootstrap value).
    pub fn peek_value(&self, obs: &[f32; OBS_DIM], hc: &[f32], s: &mut Scratch) -> f32 {
        let mut h = std::mem::take(&mut s.hp);
        h.copy_from_slice(hc);
        let mut v = [0.0];
        self.critic.step(obs, &mut h, s, &mut v);
        s.hp = h;
        v[0]
    }
}

/// The action indices 0..5 per head, greedy (`u = None`) or sampled from four uniforms.
pub fn choose(log_probs: &[f32; HEADS * CHOICES], u: Option<[f64; HEADS]>) -> [usize; HEADS] {
    let mut a = [0usize; HEADS];
    for (k, head) in log_probs.chunks_exact(CHOICES).enumerate() {
        a[k] = match u {
            None => {
                let mut best = 0;
                for (i, v) in head.iter().enumerate() {
                    if *v > head[best] {
                        best = i;
                    }
                }
                best
            }
            Some(u) => {
                let mut c = 0.0f64;
                let mut pick = CHOICES - 1;
                for (i, v) in head.iter().enumerate() {
                    c += f64::from(v.exp());
                    if u[k] < c {
                        pick = i;
                        break;
                    }
                }
                pick
            }
        };
    }
    a
}

/// The summed log-probability of the chosen indices.
pub fn log_prob_of(log_probs: &[f32; HEADS * CHOICES], a: &[usize; HEADS]) -> f32 {
    a.iter()
        .enumerate()
        .map(|(k, &i)| log_probs[k * CHOICES + i])
        .sum()
}

/// The simulator's action for indices 0..5 (index k means k − 2).
pub fn to_action(a: &[usize; HEADS]) -> aerotrack_sim::Action {
    aerotrack_sim::Action::Discrete(a.map(|k| k as i8 - 2))
}

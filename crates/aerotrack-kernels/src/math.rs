//! Scalar maths the kernels share, written so that the compiler can vectorise the loops
//! that call them: one exponential of our own (libm's `expf` is a call per element) and
//! the activations built on it. The fused ops and the frozen forward use these same
//! functions, so both round alike.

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
pub fn mish_parts(x: f32) -> (f32, f32, f32) {
    if x > 20.0 {
        return (x, 1.0, 1.0);
    }
    let n = exp(x);
    let q = n * (n + 2.0);
    let t = q / (q + 2.0);
    (x * t, t, n / (1.0 + n))
}

/// The logistic function 1/(1 + e⁻ˣ), with [`exp`].
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

/// One GRU unit in PyTorch's equations (gates r, z, n): from its three input projections
/// `gi`, its three recurrent ones `gh` (biases included) and h_prev, (r, z, n, h) with
/// r = σ(gi_r + gh_r), z = σ(gi_z + gh_z), n = tanh(gi_n + r·gh_n), h = n + z·(h_prev − n).
/// The GRU op's forward, with or without saved gates, and the frozen forward all run this,
/// so they round alike.
#[inline(always)]
pub fn gru_unit(gi: [f32; 3], gh: [f32; 3], h_prev: f32) -> (f32, f32, f32, f32) {
    let r = sigmoid(gi[0] + gh[0]);
    let z = sigmoid(gi[1] + gh[1]);
    let n = tanh(gi[2] + r * gh[2]);
    (r, z, n, n + z * (h_prev - n))
}

/// tanh as 1 − 2/(e^{2x} + 1) (one exponential; libm's `tanhf` goes through `expm1f` and
/// costs ≈ 3× more). Absolute error ≈ 1e-7.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    1.0 - 2.0 / (exp(2.0 * x) + 1.0)
}

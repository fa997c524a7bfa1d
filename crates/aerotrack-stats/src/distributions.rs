//! The special functions and distributions the tests need, written here so the crate has
//! no numerical dependency: log-gamma, the regularized incomplete gamma and beta functions,
//! and from them the normal, Student-t and chi-square distributions with their quantiles, and
//! the noncentral Student-t (for the power of a t-test).
//!
//! Accuracy: the CDFs are accurate to a few ulp relative in the tails that p-values live in
//! (continued fractions run to machine precision); the quantiles are refined by safeguarded
//! Newton steps on those CDFs until the step is below 4 ulp, so they are as accurate as the
//! CDF allows (~1e-14 relative; ~1e-11 for Student-t with more than ~10⁴ degrees of freedom,
//! where log-gamma cancellation dominates).
//!
//! Each function names the scipy / R function it matches. Arguments outside the domain give
//! NaN (as scipy does); the callers in this crate validate before calling.

use std::f64::consts::PI;

/// Relative precision the series and continued fractions run to.
const EPS: f64 = f64::EPSILON;
/// Guard against division by zero in the modified Lentz algorithm.
const FPMIN: f64 = 1e-300;
/// Iteration cap; the continued fractions converge in O(√max(a, b)) steps, far fewer.
const MAX_ITER: usize = 100_000;

/// True for a positive number (false for NaN), so that `!positive(a)` rejects NaN too.
pub(crate) fn positive(v: f64) -> bool {
    v > 0.0
}

/// True for a number ≥ 0 (false for NaN).
fn non_negative(v: f64) -> bool {
    v >= 0.0
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9; relative error ~1e-15). Matches
/// `scipy.special.gammaln` / R `lgamma` on the positive axis.
pub fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        return libm::log(PI / libm::sin(PI * x)) - ln_gamma(1.0 - x);
    }
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * libm::log(2.0 * PI) + (x + 0.5) * libm::log(t) - t + libm::log(a)
}

/// Regularized lower incomplete gamma P(a, x) (`scipy.special.gammainc`, R `pgamma`).
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if !positive(a) || !non_negative(x) {
        return f64::NAN;
    }
    if x == 0.0 {
        return 0.0;
    }
    if x < a + 1.0 {
        gamma_series(a, x)
    } else {
        1.0 - gamma_cf(a, x)
    }
}

/// Regularized upper incomplete gamma Q(a, x) = 1 − P(a, x) (`scipy.special.gammaincc`).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if !positive(a) || !non_negative(x) {
        return f64::NAN;
    }
    if x == 0.0 {
        return 1.0;
    }
    if x < a + 1.0 {
        1.0 - gamma_series(a, x)
    } else {
        gamma_cf(a, x)
    }
}

/// P(a, x) by its power series (x < a + 1).
fn gamma_series(a: f64, x: f64) -> f64 {
    let mut ap = a;
    let mut del = 1.0 / a;
    let mut sum = del;
    for _ in 0..MAX_ITER {
        ap += 1.0;
        del *= x / ap;
        sum += del;
        if del.abs() < sum.abs() * EPS {
            break;
        }
    }
    sum * libm::exp(-x + a * libm::log(x) - ln_gamma(a))
}

/// Q(a, x) by its continued fraction (x ≥ a + 1), modified Lentz.
fn gamma_cf(a: f64, x: f64) -> f64 {
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / FPMIN;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..MAX_ITER {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        let del = lentz_step(an, b, &mut c, &mut d);
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    libm::exp(-x + a * libm::log(x) - ln_gamma(a)) * h
}

/// One step of the modified Lentz algorithm for a continued fraction with partial
/// numerator `an` and denominator `b`: the new D (stored as its reciprocal) and C, each kept
/// off zero by `FPMIN`; returns the step's factor C·D. The gamma and beta continued fractions
/// share it (the beta one with `b` = 1).
fn lentz_step(an: f64, b: f64, c: &mut f64, d: &mut f64) -> f64 {
    *d = an * *d + b;
    if d.abs() < FPMIN {
        *d = FPMIN;
    }
    *c = b + an / *c;
    if c.abs() < FPMIN {
        *c = FPMIN;
    }
    *d = 1.0 / *d;
    *d * *c
}

/// Regularized incomplete beta I_x(a, b) given x and y = 1 − x separately, so that callers
/// who know 1 − x more precisely than `1.0 - x` can pass it (`scipy.special.betainc`).
pub fn beta_inc(a: f64, b: f64, x: f64, y: f64) -> f64 {
    if !positive(a) || !positive(b) || !(0.0..=1.0).contains(&x) || !(0.0..=1.0).contains(&y) {
        return f64::NAN;
    }
    if x == 0.0 {
        return 0.0;
    }
    if y == 0.0 {
        return 1.0;
    }
    // ln x and ln y from whichever of x, y is small, so that ln(1 − tiny) keeps its digits.
    let ln_x = if y < 0.5 {
        libm::log1p(-y)
    } else {
        libm::log(x)
    };
    let ln_y = if x < 0.5 {
        libm::log1p(-x)
    } else {
        libm::log(y)
    };
    let front = libm::exp(ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * ln_x + b * ln_y);
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, y) / b
    }
}

/// Continued fraction for I_x(a, b) (modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    let qab = a + b;
    let qap = a + 1.0;
    let qam = a - 1.0;
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < FPMIN {
        d = FPMIN;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..MAX_ITER {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        h *= lentz_step(aa, 1.0, &mut c, &mut d);
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        let del = lentz_step(aa, 1.0, &mut c, &mut d);
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// erfc(x) via Q(½, x²) (`scipy.special.erfc`).
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x >= 0.0 {
        gamma_q(0.5, x * x)
    } else {
        1.0 + gamma_p(0.5, x * x)
    }
}

/// Standard normal CDF Φ(z) (`scipy.stats.norm.cdf`, R `pnorm`).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// Standard normal survival function 1 − Φ(z), accurate in the upper tail
/// (`scipy.stats.norm.sf`, R `pnorm(lower.tail = FALSE)`).
pub fn normal_sf(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// Standard normal density φ(z).
pub fn normal_pdf(z: f64) -> f64 {
    libm::exp(-0.5 * z * z) / (2.0 * PI).sqrt()
}

/// Standard normal quantile Φ⁻¹(p) (`scipy.stats.norm.ppf`, R `qnorm`).
pub fn normal_ppf(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p < 0.5 {
        -normal_isf_upper(p)
    } else {
        // 1 − p is exact here (Sterbenz).
        normal_isf_upper(1.0 - p)
    }
}

/// Standard normal inverse survival function: z with 1 − Φ(z) = q (`scipy.stats.norm.isf`).
/// Precise for small q, where `normal_ppf(1 - q)` would lose digits.
pub fn normal_isf(q: f64) -> f64 {
    if !(0.0..=1.0).contains(&q) {
        return f64::NAN;
    }
    if q <= 0.5 {
        normal_isf_upper(q)
    } else {
        -normal_isf_upper(1.0 - q)
    }
}

/// z ≥ 0 with 1 − Φ(z) = q, for q ≤ ½.
fn normal_isf_upper(q: f64) -> f64 {
    if q == 0.0 {
        return f64::INFINITY;
    }
    if q == 0.5 {
        return 0.0;
    }
    // Abramowitz & Stegun 26.2.23 (|error| < 4.5e-4) as the start, then Halley steps on the
    // accurate survival function.
    let t = (-2.0 * libm::log(q)).sqrt();
    let mut z = t
        - (2.515_517 + 0.802_853 * t + 0.010_328 * t * t)
            / (1.0 + 1.432_788 * t + 0.189_269 * t * t + 0.001_308 * t * t * t);
    z = z.max(0.0);
    for _ in 0..50 {
        let pdf = normal_pdf(z);
        if pdf == 0.0 {
            break;
        }
        // g(z) = sf(z) − q has g' = −φ and g'' = zφ.
        let newton = (normal_sf(z) - q) / pdf;
        let step = newton / (1.0 + 0.5 * z * newton);
        z += step;
        if step.abs() <= 4.0 * f64::EPSILON * z.abs() {
            break;
        }
    }
    z
}

/// Student-t CDF with `df` degrees of freedom (`scipy.stats.t.cdf`, R `pt`).
pub fn t_cdf(t: f64, df: f64) -> f64 {
    if t >= 0.0 {
        1.0 - t_sf(t, df)
    } else {
        t_sf(-t, df)
    }
}

/// Student-t survival function P(T > t) (`scipy.stats.t.sf`, R `pt(lower.tail = FALSE)`).
pub fn t_sf(t: f64, df: f64) -> f64 {
    if t.is_nan() || !positive(df) {
        return f64::NAN;
    }
    if t < 0.0 {
        return 1.0 - t_sf(-t, df);
    }
    if t.is_infinite() {
        return 0.0;
    }
    // P(T > t) = ½ I_x(df/2, ½) with x = df / (df + t²), 1 − x = t² / (df + t²).
    let t2 = t * t;
    let x = df / (df + t2);
    let y = t2 / (df + t2);
    0.5 * beta_inc(0.5 * df, 0.5, x, y)
}

/// Student-t density.
pub fn t_pdf(t: f64, df: f64) -> f64 {
    let ln_c = ln_gamma(0.5 * (df + 1.0)) - ln_gamma(0.5 * df) - 0.5 * libm::log(df * PI);
    libm::exp(ln_c - 0.5 * (df + 1.0) * libm::log1p(t * t / df))
}

/// Student-t quantile (`scipy.stats.t.ppf`, R `qt`).
pub fn t_ppf(p: f64, df: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) || !positive(df) {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    if p > 0.5 {
        t_isf_upper(1.0 - p, df)
    } else {
        -t_isf_upper(p, df)
    }
}

/// Student-t inverse survival function: t with P(T > t) = q (`scipy.stats.t.isf`).
pub fn t_isf(q: f64, df: f64) -> f64 {
    if !(0.0..=1.0).contains(&q) || !positive(df) {
        return f64::NAN;
    }
    if q == 0.5 {
        return 0.0;
    }
    if q < 0.5 {
        t_isf_upper(q, df)
    } else {
        -t_isf_upper(1.0 - q, df)
    }
}

/// t > 0 with P(T > t) = q, q < ½.
fn t_isf_upper(q: f64, df: f64) -> f64 {
    if q == 0.0 {
        return f64::INFINITY;
    }
    // The t quantile exceeds the normal one; grow an upper bracket from there.
    let z = normal_isf(q);
    solve_isf(
        q,
        z.max(1.0),
        |t| t_sf(t, df),
        |t| t_pdf(t, df),
        |lo, hi| z.clamp(lo, hi),
        200,
    )
}

/// x > 0 with `sf(x)` = q for a decreasing survival function `sf` of density `pdf`: an
/// upper bracket grown by doubling from `hi` (lower end 0), then at most `iterations`
/// Newton steps from `start(lo, hi)` inside the shrinking bracket, bisecting whenever
/// Newton would leave it. The t and chi-square inverse survival functions share it.
fn solve_isf(
    q: f64,
    hi: f64,
    sf: impl Fn(f64) -> f64,
    pdf: impl Fn(f64) -> f64,
    start: impl FnOnce(f64, f64) -> f64,
    iterations: usize,
) -> f64 {
    let mut lo = 0.0_f64;
    let mut hi = hi;
    let mut guard = 0;
    while sf(hi) > q && guard < 2000 {
        lo = hi;
        hi *= 2.0;
        guard += 1;
    }
    let mut x = start(lo, hi);
    for _ in 0..iterations {
        let f = sf(x) - q;
        if f > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let d = pdf(x);
        let mut next = if d > 0.0 { x + f / d } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let step = (next - x).abs();
        x = next;
        if step <= 4.0 * f64::EPSILON * x.abs() || hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
    }
    x
}

/// Chi-square survival function P(X > x) (`scipy.stats.chi2.sf`, R `pchisq(lower.tail =
/// FALSE)`); `df` may be any positive real.
pub fn chi2_sf(x: f64, df: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    gamma_q(0.5 * df, 0.5 * x)
}

/// Chi-square CDF (`scipy.stats.chi2.cdf`, R `pchisq`).
pub fn chi2_cdf(x: f64, df: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    gamma_p(0.5 * df, 0.5 * x)
}

/// Chi-square density.
pub fn chi2_pdf(x: f64, df: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let k = 0.5 * df;
    libm::exp((k - 1.0) * libm::log(x) - 0.5 * x - k * libm::log(2.0) - ln_gamma(k))
}

/// Chi-square inverse survival function: x with P(X > x) = q (`scipy.stats.chi2.isf`,
/// R `qchisq(q, df, lower.tail = FALSE)`); `df` may be any positive real.
pub fn chi2_isf(q: f64, df: f64) -> f64 {
    if !(0.0..=1.0).contains(&q) || !positive(df) {
        return f64::NAN;
    }
    if q == 1.0 {
        return 0.0;
    }
    if q == 0.0 {
        return f64::INFINITY;
    }
    // Wilson–Hilferty start.
    let start = |lo: f64, hi: f64| {
        let z = normal_isf(q);
        let h = 2.0 / (9.0 * df);
        let wh = df * (1.0 - h + z * h.sqrt()).powi(3);
        if wh > lo && wh < hi {
            wh
        } else {
            0.5 * (lo + hi)
        }
    };
    solve_isf(
        q,
        df.max(1.0),
        |x| chi2_sf(x, df),
        |x| chi2_pdf(x, df),
        start,
        300,
    )
}

/// Chi-square quantile (`scipy.stats.chi2.ppf`, R `qchisq`).
pub fn chi2_ppf(p: f64, df: f64) -> f64 {
    chi2_isf(1.0 - p, df)
}

/// The noncentral Student-t CDF P(T ≤ t) with `df` degrees of freedom and noncentrality
/// `nc` (`scipy.stats.nct.cdf`, R `pt(t, df, ncp)`).
///
/// For t ≥ 0 it is the series of Lenth (1989, Applied Statistics algorithm AS 243, the one R's
/// `pnt` uses): Φ(−δ) + ½ Σⱼ [Pⱼ I_x(j + ½, ν/2) + Qⱼ I_x(j + 1, ν/2)] with x = t² / (t² + ν),
/// Pⱼ = e^(−δ²/2) (δ²/2)ʲ / j! and Qⱼ = e^(−δ²/2) (δ²/2)ʲ δ / (√2 Γ(j + 3/2)), summed here
/// from j = 0 until the Poisson weights are spent; for t < 0, 1 − F(−t; ν, −δ). It agrees
/// with scipy to 1e-13 absolute or better (tests: ν from 2.5 to 1000, δ from −1 to 6); the
/// error is absolute, not relative, so a tail probability far below that is not resolved.
/// For |δ| above about 37 e^(−δ²/2) underflows and the series is taken as 0.
pub fn nct_cdf(t: f64, df: f64, nc: f64) -> f64 {
    if t.is_nan() || nc.is_nan() || !positive(df) {
        return f64::NAN;
    }
    if t >= 0.0 {
        nct_series(t, df, nc)
    } else {
        1.0 - nct_series(-t, df, -nc)
    }
}

/// The noncentral Student-t survival function P(T > t) (`scipy.stats.nct.sf`), with the
/// accuracy of [`nct_cdf`].
pub fn nct_sf(t: f64, df: f64, nc: f64) -> f64 {
    if t.is_nan() || nc.is_nan() || !positive(df) {
        return f64::NAN;
    }
    if t >= 0.0 {
        1.0 - nct_series(t, df, nc)
    } else {
        nct_series(-t, df, -nc)
    }
}

/// F(t; ν, δ) for t ≥ 0 by the AS 243 series (see [`nct_cdf`]).
fn nct_series(t: f64, df: f64, nc: f64) -> f64 {
    if t.is_infinite() {
        return 1.0;
    }
    let lambda = 0.5 * nc * nc;
    let (x, y) = (t * t / (t * t + df), df / (t * t + df));
    let mut p = libm::exp(-lambda);
    if p == 0.0 {
        return normal_cdf(-nc);
    }
    let mut q = p * nc * (2.0 / PI).sqrt();
    let mut sum = 0.0;
    let mut j = 0.0_f64;
    while j < 100_000.0 {
        let term = p * beta_inc(j + 0.5, 0.5 * df, x, y) + q * beta_inc(j + 1.0, 0.5 * df, x, y);
        sum += term;
        if j > lambda && p + q.abs() < 1e-20 {
            break;
        }
        p *= lambda / (j + 1.0);
        q *= lambda / (j + 1.5);
        j += 1.0;
    }
    (normal_cdf(-nc) + 0.5 * sum).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    #[test]
    fn known_values() {
        // Checked independently: closed forms (t with even df, chi-square with df 2, Cauchy),
        // Python's math.erfc / math.lgamma, and the reference JSON (df = 3.50...).
        let cases: &[(f64, f64, f64)] = &[
            (ln_gamma(0.5), 0.572_364_942_924_700_1, 1e-14),
            (ln_gamma(10.0), 12.801_827_480_081_469, 1e-14),
            (normal_sf(1.959_963_984_540_054), 0.025, 1e-13),
            (normal_ppf(0.975), 1.959_963_984_540_054, 1e-14),
            (normal_ppf(0.025), -1.959_963_984_540_054, 1e-14),
            (normal_isf(1e-10), 6.361_340_902_404_056, 1e-13),
            (normal_cdf(-1.0), 0.158_655_253_931_457_05, 1e-14),
            (t_ppf(0.975, 14.0), 2.144_786_687_917_804, 1e-13),
            (t_ppf(0.975, 4.0), 2.776_445_105_197_794, 1e-13),
            (t_ppf(0.975, 1.0), 12.706_204_736_174_696, 1e-12),
            (t_sf(2.0, 5.0), 0.050_969_739_414_929_1, 1e-13),
            (chi2_sf(3.841_458_820_694_124, 1.0), 0.05, 1e-13),
            (chi2_isf(0.05, 2.0), 5.991_464_547_107_982, 1e-13),
            (
                chi2_isf(0.05, 3.503_876_787_768_217_8),
                8.671_598_082_935_285,
                1e-12,
            ),
        ];
        for (i, &(got, want, rel)) in cases.iter().enumerate() {
            assert!(
                close(got, want, rel),
                "case {i}: got {got:e}, want {want:e}"
            );
        }
    }
}

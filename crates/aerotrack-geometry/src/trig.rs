//! Sine and cosine of an angle in degrees, without a libm call: the simulator poses a camera
//! every step, and libm's `sin_cos` was ≈ 15 % of a step.
//!
//! The reduction is done in degrees, where the quadrant boundaries (multiples of 90) are
//! exact, so the reduced angle carries no error from an approximate π; the kernels are the
//! Taylor series of sin and cos on [−π/4, π/4] up to x¹⁷ and x¹⁸, whose truncation error
//! (< 1e-19) is far below one ulp.

/// Taylor coefficients of sin x / x in powers of x²: (−1)^k / (2k + 1)!.
const SIN: [f64; 9] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];

/// Taylor coefficients of cos x in powers of x²: (−1)^k / (2k)!.
const COS: [f64; 10] = [
    1.0,
    -0.5,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
];

/// (sin a, cos a) for `a` in degrees, accurate to a few ulp (more accurate than libm on
/// `a.to_radians()` for large |a|, since the reduction is exact in degrees); NaN for ±∞/NaN.
#[inline]
pub fn sin_cos_deg(a: f64) -> (f64, f64) {
    if a == 0.0 {
        // The usual roll: no polynomial (and sin keeps the sign of −0).
        return (a, 1.0);
    }
    if !a.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    let k = (a / 90.0).round();
    let x = (a - 90.0 * k).to_radians();
    let x2 = x * x;
    // Horner in x², innermost (highest) coefficient first: the same operations in the same
    // order as the nested form c0 + x²(c1 + x²(c2 + …)).
    let horner = |c: &[f64]| c.iter().rev().fold(0.0, |acc, &ck| ck + x2 * acc);
    let s = x * horner(&SIN);
    let c = horner(&COS);
    // k mod 4, for negative k too.
    match (k as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos_deg;

    fn check(a: f64) {
        let (s, c) = sin_cos_deg(a);
        let (s0, c0) = libm::sincos(a.to_radians());
        // The libm reference converts to radians first, which rounds the angle by up to
        // ulp(|a| in rad); our reduction in degrees does not, so allow that much as well.
        let tol = 4.0 * f64::EPSILON + 2.0 * f64::EPSILON * a.abs().to_radians();
        assert!((s - s0).abs() <= tol, "sin {a}: {s} vs {s0}");
        assert!((c - c0).abs() <= tol, "cos {a}: {c} vs {c0}");
    }

    #[test]
    fn matches_libm_over_the_gimbal_range_and_beyond() {
        let mut a = -720.0;
        while a <= 720.0 {
            check(a);
            a += 0.0137;
        }
        for a in [
            0.0,
            -0.0,
            45.0,
            90.0,
            -90.0,
            180.0,
            1e-300,
            89.999_999,
            1e5 + 0.3,
        ] {
            check(a);
        }
    }

    #[test]
    fn exact_at_quadrant_boundaries() {
        assert_eq!(sin_cos_deg(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_deg(90.0), (1.0, -0.0));
        assert_eq!(sin_cos_deg(-90.0).0, -1.0);
        assert_eq!(sin_cos_deg(180.0).1, -1.0);
        assert!(sin_cos_deg(f64::NAN).0.is_nan());
    }
}

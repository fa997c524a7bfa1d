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
    let (k, quadrant) = quadrant_of(a / 90.0);
    let x = (a - 90.0 * k).to_radians();
    let x2 = x * x;
    // Horner in x², innermost (highest) coefficient first: the same operations in the same
    // order as the nested form c0 + x²(c1 + x²(c2 + …)).
    let horner = |c: &[f64]| c.iter().rev().fold(0.0, |acc, &ck| ck + x2 * acc);
    let s = x * horner(&SIN);
    let c = horner(&COS);
    // (s, c), (c, −s), (−s, −c), (−c, s) for quadrants 0 to 3, picked by masks instead
    // of a branch: the pan's quadrant differs from one environment to the next, so a
    // branch on it would be mispredicted. Negation is the sign bit, as `-x` is.
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let first = (sb & !swap) | (cb & swap);
    let second = (cb & !swap) | (sb & swap);
    let sin_sign = (quadrant >> 1) << 63;
    let cos_sign = ((quadrant ^ (quadrant >> 1)) & 1) << 63;
    (
        f64::from_bits(first ^ sin_sign),
        f64::from_bits(second ^ cos_sign),
    )
}

/// `q` rounded half away from zero (as [`f64::round`]) and that integer mod 4 (for
/// negative ones too).
///
/// Below 2⁵² in magnitude by truncation and the fraction, both exact, without the `round`
/// call that the x86-64 baseline (no SSE4.1) makes; the value is `round`'s except that a
/// zero comes out +0 (the caller subtracts 90·k from a nonzero angle, where ±0 give the
/// same bits).
#[inline]
fn quadrant_of(q: f64) -> (f64, u64) {
    let k = if q.abs() < 4_503_599_627_370_496.0 {
        let t = q as i64;
        let fraction = q - t as f64;
        if fraction >= 0.5 {
            t + 1
        } else if fraction <= -0.5 {
            t - 1
        } else {
            t
        }
    } else {
        let k = q.round();
        return (k, (k as i64).rem_euclid(4) as u64);
    };
    (k as f64, (k & 3) as u64)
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

    /// The straightforward form: `round`, the angle's reduction and a match on k mod 4.
    fn reference(a: f64) -> (f64, f64) {
        if a == 0.0 {
            return (a, 1.0);
        }
        if !a.is_finite() {
            return (f64::NAN, f64::NAN);
        }
        let k = (a / 90.0).round();
        let x = (a - 90.0 * k).to_radians();
        let x2 = x * x;
        let horner = |c: &[f64]| c.iter().rev().fold(0.0, |acc, &ck| ck + x2 * acc);
        let (s, c) = (x * horner(&super::SIN), horner(&super::COS));
        match (k as i64).rem_euclid(4) {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }

    #[test]
    fn the_masked_quadrants_give_the_bits_of_the_match() {
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        let mut a = -1000.0;
        while a <= 1000.0 {
            assert_eq!(bits(sin_cos_deg(a)), bits(reference(a)), "{a}");
            a += 0.0071;
        }
        // Halves of 90° (ties of the rounding), quadrant boundaries and their neighbours,
        // and magnitudes where the fast rounding hands over to `round`.
        let mut cases = vec![1e-300, 5e-324, 4.0e17, 1e300, f64::MAX];
        for k in -20i32..=20 {
            let b = 45.0 * f64::from(k);
            cases.extend([b, b.next_up(), b.next_down()]);
        }
        for e in [52, 53, 54, 60, 62, 63, 64] {
            let big = 90.0 * 2f64.powi(e);
            cases.extend([big, big.next_up(), big.next_down(), -big, -big.next_down()]);
        }
        for a in cases {
            assert_eq!(bits(sin_cos_deg(a)), bits(reference(a)), "{a}");
            assert_eq!(bits(sin_cos_deg(-a)), bits(reference(-a)), "{}", -a);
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

//! Angle wrapping and trig-free rotations by the small angles of one time step.
//!
//! The models keep headings and bearings as unit vectors that they rotate a little each
//! step, so that the hot path needs no `sin`/`cos` call: at 10 Hz the angles turned per step
//! are below 0.05 rad, where a short Taylor series is exact to rounding.

use std::f64::consts::{PI, TAU};

use glam::DVec2;

/// `angle` (radians) wrapped into (−π, π]. NaN stays NaN.
///
/// ```
/// use aerotrack_dynamics::wrap_angle;
/// use std::f64::consts::PI;
/// assert_eq!(wrap_angle(-PI), PI);
/// assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
/// ```
#[inline]
pub fn wrap_angle(angle: f64) -> f64 {
    if angle > -PI && angle <= PI {
        return angle;
    }
    let w = (angle + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else if w > PI {
        w - TAU
    } else {
        w
    }
}

/// Below this |x| (radians) [`cos_sin_sinc`] uses its series; chosen: at 0.1 the first
/// omitted terms (x¹⁰/10!, x¹¹/11!) are below 3e-17, i.e. under half an ulp of 1.
const SERIES_LIMIT: f64 = 0.1;

/// `(cos x, sin x, sin x / x)`, by Taylor series for |x| ≤ 0.1 (no libm call), by libm above.
#[inline]
pub(crate) fn cos_sin_sinc(x: f64) -> (f64, f64, f64) {
    if x.abs() <= SERIES_LIMIT {
        let x2 = x * x;
        // Horner forms of 1 − x²/2! + x⁴/4! − x⁶/6! + x⁸/8! and 1 − x²/3! + x⁴/5! − x⁶/7! + x⁸/9!.
        let cos =
            1.0 - x2 * (1.0 / 2.0 - x2 * (1.0 / 24.0 - x2 * (1.0 / 720.0 - x2 * (1.0 / 40_320.0))));
        let sinc = 1.0
            - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5_040.0 - x2 * (1.0 / 362_880.0))));
        (cos, x * sinc, sinc)
    } else {
        let (sin, cos) = libm::sincos(x);
        (cos, sin, sin / x)
    }
}

/// `v` rotated counter-clockwise by the angle whose cosine and sine are `cos`, `sin`.
#[inline]
pub(crate) fn rotate(v: DVec2, cos: f64, sin: f64) -> DVec2 {
    DVec2::new(v.x * cos - v.y * sin, v.x * sin + v.y * cos)
}

/// `v` (within a few ulps of unit length) rotated counter-clockwise by the angle whose
/// cosine and sine are `cos`, `sin`, and pulled back to unit length by one Newton step of
/// 1/√(|v|²·(cos² + sin²)), so that rounding does not accumulate over many rotations. The
/// correction is computed beside the rotation, not after it, to keep the step's dependency
/// chain short.
#[inline]
pub(crate) fn rotate_unit(v: DVec2, cos: f64, sin: f64) -> DVec2 {
    let scale = 1.5 - 0.5 * (cos * cos + sin * sin) * v.length_squared();
    rotate(v, cos, sin) * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_matches_libm() {
        for i in -100..=100 {
            let x = f64::from(i) * 1e-3;
            let (c, s, k) = cos_sin_sinc(x);
            assert!((c - libm::cos(x)).abs() <= 2e-16, "cos {x}");
            assert!((s - libm::sin(x)).abs() <= 2e-16, "sin {x}");
            if x != 0.0 {
                assert!((k - libm::sin(x) / x).abs() <= 4e-16, "sinc {x}");
            }
        }
    }

    #[test]
    fn rotations_keep_unit_length() {
        let mut v = DVec2::new(0.6, 0.8);
        let (c, s, _) = cos_sin_sinc(0.0123);
        for _ in 0..1_000_000 {
            v = rotate_unit(v, c, s);
        }
        assert!((v.length() - 1.0).abs() < 1e-15, "{}", v.length());
        let expected = DVec2::new(0.6, 0.8).rotate(DVec2::from_angle(12_300.0));
        assert!((v - expected).length() < 1e-9, "{v} vs {expected}");
    }

    #[test]
    fn wrap_is_in_range() {
        for i in -1000..=1000 {
            let a = f64::from(i) * 0.037;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI);
            let d = (a - w) / TAU;
            assert!((d - d.round()).abs() < 1e-9);
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!(wrap_angle(f64::NAN).is_nan());
    }
}

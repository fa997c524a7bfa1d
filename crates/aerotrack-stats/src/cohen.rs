//! Cohen's d with pooled standard deviation, matching R's `effsize::cohen.d` (defaults:
//! `pooled = TRUE`, `paired = FALSE`, `hedges.correction = FALSE`).

use serde::{Deserialize, Serialize};

use crate::distributions::t_isf;
use crate::error::{Error, Result, check_finite, check_len};
use crate::magnitude::Magnitude;
use crate::numeric::{mean, variance};

/// The outcome of [`cohen_d`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CohenD {
    /// d = (mean(x) − mean(y)) / s_pooled.
    pub estimate: f64,
    /// Cohen's magnitude of |d|: negligible < 0.2 ≤ small < 0.5 ≤ medium < 0.8 ≤ large
    /// (effsize's `findInterval`, so a value on a threshold takes the larger class).
    pub magnitude: Magnitude,
    /// s_pooled = √(((n₁ − 1)s₁² + (n₂ − 1)s₂²) / (n₁ + n₂ − 2)).
    pub sd_pooled: f64,
    /// effsize's variance of d: (n₁ + n₂)/(n₁n₂) + d²/(2(n₁ + n₂)) (Grissom & Kim 2005).
    pub variance: f64,
    /// Lower end of d ∓ t(0.975; n₁ + n₂ − 2)·√variance (effsize's central interval).
    pub ci_low: f64,
    /// Upper end of the interval.
    pub ci_high: f64,
}

/// Cohen's d of `x` against `y` with the pooled standard deviation, as
/// `effsize::cohen.d(x, y)` (95 % central interval).
///
/// # Errors
/// [`Error::NonFinite`]; [`Error::TooFewSamples`] when a sample has fewer than two values;
/// [`Error::Degenerate`] when both samples are constant (pooled sd zero: effsize returns
/// NaN or ±∞).
pub fn cohen_d(x: &[f64], y: &[f64]) -> Result<CohenD> {
    check_finite("x", x)?;
    check_finite("y", y)?;
    check_len("x", x, 2)?;
    check_len("y", y, 2)?;
    let (estimate, sd_pooled) = d_and_sd(x, y);
    if sd_pooled == 0.0 {
        return Err(Error::Degenerate {
            field: "x, y".into(),
            reason: "both samples are constant, so the pooled standard deviation is zero and \
                     Cohen's d is undefined"
                .into(),
        });
    }
    let (n1, n2) = (x.len() as f64, y.len() as f64);
    let variance = (n1 + n2) / (n1 * n2) + 0.5 * estimate * estimate / (n1 + n2);
    let z = t_isf(0.025, n1 + n2 - 2.0);
    let s = variance.sqrt();
    Ok(CohenD {
        estimate,
        magnitude: Magnitude::cohen(estimate),
        sd_pooled,
        variance,
        ci_low: estimate - z * s,
        ci_high: estimate + z * s,
    })
}

/// (d, s_pooled) for validated samples of length ≥ 2; see [`d_from_moments`]. Samples of
/// huge or tiny magnitude (beyond 2^±500, where a square or a sum leaves the range of f64)
/// are first scaled by a power of two, which d does not depend on (and which is exact, so
/// ordinary samples keep their bits); s_pooled is scaled back.
pub(crate) fn d_and_sd(x: &[f64], y: &[f64]) -> (f64, f64) {
    let largest = x.iter().chain(y).fold(0.0f64, |m, v| m.max(v.abs()));
    let exponent = if largest > 0.0 {
        libm::log2(largest).floor()
    } else {
        0.0
    };
    if exponent.abs() <= 500.0 {
        return d_from_moments(
            (mean(x), variance(x), x.len()),
            (mean(y), variance(y), y.len()),
        );
    }
    // 2^-e in two exact halves (2^±1074 alone is not a normal number)
    let e = exponent as i32;
    let (h1, h2) = (2f64.powi(-(e / 2)), 2f64.powi(-(e - e / 2)));
    let scale = |v: &[f64]| v.iter().map(|a| a * h1 * h2).collect::<Vec<f64>>();
    let (xs, ys) = (scale(x), scale(y));
    let (d, sd) = d_from_moments(
        (mean(&xs), variance(&xs), xs.len()),
        (mean(&ys), variance(&ys), ys.len()),
    );
    (d, sd / h1 / h2)
}

/// (d, s_pooled) from (mean, sample variance, n) of each sample. With s_pooled = 0, d is ±∞
/// for different means and 0 for equal ones (the Scott-Knott merge check relies on that).
pub(crate) fn d_from_moments(a: (f64, f64, usize), b: (f64, f64, usize)) -> (f64, f64) {
    let (n1, n2) = (a.2 as f64, b.2 as f64);
    let pooled = (((n1 - 1.0) * a.1 + (n2 - 1.0) * b.1) / (n1 + n2 - 2.0)).sqrt();
    let diff = a.0 - b.0;
    let d = if pooled > 0.0 {
        diff / pooled
    } else if diff == 0.0 {
        0.0
    } else {
        diff.signum() * f64::INFINITY
    };
    (d, pooled)
}

//! Summaries for plots: quantiles, box-plot statistics with Tukey whiskers, and a Gaussian
//! kernel density estimate for violin plots.
//!
//! Quantiles use R's type 7 definition (numpy's default `linear`): for sorted x₀..xₙ₋₁ and
//! probability p, h = (n − 1)p and Q(p) = x⌊h⌋ + (h − ⌊h⌋)(x⌊h⌋₊₁ − x⌊h⌋). Box plots use these
//! quartiles (as matplotlib does; R's `boxplot.stats` uses Tukey's hinges instead, which
//! differ slightly for small n). The KDE matches `scipy.stats.gaussian_kde` in one dimension.

use serde::{Deserialize, Serialize};

use crate::distributions::positive;
use crate::error::{Error, Num, Result, check_finite, check_len};
use crate::numeric::{mean, sorted, variance};

/// The type-7 quantile of an ascending, non-empty slice at probability `p` ∈ [0, 1]
/// (`numpy.quantile(x, p)`, R `quantile(x, p, type = 7)`).
///
/// # Errors
/// [`Error::TooFewSamples`] for an empty slice; [`Error::InvalidParameter`] for `p` outside
/// [0, 1]; [`Error::NonFinite`].
pub fn quantile(values: &[f64], p: f64) -> Result<f64> {
    check_finite("values", values)?;
    check_len("values", values, 1)?;
    if !(0.0..=1.0).contains(&p) {
        return Err(Error::InvalidParameter {
            field: "p".into(),
            expected: "in [0, 1]".into(),
            got: Num(p).to_string(),
        });
    }
    Ok(quantile_sorted(&sorted(values), p))
}

fn quantile_sorted(s: &[f64], p: f64) -> f64 {
    let h = (s.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(s.len() - 1);
    s[lo] + (h - lo as f64) * (s[hi] - s[lo])
}

/// Box-plot statistics of one sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxStats {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Smallest value.
    pub min: f64,
    /// First quartile (type 7).
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile (type 7).
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Interquartile range q3 − q1.
    pub iqr: f64,
    /// Smallest value ≥ q1 − 1.5·IQR (Tukey's lower whisker end).
    pub whisker_low: f64,
    /// Largest value ≤ q3 + 1.5·IQR (Tukey's upper whisker end).
    pub whisker_high: f64,
    /// Values outside the whiskers, ascending.
    pub outliers: Vec<f64>,
}

/// Box-plot statistics with Tukey's 1.5·IQR whiskers (matplotlib's `boxplot` defaults).
///
/// # Errors
/// [`Error::TooFewSamples`] for an empty sample; [`Error::NonFinite`].
pub fn box_stats(values: &[f64]) -> Result<BoxStats> {
    check_finite("values", values)?;
    check_len("values", values, 1)?;
    let s = sorted(values);
    let q1 = quantile_sorted(&s, 0.25);
    let median = quantile_sorted(&s, 0.5);
    let q3 = quantile_sorted(&s, 0.75);
    let iqr = q3 - q1;
    // Tukey (1977): whiskers reach the most extreme data within 1.5 IQR of the box.
    let (lo_fence, hi_fence) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside: Vec<f64> = s
        .iter()
        .copied()
        .filter(|v| *v >= lo_fence && *v <= hi_fence)
        .collect();
    let outliers = s
        .iter()
        .copied()
        .filter(|v| *v < lo_fence || *v > hi_fence)
        .collect();
    Ok(BoxStats {
        n: s.len(),
        mean: mean(&s),
        min: s[0],
        q1,
        median,
        q3,
        max: s[s.len() - 1],
        iqr,
        // The quartiles lie inside the fences, so `inside` is never empty.
        whisker_low: inside.first().copied().unwrap_or(q1),
        whisker_high: inside.last().copied().unwrap_or(q3),
        outliers,
    })
}

/// Bandwidth rule of [`GaussianKde`] (scipy's `bw_method`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Bandwidth {
    /// Scott's rule, factor n^(−1/5) (scipy's default).
    #[default]
    Scott,
    /// Silverman's rule, factor (3n/4)^(−1/5).
    Silverman,
    /// A fixed factor multiplying the sample standard deviation.
    Factor(f64),
}

/// A one-dimensional Gaussian kernel density estimate (`scipy.stats.gaussian_kde`):
/// f̂(x) = (1/n) Σ φ((x − xᵢ)/h)/h with h = factor · sd(x) (sd with n − 1).
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianKde {
    data: Vec<f64>,
    bandwidth: f64,
}

impl GaussianKde {
    /// Fits the estimate.
    ///
    /// # Errors
    /// [`Error::TooFewSamples`] for fewer than two values; [`Error::NonFinite`];
    /// [`Error::Degenerate`] for a constant sample (zero bandwidth);
    /// [`Error::InvalidParameter`] for a non-positive or non-finite `Factor`.
    pub fn new(values: &[f64], rule: Bandwidth) -> Result<GaussianKde> {
        check_finite("values", values)?;
        check_len("values", values, 2)?;
        let n = values.len() as f64;
        let factor = match rule {
            Bandwidth::Scott => libm::pow(n, -0.2),
            Bandwidth::Silverman => libm::pow(n * 0.75, -0.2),
            Bandwidth::Factor(f) => {
                if !(f > 0.0 && f.is_finite()) {
                    return Err(Error::InvalidParameter {
                        field: "bandwidth factor".into(),
                        expected: "a positive finite number".into(),
                        got: Num(f).to_string(),
                    });
                }
                f
            }
        };
        let sd = variance(values).sqrt();
        if !positive(sd) {
            return Err(Error::Degenerate {
                field: "values".into(),
                reason: "all values are equal, so the kernel bandwidth would be zero".into(),
            });
        }
        Ok(GaussianKde {
            data: sorted(values),
            bandwidth: factor * sd,
        })
    }

    /// The kernel standard deviation h.
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }

    /// The density at `x`. Kernels farther than 40 h contribute below 1e-300 and are skipped.
    pub fn evaluate(&self, x: f64) -> f64 {
        let h = self.bandwidth;
        let reach = 40.0 * h;
        let lo = self.data.partition_point(|v| *v < x - reach);
        let hi = self.data.partition_point(|v| *v <= x + reach);
        let norm = 1.0 / ((2.0 * std::f64::consts::PI).sqrt() * h * self.data.len() as f64);
        let s: f64 = self.data[lo..hi]
            .iter()
            .map(|v| {
                let u = (x - v) / h;
                libm::exp(-0.5 * u * u)
            })
            .sum();
        s * norm
    }

    /// The density on `points` evenly spaced points from min − cut·h to max + cut·h
    /// (seaborn's violin default is cut = 2); returns (grid, density).
    pub fn grid(&self, points: usize, cut: f64) -> (Vec<f64>, Vec<f64>) {
        let lo = self.data[0] - cut * self.bandwidth;
        let hi = self.data[self.data.len() - 1] + cut * self.bandwidth;
        let xs: Vec<f64> = match points {
            0 => Vec::new(),
            1 => vec![0.5 * (lo + hi)],
            _ => (0..points)
                .map(|i| lo + (hi - lo) * i as f64 / (points - 1) as f64)
                .collect(),
        };
        let ys = xs.iter().map(|&x| self.evaluate(x)).collect();
        (xs, ys)
    }
}

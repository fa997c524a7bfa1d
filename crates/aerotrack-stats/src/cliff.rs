//! Cliff's delta with its variance and confidence interval, matching R's
//! `effsize::cliff.delta` (effsize 0.8.1) in O(n log n).
//!
//! δ = P(X > Y) − P(X < Y) is counted exactly by binary search in the sorted samples, and
//! so are the per-element dominance means dᵢ. and d.ⱼ that the variance needs, so 12 000
//! values per side cost a few milliseconds instead of 1.44·10⁸ comparisons.
//!
//! Two algorithms give the variance:
//! - [`CliffAlgorithm::Naive`] (default): the dominance-matrix definition, i.e. effsize with
//!   `return.dm = TRUE`. This is the correct computation.
//! - [`CliffAlgorithm::EffsizeDefault`]: a faithful port of effsize's default
//!   "row partitioning" shortcut, including its bug: for controls above the largest
//!   treatment value the second partition clamps the wrong column
//!   (`partitions[partitions[,1] > n1, 2] = n1`), which corrupts d.ⱼ and so the variance
//!   and interval (never the estimate). Offered only to reproduce published effsize numbers.

use serde::{Deserialize, Serialize};

use crate::distributions::{normal_isf, t_isf};
use crate::error::{Error, Num, Result, check_finite, check_len};
use crate::magnitude::Magnitude;
use crate::numeric::{fsum, sorted};

/// Which variance computation [`cliff_delta`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CliffAlgorithm {
    /// The dominance-matrix definition (effsize `return.dm = TRUE`): correct.
    #[default]
    Naive,
    /// effsize's default row-partitioning shortcut, bug for bug.
    EffsizeDefault,
}

/// Options of [`cliff_delta`]; `Default` is effsize's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CliffOptions {
    /// Confidence level of the interval, in [0.5, 0.9999] (effsize's limits); 0.95.
    pub conf_level: f64,
    /// Unbiased variance estimate (Cliff 1996) if true, the consistent one otherwise; true.
    pub use_unbiased: bool,
    /// Normal rather than Student-t(n₁ + n₂ − 2) quantile for the interval; false.
    pub use_normal: bool,
    /// Variance algorithm; [`CliffAlgorithm::Naive`].
    pub algorithm: CliffAlgorithm,
}

impl Default for CliffOptions {
    fn default() -> Self {
        CliffOptions {
            conf_level: 0.95,
            use_unbiased: true,
            use_normal: false,
            algorithm: CliffAlgorithm::Naive,
        }
    }
}

/// The outcome of [`cliff_delta`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CliffDelta {
    /// δ = (#{xᵢ > yⱼ} − #{xᵢ < yⱼ}) / (n₁n₂), computed from integer counts.
    pub estimate: f64,
    /// Romano magnitude of |δ| (strict `<` thresholds 0.147 / 0.33 / 0.474).
    pub magnitude: Magnitude,
    /// Estimated variance of δ (effsize's `var`).
    pub variance: f64,
    /// Lower end of the Feng & Cliff (2004) asymmetric interval.
    pub ci_low: f64,
    /// Upper end of the interval.
    pub ci_high: f64,
    /// The interval's confidence level.
    pub conf_level: f64,
    /// Number of pairs with xᵢ > yⱼ.
    pub n_greater: u64,
    /// Number of pairs with xᵢ < yⱼ.
    pub n_less: u64,
    /// Number of tied pairs.
    pub n_ties: u64,
}

/// Cliff's delta of `x` (treatment) against `y` (control), as
/// `effsize::cliff.delta(x, y, conf.level, use.unbiased, use.normal)`.
///
/// The interval is effsize's: with d′ = δ, or δ·(n₁n₂ − 1)/(n₁n₂) when |δ| = 1, and
/// s² the variance, `(d′ − d′³ ∓ Z s √((1 − d′²)² + Z² s²)) / (1 − d′² + Z² s²)`, with the
/// upper (lower) end forced to 1 (−1) when δ = 1 (−1). One deliberate difference: when the
/// unbiased variance estimate is negative (possible for tiny samples; effsize then returns a
/// NaN interval) the interval uses Cliff's floor (1 − d′²)/(n₁n₂ − 1) instead; `variance`
/// still reports the raw estimate.
///
/// # Errors
/// [`Error::NonFinite`]; [`Error::TooFewSamples`] when either sample has fewer than two
/// values (the variance divides by nᵢ − 1); [`Error::InvalidParameter`] when `conf_level` is
/// outside [0.5, 0.9999].
pub fn cliff_delta(x: &[f64], y: &[f64], options: &CliffOptions) -> Result<CliffDelta> {
    check_finite("x", x)?;
    check_finite("y", y)?;
    check_len("x", x, 2)?;
    check_len("y", y, 2)?;
    let conf = options.conf_level;
    if !(0.5..=0.9999).contains(&conf) {
        return Err(Error::InvalidParameter {
            field: "conf_level".into(),
            expected: "in [0.5, 0.9999]".into(),
            got: Num(conf).to_string(),
        });
    }
    let xs = sorted(x);
    let ys = sorted(y);
    let (n1, n2) = (xs.len() as f64, ys.len() as f64);
    let counts = DominanceCounts::new(&xs, &ys);
    let nn = xs.len() as u64 * ys.len() as u64;
    let n_ties = nn - counts.n_greater - counts.n_less;
    let estimate = (counts.n_greater as f64 - counts.n_less as f64) / (n1 * n2);

    let (d_dot, d_row, d_col, ssr_counts) = match options.algorithm {
        CliffAlgorithm::Naive => {
            let d_dot = rescale(estimate, n1 * n2);
            (
                d_dot,
                counts.row_means,
                counts.col_means,
                (counts.n_greater as f64, n_ties as f64, counts.n_less as f64),
            )
        }
        CliffAlgorithm::EffsizeDefault => effsize_row_partitioning(&xs, &ys),
    };
    // Σᵢⱼ (dᵢⱼ − d′)² from the counts of +1, 0 and −1 entries.
    let (pos, zero, neg) = ssr_counts;
    let ssr = pos * (1.0 - d_dot).powi(2) + zero * d_dot * d_dot + neg * (1.0 + d_dot).powi(2);
    let ss_row = fsum(d_row.iter().map(|d| (d - d_dot) * (d - d_dot)));
    let ss_col = fsum(d_col.iter().map(|d| (d - d_dot) * (d - d_dot)));
    let variance = if options.use_unbiased {
        (n2 * n2 * ss_row + n1 * n1 * ss_col - ssr) / (n1 * n2 * (n1 - 1.0) * (n2 - 1.0))
    } else {
        let s_row = ss_row / (n1 - 1.0);
        let s_col = ss_col / (n2 - 1.0);
        let s_ij = ssr / ((n1 - 1.0) * (n2 - 1.0));
        ((n2 - 1.0) * s_row + (n1 - 1.0) * s_col + s_ij) / (n1 * n2)
    };
    let alpha_half = (1.0 - conf) / 2.0;
    let z = if options.use_normal {
        normal_isf(alpha_half)
    } else {
        t_isf(alpha_half, n1 + n2 - 2.0)
    };
    let s2 = if variance >= 0.0 {
        variance
    } else {
        (1.0 - d_dot * d_dot) / (n1 * n2 - 1.0)
    };
    let s = s2.sqrt();
    let num_root = z * s * ((1.0 - d_dot * d_dot).powi(2) + z * z * s2).sqrt();
    let den = 1.0 - d_dot * d_dot + z * z * s2;
    let base = d_dot - d_dot.powi(3);
    let mut ci_low = (base - num_root) / den;
    let mut ci_high = (base + num_root) / den;
    if estimate == 1.0 {
        ci_high = 1.0;
    }
    if estimate == -1.0 {
        ci_low = -1.0;
    }
    Ok(CliffDelta {
        estimate,
        magnitude: Magnitude::cliff(estimate),
        variance,
        ci_low,
        ci_high,
        conf_level: conf,
        n_greater: counts.n_greater,
        n_less: counts.n_less,
        n_ties,
    })
}

/// effsize's `d.`: δ shrunk by (n₁n₂ − 1)/(n₁n₂) when the samples are disjoint, so the
/// variance and interval stay finite.
fn rescale(d: f64, nn: f64) -> f64 {
    if d.abs() == 1.0 {
        d * (nn - 1.0) / nn
    } else {
        d
    }
}

/// Dominance counts and the row / column means of the dominance matrix sign(xᵢ − yⱼ).
struct DominanceCounts {
    n_greater: u64,
    n_less: u64,
    /// dᵢ. = (#{y < xᵢ} − #{y > xᵢ}) / n₂, for x in ascending order.
    row_means: Vec<f64>,
    /// d.ⱼ = (#{x > yⱼ} − #{x < yⱼ}) / n₁, for y in ascending order.
    col_means: Vec<f64>,
}

impl DominanceCounts {
    /// One merge pass per direction over the sorted samples: O(n₁ + n₂) after sorting.
    fn new(xs: &[f64], ys: &[f64]) -> DominanceCounts {
        let (n1, n2) = (xs.len(), ys.len());
        let mut n_greater = 0u64;
        let mut n_less = 0u64;
        let row_means = below_above(xs, ys)
            .map(|(below, above)| {
                n_greater += below as u64;
                n_less += above as u64;
                (below as f64 - above as f64) / n2 as f64
            })
            .collect();
        let col_means = below_above(ys, xs)
            .map(|(below, above)| (above as f64 - below as f64) / n1 as f64)
            .collect();
        DominanceCounts {
            n_greater,
            n_less,
            row_means,
            col_means,
        }
    }
}

/// For each value v of ascending `xs`: (#{y < v}, #{y > v}) in ascending `ys`, by two
/// pointers that only move forward.
pub(crate) fn below_above<'a>(
    xs: &'a [f64],
    ys: &'a [f64],
) -> impl Iterator<Item = (usize, usize)> + 'a {
    let (mut lt, mut le) = (0usize, 0usize);
    xs.iter().map(move |&v| {
        while lt < ys.len() && ys[lt] < v {
            lt += 1;
        }
        le = le.max(lt);
        while le < ys.len() && ys[le] <= v {
            le += 1;
        }
        (lt, ys.len() - le)
    })
}

/// effsize's `.bsearch.partition(x, a)` for ascending `x` and `a`, ported statement for
/// statement (1-based indices): returns (below, above) per element of `x`.
///
/// The binary search is vectorised in R: every element is updated on every pass until all
/// have converged, so an element above max(a) that converged early is pushed one past the
/// end by the extra passes. That detail decides whether effsize's clamp bug bites, so it is
/// reproduced here (the passes are O(n log n) in total).
fn bsearch_partition(x: &[f64], a: &[f64]) -> Vec<(i64, i64)> {
    let e = a.len() as i64;
    let at = |i: i64| a[(i - 1) as usize];
    let mut lo = vec![1i64; x.len()];
    let mut hi = vec![e; x.len()];
    loop {
        for ((l, h), &v) in lo.iter_mut().zip(hi.iter_mut()).zip(x) {
            let m = (*l + *h) / 2;
            if v <= at(m) {
                *h = m;
            } else {
                *l = m + 1;
            }
        }
        if lo.iter().zip(&hi).all(|(l, h)| h <= l) {
            break;
        }
    }
    x.iter()
        .zip(lo)
        .map(|(&v, l0)| {
            // `H = L; repeat { H[a[H] == x] += 1 }`: skip the run of values equal to v.
            let mut h = l0;
            if h <= e && at(h) == v {
                h = a.partition_point(|&w| w <= v) as i64 + 1;
            }
            // `repeat { L[a[L] >= x] -= 1 }` (an index past the end reads NA and stops).
            let mut l = l0;
            if l >= 1 && l <= e && at(l) >= v {
                l = a.partition_point(|&w| w < v) as i64;
            }
            if l == h {
                h = l + 1;
            }
            (l, h.min(e + 1))
        })
        .collect()
}

/// effsize's row-partitioning branch: returns (d′, dᵢ., d.ⱼ, (#+1, #0, #−1) for SSR).
fn effsize_row_partitioning(xs: &[f64], ys: &[f64]) -> (f64, Vec<f64>, Vec<f64>, (f64, f64, f64)) {
    let (n1, n2) = (xs.len() as i64, ys.len() as i64);
    let mut pb = 0i64;
    let mut pa = 0i64;
    let d_row: Vec<f64> = bsearch_partition(xs, ys)
        .into_iter()
        .map(|(below, above)| {
            let mut c1 = below;
            let c2 = n2 - above + 1;
            if c1 > n2 {
                c1 = n2;
            }
            pb += c1;
            pa += c2;
            (c1 - c2) as f64 / n2 as f64
        })
        .collect();
    let d = fsum(d_row.iter().copied()) / n1 as f64;
    let d_dot = rescale(d, (n1 * n2) as f64);
    let d_col: Vec<f64> = bsearch_partition(ys, xs)
        .into_iter()
        .map(|(below, above)| {
            let c1 = below;
            let mut c2 = n1 - above + 1;
            // effsize: `partitions[partitions[,1] > n1, 2] = n1` — the wrong column.
            if c1 > n1 {
                c2 = n1;
            }
            (c2 - c1) as f64 / n1 as f64
        })
        .collect();
    let nn = (n1 * n2) as f64;
    let (pb, pa) = (pb as f64, pa as f64);
    (d_dot, d_row, d_col, (pb, nn - pa - pb, pa))
}

//! The Wilcoxon signed-rank test, matching `scipy.stats.wilcoxon` (scipy 1.17): paired
//! samples or differences, three zero methods, optional continuity correction, three
//! alternatives and four methods (including scipy's `auto` rule).
//!
//! The exact null distribution of W⁺ is computed by dynamic programming over rank sums
//! (normalised probabilities, so nothing overflows), for any n the work allows; the
//! permutation method enumerates all sign flips exactly by the same dynamic programme over
//! doubled (integer) average ranks, so it is exhaustive and deterministic for any n.

use serde::{Deserialize, Serialize};

use crate::distributions::{normal_cdf, normal_sf};
use crate::error::{Error, Result, check_finite};
use crate::numeric::doubled_ranks;

/// How zero differences are treated (scipy's `zero_method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ZeroMethod {
    /// Drop zero differences before ranking (Wilcoxon 1945; scipy's default).
    #[default]
    Wilcox,
    /// Rank zeros with the rest, then drop their ranks (Pratt 1959).
    Pratt,
    /// Rank zeros with the rest and split their ranks evenly between W⁺ and W⁻.
    Zsplit,
}

/// The alternative hypothesis (scipy's `alternative`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Alternative {
    /// The differences are not symmetric about zero.
    #[default]
    TwoSided,
    /// The differences are stochastically smaller than zero (x tends to be less than y).
    Less,
    /// The differences are stochastically greater than zero.
    Greater,
}

/// How the p-value is computed (scipy's `method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// scipy 1.17's rule: n > 50 → asymptotic; otherwise no ties and no zeros → exact;
    /// otherwise n ≤ 13 → permutation; otherwise asymptotic (n counts zeros).
    #[default]
    Auto,
    /// The exact null distribution of W⁺ for the number of ranked values. With ties or
    /// zeros it is not exact; like scipy we then round W⁺ conservatively (up for the lower
    /// tail, down for the upper tail).
    Exact,
    /// The normal approximation with tie-corrected variance.
    Asymptotic,
    /// All 2ⁿ sign flips of the differences, enumerated exactly.
    Permutation,
}

/// The method that actually produced the p-value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ResolvedMethod {
    /// Exact null distribution of W⁺.
    Exact,
    /// Normal approximation.
    Asymptotic,
    /// Exhaustive sign flips.
    Permutation,
}

impl ResolvedMethod {
    /// The lowercase name used by scipy and the JSON interface.
    pub fn as_str(self) -> &'static str {
        match self {
            ResolvedMethod::Exact => "exact",
            ResolvedMethod::Asymptotic => "asymptotic",
            ResolvedMethod::Permutation => "permutation",
        }
    }
}

/// Options of [`wilcoxon`]; `Default` is scipy's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct WilcoxonOptions {
    /// Treatment of zero differences.
    pub zero_method: ZeroMethod,
    /// Continuity correction of the normal approximation (scipy default `false`).
    pub correction: bool,
    /// Alternative hypothesis.
    pub alternative: Alternative,
    /// p-value method.
    pub method: Method,
}

/// The outcome of [`wilcoxon`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WilcoxonResult {
    /// scipy's statistic: min(W⁺, W⁻) for the two-sided test, W⁺ otherwise.
    pub statistic: f64,
    /// The p-value, in [0, 1]; NaN only for the asymptotic method when the null variance is
    /// zero (every difference zero under `wilcox` or `pratt`), as scipy.
    pub pvalue: f64,
    /// The method used (what `auto` resolved to).
    pub method: ResolvedMethod,
    /// W⁺: sum of the ranks of the positive differences (plus half the zero ranks under
    /// `zsplit`).
    pub r_plus: f64,
    /// W⁻: sum of the ranks of the negative differences (plus half the zero ranks under
    /// `zsplit`).
    pub r_minus: f64,
    /// Number of differences equal to zero.
    pub n_zero: usize,
    /// Number of ranked differences (n − n_zero under `wilcox`, n otherwise).
    pub n_used: usize,
    /// Mean of W⁺ under the null (adjusted for zeros under `pratt`).
    pub mean_null: f64,
    /// Tie-corrected standard deviation of W⁺ under the null (0 when nothing is left to
    /// rank, or under `pratt` when every difference is zero).
    pub se_null: f64,
    /// The standardised statistic (W⁺ − mean) / se after continuity correction, signed so
    /// that positive means W⁺ above its null mean; `Some` only for the asymptotic method,
    /// and NaN (0/0) when `se_null` is 0.
    pub z: Option<f64>,
}

impl WilcoxonResult {
    /// scipy's `zstatistic` attribute: −|z| for the two-sided test, z otherwise.
    pub fn zstatistic(&self, alternative: Alternative) -> Option<f64> {
        self.z.map(|z| match alternative {
            Alternative::TwoSided => -z.abs(),
            _ => z,
        })
    }
}

/// Above this many cell updates the exact dynamic programme is refused (a few seconds of
/// work); the asymptotic method is then indistinguishable anyway. Chosen, not from scipy.
const MAX_DP_WORK: u128 = 1 << 33;

/// The Wilcoxon signed-rank test of `x − y` (or of `x` itself when `y` is `None`).
///
/// Matches `scipy.stats.wilcoxon(x, y, zero_method, correction, alternative, method)` of
/// scipy 1.17, with documented differences: `method = permutation` always enumerates every
/// sign flip exactly (scipy samples 9 999 random flips when 2ⁿ > 9 999, and refuses n = 1),
/// and empty input, which scipy answers with NaN, is an error here.
///
/// When every difference is zero the result is scipy's, not an error: the statistic is 0
/// (`wilcox`, `pratt`) or n(n+1)/4 (`zsplit`), and the p-value is whatever the chosen
/// method gives for that statistic. In particular the asymptotic method has a null
/// variance of zero under `wilcox` and `pratt`, so its `z` and `pvalue` are NaN there;
/// `auto` picks permutation for n ≤ 13 (p = 1) and asymptotic above. `docs/STATS.md` has
/// the full table.
///
/// # Errors
/// - [`Error::LengthMismatch`] when `x` and `y` differ in length;
/// - [`Error::NonFinite`] for NaN or ±∞ in `x` or `y`;
/// - [`Error::TooFewSamples`] for empty input;
/// - [`Error::InvalidParameter`] when `exact` or `permutation` is asked for an n so large that
///   the exact distribution would take more than ~10¹⁰ operations (use `asymptotic`).
pub fn wilcoxon(x: &[f64], y: Option<&[f64]>, options: &WilcoxonOptions) -> Result<WilcoxonResult> {
    check_finite("x", x)?;
    let d: Vec<f64> = match y {
        Some(y) => {
            if x.len() != y.len() {
                return Err(Error::LengthMismatch {
                    left: "x".into(),
                    right: "y".into(),
                    left_len: x.len(),
                    right_len: y.len(),
                });
            }
            check_finite("y", y)?;
            let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
            // Finite inputs can still overflow in the subtraction.
            check_finite("x - y", &d)?;
            d
        }
        None => x.to_vec(),
    };
    signed_rank(&d, options)
}

/// The signed-rank statistics of the differences before any p-value is computed.
struct Ranked {
    /// Doubled ranks of the ranked differences that are non-zero, with their sign.
    signed: Vec<(u64, bool)>,
    /// 2·W⁺ over the non-zero differences only (no zsplit share).
    r_plus2: u64,
    r_plus: f64,
    r_minus: f64,
    count: usize,
    n_zero: usize,
    has_ties: bool,
    mean: f64,
    se: f64,
}

fn rank_differences(d: &[f64], zero_method: ZeroMethod) -> Ranked {
    let n_zero = d.iter().filter(|v| **v == 0.0).count();
    let ranked: Vec<f64> = match zero_method {
        ZeroMethod::Wilcox => d.iter().copied().filter(|v| *v != 0.0).collect(),
        ZeroMethod::Pratt | ZeroMethod::Zsplit => d.to_vec(),
    };
    let abs: Vec<f64> = ranked.iter().map(|v| v.abs()).collect();
    let (r2, ties) = doubled_ranks(&abs);
    let mut r_plus2 = 0u64;
    let mut r_minus2 = 0u64;
    let mut zero2 = 0u64;
    let mut signed = Vec::with_capacity(ranked.len());
    for (v, &r) in ranked.iter().zip(&r2) {
        if *v > 0.0 {
            r_plus2 += r;
            signed.push((r, true));
        } else if *v < 0.0 {
            r_minus2 += r;
            signed.push((r, false));
        } else {
            zero2 += r;
        }
    }
    let mut r_plus = r_plus2 as f64 / 2.0;
    let mut r_minus = r_minus2 as f64 / 2.0;
    if zero_method == ZeroMethod::Zsplit {
        r_plus += zero2 as f64 / 4.0;
        r_minus += zero2 as f64 / 4.0;
    }
    let count = ranked.len();
    let has_ties = ties.iter().any(|&t| t > 1);
    let c = count as f64;
    let mut mean = c * (c + 1.0) * 0.25;
    let mut var24 = c * (c + 1.0) * (2.0 * c + 1.0);
    // Zeros are the smallest |d|, so under pratt their tie group is the first one; scipy
    // leaves it out of the tie correction.
    let mut tie_groups: &[u64] = &ties;
    if zero_method == ZeroMethod::Pratt && n_zero > 0 {
        let z = n_zero as f64;
        mean -= z * (z + 1.0) * 0.25;
        var24 -= z * (z + 1.0) * (2.0 * z + 1.0);
        tie_groups = &ties[1..];
    }
    let tie_correct: f64 = tie_groups.iter().map(|&t| (t * t * t - t) as f64).sum();
    let se = ((var24 - tie_correct / 2.0) / 24.0).sqrt();
    Ranked {
        signed,
        r_plus2,
        r_plus,
        r_minus,
        count,
        n_zero,
        has_ties,
        mean,
        se,
    }
}

/// The signed-rank test on differences `d` (scipy's `wilcoxon(d)`); see [`wilcoxon`].
///
/// # Errors
/// As [`wilcoxon`], with `x` naming `d`.
pub fn wilcoxon_differences(d: &[f64], options: &WilcoxonOptions) -> Result<WilcoxonResult> {
    check_finite("x", d)?;
    signed_rank(d, options)
}

/// The test on validated, finite differences (messages name them `x`, as scipy's `x`).
fn signed_rank(d: &[f64], options: &WilcoxonOptions) -> Result<WilcoxonResult> {
    if d.is_empty() {
        return Err(Error::TooFewSamples {
            field: "x".into(),
            needed: 1,
            got: 0,
        });
    }
    let n = d.len();
    // Every difference zero is not special-cased: the general computation gives scipy's
    // answer for each method (see `wilcoxon`), including the NaN of `asymptotic` when the
    // null variance is zero.
    let ranked = rank_differences(d, options.zero_method);
    let method = resolve(options.method, n, &ranked);
    let alt = options.alternative;
    let mut z = None;
    let pvalue = match method {
        ResolvedMethod::Asymptotic => {
            let zz = z_statistic(&ranked, alt, options.correction);
            z = Some(zz);
            match alt {
                Alternative::Less => normal_cdf(zz),
                Alternative::Greater => normal_sf(zz),
                Alternative::TwoSided => at_most_one(2.0 * normal_sf(zz.abs())),
            }
        }
        ResolvedMethod::Exact => exact_pvalue(&ranked, alt)?,
        ResolvedMethod::Permutation => permutation_pvalue(&ranked, alt)?,
    };
    let statistic = match alt {
        Alternative::TwoSided => ranked.r_plus.min(ranked.r_minus),
        _ => ranked.r_plus,
    };
    Ok(WilcoxonResult {
        statistic,
        pvalue: pvalue.clamp(0.0, 1.0),
        method,
        r_plus: ranked.r_plus,
        r_minus: ranked.r_minus,
        n_zero: ranked.n_zero,
        n_used: ranked.count,
        mean_null: ranked.mean,
        se_null: ranked.se,
        z,
    })
}

/// The method that `method` picks for `n` differences ranked as `ranked` (scipy's `auto`:
/// exact up to 50 without ties or zeros, permutation up to 13, asymptotic otherwise).
fn resolve(method: Method, n: usize, ranked: &Ranked) -> ResolvedMethod {
    match method {
        Method::Auto => {
            if n > 50 {
                ResolvedMethod::Asymptotic
            } else if !ranked.has_ties && ranked.n_zero == 0 {
                ResolvedMethod::Exact
            } else if n <= 13 {
                ResolvedMethod::Permutation
            } else {
                ResolvedMethod::Asymptotic
            }
        }
        Method::Exact => ResolvedMethod::Exact,
        Method::Asymptotic => ResolvedMethod::Asymptotic,
        Method::Permutation => ResolvedMethod::Permutation,
    }
}

/// The normal approximation's z of W⁺, with the continuity correction toward the
/// alternative when `correction` is set.
fn z_statistic(ranked: &Ranked, alt: Alternative, correction: bool) -> f64 {
    let mut zz = (ranked.r_plus - ranked.mean) / ranked.se;
    if correction {
        let sign = match alt {
            Alternative::Greater => 1.0,
            Alternative::Less => -1.0,
            Alternative::TwoSided => {
                if zz > 0.0 {
                    1.0
                } else if zz < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        };
        zz -= sign * 0.5 / ranked.se;
    }
    zz
}

/// The exact p-value: W⁺'s null distribution over ranks 1…n.
fn exact_pvalue(ranked: &Ranked, alt: Alternative) -> Result<f64> {
    let count = ranked.count as u64;
    let total = count * (count + 1) / 2;
    // cdf(ceil W⁺) for the lower tail, sf(floor W⁺) = cdf(total − floor W⁺) upper.
    let lower_k = ranked.r_plus.ceil() as u64;
    let upper_k = total.saturating_sub(ranked.r_plus.floor() as u64);
    let need = match alt {
        Alternative::Less => lower_k,
        Alternative::Greater => upper_k,
        Alternative::TwoSided => lower_k.min(upper_k),
    };
    let weights: Vec<u64> = (1..=count).collect();
    let dist = NullDistribution::new(&weights, need, "exact")?;
    let less = dist.cdf(lower_k);
    let greater = dist.cdf(upper_k);
    Ok(tail_pvalue(alt, less, greater))
}

/// The permutation p-value: the null distribution of the doubled W⁺ over every sign flip
/// of the (tied, doubled) ranks.
fn permutation_pvalue(ranked: &Ranked, alt: Alternative) -> Result<f64> {
    let weights: Vec<u64> = ranked.signed.iter().map(|&(r, _)| r).collect();
    let total: u64 = weights.iter().sum();
    let obs = ranked.r_plus2;
    let lower_k = obs;
    let upper_k = total - obs;
    let need = match alt {
        Alternative::Less => lower_k,
        Alternative::Greater => upper_k,
        Alternative::TwoSided => lower_k.min(upper_k),
    };
    let dist = NullDistribution::new(&weights, need, "permutation")?;
    // P(S ≤ obs) and P(S ≥ obs) = P(S ≤ total − obs) by symmetry of sign flips.
    Ok(tail_pvalue(alt, dist.cdf(lower_k), dist.cdf(upper_k)))
}

fn tail_pvalue(alt: Alternative, less: f64, greater: f64) -> f64 {
    match alt {
        Alternative::Less => less,
        Alternative::Greater => greater,
        Alternative::TwoSided => at_most_one(2.0 * less.min(greater)),
    }
}

/// `min(p, 1)` that keeps a NaN (`f64::min` would turn NaN into 1, a p-value that reads
/// like a result).
fn at_most_one(p: f64) -> f64 {
    if p > 1.0 { 1.0 } else { p }
}

/// The null distribution of S = Σ wᵢ·Bᵢ with independent fair Bᵢ ∈ {0, 1}: for weights
/// 1..=n this is W⁺ under H₀; for doubled average ranks it is the sign-flip distribution.
///
/// The distribution is symmetric about total/2, so only the probabilities of the lower
/// half (and, of those, only up to the largest value a p-value needs) are computed.
struct NullDistribution {
    /// Lower cumulative probabilities P(S ≤ k) for k = 0..=cap.
    cum: Vec<f64>,
    total: u64,
}

impl NullDistribution {
    /// `need` is the largest k whose P(S ≤ k) will be asked for directly when it lies in the
    /// lower half; values above the half are answered by symmetry.
    fn new(weights: &[u64], need: u64, method: &str) -> Result<NullDistribution> {
        let total: u64 = weights.iter().sum();
        let cap = need.min(total / 2) as usize;
        // Work: Σ over weights of min(partial sum, cap) cell updates.
        let mut work: u128 = 0;
        let mut partial: u64 = 0;
        for &w in weights {
            partial += w;
            work += partial.min(cap as u64) as u128 + 1;
        }
        if work > MAX_DP_WORK {
            return Err(Error::InvalidParameter {
                field: "method".into(),
                expected: format!(
                    "'asymptotic' for n = {}: the {method} distribution would need {work} \
                     updates (limit {MAX_DP_WORK})",
                    weights.len()
                ),
                got: format!("'{method}'"),
            });
        }
        // Probabilities below this are dropped: they only matter for p-values < 1e-300 and
        // would otherwise turn into slow subnormals for n in the thousands.
        const TINY: f64 = 1e-300;
        let mut prev = vec![0.0f64; cap + 1];
        let mut next = vec![0.0f64; cap + 1];
        prev[0] = 1.0;
        let mut reach: usize = 0; // largest index that can be non-zero
        for &w in weights {
            let w = w as usize;
            let new_reach = (reach + w).min(cap);
            let split = w.min(new_reach + 1);
            for (n, p) in next[..split].iter_mut().zip(&prev[..split]) {
                *n = 0.5 * p;
            }
            if split <= new_reach {
                // Here split == w; zipped slices let the compiler vectorise the update.
                let hi = &prev[w..=new_reach];
                let lo = &prev[..=new_reach - w];
                for ((n, a), b) in next[w..=new_reach].iter_mut().zip(hi).zip(lo) {
                    let v = 0.5 * (a + b);
                    *n = if v < TINY { 0.0 } else { v };
                }
            }
            std::mem::swap(&mut prev, &mut next);
            reach = new_reach;
        }
        let mut cum = prev;
        let mut acc = 0.0;
        for v in cum.iter_mut() {
            acc += *v;
            *v = acc;
        }
        Ok(NullDistribution { cum, total })
    }

    /// P(S ≤ k).
    fn cdf(&self, k: u64) -> f64 {
        if k >= self.total {
            return 1.0;
        }
        let cap = (self.cum.len() - 1) as u64;
        if k <= cap {
            self.cum[k as usize]
        } else {
            // P(S ≤ k) = 1 − P(S ≥ k + 1) = 1 − P(S ≤ total − k − 1).
            let j = self.total - k - 1;
            if j <= cap {
                1.0 - self.cum[j as usize]
            } else {
                // Only reached for a k that `need` did not cover; both tails are large.
                f64::NAN
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_distribution_small() {
        // n = 3: W⁺ takes 0,1,2,3,3,4,5,6 → P(W ≤ 3) = 5/8.
        let d = NullDistribution::new(&[1, 2, 3], 3, "exact").unwrap();
        assert_eq!(d.cdf(3), 5.0 / 8.0);
        assert_eq!(d.cdf(0), 1.0 / 8.0);
        assert_eq!(d.cdf(5), 7.0 / 8.0);
        assert_eq!(d.cdf(6), 1.0);
    }
}

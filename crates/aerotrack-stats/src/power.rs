//! How many agents (training seeds) per recipe a comparison needs: the sample size at which
//! a two-sample test of two recipes detects a difference Δ in their mean score with a given
//! power, from the spread of per-seed scores measured so far.
//!
//! Two methods:
//!
//! - [`t_test_sample_size`]: the two-sample t-test's power from the noncentral t
//!   distribution, solved for n, as R's `power.t.test(delta =, sd =, sig.level =, power =)`
//!   computes it (two-sided; by default, as R's `strict = FALSE`, only the tail in the
//!   direction of Δ counts). It assumes normal scores with a common standard deviation,
//!   [`pooled_sd`] of the measured ones.
//! - [`simulated_sample_size`]: no distributional assumption. Each simulated experiment draws
//!   n seeds of each recipe with replacement from its measured per-seed scores, centred, adds
//!   Δ to the second, and applies the Mann–Whitney test (two-sided, normal approximation with
//!   the tie correction, i.e. [`crate::kruskal_wallis`] of the two groups); the power at n is
//!   the share of experiments that reject at α. Skewed or bimodal spreads — a recipe whose
//!   seeds either learn or do not — are kept as measured.

use crate::aggregate::SplitMix64;
use crate::distributions::{nct_cdf, nct_sf, t_isf};
use crate::error::{Error, Num, Result, check_finite, check_len};
use crate::kruskal::kruskal_wallis;
use crate::numeric::{mean, variance};

/// The design of a power calculation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerOptions {
    /// The two-sided significance level, in (0, 1) (default 0.05).
    pub alpha: f64,
    /// The power wanted, in (0, 1) (default 0.8).
    pub power: f64,
    /// Count the rejections in the wrong tail too (R's `strict = TRUE`; default false).
    pub strict: bool,
}

impl Default for PowerOptions {
    fn default() -> Self {
        Self {
            alpha: 0.05,
            power: 0.8,
            strict: false,
        }
    }
}

impl PowerOptions {
    fn check(&self) -> Result<()> {
        for (field, v) in [("alpha", self.alpha), ("power", self.power)] {
            if !(v > 0.0 && v < 1.0) {
                return Err(Error::InvalidParameter {
                    field: field.into(),
                    expected: "in (0, 1)".into(),
                    got: Num(v).to_string(),
                });
            }
        }
        Ok(())
    }
}

/// The sample size of [`t_test_sample_size`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleSize {
    /// The (fractional) number per group at which the power is exactly the target, as R
    /// prints it; at least 2.
    pub n: f64,
    /// Seeds per recipe to train: ⌈n⌉.
    pub seeds: usize,
    /// The power with `seeds` per recipe.
    pub power: f64,
}

fn positive_finite(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            field: field.into(),
            expected: "finite and > 0".into(),
            got: Num(v).to_string(),
        })
    }
}

/// The power of the two-sided two-sample t-test with `n` per group (n ≥ 2, fractional
/// allowed) for a true difference `delta` and common standard deviation `sd` (R's
/// `power.t.test(n =, delta =, sd =, sig.level = alpha)$power`).
///
/// # Errors
/// [`Error::InvalidParameter`] for n < 2, a `delta` or `sd` that is not finite and > 0, or
/// bad options.
pub fn t_test_power(n: f64, delta: f64, sd: f64, options: &PowerOptions) -> Result<f64> {
    options.check()?;
    positive_finite("delta", delta)?;
    positive_finite("sd", sd)?;
    if !(n.is_finite() && n >= 2.0) {
        return Err(Error::InvalidParameter {
            field: "n".into(),
            expected: "finite and ≥ 2".into(),
            got: Num(n).to_string(),
        });
    }
    Ok(power_at(n, delta / sd, options))
}

fn power_at(n: f64, effect: f64, options: &PowerOptions) -> f64 {
    let df = 2.0 * (n - 1.0);
    let crit = t_isf(0.5 * options.alpha, df);
    let nc = (0.5 * n).sqrt() * effect;
    let upper = nct_sf(crit, df, nc);
    if options.strict {
        upper + nct_cdf(-crit, df, nc)
    } else {
        upper
    }
}

/// The number per group at which the two-sided two-sample t-test detects `delta` with
/// `options.power` (R's `power.t.test(delta =, sd =, sig.level =, power =)$n`).
///
/// n is found by bisection in [2, 10⁷] (R's interval) to the last bit rather than to R's
/// default `tol` of 1.2e-4, so it agrees with R's n to R's tolerance and with
/// `power.t.test(..., tol = 1e-12)` to about 1e-12. Where two seeds per recipe already give
/// the power, n = 2 (R would extend its interval below 2, where a t-test is not defined).
///
/// ```
/// use aerotrack_stats::power::{PowerOptions, t_test_sample_size};
///
/// // Δ = one standard deviation: 17 per group. n = 16.7147598…; R prints 16.71477, its
/// // root found to its default tolerance of 1.2e-4.
/// let s = t_test_sample_size(1.0, 1.0, &PowerOptions::default())?;
/// assert!((s.n - 16.71477).abs() < 1.2e-4);
/// assert_eq!(s.seeds, 17);
/// # Ok::<(), aerotrack_stats::Error>(())
/// ```
///
/// # Errors
/// As [`t_test_power`]; [`Error::Degenerate`] when even 10⁷ per group fall short.
pub fn t_test_sample_size(delta: f64, sd: f64, options: &PowerOptions) -> Result<SampleSize> {
    t_test_power(2.0, delta, sd, options)?;
    let effect = delta / sd;
    let short = |n: f64| power_at(n, effect, options) < options.power;
    let (mut lo, mut hi) = (2.0_f64, 1e7_f64);
    if short(hi) {
        return Err(Error::Degenerate {
            field: "delta".into(),
            reason: format!(
                "a difference of {} with sd {} needs more than 1e7 per group",
                Num(delta),
                Num(sd)
            ),
        });
    }
    let n = if short(lo) {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if short(mid) { lo = mid } else { hi = mid }
        }
        hi
    } else {
        lo
    };
    let seeds = n.ceil();
    Ok(SampleSize {
        n,
        seeds: seeds as usize,
        power: power_at(seeds, effect, options),
    })
}

/// The pooled standard deviation of two samples, √(((n₁−1)s₁² + (n₂−1)s₂²) / (n₁+n₂−2)),
/// the `sd` that [`t_test_sample_size`] takes for two recipes' per-seed scores.
///
/// # Errors
/// [`Error::TooFewSamples`] for fewer than two values in either, [`Error::NonFinite`].
pub fn pooled_sd(a: &[f64], b: &[f64]) -> Result<f64> {
    check_finite("a", a)?;
    check_finite("b", b)?;
    check_len("a", a, 2)?;
    check_len("b", b, 2)?;
    let (na, nb) = (a.len() as f64 - 1.0, b.len() as f64 - 1.0);
    Ok(((na * variance(a) + nb * variance(b)) / (na + nb)).sqrt())
}

/// Options of [`simulated_sample_size`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationOptions {
    /// α and the power wanted (`strict` is not used: the test is two-sided).
    pub design: PowerOptions,
    /// Simulated experiments per candidate n, at least 1 (default 4,000: the power's
    /// standard error at 0.8 is then 0.006).
    pub experiments: usize,
    /// The largest n tried, at least 2 (default 400).
    pub max_n: usize,
    /// The seed of the resampling.
    pub seed: u64,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            design: PowerOptions::default(),
            experiments: 4_000,
            max_n: 400,
            seed: 0,
        }
    }
}

/// The smallest n per group (2 ≤ n ≤ `max_n`) at which the simulated power reaches the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulatedSize {
    /// Seeds per recipe.
    pub seeds: usize,
    /// The simulated power at `seeds`.
    pub power: f64,
}

/// The share of `experiments` simulated experiments with `n` per group that reject (see the
/// module documentation); experiment e of size n draws from a stream keyed by (seed, n, e).
fn simulated_power(a: &[f64], b: &[f64], delta: f64, n: usize, o: &SimulationOptions) -> f64 {
    let mut rejected = 0usize;
    let (mut xa, mut xb) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for e in 0..o.experiments {
        let mut key = SplitMix64(((n as u64) << 32) ^ e as u64);
        let mut rng = SplitMix64(o.seed ^ key.next());
        xa.clear();
        xb.clear();
        xa.extend((0..n).map(|_| a[rng.below(a.len())]));
        xb.extend((0..n).map(|_| b[rng.below(b.len())] + delta));
        // All 2n values equal (no spread drawn) cannot reject.
        if kruskal_wallis(&[&xa, &xb]).is_ok_and(|k| k.pvalue < o.design.alpha) {
            rejected += 1;
        }
    }
    rejected as f64 / o.experiments as f64
}

/// The seeds per recipe at which the Mann–Whitney test detects a shift `delta` between
/// recipes with the spreads of the measured per-seed scores `a` and `b` (see the module
/// documentation), found by doubling and bisection over n (the simulated power is taken as
/// increasing in n).
///
/// # Errors
/// As [`pooled_sd`]; [`Error::InvalidParameter`] for a `delta` that is not finite and > 0,
/// zero experiments, `max_n` < 2 or bad design; [`Error::Degenerate`] when `max_n` falls short.
pub fn simulated_sample_size(
    a: &[f64],
    b: &[f64],
    delta: f64,
    options: &SimulationOptions,
) -> Result<SimulatedSize> {
    pooled_sd(a, b)?;
    positive_finite("delta", delta)?;
    options.design.check()?;
    if options.experiments == 0 || options.max_n < 2 {
        let (field, got) = if options.experiments == 0 {
            ("experiments", 0)
        } else {
            ("max_n", options.max_n)
        };
        return Err(Error::InvalidParameter {
            field: field.into(),
            expected: if field == "max_n" {
                "at least 2"
            } else {
                "at least 1"
            }
            .into(),
            got: got.to_string(),
        });
    }
    let (ma, mb) = (mean(a), mean(b));
    let ca: Vec<f64> = a.iter().map(|v| v - ma).collect();
    let cb: Vec<f64> = b.iter().map(|v| v - mb).collect();
    let power = |n: usize| simulated_power(&ca, &cb, delta, n, options);
    let enough = |n: usize| power(n) >= options.design.power;
    let (mut lo, mut hi) = (1usize, 2usize);
    while !enough(hi) {
        if hi == options.max_n {
            return Err(Error::Degenerate {
                field: "delta".into(),
                reason: format!("a shift of {} needs more than {} per group", Num(delta), hi),
            });
        }
        (lo, hi) = (hi, (2 * hi).min(options.max_n));
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if enough(mid) { hi = mid } else { lo = mid }
    }
    Ok(SimulatedSize {
        seeds: hi,
        power: power(hi),
    })
}

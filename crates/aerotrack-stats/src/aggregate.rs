//! Aggregates over training seeds as rliable recommends (Agarwal et al., "Deep Reinforcement
//! Learning at the Edge of the Statistical Precipice", NeurIPS 2021): the interquartile mean
//! (IQM) of the scores, with a percentile confidence interval from a stratified bootstrap.
//!
//! - [`iqm`] is scipy's `trim_mean(x, 0.25)`: sort, drop ⌊n/4⌋ values at each end, average
//!   the rest (for n < 4 nothing is dropped, so it is the mean).
//! - [`stratified_bootstrap_iqm`] takes scores as tasks × runs (here: scenarios × seeds). A
//!   bootstrap replicate resamples the runs of every task with replacement, independently
//!   per task, and takes the IQM of all resampled scores pooled; the interval is the
//!   replicates' 2.5 % and 97.5 % quantiles (rliable's `get_interval_estimates`, percentile
//!   method). The resampling draws from a SplitMix64 stream of the caller's seed, so the
//!   interval is a function of the scores and the seed, on every machine.

use crate::error::{Error, Result, check_finite};
use crate::summary::quantile;

/// The interquartile mean: the mean of the values left after dropping ⌊n/4⌋ from each end of
/// the sorted values (scipy `trim_mean(values, 0.25)`).
///
/// # Errors
/// No values, or a value that is not finite.
pub fn iqm(values: &[f64]) -> Result<f64> {
    check_finite("values", values)?;
    if values.is_empty() {
        return Err(Error::TooFewSamples {
            field: "values".into(),
            needed: 1,
            got: 0,
        });
    }
    let mut v = values.to_vec();
    v.sort_unstable_by(f64::total_cmp);
    Ok(trimmed(&v))
}

/// The mean of the middle values, taken about the first of them (so that identical values
/// give exactly their value, and sums of nearby values lose no digits to their magnitude).
pub(crate) fn trimmed(sorted: &[f64]) -> f64 {
    let cut = sorted.len() / 4;
    let kept = &sorted[cut..sorted.len() - cut];
    let origin = kept[0];
    origin + kept.iter().map(|v| v - origin).sum::<f64>() / kept.len() as f64
}

/// An aggregate with its confidence interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// The statistic of the scores as given (for [`stratified_bootstrap_iqm`], the IQM of
    /// every score).
    pub estimate: f64,
    /// The interval's lower end.
    pub lo: f64,
    /// The interval's upper end.
    pub hi: f64,
}

/// SplitMix64 (Steele, Lea and Flood 2014): a small generator with a fixed output for a seed.
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (Lemire's multiply-shift; the bias is below 2⁻⁵⁰ for the n used here).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next()) * n as u128) >> 64) as usize
    }
}

/// The IQM of `scores` (tasks × runs, every task with at least one run) and its 95 %
/// stratified-bootstrap percentile interval over `reps` replicates drawn from `seed`.
///
/// # Errors
/// No task, a task without runs, a score that is not finite, or `reps` = 0.
pub fn stratified_bootstrap_iqm(scores: &[Vec<f64>], reps: usize, seed: u64) -> Result<Interval> {
    if scores.is_empty() || scores.iter().any(Vec::is_empty) {
        return Err(Error::TooFewSamples {
            field: "scores".into(),
            needed: 1,
            got: 0,
        });
    }
    if reps == 0 {
        return Err(Error::InvalidParameter {
            field: "reps".into(),
            expected: "at least 1".into(),
            got: "0".into(),
        });
    }
    let all: Vec<f64> = scores.iter().flatten().copied().collect();
    let estimate = iqm(&all)?;
    let mut rng = SplitMix64(seed);
    let mut sample = Vec::with_capacity(all.len());
    let mut replicates = Vec::with_capacity(reps);
    for _ in 0..reps {
        sample.clear();
        for task in scores {
            for _ in 0..task.len() {
                sample.push(task[rng.below(task.len())]);
            }
        }
        sample.sort_unstable_by(f64::total_cmp);
        replicates.push(trimmed(&sample));
    }
    Ok(Interval {
        estimate,
        lo: quantile(&replicates, 0.025)?,
        hi: quantile(&replicates, 0.975)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqm_is_scipys_quarter_trimmed_mean() {
        // scipy.stats.trim_mean([...], 0.25)
        assert_eq!(iqm(&[3.0, 1.0, 2.0]).unwrap(), 2.0);
        assert_eq!(iqm(&[1.0, 2.0, 3.0, 100.0]).unwrap(), 2.5);
        assert_eq!(iqm(&[5.0, 1.0, 4.0, 2.0, 3.0]).unwrap(), 3.0);
        assert_eq!(iqm(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1e9]).unwrap(), 3.5);
        assert!(iqm(&[]).is_err() && iqm(&[f64::NAN]).is_err());
        // Identical values give exactly their value.
        let x = 0.043_388_553_141_097_894;
        assert_eq!(iqm(&[x, x, x]).unwrap().to_bits(), x.to_bits());
    }

    #[test]
    fn the_interval_brackets_the_estimate_and_is_reproducible() {
        let scores = vec![
            vec![0.20, 0.22, 0.19, 0.30, 0.21],
            vec![0.25, 0.24, 0.26, 0.40, 0.23],
        ];
        let a = stratified_bootstrap_iqm(&scores, 2000, 7).unwrap();
        let b = stratified_bootstrap_iqm(&scores, 2000, 7).unwrap();
        assert_eq!(a, b);
        assert!(a.lo <= a.estimate && a.estimate <= a.hi, "{a:?}");
        assert!(a.lo >= 0.19 && a.hi <= 0.40, "{a:?}");
        // Identical runs leave no spread.
        let flat = stratified_bootstrap_iqm(&[vec![1.5; 5]], 100, 1).unwrap();
        assert_eq!((flat.lo, flat.estimate, flat.hi), (1.5, 1.5, 1.5));
        assert!(stratified_bootstrap_iqm(&[vec![]], 10, 1).is_err());
        assert!(stratified_bootstrap_iqm(&[vec![1.0]], 0, 1).is_err());
    }

    #[test]
    fn resampling_stays_within_each_task() {
        // Two tasks far apart: every replicate pools 3 draws from each, so its IQM lies
        // between the tasks' values, never at either task alone.
        let scores = vec![vec![0.0, 0.0, 0.0], vec![10.0, 10.0, 10.0]];
        let i = stratified_bootstrap_iqm(&scores, 500, 3).unwrap();
        assert_eq!((i.lo, i.estimate, i.hi), (5.0, 5.0, 5.0));
    }
}

//! Agent-level statistics as rliable defines them (Agarwal et al., "Deep Reinforcement
//! Learning at the Edge of the Statistical Precipice", NeurIPS 2021), over a matrix of
//! scores with one row per agent (a training run) and one column per scenario (a task).
//!
//! - Aggregates ([`Aggregate`]): the interquartile mean of every score pooled (rliable's
//!   `aggregate_iqm`, scipy's `trim_mean(scores, 0.25)` over the whole matrix), the mean of
//!   every score, and the median over scenarios of each scenario's mean over agents
//!   (rliable's `aggregate_median`).
//! - [`probability_of_improvement`]: P(X > Y) for an agent of set X against one of set Y,
//!   per scenario the Mann–Whitney U statistic over n·m agent pairs (ties count ½) divided by
//!   n·m, averaged over scenarios (rliable's `probability_of_improvement`).
//! - Percentile bootstrap intervals of both ([`aggregate_interval`],
//!   [`improvement_interval`]). The same agents play every scenario, so their scores in
//!   different scenarios are correlated; [`Resampling::Joint`] (the default) draws one set of
//!   agent indices per replicate and applies it to every column, keeping each agent's row
//!   whole. [`Resampling::PerScenario`] draws the agents of each scenario independently,
//!   as rliable's `StratifiedBootstrap` does; it treats the columns as independent and so
//!   gives narrower intervals when they are not.
//!
//! Replicate r draws from a SplitMix64 stream keyed by (seed, r) alone, each replicate's
//! statistic lands in slot r, and the interval is taken from the sorted replicates, so the
//! result is a function of the scores, the options and the seed, whatever the thread count.
//! Nothing here depends on the SIMD level: every sum is a scalar loop in a fixed order or an
//! exactly rounded sum.

use crate::aggregate::{Interval, SplitMix64, trimmed};
use crate::error::{Error, Num, Result, check_finite};
use crate::numeric::{fsum, median};
use crate::summary::quantile;

/// The default number of bootstrap replicates (rliable's recommendation is ≥ 2,000 for a
/// two-digit interval; 10,000 leaves the printed ends stable from one seed to the next).
pub const BOOTSTRAP_REPLICATES: usize = 10_000;

/// Scores of agents × scenarios, every cell finite, stored row by row.
#[derive(Clone, Debug, PartialEq)]
pub struct ScoreMatrix {
    agents: usize,
    scenarios: usize,
    cells: Vec<f64>,
}

impl ScoreMatrix {
    /// A matrix from one row per agent, each with one score per scenario. `field` names the
    /// input in error messages (`"scores"`, `"x"`, ...).
    ///
    /// # Errors
    /// [`Error::TooFewSamples`] for no agent or no scenario, [`Error::LengthMismatch`] for a
    /// row of another length than the first, [`Error::NonFinite`] for NaN or ±∞.
    pub fn from_agents(field: &str, rows: &[Vec<f64>]) -> Result<Self> {
        let first = rows.first().map_or(0, Vec::len);
        if rows.is_empty() || first == 0 {
            return Err(Error::TooFewSamples {
                field: if rows.is_empty() {
                    field.to_owned()
                } else {
                    format!("{field}[0]")
                },
                needed: 1,
                got: 0,
            });
        }
        let mut cells = Vec::with_capacity(rows.len() * first);
        for (i, row) in rows.iter().enumerate() {
            if row.len() != first {
                return Err(Error::LengthMismatch {
                    left: format!("{field}[0]"),
                    right: format!("{field}[{i}]"),
                    left_len: first,
                    right_len: row.len(),
                });
            }
            check_finite(&format!("{field}[{i}]"), row)?;
            cells.extend_from_slice(row);
        }
        Ok(Self {
            agents: rows.len(),
            scenarios: first,
            cells,
        })
    }

    /// A matrix from one column per scenario, each with one score per agent (the layout of
    /// [`crate::stratified_bootstrap_iqm`]); the same errors as [`Self::from_agents`], the
    /// indices naming columns.
    ///
    /// # Errors
    /// As [`Self::from_agents`].
    pub fn from_scenarios(field: &str, columns: &[Vec<f64>]) -> Result<Self> {
        let t = Self::from_agents(field, columns)?;
        let mut cells = Vec::with_capacity(t.cells.len());
        for a in 0..t.scenarios {
            cells.extend((0..t.agents).map(|s| t.cells[s * t.scenarios + a]));
        }
        Ok(Self {
            agents: t.scenarios,
            scenarios: t.agents,
            cells,
        })
    }

    /// The number of agents (rows).
    pub fn agents(&self) -> usize {
        self.agents
    }

    /// The number of scenarios (columns).
    pub fn scenarios(&self) -> usize {
        self.scenarios
    }

    /// Agent `agent`'s score in scenario `scenario` (`None` when either is out of range).
    pub fn get(&self, agent: usize, scenario: usize) -> Option<f64> {
        (agent < self.agents && scenario < self.scenarios)
            .then(|| self.cells[agent * self.scenarios + scenario])
    }

    /// Agent `agent`'s row.
    fn row(&self, agent: usize) -> &[f64] {
        &self.cells[agent * self.scenarios..(agent + 1) * self.scenarios]
    }
}

/// What an interval summarises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aggregate {
    /// The interquartile mean of every score pooled (scipy `trim_mean(·, 0.25)`, rliable
    /// `aggregate_iqm`).
    Iqm,
    /// The mean of every score (rliable `aggregate_mean`), exactly rounded.
    Mean,
    /// The median over scenarios of each scenario's mean over agents (rliable
    /// `aggregate_median`).
    Median,
}

/// How a bootstrap replicate resamples the agents.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Resampling {
    /// One draw of agent indices (with replacement) applied to every scenario: an agent's
    /// scores stay together, as they were produced.
    #[default]
    Joint,
    /// An independent draw of agent indices for each scenario (rliable's stratified
    /// bootstrap).
    PerScenario,
}

/// Options of a bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BootstrapOptions {
    /// The number of replicates, at least 1 (default [`BOOTSTRAP_REPLICATES`]).
    pub replicates: usize,
    /// The coverage of the percentile interval, in (0, 1) (default 0.95).
    pub level: f64,
    /// The seed of the resampling.
    pub seed: u64,
    /// Joint (default) or per-scenario resampling of the agents.
    pub resampling: Resampling,
    /// Threads computing replicates, at least 1 (default 1); the result does not depend on it.
    pub threads: usize,
}

impl Default for BootstrapOptions {
    fn default() -> Self {
        Self {
            replicates: BOOTSTRAP_REPLICATES,
            level: 0.95,
            seed: 0,
            resampling: Resampling::Joint,
            threads: 1,
        }
    }
}

impl BootstrapOptions {
    fn check(&self) -> Result<()> {
        let bad = |field: &str, expected: &str, got: String| {
            Err(Error::InvalidParameter {
                field: field.into(),
                expected: expected.into(),
                got,
            })
        };
        if self.replicates == 0 {
            return bad("replicates", "at least 1", "0".into());
        }
        if !(self.level > 0.0 && self.level < 1.0) {
            return bad("level", "in (0, 1)", Num(self.level).to_string());
        }
        if self.threads == 0 {
            return bad("threads", "at least 1", "0".into());
        }
        Ok(())
    }
}

/// `aggregate` of every score of `scores`.
///
/// ```
/// use aerotrack_stats::agents::{Aggregate, ScoreMatrix, aggregate};
///
/// // Three agents × three scenarios.
/// let m = ScoreMatrix::from_agents(
///     "scores",
///     &[vec![1.0, 2.0, 6.0], vec![3.0, 4.0, 7.0], vec![5.0, 100.0, 8.0]],
/// )?;
/// assert_eq!(aggregate(&m, Aggregate::Iqm), 5.0); // 1 2 | 3 4 5 6 7 | 8 100
/// assert_eq!(aggregate(&m, Aggregate::Mean), 136.0 / 9.0);
/// assert_eq!(aggregate(&m, Aggregate::Median), 7.0); // of the scenario means 3, 35.3, 7
/// # Ok::<(), aerotrack_stats::Error>(())
/// ```
pub fn aggregate(scores: &ScoreMatrix, aggregate: Aggregate) -> f64 {
    let rows: Vec<usize> = (0..scores.agents).collect();
    let mut scratch = Vec::new();
    of_rows(scores, &rows, aggregate, &mut scratch)
}

/// `aggregate` of the matrix whose rows are `scores`' rows `rows` (repeats allowed).
fn of_rows(scores: &ScoreMatrix, rows: &[usize], aggregate: Aggregate, buf: &mut Vec<f64>) -> f64 {
    buf.clear();
    match aggregate {
        Aggregate::Iqm => {
            buf.extend(rows.iter().flat_map(|&r| scores.row(r).iter().copied()));
            buf.sort_unstable_by(f64::total_cmp);
            trimmed(buf)
        }
        Aggregate::Mean => {
            buf.extend(rows.iter().flat_map(|&r| scores.row(r).iter().copied()));
            fsum(buf.iter().copied()) / buf.len() as f64
        }
        Aggregate::Median => {
            let n = rows.len() as f64;
            buf.extend(
                (0..scores.scenarios).map(|s| {
                    fsum(rows.iter().map(|&r| scores.cells[r * scores.scenarios + s])) / n
                }),
            );
            median(buf)
        }
    }
}

/// `aggregate` of the matrix whose column s is `scores`' column s at rows
/// `rows[s·n..(s+1)·n]` (n the number of agents): the per-scenario resampling.
fn of_columns(
    scores: &ScoreMatrix,
    rows: &[usize],
    aggregate: Aggregate,
    buf: &mut Vec<f64>,
) -> f64 {
    let (n, m) = (scores.agents, scores.scenarios);
    let cell = |k: usize| scores.cells[rows[k] * m + k / n];
    buf.clear();
    match aggregate {
        Aggregate::Iqm => {
            buf.extend((0..n * m).map(cell));
            buf.sort_unstable_by(f64::total_cmp);
            trimmed(buf)
        }
        Aggregate::Mean => fsum((0..n * m).map(cell)) / (n * m) as f64,
        Aggregate::Median => {
            buf.extend((0..m).map(|s| fsum((s * n..(s + 1) * n).map(cell)) / n as f64));
            median(buf)
        }
    }
}

/// The stream of replicate `r` under `seed`: its state is a hash of both, so replicates
/// draw independent-looking streams and any replicate can be computed alone.
fn stream(seed: u64, r: usize) -> SplitMix64 {
    let mut key = SplitMix64(r as u64);
    SplitMix64(seed ^ key.next())
}

/// Fills `out[i]` with `replicate(first + i)` for every i, on `threads` threads, each with
/// its own scratch (replicate r's value depends on r alone).
fn replicates<F>(count: usize, threads: usize, replicate: F) -> Vec<f64>
where
    F: Fn(usize, &mut Vec<usize>, &mut Vec<f64>) -> f64 + Sync,
{
    let mut out = vec![0.0; count];
    let per = count.div_ceil(threads.min(count).max(1));
    std::thread::scope(|scope| {
        for (c, chunk) in out.chunks_mut(per).enumerate() {
            let replicate = &replicate;
            scope.spawn(move || {
                let (mut idx, mut buf) = (Vec::new(), Vec::new());
                for (i, slot) in chunk.iter_mut().enumerate() {
                    *slot = replicate(c * per + i, &mut idx, &mut buf);
                }
            });
        }
    });
    out
}

/// The percentile interval at `level` of `reps` around `estimate` (numpy's default linear
/// quantile, as rliable's percentile method).
fn percentile(estimate: f64, reps: &[f64], level: f64) -> Result<Interval> {
    let tail = 0.5 * (1.0 - level);
    Ok(Interval {
        estimate,
        lo: quantile(reps, tail)?,
        hi: quantile(reps, 1.0 - tail)?,
    })
}

/// Draws `count` indices below `n` into `idx` (appending).
fn draw(rng: &mut SplitMix64, n: usize, count: usize, idx: &mut Vec<usize>) {
    idx.extend((0..count).map(|_| rng.below(n)));
}

/// `aggregate` of `scores` with its percentile bootstrap interval.
///
/// Each replicate resamples the agents with replacement — one draw for every scenario
/// ([`Resampling::Joint`]) or one per scenario ([`Resampling::PerScenario`]) — and takes the
/// aggregate of the resampled matrix.
///
/// ```
/// use aerotrack_stats::agents::{Aggregate, BootstrapOptions, ScoreMatrix, aggregate_interval};
///
/// let m = ScoreMatrix::from_agents("scores", &[
///     vec![0.11, 0.12, 0.10], vec![0.16, 0.17, 0.15], vec![0.10, 0.11, 0.10],
///     vec![0.13, 0.14, 0.12], vec![0.11, 0.12, 0.11],
/// ])?;
/// let i = aggregate_interval(&m, Aggregate::Iqm, &BootstrapOptions::default())?;
/// assert!(i.lo <= i.estimate && i.estimate <= i.hi);
/// # Ok::<(), aerotrack_stats::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for zero replicates or threads, or a level outside (0, 1).
pub fn aggregate_interval(
    scores: &ScoreMatrix,
    which: Aggregate,
    options: &BootstrapOptions,
) -> Result<Interval> {
    options.check()?;
    let (n, m) = (scores.agents, scores.scenarios);
    let reps = replicates(options.replicates, options.threads, |r, idx, buf| {
        let mut rng = stream(options.seed, r);
        idx.clear();
        match options.resampling {
            Resampling::Joint => {
                draw(&mut rng, n, n, idx);
                of_rows(scores, idx, which, buf)
            }
            Resampling::PerScenario => {
                draw(&mut rng, n, n * m, idx);
                of_columns(scores, idx, which, buf)
            }
        }
    });
    percentile(aggregate(scores, which), &reps, options.level)
}

/// Twice the Mann–Whitney U of `x` over `y` (pairs with x > y count 2, ties 1).
fn doubled_u(x: impl Iterator<Item = f64> + Clone, y: impl Iterator<Item = f64>) -> u64 {
    let mut u = 0;
    for b in y {
        for a in x.clone() {
            u += u64::from(a > b) * 2 + u64::from(a == b);
        }
    }
    u
}

fn check_pair(x: &ScoreMatrix, y: &ScoreMatrix) -> Result<()> {
    if x.scenarios != y.scenarios {
        return Err(Error::LengthMismatch {
            left: "x scenarios".into(),
            right: "y scenarios".into(),
            left_len: x.scenarios,
            right_len: y.scenarios,
        });
    }
    Ok(())
}

/// The mean over scenarios of U / (n·m) with x's rows `xr` and y's rows `yr` of scenario s
/// given by `pick(s)`.
fn improvement_of<'a, P>(x: &ScoreMatrix, y: &ScoreMatrix, pick: P) -> f64
where
    P: Fn(usize) -> (&'a [usize], &'a [usize]),
{
    let per = (0..x.scenarios).map(|s| {
        let (xr, yr) = pick(s);
        let xs = xr.iter().map(|&r| x.cells[r * x.scenarios + s]);
        let ys = yr.iter().map(|&r| y.cells[r * y.scenarios + s]);
        doubled_u(xs, ys) as f64 / (2 * xr.len() * yr.len()) as f64
    });
    fsum(per) / x.scenarios as f64
}

/// The probability that an agent of `x` scores higher than an agent of `y` in a scenario,
/// averaged over scenarios (ties count ½): rliable's `probability_of_improvement`, per
/// scenario `scipy.stats.mannwhitneyu(x, y).statistic / (n·m)`. "Higher" is better: pass
/// negated scores for a statistic where lower is better (an error, a CLE).
///
/// ```
/// use aerotrack_stats::agents::{ScoreMatrix, probability_of_improvement};
///
/// let x = ScoreMatrix::from_agents("x", &[vec![3.0], vec![5.0]])?;
/// let y = ScoreMatrix::from_agents("y", &[vec![1.0], vec![3.0], vec![4.0]])?;
/// // x = 3 beats 1, ties 3; x = 5 beats all three: (1 + ½ + 3) / 6.
/// assert_eq!(probability_of_improvement(&x, &y)?, 0.75);
/// # Ok::<(), aerotrack_stats::Error>(())
/// ```
///
/// # Errors
/// [`Error::LengthMismatch`] when x and y have different numbers of scenarios.
pub fn probability_of_improvement(x: &ScoreMatrix, y: &ScoreMatrix) -> Result<f64> {
    check_pair(x, y)?;
    let xr: Vec<usize> = (0..x.agents).collect();
    let yr: Vec<usize> = (0..y.agents).collect();
    Ok(improvement_of(x, y, |_| (&xr, &yr)))
}

/// [`probability_of_improvement`] with its percentile bootstrap interval: each replicate
/// resamples the agents of x and, independently, those of y (jointly over scenarios, or per
/// scenario, as `options.resampling` says).
///
/// # Errors
/// As [`probability_of_improvement`] and [`aggregate_interval`].
pub fn improvement_interval(
    x: &ScoreMatrix,
    y: &ScoreMatrix,
    options: &BootstrapOptions,
) -> Result<Interval> {
    let estimate = probability_of_improvement(x, y)?;
    options.check()?;
    let (n, k, m) = (x.agents, y.agents, x.scenarios);
    let reps = replicates(options.replicates, options.threads, |r, idx, _| {
        let mut rng = stream(options.seed, r);
        idx.clear();
        match options.resampling {
            Resampling::Joint => {
                draw(&mut rng, n, n, idx);
                draw(&mut rng, k, k, idx);
                let (xr, yr) = idx.split_at(n);
                improvement_of(x, y, |_| (xr, yr))
            }
            Resampling::PerScenario => {
                for _ in 0..m {
                    draw(&mut rng, n, n, idx);
                    draw(&mut rng, k, k, idx);
                }
                let idx = &idx[..];
                improvement_of(x, y, |s| {
                    let at = s * (n + k);
                    (&idx[at..at + n], &idx[at + n..at + n + k])
                })
            }
        }
    });
    percentile(estimate, &reps, options.level)
}

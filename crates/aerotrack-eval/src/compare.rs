//! Comparing controllers on the stability records (§4.2): paired CLE samples, the Wilcoxon
//! signed-rank test and Cliff's delta per scenario, and Scott-Knott ESD ranks of one
//! controller's scenarios (Tables 1 and 2).
//!
//! Pairing: two controllers run the same seeds, so frame t of episode e of a scenario is the
//! same moment of the same vehicle and UAV paths for both. A pair is (episode, frame) with
//! frame ≥ 1 where both controllers see the vehicle; episodes present for only one
//! controller are skipped, and an episode index with different seeds is an error.

use std::collections::BTreeMap;

use aerotrack_stats::{
    CliffOptions, Magnitude, SkOptions, WilcoxonOptions, cliff_delta, sk_esd, wilcoxon,
};
use serde::{Deserialize, Serialize};

use crate::error::{EvalError, Result, stats};
use crate::metrics::{ScenarioSummary, controller_of, mean, scenarios_in, summarize, visible_cles};
use crate::record::{CleUnit, EpisodeRecord};

/// The paired CLE samples of `a` and `b` in `scenario`: one (x, y) per (episode, frame) in
/// which both see the vehicle, in episode then frame order.
///
/// # Errors
/// [`EvalError::Inconsistent`] when an episode index has different seeds in `a` and `b`.
pub fn paired_cle(
    a: &[EpisodeRecord],
    b: &[EpisodeRecord],
    scenario: &str,
    unit: CleUnit,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let other: BTreeMap<u32, &EpisodeRecord> = b
        .iter()
        .filter(|e| e.scenario == scenario)
        .map(|e| (e.episode, e))
        .collect();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for ea in a.iter().filter(|e| e.scenario == scenario) {
        let Some(eb) = other.get(&ea.episode) else {
            continue;
        };
        if ea.seed != eb.seed {
            return Err(EvalError::Inconsistent(format!(
                "episode {} of '{scenario}' has seed {} for '{}' but {} for '{}': not paired",
                ea.episode, ea.seed, ea.controller, eb.seed, eb.controller
            )));
        }
        // Merge-join on the frame number (records are in frame order).
        let mut fb = eb.frames().peekable();
        for sa in ea.frames() {
            while fb.peek().is_some_and(|sb| sb.step < sa.step) {
                fb.next();
            }
            if let Some(sb) = fb.peek().filter(|sb| sb.step == sa.step)
                && let (Some(va), Some(vb)) = (sa.visible_cle(unit), sb.visible_cle(unit))
            {
                x.push(va);
                y.push(vb);
            }
        }
    }
    Ok((x, y))
}

/// The Wilcoxon signed-rank test and Cliff's delta on paired samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedTest {
    /// Number of pairs.
    pub n_pairs: usize,
    /// Mean of x − y.
    pub mean_difference: f64,
    /// Two-sided Wilcoxon signed-rank p-value (scipy defaults: zero_method wilcox, no
    /// correction, method auto); `None` when undefined: no pairs, or more than 13 pairs
    /// that all tie (scipy's p-value is NaN there; with 13 or fewer its permutation test
    /// gives 1).
    pub wilcoxon_p: Option<f64>,
    /// Cliff's δ of x against y (δ > 0: x tends to be larger); `None` when undefined.
    pub cliff_delta: Option<f64>,
    /// Romano magnitude of δ.
    pub magnitude: Option<Magnitude>,
    /// Why a statistic is missing, if one is.
    pub note: Option<String>,
}

/// Tests paired samples `x` (treatment) and `y` (control) of equal length.
pub fn paired_test(x: &[f64], y: &[f64]) -> PairedTest {
    let mut notes = Vec::new();
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let wilcoxon_p = match wilcoxon(x, Some(y), &WilcoxonOptions::default()) {
        // Every difference zero and `auto` chose the normal approximation, whose null
        // variance is then zero: scipy's NaN, which is no p-value.
        Ok(w) if w.pvalue.is_nan() => {
            notes.push("Wilcoxon: p-value undefined (every difference is zero)".to_owned());
            None
        }
        Ok(w) => Some(w.pvalue),
        Err(e) => {
            notes.push(format!("Wilcoxon: {e}"));
            None
        }
    };
    let (cliff, magnitude) = match cliff_delta(x, y, &CliffOptions::default()) {
        Ok(c) => (Some(c.estimate), Some(c.magnitude)),
        Err(e) => {
            notes.push(format!("Cliff's delta: {e}"));
            (None, None)
        }
    };
    let diffs: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    PairedTest {
        n_pairs: n,
        mean_difference: mean(&diffs),
        wilcoxon_p,
        cliff_delta: cliff,
        magnitude,
        note: (!notes.is_empty()).then(|| notes.join("; ")),
    }
}

/// One scenario of a comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComparisonRow {
    /// The scenario.
    pub scenario: String,
    /// The first controller's figures.
    pub a: ScenarioSummary,
    /// The second controller's figures.
    pub b: ScenarioSummary,
    /// Tests on the paired CLE in pixels (the paper's).
    pub px: PairedTest,
    /// Tests on the paired CLE in degrees.
    pub deg: PairedTest,
}

/// Two controllers compared per scenario on their stability records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The first controller (the treatment: δ > 0 means its CLE is larger).
    pub a: String,
    /// The second controller.
    pub b: String,
    /// One row per scenario that both ran, in `a`'s order.
    pub rows: Vec<ComparisonRow>,
}

/// Compares `a` with `b` on every scenario both ran.
///
/// # Errors
/// As [`controller_of`], [`summarize`] and [`paired_cle`].
pub fn compare(a: &[EpisodeRecord], b: &[EpisodeRecord]) -> Result<Comparison> {
    let (name_a, name_b) = (controller_of(a)?, controller_of(b)?);
    let in_b = scenarios_in(b);
    let mut rows = Vec::new();
    for s in scenarios_in(a).into_iter().filter(|s| in_b.contains(s)) {
        let (xp, yp) = paired_cle(a, b, &s, CleUnit::Px)?;
        let (xd, yd) = paired_cle(a, b, &s, CleUnit::Deg)?;
        rows.push(ComparisonRow {
            a: summarize(a, &s)?,
            b: summarize(b, &s)?,
            px: paired_test(&xp, &yp),
            deg: paired_test(&xd, &yd),
            scenario: s,
        });
    }
    Ok(Comparison {
        a: name_a,
        b: name_b,
        rows,
    })
}

/// One scenario's Scott-Knott ESD rank.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RankRow {
    /// The scenario.
    pub scenario: String,
    /// CLE samples.
    pub n: usize,
    /// Mean CLE.
    pub mean: f64,
    /// Median CLE.
    pub median: f64,
    /// Group (1 = highest mean CLE, as the paper's Tables 1 and 2).
    pub rank: usize,
}

/// Scott-Knott ESD ranks of one controller's scenarios by CLE.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RankTable {
    /// The controller.
    pub controller: String,
    /// The CLE's unit.
    pub unit: CleUnit,
    /// One row per scenario, in the order asked for.
    pub rows: Vec<RankRow>,
    /// Number of distinct groups.
    pub groups: usize,
}

impl RankTable {
    /// The groups in rank order with their scenarios, as the paper prints Tables 1 and 2.
    pub fn grouped(&self) -> Vec<(usize, Vec<&str>)> {
        let mut g: BTreeMap<usize, Vec<&str>> = BTreeMap::new();
        for r in &self.rows {
            g.entry(r.rank).or_default().push(&r.scenario);
        }
        g.into_iter().collect()
    }
}

/// Scott-Knott ESD (R `sk_esd`, version "p") on the visible-frame CLE of each scenario in
/// `scenarios` (Table 1: the motions; Table 2: the disturbance modes).
///
/// # Errors
/// [`EvalError::NoRecords`] for a scenario without records; [`EvalError::Stats`] when a
/// scenario has fewer than two CLE samples.
pub fn scott_knott_ranks(
    records: &[EpisodeRecord],
    scenarios: &[&str],
    unit: CleUnit,
) -> Result<RankTable> {
    let controller = controller_of(records)?;
    let mut treatments = Vec::new();
    for s in scenarios {
        if !records.iter().any(|e| e.scenario == *s) {
            return Err(EvalError::NoRecords(format!(
                "no episode of scenario '{s}' for '{controller}'"
            )));
        }
        treatments.push((s.to_string(), visible_cles(records, s, unit)));
    }
    let sk = sk_esd(&treatments, &SkOptions::default()).map_err(|e| {
        stats(
            format!(
                "Scott-Knott ESD of '{controller}' over {} (CLE {})",
                scenarios.join(", "),
                unit.as_str()
            ),
            e,
        )
    })?;
    let rows = treatments
        .iter()
        .map(|(s, _)| RankRow {
            scenario: s.clone(),
            n: sk.sizes[s],
            mean: sk.means[s],
            median: sk.medians[s],
            rank: sk.ranks[s],
        })
        .collect();
    Ok(RankTable {
        controller,
        unit,
        rows,
        groups: sk.groups_in_order.last().copied().unwrap_or(0),
    })
}

/// The paper's Table 1 (ranks of its method's CLE by motion).
pub const PAPER_TABLE1: [(&str, usize); 3] = [("s-curve", 1), ("random", 1), ("rectilinear", 2)];

/// The paper's Table 2 (ranks of its method's CLE by disturbance mode).
pub const PAPER_TABLE2: [(&str, usize); 4] = [
    ("vibration", 1),
    ("speed", 2),
    ("direction", 2),
    ("normal", 3),
];

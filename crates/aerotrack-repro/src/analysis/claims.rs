//! The statistics of a run and the verdict on each of the paper's claims, computed from
//! the numbers by the rules below (the page prints the rules beside the verdicts).

use aerotrack_eval::{
    ClassSummary, CleUnit, Comparison, EpisodeRecord, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET,
    ImageQuality, PAPER_TABLE1, PAPER_TABLE2, PAPER_TABLE3, PaperTable3, RankTable, Robustness,
    ScenarioSummary, compare, image_quality, paired_cle, robustness, scott_knott_ranks,
    summarize_all,
};
use aerotrack_registry::error::{Result, ToolError};
use aerotrack_sim::{DISTURBANCE_SCENARIOS, MOTION_SCENARIOS};

use crate::stages::Runs;

/// Fig. 4: PID's mean CLE over PPO's at which "≈ 2× smaller" counts as met.
pub const FIG4_RATIO: f64 = 1.5;
/// The significance level of the paper's Wilcoxon tests.
pub const ALPHA: f64 = 0.05;
/// Romano's "large" |δ|.
pub const LARGE_DELTA: f64 = 0.474;
/// Image quality: a mean p̄ within this relative distance of the paper's is reproduced.
pub const P_REL_TOL: f64 = 0.2;
/// … and within this one, partly.
pub const P_REL_PARTLY: f64 = 0.5;
/// The paper's "about 40 steps", with half again as slack.
pub const P_STEPS: u32 = 60;
/// Table 3: an Ro within max(this many percentage points, …
pub const RO_ABS_TOL: f64 = 2.5;
/// … this share of the paper's value) is reproduced.
pub const RO_REL_TOL: f64 = 0.25;
/// A Table 3 Ro row is "partly" only when some cell holds and its total is within this
/// many times the cells' band of the paper's total.
pub const RO_PARTLY_FACTOR: f64 = 2.0;
/// Table 3: an outFoV share within this many percentage points of the paper's is reproduced.
pub const COUNT_TOL_PCT: f64 = 10.0;
/// Two Ro totals closer than this (percentage points) are equal (they print the same).
pub const RO_EQUAL: f64 = 0.005;

/// The paper's image-quality numbers.
pub const PAPER_P_START: f64 = 0.123;
/// PID's mean p̄ at the end.
pub const PAPER_P_PID_END: f64 = 0.124;
/// The paper's method reaches ≈ 1 within ≈ 40 steps.
pub const PAPER_P_STEPS: u32 = 40;

/// A verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// The claim holds in our numbers.
    Reproduced,
    /// Part of it holds.
    Partly,
    /// It does not hold.
    NotReproduced,
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Level::Reproduced => "reproduced",
            Level::Partly => "partly",
            Level::NotReproduced => "not reproduced",
        })
    }
}

/// All → reproduced, none → not reproduced, otherwise partly (partly counts as half).
fn overall(levels: &[Level]) -> Level {
    if !levels.is_empty() && levels.iter().all(|l| *l == Level::Reproduced) {
        Level::Reproduced
    } else if levels.iter().any(|l| *l != Level::NotReproduced) {
        Level::Partly
    } else {
        Level::NotReproduced
    }
}

fn count(levels: &[Level], l: Level) -> usize {
    levels.iter().filter(|x| **x == l).count()
}

/// What a claim's verdict rests on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// Judged on our numbers by the rule printed on the page.
    Judged,
    /// Fixed by a calibration target of the world (which one, and how): our numbers meet it
    /// because the world was calibrated to it, so it is not a finding.
    Calibrated(&'static str),
    /// Fixed by how a baseline is built: it cannot come out otherwise.
    Construction(&'static str),
}

/// One claim of the paper with ours beside it.
#[derive(Clone, Debug)]
pub struct Claim {
    /// Where the paper makes it.
    pub source: &'static str,
    /// The claim.
    pub claim: String,
    /// The paper's number.
    pub paper: String,
    /// Ours.
    pub ours: String,
    /// The verdict.
    pub level: Level,
    /// One sentence of why.
    pub why: String,
    /// What the verdict rests on.
    pub basis: Basis,
}

/// One claim's verdict over the seeds, each seed judged on its own: the level a strict
/// majority of the seeds reach, else [`Level::Partly`] (a split); no seed breaks a tie.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeedVerdict {
    /// The verdict.
    pub level: Level,
    /// Seeds reproducing, partly reproducing and not reproducing it.
    pub counts: [usize; 3],
    /// Whether no level has a strict majority.
    pub split: bool,
}

impl SeedVerdict {
    /// The verdict of `levels`, one per seed.
    pub fn of(levels: &[Level]) -> Self {
        let counts = [
            count(levels, Level::Reproduced),
            count(levels, Level::Partly),
            count(levels, Level::NotReproduced),
        ];
        let n = levels.len();
        let majority = [Level::Reproduced, Level::Partly, Level::NotReproduced]
            .into_iter()
            .zip(counts)
            .find(|(_, k)| 2 * k > n)
            .map(|(l, _)| l);
        Self {
            level: majority.unwrap_or(Level::Partly),
            counts,
            split: majority.is_none(),
        }
    }

    /// Every claim's verdict over `per_seed` (each seed's own claims, in the same order).
    pub fn per_claim(per_seed: &[Analysis]) -> Vec<Self> {
        let n = per_seed.first().map_or(0, |a| a.claims.len());
        (0..n)
            .map(|i| {
                let levels: Vec<Level> = per_seed
                    .iter()
                    .filter_map(|a| a.claims.get(i).map(|c| c.level))
                    .collect();
                Self::of(&levels)
            })
            .collect()
    }

    /// How many seeds reach [`SeedVerdict::level`].
    pub fn agreeing(&self) -> usize {
        match self.level {
            Level::Reproduced => self.counts[0],
            Level::Partly if !self.split => self.counts[1],
            Level::Partly => 0,
            Level::NotReproduced => self.counts[2],
        }
    }
}

/// One scenario of the PPO-against-PID comparison (Fig. 4, Wilcoxon, Cliff's δ).
#[derive(Clone, Debug)]
pub struct ScenarioRow {
    /// The scenario.
    pub scenario: String,
    /// Mean CLE px of PPO and PID.
    pub mean_px: (Option<f64>, Option<f64>),
    /// Mean CLE ° of PPO and PID.
    pub mean_deg: (Option<f64>, Option<f64>),
    /// PID's mean CLE over PPO's, px.
    pub ratio_px: Option<f64>,
    /// The same in degrees.
    pub ratio_deg: Option<f64>,
    /// Fig. 4's verdict.
    pub fig4: Level,
    /// Pairs.
    pub pairs: usize,
    /// Wilcoxon p (px).
    pub p: Option<f64>,
    /// Median of the paired differences PPO − PID (px): < 0 when PPO's CLE is lower.
    pub median_diff: Option<f64>,
    /// The Wilcoxon verdict.
    pub wilcoxon: Level,
    /// Cliff's δ of PPO against PID (px): < 0 when PPO's CLE tends to be lower.
    pub delta: Option<f64>,
    /// The δ verdict.
    pub cliff: Level,
    /// Over seeds (an aggregate only): the seeds whose own test has p < [`ALPHA`] with PPO
    /// lower, and the seeds; p-values are not averaged, so an aggregate's `p` is `None`.
    pub p_seeds: Option<(usize, usize)>,
    /// `p` adjusted by Holm's step-down over the family of the seven scenarios' tests (one
    /// seed's); the Wilcoxon verdict reads this one.
    pub p_holm: Option<f64>,
}

/// Holm's adjustment of the rows' Wilcoxon p-values as one family (the rows with a p), and
/// each row's Wilcoxon verdict judged on its adjusted p.
fn holm_adjust(rows: &mut [ScenarioRow]) {
    let ps: Vec<f64> = rows.iter().filter_map(|r| r.p).collect();
    let Ok(h) = aerotrack_stats::multitest::holm(&ps, ALPHA) else {
        return;
    };
    let mut adjusted = h.adjusted.into_iter();
    for r in rows.iter_mut() {
        if r.p.is_some() {
            r.p_holm = adjusted.next();
            r.wilcoxon = wilcoxon_level(r.p_holm, r.median_diff);
        }
    }
}

/// Scott-Knott ESD ranks of one controller: (px, °) for the motions and the modes, or why
/// they could not be computed.
#[derive(Clone, Debug)]
pub struct Ranks {
    /// The controller.
    pub controller: String,
    /// Table 1.
    pub motions: std::result::Result<(RankTable, RankTable), String>,
    /// Table 2.
    pub modes: std::result::Result<(RankTable, RankTable), String>,
}

/// One cell of Table 3 with its verdict.
#[derive(Clone, Debug)]
pub struct Table3Cell {
    /// "PID" or "Ours".
    pub method: &'static str,
    /// inFoV, outFoV or Total.
    pub class: &'static str,
    /// The paper's Ro (%) and runs.
    pub paper: (f64, Option<usize>),
    /// Ours.
    pub ours: (Option<f64>, usize),
    /// The verdict.
    pub level: Level,
}

/// Every statistic of a run, and the claims.
pub struct Analysis {
    /// Controller names (as [`Runs::names`]).
    pub names: Vec<String>,
    /// Stability summaries per controller.
    pub summaries: Vec<Vec<ScenarioSummary>>,
    /// ppo–pid, ppo–ground-truth, pid–ground-truth.
    pub comparisons: Vec<Comparison>,
    /// PPO against PID per scenario.
    pub rows: Vec<ScenarioRow>,
    /// Ranks of ppo, pid and ground truth.
    pub ranks: Vec<Ranks>,
    /// Image quality per controller.
    pub iq: Vec<ImageQuality>,
    /// Robustness per controller.
    pub ro: Vec<Robustness>,
    /// Table 3 cell by cell.
    pub table3: Vec<Table3Cell>,
    /// The claims, in the paper's order.
    pub claims: Vec<Claim>,
}

fn ranks_of(
    records: &[EpisodeRecord],
    scenarios: &[&str],
) -> std::result::Result<(RankTable, RankTable), String> {
    let px = scott_knott_ranks(records, scenarios, CleUnit::Px).map_err(|e| e.to_string())?;
    let deg = scott_knott_ranks(records, scenarios, CleUnit::Deg).map_err(|e| e.to_string())?;
    Ok((px, deg))
}

fn median(v: &[f64]) -> Option<f64> {
    aerotrack_stats::quantile(v, 0.5).ok()
}

/// Groups as the paper prints them: `1: s-curve, random; 2: rectilinear`.
pub fn groups_text(groups: &[(usize, Vec<&str>)]) -> String {
    groups
        .iter()
        .map(|(g, s)| format!("{g}: {}", s.join(", ")))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The paper's ranks as groups.
pub fn paper_groups(table: &[(&'static str, usize)]) -> Vec<(usize, Vec<&'static str>)> {
    let mut g: Vec<(usize, Vec<&str>)> = Vec::new();
    for (s, r) in table {
        match g.iter_mut().find(|(k, _)| k == r) {
            Some((_, v)) => v.push(s),
            None => g.push((*r, vec![s])),
        }
    }
    g.sort_by_key(|(k, _)| *k);
    g
}

fn rank_of(t: &RankTable, s: &str) -> Option<usize> {
    t.rows.iter().find(|r| r.scenario == s).map(|r| r.rank)
}

fn mean_of(t: &RankTable, s: &str) -> Option<f64> {
    t.rows.iter().find(|r| r.scenario == s).map(|r| r.mean)
}

fn same_ranks(t: &RankTable, paper: &[(&str, usize)]) -> bool {
    paper.iter().all(|(s, r)| rank_of(t, s) == Some(*r))
}

/// Table 1: exactly the paper's groups → reproduced; rectilinear with the smallest mean CLE
/// (the paper's reading) but other groups → partly.
pub fn table1_level(t: &RankTable) -> Level {
    if same_ranks(t, &PAPER_TABLE1) {
        return Level::Reproduced;
    }
    let rect = mean_of(t, "rectilinear");
    let others = ["s-curve", "random"].map(|s| mean_of(t, s));
    match (rect, others) {
        (Some(r), [Some(a), Some(b)]) if r < a && r < b => Level::Partly,
        _ => Level::NotReproduced,
    }
}

/// Table 2: exactly the paper's groups → reproduced; vibration alone in group 1 (the
/// greatest impact) or normal alone in the last group → partly.
pub fn table2_level(t: &RankTable) -> Level {
    if same_ranks(t, &PAPER_TABLE2) {
        return Level::Reproduced;
    }
    let groups = t.grouped();
    let alone = |g: Option<&(usize, Vec<&str>)>, s: &str| g.is_some_and(|(_, v)| v == &[s]);
    if alone(groups.first(), "vibration") || (groups.len() > 1 && alone(groups.last(), "normal")) {
        Level::Partly
    } else {
        Level::NotReproduced
    }
}

/// A mean p̄ against the paper's: within [`P_REL_TOL`] reproduced, within
/// [`P_REL_PARTLY`] partly.
pub fn p_level(ours: f64, paper: f64) -> Level {
    let rel = (ours - paper).abs() / paper;
    if rel <= P_REL_TOL {
        Level::Reproduced
    } else if rel <= P_REL_PARTLY {
        Level::Partly
    } else {
        Level::NotReproduced
    }
}

/// PPO's image quality: tail mean ≥ 0.9 and the mean reaching 0.9 by frame [`P_STEPS`] →
/// reproduced; one of the two → partly.
pub fn zoom_level(q: &ImageQuality) -> Level {
    let holds = q.tail_mean >= IMAGE_QUALITY_TARGET;
    let fast = q.step_to_target.is_some_and(|s| s <= P_STEPS);
    match (holds, fast) {
        (true, true) => Level::Reproduced,
        (false, false) => Level::NotReproduced,
        _ => Level::Partly,
    }
}

/// An Ro against the paper's: within max([`RO_ABS_TOL`], [`RO_REL_TOL`] · paper)
/// percentage points → reproduced.
pub fn ro_level(ours: Option<f64>, paper: f64) -> Level {
    match ours {
        Some(v) if (v - paper).abs() <= RO_ABS_TOL.max(RO_REL_TOL * paper) => Level::Reproduced,
        _ => Level::NotReproduced,
    }
}

/// The inFoV/outFoV split against the paper's: the outFoV share within
/// [`COUNT_TOL_PCT`] points → reproduced; outFoV the majority, as in the paper → partly.
pub fn counts_level(ours: &Robustness, paper: &PaperTable3) -> Level {
    let n = ours.total.runs.max(1) as f64;
    let share = 100.0 * ours.out_fov.runs as f64 / n;
    let paper_n = (paper.in_fov_runs + paper.out_fov_runs) as f64;
    let paper_share = 100.0 * paper.out_fov_runs as f64 / paper_n;
    if (share - paper_share).abs() <= COUNT_TOL_PCT {
        Level::Reproduced
    } else if ours.out_fov.runs > ours.in_fov.runs {
        Level::Partly
    } else {
        Level::NotReproduced
    }
}

/// PPO more robust than PID: a lower total Ro (and a lower outFoV Ro when both have
/// outFoV runs) → reproduced; equal totals → partly.
pub fn robust_level(ppo: &Robustness, pid: &Robustness) -> Level {
    let (Some(a), Some(b)) = (ppo.total.ro_pct, pid.total.ro_pct) else {
        return Level::NotReproduced;
    };
    let out_ok = match (ppo.out_fov.ro_pct, pid.out_fov.ro_pct) {
        (Some(x), Some(y)) => x < y,
        _ => true,
    };
    if (a - b).abs() < RO_EQUAL {
        Level::Partly
    } else if a < b && out_ok {
        Level::Reproduced
    } else if a < b {
        Level::Partly
    } else {
        Level::NotReproduced
    }
}

fn fig4_level(ratio: Option<f64>) -> Level {
    match ratio {
        Some(r) if r >= FIG4_RATIO => Level::Reproduced,
        Some(r) if r > 1.0 => Level::Partly,
        _ => Level::NotReproduced,
    }
}

fn wilcoxon_level(p: Option<f64>, median_diff: Option<f64>) -> Level {
    match (p, median_diff) {
        (Some(p), Some(d)) if p < ALPHA && d < 0.0 => Level::Reproduced,
        _ => Level::NotReproduced,
    }
}

fn cliff_level(delta: Option<f64>) -> Level {
    match delta {
        Some(d) if d <= -LARGE_DELTA => Level::Reproduced,
        Some(d) if d < 0.0 => Level::Partly,
        _ => Level::NotReproduced,
    }
}

pub(crate) fn range(values: impl Iterator<Item = Option<f64>>) -> Option<(f64, f64)> {
    let v: Vec<f64> = values.flatten().collect();
    if v.is_empty() {
        return None;
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some((lo, hi))
}

pub(crate) fn range_text(r: Option<(f64, f64)>, digits: usize) -> String {
    match r {
        None => "—".into(),
        Some((lo, hi)) if format!("{lo:.digits$}") == format!("{hi:.digits$}") => {
            format!("{lo:.digits$}")
        }
        Some((lo, hi)) => format!("{lo:.digits$}–{hi:.digits$}"),
    }
}

/// A percentage with its runs: `12.34 % (6)`, or `— (0)`.
pub fn ro_text(ro: Option<f64>, runs: usize) -> String {
    ro.map_or_else(|| format!("— ({runs})"), |v| format!("{v:.2} % ({runs})"))
}

fn class_of<'a>(r: &'a Robustness, class: &str) -> &'a ClassSummary {
    match class {
        "inFoV" => &r.in_fov,
        "outFoV" => &r.out_fov,
        _ => &r.total,
    }
}

impl Analysis {
    /// Every statistic and verdict of `runs` (whose first three controllers are ppo, pid
    /// and ground-truth).
    pub fn new(runs: &Runs) -> Result<Self> {
        if runs.names.len() < 3 || runs.names[..3] != ["ppo", "pid", "ground-truth"] {
            return Err(ToolError::Inconsistent(format!(
                "expected the controllers ppo, pid, ground-truth first, got {:?}",
                runs.names
            )));
        }
        let st = &runs.stability;
        let summaries = st
            .iter()
            .map(|r| summarize_all(r))
            .collect::<aerotrack_eval::Result<Vec<_>>>()?;
        let comparisons = vec![
            compare(&st[0], &st[1])?,
            compare(&st[0], &st[2])?,
            compare(&st[1], &st[2])?,
        ];
        let mut rows = Vec::new();
        for r in &comparisons[0].rows {
            let (x, y) = paired_cle(&st[0], &st[1], &r.scenario, CleUnit::Px)?;
            let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
            let mean = |s: &ScenarioSummary, u: CleUnit| match u {
                CleUnit::Px => s.cle_px.map(|c| c.mean),
                CleUnit::Deg => s.cle_deg.map(|c| c.mean),
            };
            let ratio = |u| match (mean(&r.b, u), mean(&r.a, u)) {
                (Some(pid), Some(ppo)) if ppo > 0.0 => Some(pid / ppo),
                _ => None,
            };
            let median_diff = median(&d);
            rows.push(ScenarioRow {
                scenario: r.scenario.clone(),
                mean_px: (mean(&r.a, CleUnit::Px), mean(&r.b, CleUnit::Px)),
                mean_deg: (mean(&r.a, CleUnit::Deg), mean(&r.b, CleUnit::Deg)),
                ratio_px: ratio(CleUnit::Px),
                ratio_deg: ratio(CleUnit::Deg),
                fig4: fig4_level(ratio(CleUnit::Px)),
                pairs: r.px.n_pairs,
                p: r.px.wilcoxon_p,
                median_diff,
                wilcoxon: wilcoxon_level(r.px.wilcoxon_p, median_diff),
                delta: r.px.cliff_delta,
                cliff: cliff_level(r.px.cliff_delta),
                p_seeds: None,
                p_holm: None,
            });
        }
        holm_adjust(&mut rows);
        let ranks = (0..3)
            .map(|i| Ranks {
                controller: runs.names[i].clone(),
                motions: ranks_of(&st[i], &MOTION_SCENARIOS),
                modes: ranks_of(&st[i], &DISTURBANCE_SCENARIOS),
            })
            .collect();
        let iq = st
            .iter()
            .map(|r| image_quality(r, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET))
            .collect::<aerotrack_eval::Result<Vec<_>>>()?;
        let ro = runs
            .robustness
            .iter()
            .map(|r| robustness(r, runs.config.return_frame()))
            .collect::<aerotrack_eval::Result<Vec<_>>>()?;
        let mut table3 = Vec::new();
        for (paper, ours) in PAPER_TABLE3.iter().zip([&ro[1], &ro[0]]) {
            for (class, pct, n) in [
                ("inFoV", paper.in_fov_pct, Some(paper.in_fov_runs)),
                ("outFoV", paper.out_fov_pct, Some(paper.out_fov_runs)),
                ("Total", paper.total_pct, None),
            ] {
                let c = class_of(ours, class);
                table3.push(Table3Cell {
                    method: paper.method,
                    class,
                    paper: (pct, n),
                    ours: (c.ro_pct, c.runs),
                    level: ro_level(c.ro_pct, pct),
                });
            }
        }
        let mut a = Self {
            names: runs.names.clone(),
            summaries,
            comparisons,
            rows,
            ranks,
            iq,
            ro,
            table3,
            claims: Vec::new(),
        };
        a.claims = a.make_claims();
        Ok(a)
    }

    /// The analysis over seeds: `per_seed[0]`'s structure with every figure of `rows`, the
    /// image quality, the robustness classes and Table 3 replaced by the interquartile mean
    /// of the seeds' values (the baselines' values are the same in every seed, so they are
    /// unchanged), the PPO ranks by the grouping most seeds give, and the claims judged
    /// again on these numbers by the same rules. The per-episode tables (`summaries`,
    /// `comparisons`) and the runs behind the figures stay the first seed's, and so do the
    /// controllers only the first seed has (its `ppo-final`).
    ///
    /// # Errors
    /// No seeds, or seeds whose analyses do not line up (other scenarios, or controllers
    /// that differ where the seeds share them).
    pub fn aggregate(per_seed: &[Analysis]) -> Result<Analysis> {
        let Some(first) = per_seed.first() else {
            return Err(ToolError::Inconsistent("no seeds to aggregate".into()));
        };
        // The controllers every seed has (the first seed may add its final checkpoint).
        let common = per_seed.iter().map(|a| a.names.len()).min().unwrap_or(0);
        if !lined_up(per_seed, first, common) {
            return Err(ToolError::Inconsistent(
                "the seeds' analyses do not line up".into(),
            ));
        }
        let seeds = Seeds(per_seed);
        let mut a = Analysis {
            names: first.names.clone(),
            summaries: first.summaries.clone(),
            comparisons: first.comparisons.clone(),
            rows: first.rows.clone(),
            ranks: first.ranks.clone(),
            iq: first.iq.clone(),
            ro: first.ro.clone(),
            table3: first.table3.clone(),
            claims: Vec::new(),
        };
        seeds.rows(&mut a.rows);
        seeds.image_quality(&mut a.iq, common);
        seeds.robustness(&mut a.ro, common);
        seeds.table3(&mut a.table3);
        a.ranks[0] = per_seed[seeds.modal_ranks()].ranks[0].clone();
        a.claims = a.make_claims();
        Ok(a)
    }

    /// Controller `name`'s mean CLE in degrees in each stability scenario (on the frames where
    /// it sees the vehicle), in the order of [`Analysis::rows`]; empty for an unknown name.
    pub fn cle_deg_means(&self, name: &str) -> Vec<Option<f64>> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| {
                self.summaries[i]
                    .iter()
                    .map(|s| s.cle_deg.map(|c| c.mean))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// For each claim of `self`, how many of `per_seed` reach the same verdict on their own.
    pub fn seeds_agreeing(&self, per_seed: &[Analysis]) -> Vec<usize> {
        self.claims
            .iter()
            .enumerate()
            .map(|(i, c)| {
                per_seed
                    .iter()
                    .filter(|a| a.claims.get(i).is_some_and(|x| x.level == c.level))
                    .count()
            })
            .collect()
    }

    /// Every claim of the page, in the paper's order.
    fn make_claims(&self) -> Vec<Claim> {
        let mut claims = vec![self.fig4_claim(), self.wilcoxon_claim(), self.cliff_claim()];
        claims.extend(self.rank_claims());
        claims.push(self.start_quality_claim());
        claims.push(self.zoom_claim());
        claims.push(self.pid_quality_claim());
        claims.extend(self.counts_claims());
        claims.extend(["PID", "Ours"].map(|method| self.ro_claim(method)));
        claims.push(self.robust_claim());
        claims
    }

    /// Fig. 4: PPO's CLE about 2× smaller than PID's in every scenario.
    fn fig4_claim(&self) -> Claim {
        let n = self.rows.len();
        let levels: Vec<Level> = self.rows.iter().map(|r| r.fig4).collect();
        let px = range(self.rows.iter().map(|r| r.ratio_px));
        let deg = range(self.rows.iter().map(|r| r.ratio_deg));
        Claim {
            source: "Fig. 4",
            claim: "PPO's CLE is about 2× smaller than PID's in every scenario".into(),
            paper: "≈ 2× in all 7".into(),
            ours: format!(
                "PID/PPO mean CLE {}× (px), {}× (°)",
                range_text(px, 2),
                range_text(deg, 2)
            ),
            level: overall(&levels),
            why: format!(
                "The ratio of mean pixel CLEs is ≥ {FIG4_RATIO} in {} of {n} scenarios and > 1 (PPO lower) in {}.",
                count(&levels, Level::Reproduced),
                self.rows
                    .iter()
                    .filter(|r| r.ratio_px.is_some_and(|v| v > 1.0))
                    .count()
            ),
            basis: Basis::Judged,
        }
    }

    /// §4.2's Wilcoxon tests: the difference significant in each scenario, PPO lower.
    fn wilcoxon_claim(&self) -> Claim {
        let n = self.rows.len();
        let levels: Vec<Level> = self.rows.iter().map(|r| r.wilcoxon).collect();
        let lower = count(&levels, Level::Reproduced);
        let (ours, why) = if self.rows.iter().any(|r| r.p_seeds.is_some()) {
            let per: Vec<String> = self
                .rows
                .iter()
                .map(|r| r.p_seeds.map_or("—".into(), |(k, m)| format!("{k}/{m}")))
                .collect();
            (
                format!(
                    "seeds with p < {ALPHA} and PPO lower, per scenario: {}",
                    per.join(", ")
                ),
                format!(
                    "In {lower} of {n} scenarios most seeds' own tests give a Holm-adjusted p < \
                     {ALPHA} (each seed's seven tests one family) with PPO's median paired \
                     difference below 0; each seed is tested on its own episodes and p-values \
                     are not averaged."
                ),
            )
        } else {
            let significant = self
                .rows
                .iter()
                .filter(|r| r.p_holm.is_some_and(|p| p < ALPHA))
                .count();
            (
                format!(
                    "Holm-adjusted p < {ALPHA} in {significant} of {n}; PPO lower in {lower} of \
                     those"
                ),
                format!(
                    "{lower} of {n} scenarios have a Holm-adjusted p < {ALPHA} (the seven \
                     scenarios' tests one family) with PPO's median paired difference below 0; \
                     {} have it with PPO's CLE higher.",
                    significant.saturating_sub(lower)
                ),
            )
        };
        Claim {
            source: "§4.2, Wilcoxon",
            claim: "the difference is significant in each scenario, PPO lower".into(),
            paper: format!("p < {ALPHA} in all 7"),
            ours,
            level: overall(&levels),
            why,
            basis: Basis::Judged,
        }
    }

    /// §4.2's Cliff's δ: the effect large in each scenario, PPO lower.
    fn cliff_claim(&self) -> Claim {
        let n = self.rows.len();
        let levels: Vec<Level> = self.rows.iter().map(|r| r.cliff).collect();
        let d = range(self.rows.iter().map(|r| r.delta));
        Claim {
            source: "§4.2, Cliff's δ",
            claim: "the effect is large in each scenario, PPO lower".into(),
            paper: format!("|δ| > {LARGE_DELTA} in all 7"),
            ours: match d {
                Some((lo, hi)) => format!("δ(PPO, PID) from {lo:+.3} to {hi:+.3}"),
                None => "no pairs".into(),
            },
            level: overall(&levels),
            why: format!(
                "δ ≤ −{LARGE_DELTA} (large, PPO lower) in {} of {n} scenarios, PPO lower but not large in {}, PPO not lower in {}.",
                count(&levels, Level::Reproduced),
                count(&levels, Level::Partly),
                count(&levels, Level::NotReproduced)
            ),
            basis: Basis::Judged,
        }
    }

    /// Tables 1 and 2: the Scott-Knott ESD ranks of PPO's CLE over the motions and the modes.
    fn rank_claims(&self) -> [Claim; 2] {
        let ppo = &self.ranks[0];
        [
            rank_claim(
                "Table 1",
                &ppo.motions,
                &PAPER_TABLE1[..],
                table1_level,
                "rectilinear motion is tracked more stably than S-curve and random",
            ),
            rank_claim(
                "Table 2",
                &ppo.modes,
                &PAPER_TABLE2[..],
                table2_level,
                "vibration has the greatest impact, then speed and direction, then normal",
            ),
        ]
    }

    /// §4.2's image quality at the start: the mean p̄ about 0.123 for both.
    fn start_quality_claim(&self) -> Claim {
        let (q_ppo, q_pid) = (&self.iq[0], &self.iq[1]);
        let start = [
            p_level(q_ppo.at_start, PAPER_P_START),
            p_level(q_pid.at_start, PAPER_P_START),
        ];
        Claim {
            source: "§4.2, image quality",
            claim: "at the start (50×) the mean p̄ is about 0.123 for both".into(),
            paper: format!("≈ {PAPER_P_START}"),
            ours: format!("PPO {:.4}, PID {:.4}", q_ppo.at_start, q_pid.at_start),
            level: overall(&start),
            why: format!(
                "Within {:.0} % of {PAPER_P_START} counts as reproduced; ours is {:+.1} % off.",
                100.0 * P_REL_TOL,
                100.0 * (q_ppo.at_start - PAPER_P_START) / PAPER_P_START
            ),
            basis: Basis::Calibrated(
                "calibration target C1 sets the recognition at the 50× start to the paper's 0.123",
            ),
        }
    }

    /// §4.2's image quality of PPO: p̄ close to 1 within about 40 steps, held to the end.
    fn zoom_claim(&self) -> Claim {
        let q_ppo = &self.iq[0];
        let level = zoom_level(q_ppo);
        Claim {
            source: "§4.2, image quality",
            claim: "PPO zooms in: p̄ close to 1 within about 40 steps, held to the end".into(),
            paper: format!("≈ 1 after ≈ {PAPER_P_STEPS} steps"),
            ours: format!(
                "≥ {IMAGE_QUALITY_TARGET} from frame {}, {:.4} over the last {} frames",
                q_ppo
                    .step_to_target
                    .map_or("never".into(), |s| s.to_string()),
                q_ppo.tail_mean,
                q_ppo.tail_steps
            ),
            level,
            why: format!(
                "The mean p̄ {} {IMAGE_QUALITY_TARGET} by frame {P_STEPS} and {} at least {IMAGE_QUALITY_TARGET} over the last {} frames.",
                if q_ppo.step_to_target.is_some_and(|s| s <= P_STEPS) {
                    "reaches"
                } else {
                    "does not reach"
                },
                if q_ppo.tail_mean >= IMAGE_QUALITY_TARGET {
                    "stays"
                } else {
                    "does not stay"
                },
                q_ppo.tail_steps
            ),
            basis: Basis::Judged,
        }
    }

    /// §4.2's image quality of PID: it hardly improves p̄ and ends at about 0.124.
    fn pid_quality_claim(&self) -> Claim {
        let q_pid = &self.iq[1];
        Claim {
            source: "§4.2, image quality",
            claim: "PID hardly improves p̄ and ends at about 0.124".into(),
            paper: format!("≈ {PAPER_P_PID_END}"),
            ours: format!(
                "{:.4} over the last {} frames",
                q_pid.tail_mean, q_pid.tail_steps
            ),
            level: p_level(q_pid.tail_mean, PAPER_P_PID_END),
            why: format!(
                "Ours is {:+.1} % off the paper's (within {:.0} % counts as reproduced); PID's p̄ changes by {:+.4} from the start.",
                100.0 * (q_pid.tail_mean - PAPER_P_PID_END) / PAPER_P_PID_END,
                100.0 * P_REL_TOL,
                q_pid.tail_mean - q_pid.at_start
            ),
            basis: Basis::Construction(
                "the paper's PID never zooms, so its p̄ stays at the start's, which C1 sets",
            ),
        }
    }

    /// Table 3's counts, PID's then PPO's: the vehicle mostly out of view when the signal
    /// returns.
    fn counts_claims(&self) -> [Claim; 2] {
        let (r_ppo, r_pid) = (&self.ro[0], &self.ro[1]);
        [
            counts_claim(&PAPER_TABLE3[0], r_pid, "PID"),
            counts_claim(&PAPER_TABLE3[1], r_ppo, "PPO"),
        ]
    }

    /// Table 3's Ro of `method` ("PID" or "Ours") per class and in total.
    fn ro_claim(&self, method: &str) -> Claim {
        let cells: Vec<&Table3Cell> = self.table3.iter().filter(|c| c.method == method).collect();
        let levels: Vec<Level> = cells.iter().map(|c| c.level).collect();
        let fmt = |c: &Table3Cell, paper: bool| {
            if paper {
                format!("{:.2} %", c.paper.0)
            } else {
                c.ours.0.map_or("—".into(), |v| format!("{v:.2} %"))
            }
        };
        let join = |paper: bool| {
            cells
                .iter()
                .map(|c| format!("{} {}", c.class, fmt(c, paper)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let who = if method == "Ours" { "PPO" } else { "PID" };
        let held: Vec<&str> = cells
            .iter()
            .filter(|c| c.level == Level::Reproduced)
            .map(|c| c.class)
            .collect();
        let total = cells.iter().find(|c| c.class == "Total");
        let total_near = total.is_some_and(|c| {
            c.ours.0.is_some_and(|v| {
                (v - c.paper.0).abs() <= RO_PARTLY_FACTOR * RO_ABS_TOL.max(RO_REL_TOL * c.paper.0)
            })
        });
        let level = if held.len() == cells.len() && !cells.is_empty() {
            Level::Reproduced
        } else if !held.is_empty() && total_near {
            Level::Partly
        } else {
            Level::NotReproduced
        };
        Claim {
            source: "Table 3, Ro",
            claim: format!("{who}'s Ro per class and in total"),
            paper: join(true),
            ours: join(false),
            level,
            why: format!(
                "{} of {} cells within max({RO_ABS_TOL} points, {:.0} %) of the paper's ({}); \
                 the total is {} {RO_PARTLY_FACTOR}× that band, which a partial match needs{}.",
                held.len(),
                levels.len(),
                100.0 * RO_REL_TOL,
                if held.is_empty() {
                    "none".to_string()
                } else {
                    held.join(", ")
                },
                if total_near { "within" } else { "outside" },
                if cells.iter().any(|c| c.ours.1 == 0) {
                    "; a class without runs has no Ro"
                } else {
                    ""
                }
            ),
            basis: Basis::Judged,
        }
    }

    /// Table 3 and Fig. 5: PPO more robust than PID, especially outFoV.
    fn robust_claim(&self) -> Claim {
        let (r_ppo, r_pid) = (&self.ro[0], &self.ro[1]);
        Claim {
            source: "Table 3, Fig. 5",
            claim: "PPO is more robust than PID, especially outFoV".into(),
            paper: format!(
                "{:.2} % against {:.2} %",
                PAPER_TABLE3[1].total_pct, PAPER_TABLE3[0].total_pct
            ),
            ours: format!(
                "{} against {}",
                r_ppo
                    .total
                    .ro_pct
                    .map_or("—".into(), |v| format!("{v:.2} %")),
                r_pid
                    .total
                    .ro_pct
                    .map_or("—".into(), |v| format!("{v:.2} %"))
            ),
            level: robust_level(r_ppo, r_pid),
            why: match (r_ppo.total.ro_pct, r_pid.total.ro_pct) {
                (Some(a), Some(b)) if (a - b).abs() < RO_EQUAL => {
                    "The totals are equal, so PPO is as robust as PID but not more.".to_string()
                }
                (Some(a), Some(b)) if a < b => format!(
                    "PPO's total Ro is {:.2} points lower; outFoV: {} against {}.",
                    b - a,
                    ro_text(r_ppo.out_fov.ro_pct, r_ppo.out_fov.runs),
                    ro_text(r_pid.out_fov.ro_pct, r_pid.out_fov.runs)
                ),
                (Some(a), Some(b)) => {
                    format!("PPO's total Ro is {:.2} points higher than PID's.", a - b)
                }
                _ => "No robustness runs.".to_string(),
            },
            basis: Basis::Judged,
        }
    }
}

/// Table 1 or 2 (`source`): the Scott-Knott ESD ranks of PPO's CLE (`result`) against the
/// paper's (`paper`), judged by `level_of`; `reading` is the paper's reading of them.
fn rank_claim(
    source: &'static str,
    result: &std::result::Result<(RankTable, RankTable), String>,
    paper: &[(&'static str, usize)],
    level_of: fn(&RankTable) -> Level,
    reading: &str,
) -> Claim {
    let paper_text = groups_text(&paper_groups(paper));
    match result {
        Ok((px, deg)) => {
            let level = level_of(px);
            let means: Vec<String> = px
                .rows
                .iter()
                .map(|r| format!("{} {:.2}", r.scenario, r.mean))
                .collect();
            Claim {
                source,
                claim: format!("Scott-Knott ESD ranks of PPO's CLE: {reading}"),
                paper: paper_text,
                ours: format!(
                    "{} (px); {} (°)",
                    groups_text(&px.grouped()),
                    groups_text(&deg.grouped())
                ),
                level,
                why: format!(
                    "{} group{} in pixels; mean CLE px: {}.",
                    px.groups,
                    if px.groups == 1 { "" } else { "s" },
                    means.join(", ")
                ),
                basis: Basis::Judged,
            }
        }
        Err(e) => Claim {
            source,
            claim: format!("Scott-Knott ESD ranks of PPO's CLE: {reading}"),
            paper: paper_text,
            ours: "not ranked".into(),
            level: Level::NotReproduced,
            why: format!("Scott-Knott ESD failed: {e}."),
            basis: Basis::Judged,
        },
    }
}

/// Table 3's counts of `who` (`ours`) against the paper's row: the vehicle mostly out of
/// view when the signal returns.
fn counts_claim(paper: &PaperTable3, ours: &Robustness, who: &str) -> Claim {
    Claim {
        source: "Table 3, counts",
        claim: format!("{who}: the vehicle is mostly out of view when the signal returns"),
        paper: format!(
            "{} inFoV / {} outFoV",
            paper.in_fov_runs, paper.out_fov_runs
        ),
        ours: format!("{} inFoV / {} outFoV", ours.in_fov.runs, ours.out_fov.runs),
        level: counts_level(ours, paper),
        why: format!(
            "{:.0} % of our runs are outFoV at frame {}, the paper's {:.0} %.",
            100.0 * ours.out_fov.runs as f64 / ours.total.runs.max(1) as f64,
            ours.return_frame,
            100.0 * paper.out_fov_runs as f64 / (paper.in_fov_runs + paper.out_fov_runs) as f64
        ),
        basis: Basis::Judged,
    }
}

/// Whether the seeds' analyses line up with `first`'s: the same first `common` controllers,
/// and as many rows, Table 3 cells and claims.
fn lined_up(per_seed: &[Analysis], first: &Analysis, common: usize) -> bool {
    per_seed.iter().all(|a| {
        a.names[..common] == first.names[..common]
            && a.iq.len() == a.names.len()
            && a.ro.len() == a.names.len()
            && a.rows.len() == first.rows.len()
            && a.table3.len() == first.table3.len()
            && a.claims.len() == first.claims.len()
    })
}

/// Robustness class `class` (0 inFoV, 1 outFoV, else total) of controller `i` of `x`.
fn class_at(x: &Analysis, i: usize, class: usize) -> &ClassSummary {
    match class {
        0 => &x.ro[i].in_fov,
        1 => &x.ro[i].out_fov,
        _ => &x.ro[i].total,
    }
}

/// The seeds' analyses, whose values [`Analysis::aggregate`] combines.
struct Seeds<'a>(&'a [Analysis]);

impl Seeds<'_> {
    /// The interquartile mean of `f` over the seeds that have it; missing when most lack it.
    fn of(&self, f: &dyn Fn(&Analysis) -> Option<f64>) -> Option<f64> {
        let v: Vec<f64> = self.0.iter().filter_map(f).collect();
        // A value that most seeds lack stays missing.
        (2 * v.len() > self.0.len())
            .then(|| aerotrack_stats::iqm(&v).ok())
            .flatten()
    }

    /// The interquartile mean of the count `f` over the seeds, rounded (0 when missing).
    fn count(&self, f: &dyn Fn(&Analysis) -> usize) -> usize {
        self.of(&|a| Some(f(a) as f64))
            .map_or(0, |v| v.round() as usize)
    }

    /// Every figure of the PPO-against-PID rows over the seeds, judged again.
    fn rows(&self, rows: &mut [ScenarioRow]) {
        for (k, r) in rows.iter_mut().enumerate() {
            r.mean_px = (
                self.of(&|x| x.rows[k].mean_px.0),
                self.of(&|x| x.rows[k].mean_px.1),
            );
            r.mean_deg = (
                self.of(&|x| x.rows[k].mean_deg.0),
                self.of(&|x| x.rows[k].mean_deg.1),
            );
            r.ratio_px = self.of(&|x| x.rows[k].ratio_px);
            r.ratio_deg = self.of(&|x| x.rows[k].ratio_deg);
            r.fig4 = fig4_level(r.ratio_px);
            r.pairs = self.count(&|x| x.rows[k].pairs);
            // each seed's test judged on its own: no averaged p-values
            r.p = None;
            r.p_holm = None;
            r.median_diff = self.of(&|x| x.rows[k].median_diff);
            let levels: Vec<Level> = self.0.iter().map(|x| x.rows[k].wilcoxon).collect();
            r.wilcoxon = SeedVerdict::of(&levels).level;
            r.p_seeds = Some((count(&levels, Level::Reproduced), levels.len()));
            r.delta = self.of(&|x| x.rows[k].delta);
            r.cliff = cliff_level(r.delta);
        }
    }

    /// The image quality of the first `common` controllers over the seeds.
    fn image_quality(&self, iq: &mut [ImageQuality], common: usize) {
        for (i, q) in iq.iter_mut().enumerate().take(common) {
            q.at_start = self.of(&|x| Some(x.iq[i].at_start)).unwrap_or(f64::NAN);
            q.tail_mean = self.of(&|x| Some(x.iq[i].tail_mean)).unwrap_or(f64::NAN);
            for (t, v) in q.curve.iter_mut().enumerate() {
                *v = self
                    .of(&|x| x.iq[i].curve.get(t).copied())
                    .unwrap_or(f64::NAN);
            }
            // Never reaching the target counts as one frame past the last.
            let never = q.curve.len() as f64;
            q.step_to_target = self
                .of(&|x| Some(x.iq[i].step_to_target.map_or(never, f64::from)))
                .filter(|s| *s < never)
                .map(|s| s.round() as u32);
        }
    }

    /// The robustness classes of the first `common` controllers over the seeds.
    fn robustness(&self, ro: &mut [Robustness], common: usize) {
        for (i, r) in ro.iter_mut().enumerate().take(common) {
            for (class, c) in [(0, &mut r.in_fov), (1, &mut r.out_fov), (2, &mut r.total)] {
                c.runs = self.count(&|x| class_at(x, i, class).runs);
                c.ro_pct = self.of(&|x| class_at(x, i, class).ro_pct);
                c.miss_pct = self.of(&|x| class_at(x, i, class).miss_pct);
                c.no_signal_pct = self.of(&|x| class_at(x, i, class).no_signal_pct);
            }
        }
    }

    /// Table 3's cells over the seeds, judged again.
    fn table3(&self, table3: &mut [Table3Cell]) {
        for (k, c) in table3.iter_mut().enumerate() {
            c.ours = (
                self.of(&|x| x.table3[k].ours.0),
                self.count(&|x| x.table3[k].ours.1),
            );
            c.level = ro_level(c.ours.0, c.paper.0);
        }
    }

    /// PPO's ranks: the first seed whose pixel groupings (motions and modes) most seeds
    /// share.
    fn modal_ranks(&self) -> usize {
        let key = |x: &Analysis| {
            let g = |r: &std::result::Result<(RankTable, RankTable), String>| match r {
                Ok((px, _)) => groups_text(&px.grouped()),
                Err(e) => e.clone(),
            };
            (g(&x.ranks[0].motions), g(&x.ranks[0].modes))
        };
        let keys: Vec<_> = self.0.iter().map(key).collect();
        (0..keys.len())
            .max_by_key(|&i| {
                (
                    keys.iter().filter(|k| **k == keys[i]).count(),
                    std::cmp::Reverse(i),
                )
            })
            .unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aerotrack_eval::{FovClass, RankRow, RobustnessRun};

    fn table(rows: &[(&str, f64, usize)]) -> RankTable {
        RankTable {
            controller: "ppo".into(),
            unit: CleUnit::Px,
            rows: rows
                .iter()
                .map(|(s, m, r)| RankRow {
                    scenario: s.to_string(),
                    n: 10,
                    mean: *m,
                    median: *m,
                    rank: *r,
                })
                .collect(),
            groups: rows.iter().map(|r| r.2).max().unwrap_or(0),
        }
    }

    #[test]
    fn table_verdicts() {
        let paper = table(&[
            ("rectilinear", 1.0, 2),
            ("s-curve", 2.0, 1),
            ("random", 2.1, 1),
        ]);
        assert_eq!(table1_level(&paper), Level::Reproduced);
        let one = table(&[
            ("rectilinear", 1.0, 1),
            ("s-curve", 1.1, 1),
            ("random", 1.2, 1),
        ]);
        assert_eq!(table1_level(&one), Level::Partly);
        let wrong = table(&[
            ("rectilinear", 3.0, 1),
            ("s-curve", 1.1, 2),
            ("random", 1.2, 2),
        ]);
        assert_eq!(table1_level(&wrong), Level::NotReproduced);
        let t2 = table(&[
            ("normal", 1.0, 3),
            ("speed", 2.0, 2),
            ("direction", 2.1, 2),
            ("vibration", 4.0, 1),
        ]);
        assert_eq!(table2_level(&t2), Level::Reproduced);
        let vib = table(&[
            ("normal", 1.0, 2),
            ("speed", 1.1, 2),
            ("direction", 1.2, 2),
            ("vibration", 4.0, 1),
        ]);
        assert_eq!(table2_level(&vib), Level::Partly);
        let flat = table(&[
            ("normal", 1.0, 1),
            ("speed", 1.1, 1),
            ("direction", 1.2, 1),
            ("vibration", 1.3, 1),
        ]);
        assert_eq!(table2_level(&flat), Level::NotReproduced);
    }

    #[test]
    fn scenario_verdicts() {
        assert_eq!(fig4_level(Some(2.0)), Level::Reproduced);
        assert_eq!(fig4_level(Some(1.2)), Level::Partly);
        assert_eq!(fig4_level(Some(0.5)), Level::NotReproduced);
        assert_eq!(fig4_level(None), Level::NotReproduced);
        assert_eq!(wilcoxon_level(Some(0.01), Some(-1.0)), Level::Reproduced);
        assert_eq!(wilcoxon_level(Some(0.01), Some(1.0)), Level::NotReproduced);
        assert_eq!(wilcoxon_level(Some(0.2), Some(-1.0)), Level::NotReproduced);
        assert_eq!(cliff_level(Some(-0.6)), Level::Reproduced);
        assert_eq!(cliff_level(Some(-0.2)), Level::Partly);
        assert_eq!(cliff_level(Some(0.9)), Level::NotReproduced);
        assert_eq!(overall(&[Level::Reproduced; 3]), Level::Reproduced);
        assert_eq!(
            overall(&[Level::Reproduced, Level::NotReproduced]),
            Level::Partly
        );
        assert_eq!(overall(&[Level::NotReproduced; 2]), Level::NotReproduced);
    }

    #[test]
    fn number_verdicts() {
        assert_eq!(p_level(0.12, 0.123), Level::Reproduced);
        assert_eq!(p_level(0.17, 0.123), Level::Partly);
        assert_eq!(p_level(0.9, 0.123), Level::NotReproduced);
        assert_eq!(ro_level(Some(3.0), 2.51), Level::Reproduced);
        assert_eq!(ro_level(Some(14.0), 2.51), Level::NotReproduced);
        assert_eq!(ro_level(Some(70.0), 78.5), Level::Reproduced);
        assert_eq!(ro_level(None, 2.84), Level::NotReproduced);
    }

    fn robustness_of(ro: &[(bool, f64)]) -> Robustness {
        let runs: Vec<RobustnessRun> = ro
            .iter()
            .enumerate()
            .map(|(i, (out, pct))| RobustnessRun {
                episode: i as u32,
                seed: i as u64,
                class: if *out {
                    FovClass::OutFov
                } else {
                    FovClass::InFov
                },
                frames_after: 280,
                ro_pct: *pct,
                miss_pct: 0.0,
                no_signal_pct: *pct,
            })
            .collect();
        let of = |c: Option<FovClass>| {
            let v: Vec<f64> = runs
                .iter()
                .filter(|r| c.is_none_or(|c| r.class == c))
                .map(|r| r.ro_pct)
                .collect();
            let m = (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
            ClassSummary {
                runs: v.len(),
                ro_pct: m,
                miss_pct: m.map(|_| 0.0),
                no_signal_pct: m,
            }
        };
        Robustness {
            controller: "x".into(),
            return_frame: 120,
            in_fov: of(Some(FovClass::InFov)),
            out_fov: of(Some(FovClass::OutFov)),
            total: of(None),
            runs,
        }
    }

    fn small_runs() -> crate::stages::Runs {
        use aerotrack_eval::{EvalConfig, run_robustness, run_stability};
        let config = EvalConfig {
            stability_episodes: 2,
            robustness_runs: 4,
            threads: Some(1),
            ..EvalConfig::paper()
        };
        let names = ["ppo", "pid", "ground-truth", "predictive"];
        let (mut stability, mut robust) = (Vec::new(), Vec::new());
        for n in names {
            // The quantized truth stands in for the agent: a discrete controller.
            let by = if n == "ppo" { "quantized-truth" } else { n };
            let f = aerotrack_registry::controller_factory(by, &config.world, false).unwrap();
            stability.push(std::sync::Arc::new(
                run_stability(&config, f.as_ref(), &|| {}).unwrap(),
            ));
            robust.push(std::sync::Arc::new(
                run_robustness(&config, f.as_ref(), &|| {}).unwrap(),
            ));
        }
        crate::stages::Runs {
            config,
            names: names.map(String::from).to_vec(),
            stability,
            robustness: robust,
        }
    }

    #[test]
    fn a_claim_over_seeds_takes_the_majority_and_no_seed_breaks_a_tie() {
        use Level::{NotReproduced as N, Partly as P, Reproduced as R};
        // the first seed fails, three of five reproduce: reproduced, 3 of 5
        let v = SeedVerdict::of(&[N, R, R, N, R]);
        assert_eq!((v.level, v.agreeing(), v.split), (R, 3, false));
        assert_eq!(v.counts, [3, 0, 2]);
        // no strict majority: a split, partly, whichever seed comes first
        for levels in [[R, R, N, N, P], [N, N, R, R, P]] {
            let v = SeedVerdict::of(&levels);
            assert_eq!((v.level, v.split, v.agreeing()), (P, true, 0));
        }
        assert_eq!(SeedVerdict::of(&[P, P, N]).level, P);
        assert_eq!(SeedVerdict::of(&[N, N]).level, N);
        assert!(SeedVerdict::of(&[R, N]).split);
    }

    #[test]
    fn aggregating_identical_seeds_changes_no_verdict_and_every_seed_agrees() {
        let runs = small_runs();
        let per_seed: Vec<Analysis> = (0..3).map(|_| Analysis::new(&runs).unwrap()).collect();
        let agg = Analysis::aggregate(&per_seed).unwrap();
        assert_eq!(agg.claims.len(), per_seed[0].claims.len());
        for (a, b) in agg.claims.iter().zip(&per_seed[0].claims) {
            assert_eq!(a.level, b.level, "{}", a.claim);
            // the aggregate's Wilcoxon row counts seeds instead of averaging p-values
            if a.source != "§4.2, Wilcoxon" {
                assert_eq!(a.ours, b.ours, "{}", a.claim);
            }
        }
        assert!(
            agg.rows
                .iter()
                .all(|r| r.p.is_none() && r.p_seeds.is_some())
        );
        assert_eq!(agg.seeds_agreeing(&per_seed), vec![3; agg.claims.len()]);
        for (v, c) in SeedVerdict::per_claim(&per_seed).iter().zip(&agg.claims) {
            assert_eq!((v.level, v.agreeing(), v.split), (c.level, 3, false));
        }
        for (a, b) in agg.rows.iter().zip(&per_seed[0].rows) {
            assert_eq!(a.ratio_deg, b.ratio_deg);
            assert_eq!(a.mean_deg, b.mean_deg);
        }
        assert!(Analysis::aggregate(&[]).is_err());
    }

    #[test]
    fn a_final_checkpoint_only_the_first_seed_has_is_kept_as_it_is() {
        let runs = small_runs();
        // The first seed also evaluates its final checkpoint (here: pid under that name).
        let mut first = runs.clone();
        first.names.push("ppo-final".into());
        first.stability.push(runs.stability[1].clone());
        first.robustness.push(runs.robustness[1].clone());
        let per_seed = vec![
            Analysis::new(&first).unwrap(),
            Analysis::new(&runs).unwrap(),
            Analysis::new(&runs).unwrap(),
        ];
        let agg = Analysis::aggregate(&per_seed).unwrap();
        assert_eq!(agg.names, per_seed[0].names);
        let k = agg.names.len() - 1;
        assert_eq!(agg.iq[k].tail_mean, per_seed[0].iq[k].tail_mean);
        assert_eq!(agg.ro[k].total.ro_pct, per_seed[0].ro[k].total.ro_pct);
        assert_eq!(agg.seeds_agreeing(&per_seed), vec![3; agg.claims.len()]);
        // Seeds that disagree on a shared controller do not line up.
        let mut other = runs.clone();
        other.names[3] = "quantized-truth".into();
        let bad = vec![
            Analysis::new(&runs).unwrap(),
            Analysis::new(&other).unwrap(),
        ];
        assert!(Analysis::aggregate(&bad).is_err());
    }

    #[test]
    fn the_aggregate_is_the_interquartile_mean_of_the_seeds() {
        let runs = small_runs();
        let mut per_seed: Vec<Analysis> = (0..5).map(|_| Analysis::new(&runs).unwrap()).collect();
        // Seed k's PPO ratio in the first scenario: 1, 2, 3, 4, 100 → IQM 3 (drops 1 and 100).
        for (k, a) in per_seed.iter_mut().enumerate() {
            a.rows[0].ratio_deg = Some([1.0, 2.0, 3.0, 4.0, 100.0][k]);
            a.rows[0].ratio_px = Some([1.0, 2.0, 3.0, 4.0, 100.0][k]);
        }
        let agg = Analysis::aggregate(&per_seed).unwrap();
        assert_eq!(agg.rows[0].ratio_deg, Some(3.0));
        assert_eq!(agg.rows[0].fig4, Level::Reproduced);
    }

    #[test]
    fn robustness_verdicts() {
        let ppo = robustness_of(&[(true, 2.0), (true, 3.0), (false, 0.0)]);
        let pid = robustness_of(&[(true, 90.0), (true, 95.0), (false, 0.0)]);
        assert_eq!(robust_level(&ppo, &pid), Level::Reproduced);
        assert_eq!(robust_level(&pid, &ppo), Level::NotReproduced);
        let zero = robustness_of(&[(false, 0.0), (false, 0.0)]);
        assert_eq!(robust_level(&zero, &zero), Level::Partly);
        // the paper: 41 of 50 outFoV for PID
        let many = robustness_of(
            &[(true, 90.0); 8]
                .into_iter()
                .chain([(false, 0.0); 2])
                .collect::<Vec<_>>(),
        );
        assert_eq!(counts_level(&many, &PAPER_TABLE3[0]), Level::Reproduced);
        let some = robustness_of(
            &[(true, 90.0); 6]
                .into_iter()
                .chain([(false, 0.0); 4])
                .collect::<Vec<_>>(),
        );
        assert_eq!(counts_level(&some, &PAPER_TABLE3[0]), Level::Partly);
        assert_eq!(counts_level(&zero, &PAPER_TABLE3[0]), Level::NotReproduced);
    }
}

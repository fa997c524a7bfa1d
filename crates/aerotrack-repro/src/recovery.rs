//! The recovering agent's part of the study (`cargo xtask study`, `docs/MODEL.md` §6, "The
//! recovering agent"): the targets of an agent that finds the vehicle again, judged per
//! recipe over the study's seeds; what each agent does during and after the signal cut;
//! and the confirmation of the chosen recipe ([`CANDIDATE`]) on training seeds it was never
//! chosen on, on other evaluation episodes, and on cuts held out of its training.

use std::fmt::Write as _;
use std::sync::Arc;

use aerotrack_eval::{EpisodeRecord, EvalConfig, FovClass, Robustness, robustness, run_robustness};
use aerotrack_registry::error::{Result, ToolError};
use aerotrack_registry::recipes::{OURS, Recipe};
use aerotrack_sim::{ROBUSTNESS_SCENARIO, SignalCut, World};
use aerotrack_stats::Interval;

use crate::analysis::claims::Analysis;
use crate::pages::text::{interval, interval_text, opt, text_table};
use crate::plan::Plan;
use crate::stages::{self, PpoOutcome, Provenance, Runs, SrmOutcome};

/// The study's third recipe: the one chosen for recovery.
pub const CANDIDATE: &str = aerotrack_registry::recipes::RECOVERY;

/// The cuts held out of training, `[first, end)` frames: their first frames are off the
/// training grid (multiples of 20) and their lengths (47, 60) are not among the training
/// lengths: longer than ours' cuts of up to 40 frames (which `ours` and `recovery` train
/// on), within the long cuts' range (up to 100). The third, 120 frames, is longer than any
/// training cut: an extrapolation, reported beside the targets, not judged by them.
pub const HELD_OUT_CUTS: [(u32, u32); 3] = [(110, 157), (250, 310), (250, 370)];

/// The held-out cuts the targets judge (the first two of [`HELD_OUT_CUTS`]).
pub const JUDGED_CUTS: usize = 2;

/// Fresh training seeds of the confirmation, after the study's.
pub const CONFIRM_SEEDS: u32 = 10;

/// The targets, as `docs/MODEL.md` states them.
pub mod target {
    /// Ro total, IQM over the seeds, at most (%).
    pub const RO: f64 = 5.0;
    /// A seed recovers when its Ro is at most this (%).
    pub const RO_SEED: f64 = 10.0;
    /// The share of seeds that recover, at least.
    pub const SEED_SHARE: f64 = 0.8;
    /// Ro of the runs out of view at the return, pooled over the seeds, at most (%).
    pub const RO_OUT: f64 = 10.0;
    /// Each scenario's IQM CLE over `predictive`'s, at most.
    pub const CLE_RATIO: f64 = 1.25;
    /// p̄ over the last 100 frames, every seed, at least.
    pub const P_TAIL: f64 = 0.98;
    /// p̄ this high …
    pub const P_REACH: f64 = 0.9;
    /// … within this many steps, every seed.
    pub const P_STEPS: u32 = 40;
}

/// How `ro` (one agent's robustness runs per seed) does against the recovery targets.
#[derive(Clone, Debug)]
pub struct RecoveryFigures {
    /// IQM of the per-seed total Ro with its interval.
    pub ro: Option<Interval>,
    /// Seeds at Ro ≤ [`target::RO_SEED`], and seeds.
    pub seeds_low: (usize, usize),
    /// The runs out of view at the return, pooled over the seeds, and their mean Ro.
    pub pooled_out: (usize, Option<f64>),
    /// The agents with at least one such run, and the pooled Ro's 95 % interval from a
    /// bootstrap over the agents and their runs ([`pooled_interval`]; `None` below two such
    /// agents).
    pub pooled_ci: (usize, Option<Interval>),
}

/// One agent's robustness runs as the pooled figure sees them: how many runs it has, and the
/// Ro (%) of each of those out of view when the signal returns, in run order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutOfView {
    /// The agent's robustness runs.
    pub runs: usize,
    /// The Ro of its runs out of view at the return.
    pub out: Vec<f64>,
}

impl OutOfView {
    /// The runs of one agent's robustness results.
    pub fn of(r: &Robustness) -> Self {
        Self {
            runs: r.runs.len(),
            out: r
                .runs
                .iter()
                .filter(|run| run.class == FovClass::OutFov)
                .map(|run| run.ro_pct)
                .collect(),
        }
    }
}

/// The pooled Ro of the runs out of view at the return over `agents` (their Ro summed over
/// every agent, in agent and run order, over their number), `None` without such runs.
pub fn pooled(agents: &[OutOfView]) -> Option<f64> {
    let (k, sum) = agents.iter().fold((0usize, 0.0), |(k, s), a| {
        (k + a.out.len(), a.out.iter().fold(s, |s, v| s + v))
    });
    (k > 0).then(|| sum / k as f64)
}

/// [`pooled`] with its 95 % percentile interval from a two-stage bootstrap: each of
/// [`aerotrack_stats::agents::BOOTSTRAP_REPLICATES`] replicates draws as many agents as there
/// are, with replacement (the runs of one agent share its weights, and a recovering agent's
/// such runs cluster on a few seeds), then for each agent drawn as many of its runs as it has,
/// with replacement (the chance in which of its runs it lost the vehicle), and pools the
/// drawn runs out of view at the return; a replicate that draws none is left out. Resampling
/// at both stages errs wide, the second stage adding its spread to the first's, which already
/// holds some of it: with few agents carrying the runs, the first alone would only span
/// their own figures. `None` when fewer than two agents have such runs.
pub fn pooled_interval(agents: &[OutOfView]) -> Option<Interval> {
    use rand::{Rng as _, SeedableRng as _};
    let estimate = pooled(agents)?;
    if agents.iter().filter(|a| !a.out.is_empty()).count() < 2 {
        return None;
    }
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(crate::pages::text::INTERVAL_SEED);
    let mut reps = Vec::with_capacity(aerotrack_stats::agents::BOOTSTRAP_REPLICATES);
    for _ in 0..aerotrack_stats::agents::BOOTSTRAP_REPLICATES {
        let (mut n, mut s) = (0usize, 0.0);
        for _ in 0..agents.len() {
            let a = &agents[rng.random_range(0..agents.len())];
            // an agent without such runs draws none: its runs need not be drawn
            if a.out.is_empty() {
                continue;
            }
            // its runs out of view first, then the others: a draw below `out.len()` is one
            for _ in 0..a.runs {
                if let Some(v) = a.out.get(rng.random_range(0..a.runs)) {
                    n += 1;
                    s += v;
                }
            }
        }
        if n > 0 {
            reps.push(s / n as f64);
        }
    }
    Some(Interval {
        estimate,
        lo: aerotrack_stats::quantile(&reps, 0.025).ok()?,
        hi: aerotrack_stats::quantile(&reps, 0.975).ok()?,
    })
}

impl RecoveryFigures {
    /// The figures of the per-seed robustness results `ro`.
    pub fn of(ro: &[&Robustness]) -> Self {
        let totals: Vec<f64> = ro.iter().filter_map(|r| r.total.ro_pct).collect();
        let agents: Vec<OutOfView> = ro.iter().map(|r| OutOfView::of(r)).collect();
        Self {
            ro: interval(std::slice::from_ref(&totals)),
            seeds_low: (
                totals.iter().filter(|v| **v <= target::RO_SEED).count(),
                totals.len(),
            ),
            pooled_out: (agents.iter().map(|a| a.out.len()).sum(), pooled(&agents)),
            pooled_ci: (
                agents.iter().filter(|a| !a.out.is_empty()).count(),
                pooled_interval(&agents),
            ),
        }
    }

    /// Whether all three robustness targets hold.
    pub fn met(&self) -> bool {
        let (low, n) = self.seeds_low;
        self.ro.is_some_and(|i| i.estimate <= target::RO)
            && n > 0
            && low as f64 >= target::SEED_SHARE * n as f64
            && self.pooled_out.1.is_none_or(|v| v <= target::RO_OUT)
    }

    pub(crate) fn cells(&self) -> [String; 3] {
        let (low, n) = self.seeds_low;
        [
            interval_text(self.ro, 2),
            format!("{low} of {n}"),
            match (self.pooled_out, self.pooled_ci) {
                ((0, _), _) => "no such runs".into(),
                ((1, v), _) => format!("{} (1 run)", opt(v, 2)),
                ((k, v), (a, ci)) => {
                    let figure = ci.map_or_else(|| opt(v, 2), |i| interval_text(Some(i), 2));
                    let who = if a == 1 {
                        "1 agent".into()
                    } else {
                        format!("{a} agents")
                    };
                    format!("{figure} ({k} runs, {who})")
                }
            },
        ]
    }
}

/// The IQM over seeds of one number per seed.
fn iqm(v: &[f64]) -> Option<f64> {
    aerotrack_stats::aggregate::iqm(v).ok()
}

/// Per stability scenario, the IQM over the seeds of the agent's mean CLE over `predictive`'s
/// (the same episodes); the worst scenario and its ratio.
fn worst_ratio(analyses: &[Analysis]) -> Option<(String, f64)> {
    let first = analyses.first()?;
    let pred = first.cle_deg_means("predictive");
    let i = first.names.iter().position(|n| n == "ppo")?;
    let mut worst: Option<(String, f64)> = None;
    for (s, p) in pred.iter().enumerate() {
        let p = (*p)?;
        let per: Vec<f64> = analyses
            .iter()
            .filter_map(|a| a.cle_deg_means("ppo").get(s).copied().flatten())
            .collect();
        let r = iqm(&per)? / p;
        if worst.as_ref().is_none_or(|(_, w)| r > *w) {
            worst = Some((first.summaries[i][s].scenario.clone(), r));
        }
    }
    worst
}

/// The mean over the stability scenarios of controller `name`'s mean CLE in degrees and in
/// pixels, in one analysis.
fn cle_of(a: &Analysis, name: &str) -> (Option<f64>, Option<f64>) {
    let Some(i) = a.names.iter().position(|n| n == name) else {
        return (None, None);
    };
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let s = &a.summaries[i];
    (
        mean(s.iter().filter_map(|x| x.cle_deg.map(|c| c.mean)).collect()),
        mean(s.iter().filter_map(|x| x.cle_px.map(|c| c.mean)).collect()),
    )
}

/// The mean training seconds of the agents trained (or resumed) in this run; `None` when
/// all were reused.
fn train_seconds(agents: &[PpoOutcome]) -> Option<f64> {
    let t: Vec<f64> = agents
        .iter()
        .filter(|a| a.provenance != Provenance::Reused)
        .map(|a| a.seconds)
        .collect();
    (!t.is_empty()).then(|| t.iter().sum::<f64>() / t.len() as f64)
}

fn yes(ok: bool) -> &'static str {
    if ok { "met" } else { "not met" }
}

/// The targets table: one column per recipe.
pub(crate) fn targets_section(
    names: &[&str],
    families: &[Vec<PpoOutcome>],
    analyses: &[Vec<Analysis>],
) -> String {
    let mut rows: Vec<Vec<String>> = [
        "Ro total %, IQM [95 % CI] (≤ 5)",
        "seeds at Ro ≤ 10 % (≥ 80 %)",
        "Ro of the runs out of view at the return, pooled [95 % CI, agents and runs resampled] (≤ 10 %)",
        "recovery targets",
        "mean CLE °, IQM [95 % CI]",
        "worst scenario's CLE over `predictive`'s (≤ 1.25)",
        "lowest p̄ over the last 100 frames (≥ 0.98, every seed)",
        "latest step to p̄ ≥ 0.9 (≤ 40, every seed)",
        "image-quality targets",
        "training seconds per agent trained in this run",
    ]
    .iter()
    .map(|t| vec![(*t).to_string()])
    .collect();
    let ours_secs = names
        .iter()
        .position(|n| *n == OURS)
        .and_then(|i| train_seconds(&families[i]));
    for (agents, an) in families.iter().zip(analyses) {
        let ro: Vec<&Robustness> = an.iter().map(|a| &a.ro[0]).collect();
        let f = RecoveryFigures::of(&ro);
        let [a, b, c] = f.cells();
        let cle: Vec<f64> = an.iter().filter_map(|a| cle_of(a, "ppo").0).collect();
        let worst = worst_ratio(an);
        let p_tail = an
            .iter()
            .map(|a| a.iq[0].tail_mean)
            .fold(f64::NAN, f64::min);
        let reach: Vec<Option<u32>> = an.iter().map(|a| reach_step(&a.iq[0].curve)).collect();
        let latest = reach
            .iter()
            .copied()
            .try_fold(0, |m, r| r.map(|r| m.max(r)));
        let iq_met = p_tail >= target::P_TAIL && latest.is_some_and(|s| s <= target::P_STEPS);
        let secs = train_seconds(agents);
        let cells = [
            a,
            b,
            c,
            yes(f.met()).to_string(),
            interval_text(interval(std::slice::from_ref(&cle)), 4),
            worst.map_or("—".into(), |(s, r)| format!("{r:.2} ({s})")),
            format!("{p_tail:.3}"),
            latest.map_or("never, on some seed".into(), |s| s.to_string()),
            yes(iq_met).to_string(),
            match (secs, ours_secs) {
                (Some(s), Some(o)) => format!("{s:.0} ({:.2}× `{OURS}`)", s / o),
                (Some(s), None) => format!("{s:.0}"),
                _ => "— (reused)".into(),
            },
        ];
        for (row, cell) in rows.iter_mut().zip(cells) {
            row.push(cell);
        }
    }
    let mut head = vec!["target".to_string()];
    head.extend(names.iter().map(|n| format!("`{n}`")));
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    text_table(&head, &rows)
}

/// The first frame at which a mean p̄ curve reaches [`target::P_REACH`].
fn reach_step(curve: &[f64]) -> Option<u32> {
    curve
        .iter()
        .position(|p| *p >= target::P_REACH)
        .and_then(|i| u32::try_from(i).ok())
}

/// The CLE of each recipe (IQM over the seeds) beside the baselines with the agent's
/// actuator, in degrees and in pixels.
pub(crate) fn precision_section(names: &[&str], analyses: &[Vec<Analysis>]) -> String {
    let mut rows = Vec::new();
    for (name, an) in names.iter().zip(analyses) {
        let deg: Vec<f64> = an.iter().filter_map(|a| cle_of(a, "ppo").0).collect();
        let px: Vec<f64> = an.iter().filter_map(|a| cle_of(a, "ppo").1).collect();
        rows.push(vec![
            format!("`{name}` (IQM of {} seeds)", an.len()),
            opt(iqm(&deg), 4),
            opt(iqm(&px), 1),
        ]);
    }
    if let Some(first) = analyses.first().and_then(|a| a.first()) {
        for b in [
            "predictive",
            "quantized-truth",
            "pid-discrete",
            "pid-zoom",
            "pid",
        ] {
            let (d, p) = cle_of(first, b);
            rows.push(vec![format!("`{b}`"), opt(d, 4), opt(p, 1)]);
        }
    }
    text_table(&["controller", "mean CLE °", "mean CLE px"], &rows)
}

/// What one agent does during and after the cut, over its robustness runs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CutBehaviour {
    /// Mean zoom over the cut's frames.
    pub zoom_cut: f64,
    /// Mean zoom at the return frame.
    pub zoom_return: f64,
    /// Mean turn from the cut's first frame to the return, degrees (√(Δpan² + Δtilt²)).
    pub turn_deg: f64,
    /// Mean CLE at the return frame, degrees (runs with the vehicle in front of the camera).
    pub off_deg: f64,
    /// Runs out of view at the return, and of those, the runs that find it again.
    pub out: (usize, usize),
    /// Median frames from the return to the first frame with the vehicle detected within a
    /// quarter of the image of its centre, over the runs that get there; runs that never do.
    pub reacquire: (Option<f64>, usize),
}

/// The behaviour of the runs `records` (one agent's robustness protocol) around the cut
/// `cut`, the image `w` × `h` pixels.
pub fn cut_behaviour(records: &[EpisodeRecord], cut: SignalCut, w: f64, h: f64) -> CutBehaviour {
    let (mut zc, mut zr, mut turn, mut off, mut n_off) = (0.0, 0.0, 0.0, 0.0, 0usize);
    let (mut out, mut found, mut frames, mut never) = (0, 0, Vec::new(), 0);
    let back = cut.end_step;
    for e in records {
        let at = |t: u32| e.steps.iter().find(|s| s.step == t);
        let (Some(first), Some(ret)) = (at(cut.start_step), at(back)) else {
            continue;
        };
        let during: Vec<f64> = e
            .steps
            .iter()
            .filter(|s| (cut.start_step..back).contains(&s.step))
            .map(|s| s.zoom)
            .collect();
        zc += during.iter().sum::<f64>() / during.len().max(1) as f64;
        zr += ret.zoom;
        turn += libm::hypot(ret.pan_deg - first.pan_deg, ret.tilt_deg - first.tilt_deg);
        if let Some(c) = ret.cle_deg {
            off += c;
            n_off += 1;
        }
        let near = e.steps.iter().filter(|s| s.step >= back).find(|s| {
            s.detected
                && s.x_px.is_some_and(|x| x.abs() <= w / 4.0)
                && s.y_px.is_some_and(|y| y.abs() <= h / 4.0)
        });
        if !ret.visible {
            out += 1;
            found += usize::from(near.is_some());
        }
        match near {
            Some(s) => frames.push(f64::from(s.step - back)),
            None => never += 1,
        }
    }
    let n = records.len().max(1) as f64;
    CutBehaviour {
        zoom_cut: zc / n,
        zoom_return: zr / n,
        turn_deg: turn / n,
        off_deg: off / n_off.max(1) as f64,
        out: (out, found),
        reacquire: (aerotrack_stats::quantile(&frames, 0.5).ok(), never),
    }
}

/// The robustness scenario's cut in `world`.
fn cut_of(world: &World) -> Option<SignalCut> {
    world.scenario(ROBUSTNESS_SCENARIO).ok()?.signal_cut
}

/// The per-seed table of what each agent of `families` does around the cut, and its CSV
/// rows (`recipe,training_seed,cut,…`).
pub(crate) fn behaviour_section(
    plan: &Plan,
    families: &[Vec<PpoOutcome>],
    runs: &[Vec<Runs>],
    keep: &[&str],
) -> (String, String) {
    let cam = &plan.world.base().camera;
    let (w, h) = (f64::from(cam.width()), f64::from(cam.height()));
    let Some(cut) = cut_of(&plan.world) else {
        return (
            "The world's robustness scenario has no cut.\n".into(),
            String::new(),
        );
    };
    let mut rows = Vec::new();
    let mut csv = String::new();
    for (agents, rs) in families.iter().zip(runs) {
        for (a, r) in agents.iter().zip(rs) {
            if !keep.contains(&a.recipe) {
                continue;
            }
            let b = cut_behaviour(&r.robustness[0], cut, w, h);
            rows.push(behaviour_row(a, &b));
            let ro = robustness(&r.robustness[0], cut.end_step)
                .ok()
                .and_then(|x| x.total.ro_pct);
            let _ = writeln!(
                csv,
                "{}",
                behaviour_csv("study", (a.recipe, a.seed), cut, &b, ro)
            );
        }
    }
    let table = text_table(
        &[
            "recipe",
            "seed",
            "zoom in the cut ×",
            "zoom at the return ×",
            "turn in the cut °",
            "CLE at the return °",
            "out of view at the return: found again",
            "frames to re-acquire, median",
            "runs never re-acquired",
        ],
        &rows,
    );
    (table, csv)
}

fn behaviour_row(a: &PpoOutcome, b: &CutBehaviour) -> Vec<String> {
    vec![
        format!("`{}`", a.recipe),
        a.seed.to_string(),
        format!("{:.0}", b.zoom_cut),
        format!("{:.0}", b.zoom_return),
        format!("{:.2}", b.turn_deg),
        format!("{:.3}", b.off_deg),
        format!("{} of {}", b.out.1, b.out.0),
        opt(b.reacquire.0, 0),
        b.reacquire.1.to_string(),
    ]
}

/// One CSV row: the set (`study`, `fresh`, `held-out`), the agent, the cut, the
/// behaviour and the agent's total Ro on those runs.
fn behaviour_csv(
    set: &str,
    (recipe, seed): (&str, u64),
    cut: SignalCut,
    b: &CutBehaviour,
    ro: Option<f64>,
) -> String {
    format!(
        "{set},{recipe},{seed},{}-{},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{}",
        cut.start_step,
        cut.end_step,
        b.zoom_cut,
        b.zoom_return,
        b.turn_deg,
        b.off_deg,
        b.out.0,
        b.out.1,
        b.reacquire.0.map_or(String::new(), |v| format!("{v}")),
        b.reacquire.1,
        ro.map_or(String::new(), |v| format!("{v:.6}")),
    )
}

/// The CSV header of [`behaviour_section`]'s and [`Confirmation`]'s rows.
pub const BEHAVIOUR_HEADER: &str = "set,recipe,training_seed,cut,zoom_cut,zoom_return,\
    turn_deg,cle_return_deg,outfov_runs,outfov_found,reacquire_median_frames,\
    never_reacquired,ro_pct";

/// One recipe's agents on one held-out cut.
#[derive(Clone, Debug)]
pub struct CutResult {
    /// The cut.
    pub cut: SignalCut,
    /// Whether the targets judge it (the first [`JUDGED_CUTS`] of [`HELD_OUT_CUTS`]).
    pub judged: bool,
    /// The recipe.
    pub recipe: &'static str,
    /// Per agent: its training seed, its robustness results, its behaviour.
    pub agents: Vec<(u64, Robustness, CutBehaviour)>,
    /// `predictive` on the same runs.
    pub predictive: Robustness,
}

/// The confirmation: fresh agents of the candidate and every agent on the held-out cuts.
pub struct Confirmation {
    /// The candidate's agents on fresh training seeds.
    pub fresh: Vec<PpoOutcome>,
    /// Their analyses, on the evaluation episodes of the next root seed.
    pub fresh_analyses: Vec<Analysis>,
    /// Their behaviour around the paper's cut on those episodes, the cut, their total Ro.
    pub fresh_behaviour: Vec<(CutBehaviour, SignalCut, Option<f64>)>,
    /// The evaluation root seed of those.
    pub root_seed: u64,
    /// Per held-out cut and recipe.
    pub cuts: Vec<CutResult>,
}

/// Trains (or reuses) [`CONFIRM_SEEDS`] agents of `candidate` on the training seeds after
/// the study's, evaluates them on the episodes of the next root seed, and runs `ours` and
/// every candidate agent (the study's and the fresh ones) through the robustness protocol
/// on each of [`HELD_OUT_CUTS`], `predictive` beside them.
///
/// # Errors
/// As the study's stages.
pub(crate) fn confirm(
    base: &Plan,
    srm: &SrmOutcome,
    candidate: &Recipe,
    studied: &[(&'static str, &[PpoOutcome])],
) -> Result<Confirmation> {
    let mut plan = base.clone();
    plan.seed = base.seed + u64::from(base.sizes.seeds);
    plan.sizes.seeds = CONFIRM_SEEDS.min(base.sizes.seeds);
    plan.sizes.eval.root_seed = base.sizes.eval.root_seed + 1;
    let fresh = stages::stage_families(&plan, srm, std::slice::from_ref(candidate))?
        .into_iter()
        .next()
        .map(|(agents, detail)| {
            aerotrack_cli::cli::say(format_args!("confirmation: {detail}"));
            agents
        })
        .unwrap_or_default();
    let (runs, _) = stages::stage_eval(&plan, &[&fresh])?;
    let fresh_runs = runs.into_iter().next().unwrap_or_default();
    let fresh_analyses = fresh_runs
        .iter()
        .map(Analysis::new)
        .collect::<Result<Vec<_>>>()?;
    let cam = &base.world.base().camera;
    let (w, h) = (f64::from(cam.width()), f64::from(cam.height()));
    let fresh_behaviour = match cut_of(&base.world) {
        Some(cut) => fresh_runs
            .iter()
            .zip(&fresh_analyses)
            .map(|(r, a)| {
                (
                    cut_behaviour(&r.robustness[0], cut, w, h),
                    cut,
                    a.ro[0].total.ro_pct,
                )
            })
            .collect(),
        None => Vec::new(),
    };
    let mut cuts = Vec::new();
    for (k, range) in HELD_OUT_CUTS.into_iter().enumerate() {
        let (cut, config) = held_out_config(base, range)?;
        let predictive = predictive_on(&config)?;
        for (recipe, agents) in studied {
            let mut all: Vec<&PpoOutcome> = agents.iter().collect();
            if *recipe == candidate.name {
                all.extend(fresh.iter());
            }
            cuts.push(CutResult {
                cut,
                judged: k < JUDGED_CUTS,
                recipe,
                agents: held_out(&config, cut, &all)?,
                predictive: predictive.clone(),
            });
        }
    }
    Ok(Confirmation {
        fresh,
        fresh_analyses,
        fresh_behaviour,
        root_seed: plan.sizes.eval.root_seed,
        cuts,
    })
}

/// The robustness protocol of the plan's world with the robustness scenario's cut moved to
/// `[start, end)`, with the plan's runs per agent on a held-out cut
/// ([`crate::plan::Sizes::held_out_runs`]), the plan's sizes otherwise.
///
/// # Errors
/// A cut the world refuses (named).
pub(crate) fn held_out_config(
    base: &Plan,
    (start, end): (u32, u32),
) -> Result<(SignalCut, EvalConfig)> {
    let cut = SignalCut {
        start_step: start,
        end_step: end,
    };
    let world = base
        .world
        .with_signal_cut(ROBUSTNESS_SCENARIO, Some(cut))
        .map_err(|e| ToolError::Inconsistent(format!("the held-out cut {start}–{end}: {e}")))?;
    Ok((
        cut,
        EvalConfig {
            world,
            robustness_runs: base.sizes.held_out_runs,
            ..base.sizes.eval.clone()
        },
    ))
}

/// `predictive` through the robustness protocol of `config` (a held-out cut), judged at the
/// cut's own return frame.
///
/// # Errors
/// As the evaluation's.
pub(crate) fn predictive_on(config: &EvalConfig) -> Result<Robustness> {
    let pred = aerotrack_registry::controller_factory("predictive", &config.world, true)?;
    let quiet = || {};
    Ok(robustness(
        &run_robustness(config, pred.as_ref(), &quiet)?,
        config.return_frame(),
    )?)
}

/// `agents` through the robustness protocol of `config` (a held-out cut), judged at the
/// cut's own return frame: per agent its training seed, its robustness results and its
/// behaviour around `cut`.
///
/// # Errors
/// As the evaluation's.
pub(crate) fn held_out(
    config: &EvalConfig,
    cut: SignalCut,
    agents: &[&PpoOutcome],
) -> Result<Vec<(u64, Robustness, CutBehaviour)>> {
    let world = &config.world;
    let cam = &world.base().camera;
    let (w, h) = (f64::from(cam.width()), f64::from(cam.height()));
    let back = config.return_frame();
    let quiet = || {};
    let mut out = Vec::new();
    for a in agents {
        let f = aerotrack_registry::agent_factory(&a.selected, world, true, "ppo")?;
        let records = Arc::new(run_robustness(config, f.as_ref(), &quiet)?);
        let b = cut_behaviour(&records, cut, w, h);
        out.push((a.seed, robustness(&records, back)?, b));
    }
    Ok(out)
}

/// The confirmation's section and its CSV rows.
pub(crate) fn confirmation_section(c: &Confirmation, study_seeds: u32) -> (String, String) {
    let mut s = fresh_section(c, study_seeds);
    let (held_out, csv) = held_out_section(c);
    s += &held_out;
    (s, csv)
}

/// The confirmation's table of the fresh training seeds.
fn fresh_section(c: &Confirmation, study_seeds: u32) -> String {
    let mut s = String::new();
    let ro: Vec<&Robustness> = c.fresh_analyses.iter().map(|a| &a.ro[0]).collect();
    let f = RecoveryFigures::of(&ro);
    let [a, b, d] = f.cells();
    let cle: Vec<f64> = c
        .fresh_analyses
        .iter()
        .filter_map(|a| cle_of(a, "ppo").0)
        .collect();
    let worst = worst_ratio(&c.fresh_analyses);
    let p_tail = c
        .fresh_analyses
        .iter()
        .map(|a| a.iq[0].tail_mean)
        .fold(f64::NAN, f64::min);
    let seeds: Vec<u64> = c.fresh.iter().map(|a| a.seed).collect();
    let _ = write!(
        s,
        "### Fresh training seeds\n\n{} agents of `{CANDIDATE}` on training seeds {}–{} (after \
         the study's {study_seeds}), evaluated on the episodes of root seed {} (the study's \
         are root seed {}'s), the paper's cut:\n\n",
        c.fresh.len(),
        seeds.first().copied().unwrap_or_default(),
        seeds.last().copied().unwrap_or_default(),
        c.root_seed,
        c.root_seed.saturating_sub(1),
    );
    s += &text_table(
        &[
            "Ro total %, IQM [95 % CI]",
            "seeds at Ro ≤ 10 %",
            "Ro out of view at the return, pooled [95 % CI, agents and runs resampled]",
            "recovery targets",
            "mean CLE °, IQM [95 % CI]",
            "worst scenario over `predictive`",
            "lowest p̄, last 100 frames",
        ],
        &[vec![
            a,
            b,
            d,
            yes(f.met()).to_string(),
            interval_text(interval(std::slice::from_ref(&cle)), 4),
            worst.map_or("—".into(), |(s, r)| format!("{r:.2} ({s})")),
            format!("{p_tail:.3}"),
        ]],
    );
    s
}

/// The confirmation's table of the held-out cuts and the CSV rows of both its parts.
fn held_out_section(c: &Confirmation) -> (String, String) {
    let runs = c
        .cuts
        .first()
        .and_then(|r| r.agents.first())
        .map_or(0, |(_, ro, _)| ro.runs.len());
    let mut s = format!(
        "\n### Held-out cuts\n\nEvery agent of each recipe (for the candidate, the study's \
         and the fresh ones) through {runs} runs of the robustness protocol with the cut moved \
         (more than the protocol's: a run out of view when the signal \
         returns is rare for a recovering agent, and the target on those runs needs many of \
         them), judged at the cut's own return frame, `predictive` on the same runs. The pooled \
         Ro of the runs out of view at the return has its 95 % interval from a two-stage \
         bootstrap (each replicate draws as many agents as there are, then as many of each \
         drawn agent's runs as it has, both with replacement, and pools the drawn runs out \
         of view: they cluster on a few agents, and within those on chance), given when two \
         or more agents have such runs. \
         The \
         first two are longer than ours' training cuts (up to 40 steps, those of `ours` and \
         of the recovering recipe) and within the long cuts' (up to 100); the last is longer \
         than any cut in training: reported, not judged.\n\n"
    );
    let mut rows = Vec::new();
    let mut csv = String::new();
    for (a, b) in c.fresh.iter().zip(&c.fresh_behaviour) {
        let _ = writeln!(
            csv,
            "{}",
            behaviour_csv("fresh", (a.recipe, a.seed), b.1, &b.0, b.2)
        );
    }
    for r in &c.cuts {
        let ro: Vec<&Robustness> = r.agents.iter().map(|(_, ro, _)| ro).collect();
        let f = RecoveryFigures::of(&ro);
        let [a, b, d] = f.cells();
        let judged = r.judged;
        rows.push(vec![
            format!("[{}, {})", r.cut.start_step, r.cut.end_step),
            format!("`{}`", r.recipe),
            r.agents.len().to_string(),
            a,
            b,
            d,
            if judged {
                yes(f.met()).to_string()
            } else {
                format!("({}, not judged)", yes(f.met()))
            },
            opt(r.predictive.total.ro_pct, 2),
        ]);
        for (seed, ro, beh) in &r.agents {
            let _ = writeln!(
                csv,
                "{}",
                behaviour_csv("held-out", (r.recipe, *seed), r.cut, beh, ro.total.ro_pct)
            );
        }
    }
    s += &text_table(
        &[
            "cut",
            "recipe",
            "agents",
            "Ro total %, IQM [95 % CI]",
            "seeds at Ro ≤ 10 %",
            "Ro out of view at the return, pooled [95 % CI, agents and runs resampled]",
            "recovery targets",
            "`predictive` Ro total %",
        ],
        &rows,
    );
    (s, csv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use aerotrack_eval::StepRecord;

    /// A 30-frame run with the cut over frames 10..20: the camera zooms from 400× to 200×
    /// during the cut and pans 3° east, the vehicle out of view at the return when `lost`,
    /// detected near the centre from frame `found` on.
    fn run(lost: bool, found: Option<u32>) -> EpisodeRecord {
        let steps = (0..30)
            .map(|t| {
                let cut = (10..20).contains(&t);
                let near = found.is_some_and(|f| t >= f);
                StepRecord {
                    step: t,
                    visible: !(lost && (15..25).contains(&t)),
                    detected: !cut && near,
                    signal_cut: cut,
                    cle_deg: Some(if t == 20 { 0.5 } else { 0.1 }),
                    x_px: Some(if near { 100.0 } else { 400.0 }),
                    y_px: Some(10.0),
                    zoom: if cut { 200.0 } else { 400.0 },
                    pan_deg: if t >= 10 {
                        0.3 * f64::from(t.min(20) - 10)
                    } else {
                        0.0
                    },
                    ..StepRecord::default()
                }
            })
            .collect();
        EpisodeRecord {
            controller: "ppo".into(),
            steps,
            ..EpisodeRecord::default()
        }
    }

    #[test]
    fn the_behaviour_around_the_cut_is_measured_from_the_frames() {
        let cut = SignalCut {
            start_step: 10,
            end_step: 20,
        };
        let b = cut_behaviour(
            &[run(false, Some(20)), run(true, Some(26)), run(true, None)],
            cut,
            1024.0,
            768.0,
        );
        // 200× through the cut, 400× at the return (the cut's last frame is 19)
        assert_eq!((b.zoom_cut, b.zoom_return), (200.0, 400.0));
        assert!((b.turn_deg - 3.0).abs() < 1e-12, "{b:?}");
        assert!((b.off_deg - 0.5).abs() < 1e-12);
        // two runs lost at the return, one found again; 0 and 6 frames to re-acquire
        assert_eq!(b.out, (2, 1));
        assert_eq!(b.reacquire, (Some(3.0), 1));
        // found at x = 100 px: within a quarter of a 1024-px image, not of a 300-px one
        let far = cut_behaviour(&[run(false, Some(20))], cut, 1024.0, 768.0);
        assert_eq!(far.reacquire.1, 0);
        let narrow = cut_behaviour(&[run(false, Some(20))], cut, 300.0, 768.0);
        assert_eq!(narrow.reacquire, (None, 1));
    }

    /// One run of class `class` with Ro `ro_pct`.
    fn one_run(class: FovClass, ro_pct: f64) -> aerotrack_eval::RobustnessRun {
        aerotrack_eval::RobustnessRun {
            episode: 0,
            seed: 0,
            class,
            frames_after: 280,
            ro_pct,
            miss_pct: 0.0,
            no_signal_pct: 0.0,
        }
    }

    /// Per seed, its total Ro and the Ro of its runs out of view at the return (one run in
    /// view beside them).
    fn ro(totals_and_out: &[(f64, &[f64])]) -> Vec<Robustness> {
        let summary = |ro| aerotrack_eval::ClassSummary {
            runs: 1,
            ro_pct: Some(ro),
            miss_pct: None,
            no_signal_pct: None,
        };
        totals_and_out
            .iter()
            .map(|(total, out)| {
                let mut runs: Vec<_> = out.iter().map(|v| one_run(FovClass::OutFov, *v)).collect();
                runs.push(one_run(FovClass::InFov, 0.0));
                Robustness {
                    controller: "ppo".into(),
                    return_frame: 120,
                    runs,
                    in_fov: summary(0.0),
                    out_fov: summary(0.0),
                    total: summary(*total),
                }
            })
            .collect()
    }

    #[test]
    fn the_recovery_targets_need_all_three() {
        let judge = |v: &[(f64, &[f64])]| {
            let r = ro(v);
            let refs: Vec<&Robustness> = r.iter().collect();
            RecoveryFigures::of(&refs)
        };
        // every seed at 0 %, no run out of view at the return: met
        let f = judge(&[(0.0, &[]), (0.0, &[]), (0.0, &[]), (0.0, &[]), (0.0, &[])]);
        assert_eq!((f.seeds_low, f.pooled_out), ((5, 5), (0, None)));
        assert!(f.met());
        // a low IQM, but one seed in five above 10 % is still 80 %: met
        let f = judge(&[(0.0, &[]), (0.0, &[]), (0.0, &[]), (1.0, &[]), (40.0, &[])]);
        assert!(f.met(), "{f:?}");
        // two in five above 10 %: the share fails
        let f = judge(&[(0.0, &[]), (0.0, &[]), (1.0, &[]), (40.0, &[]), (40.0, &[])]);
        assert_eq!(f.seeds_low, (3, 5));
        assert!(!f.met());
        // the runs out of view at the return, pooled: 2 runs at 100 and 0 % → 50 %
        let f = judge(&[
            (0.0, &[100.0]),
            (0.0, &[0.0]),
            (0.0, &[]),
            (0.0, &[]),
            (0.0, &[]),
        ]);
        assert_eq!(f.pooled_out, (2, Some(50.0)));
        assert_eq!(f.pooled_ci.0, 2);
        assert!(!f.met());
    }

    #[test]
    fn the_pooled_interval_resamples_agents_then_their_runs() {
        let agent = |runs, out: &[f64]| OutOfView {
            runs,
            out: out.to_vec(),
        };
        // one agent's runs, or none: no interval
        let lone = [agent(20, &[50.0, 100.0]), agent(20, &[])];
        assert_eq!(pooled(&lone), Some(75.0));
        assert!(pooled_interval(&lone).is_none());
        assert!(pooled_interval(&[agent(20, &[]), agent(20, &[])]).is_none());
        assert!(pooled(&[]).is_none() && pooled_interval(&[]).is_none());
        // two agents of 20 runs with 1 run at 0 % and 3 at 100 %, 18 without such runs: the
        // estimate pools the runs (300 / 4 = 75 %). About a fifth of the replicates draw only
        // one of the two agents, all of whose runs out of view are at 0 % (or at 100 %), so
        // the interval's ends are 0 and 100; had the four runs been resampled apart from
        // their agents, a replicate at 0 % would take all four draws on the one run at 0 %
        // (0.4 %) and the interval would start at 25
        let mut agents = vec![agent(20, &[0.0]), agent(20, &[100.0, 100.0, 100.0])];
        agents.extend(std::iter::repeat_n(agent(20, &[]), 18));
        let i = pooled_interval(&agents).unwrap();
        assert_eq!(i.estimate, 75.0);
        assert_eq!((i.lo, i.hi), (0.0, 100.0), "{i:?}");
        // the same draws again: the same bits
        assert_eq!(pooled_interval(&agents).unwrap(), i);
        // 30 agents alike, each with 2 runs of 100 out of view, at 10 and 11 %: an interval
        // around 10.5 as wide as about 60 draws of 10 or 11 make it (± 0.13), well inside
        let alike = vec![agent(100, &[10.0, 11.0]); 30];
        let j = pooled_interval(&alike).unwrap();
        assert_eq!(j.estimate, 10.5);
        assert!(j.lo > 10.2 && j.hi < 10.8 && j.hi - j.lo < 0.4, "{j:?}");
        assert!(j.lo < j.estimate && j.estimate < j.hi, "{j:?}");
        // the second stage: one agent among many alike draws the spread of its own runs too
        let mut mixed = vec![agent(100, &[0.0]); 29];
        mixed.push(agent(100, &[0.0, 100.0]));
        let m = pooled_interval(&mixed).unwrap();
        assert!((m.estimate - 100.0 / 31.0).abs() < 1e-12, "{m:?}");
        assert!(m.hi > m.estimate && m.lo < m.estimate, "{m:?}");
    }

    #[test]
    fn a_single_run_out_of_view_is_one_run() {
        let f = |k, agents, ci| RecoveryFigures {
            ro: None,
            seeds_low: (1, 1),
            pooled_out: (k, Some(5.0)),
            pooled_ci: (agents, ci),
        };
        assert_eq!(f(1, 1, None).cells()[2], "5.00 (1 run)");
        assert_eq!(f(2, 1, None).cells()[2], "5.00 (2 runs, 1 agent)");
        assert_eq!(f(0, 0, None).cells()[2], "no such runs");
        let i = Interval {
            estimate: 5.0,
            lo: 1.0,
            hi: 12.5,
        };
        assert_eq!(
            f(3, 2, Some(i)).cells()[2],
            "5.00 [1.00, 12.50] (3 runs, 2 agents)"
        );
    }

    #[test]
    fn the_held_out_cuts_are_off_the_training_grid() {
        use aerotrack_ppo::train::{CUT_STARTS, LONG_CUT_LENGTHS};
        for (start, end) in HELD_OUT_CUTS {
            assert!(!CUT_STARTS.contains(&start), "{start}");
            assert!(!LONG_CUT_LENGTHS.contains(&(end - start)), "{start}–{end}");
        }
        let longest = LONG_CUT_LENGTHS.iter().max().copied().unwrap_or_default();
        for (k, (start, end)) in HELD_OUT_CUTS.into_iter().enumerate() {
            // the judged cuts are within the training lengths; the rest beyond them
            assert_eq!(k < JUDGED_CUTS, end - start < longest, "{start}–{end}");
        }
    }
}

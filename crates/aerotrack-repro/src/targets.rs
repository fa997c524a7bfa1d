//! What the agent must show beyond the paper's verdicts (`docs/MODEL.md` §6, "The agent's
//! targets"): a CLE in degrees below PID's in every scenario (Wilcoxon on per-episode
//! means, Cliff's δ large) and within 1.5× of `predictive`, the paper's image quality, a
//! total Ro of at most 10 % and below every PID variant's, each met by at least 4 of 5
//! seeds on their own; and what the agent does while the signal is cut. Computed per seed
//! from the records of [`Runs`], for any recipe's agents.

use aerotrack_eval::EpisodeRecord;
use aerotrack_stats::{CliffOptions, WilcoxonOptions, cliff_delta, wilcoxon};

use crate::claims::{ALPHA, Analysis, LARGE_DELTA, P_STEPS};
use crate::pipeline::Runs;
use aerotrack_registry::error::{Result, ToolError};

/// The agent's CLE may be at most this multiple of `predictive`'s in every scenario.
pub const PREDICTIVE_RATIO: f64 = 1.5;
/// The largest total Ro (%) the robustness target allows.
pub const RO_MAX_PCT: f64 = 10.0;
/// The seeds (of five) that must meet a target on their own.
pub const SEEDS_NEEDED: usize = 4;
/// The PID variants whose Ro the agent's must be below.
pub const PID_VARIANTS: [&str; 3] = ["pid", "pid-reset", "pid-corner"];
/// The targets, in the order of [`SeedTargets::met`].
pub const TARGETS: [&str; 4] = [
    "stability: CLE ° below PID's in every scenario (Wilcoxon p < 0.05 on per-episode means, Cliff's δ ≤ −0.474)",
    "stability: CLE ° within 1.5× predictive's in every scenario",
    "image quality: mean p̄ ≥ 0.9 by frame 60 and over the last 100 frames",
    "robustness: total Ro ≤ 10 % and below every PID variant's",
];

/// One stability scenario of one seed.
#[derive(Clone, Debug)]
pub struct StabilityCell {
    /// The scenario.
    pub scenario: String,
    /// Mean over the episodes of each episode's mean CLE in degrees: the agent, PID,
    /// `predictive`.
    pub means: (f64, f64, f64),
    /// Paired episodes.
    pub pairs: usize,
    /// Two-sided Wilcoxon signed-rank p of the per-episode means, agent against PID.
    pub p: Option<f64>,
    /// Cliff's δ of the agent's per-episode means against PID's (< 0: the agent's lower).
    pub delta: Option<f64>,
}

impl StabilityCell {
    /// Below PID's: lower mean, p < 0.05 and δ large.
    pub fn below_pid(&self) -> bool {
        self.means.0 < self.means.1
            && self.p.is_some_and(|p| p < ALPHA)
            && self.delta.is_some_and(|d| d <= -LARGE_DELTA)
    }
    /// Within [`PREDICTIVE_RATIO`] of `predictive`'s.
    pub fn within_predictive(&self) -> bool {
        self.means.0 <= PREDICTIVE_RATIO * self.means.2
    }
}

/// What a controller does while the signal is cut, averaged over the robustness runs.
#[derive(Clone, Debug, Default)]
pub struct CutBehaviour {
    /// Mean zoom at the last frame before the cut.
    pub zoom_before: f64,
    /// Mean zoom at the cut's last frame.
    pub zoom_end: f64,
    /// Mean angle (degrees) the optical axis turned between those two frames.
    pub turn_deg: f64,
    /// Mean CLE in degrees at the cut's last frame, over the runs with the vehicle behind
    /// the image plane excluded.
    pub cle_end_deg: f64,
    /// Share (%) of the runs with the vehicle out of view when the signal returns.
    pub out_fov_pct: f64,
    /// Runs averaged.
    pub runs: usize,
}

/// Every target figure of one seed.
#[derive(Clone, Debug)]
pub struct SeedTargets {
    /// Per stability scenario.
    pub stability: Vec<StabilityCell>,
    /// The first frame with mean p̄ ≥ 0.9, and the mean over the last 100 frames.
    pub image_quality: (Option<u32>, f64),
    /// The agent's total Ro (%).
    pub ro: f64,
    /// Each PID variant's total Ro (%), in [`PID_VARIANTS`] order.
    pub pid_ro: Vec<f64>,
    /// `predictive`'s total Ro (%).
    pub predictive_ro: f64,
    /// The agent during the cut.
    pub cut: CutBehaviour,
}

fn index(runs: &Runs, name: &str) -> Result<usize> {
    runs.names
        .iter()
        .position(|n| n == name)
        .ok_or_else(|| ToolError::Inconsistent(format!("no records of {name}")))
}

/// Each episode's mean CLE in degrees over its frames with the vehicle in view, by
/// (scenario, episode) as the records come.
fn episode_means(records: &[EpisodeRecord], scenario: &str) -> Vec<Option<f64>> {
    records
        .iter()
        .filter(|r| r.scenario == scenario)
        .map(|r| {
            let v: Vec<f64> = r
                .frames()
                .filter(|s| s.visible)
                .filter_map(|s| s.cle_deg)
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The angle between two camera directions given by pan and tilt (degrees).
fn turn(pan0: f64, tilt0: f64, pan1: f64, tilt1: f64) -> f64 {
    let dir = |pan: f64, tilt: f64| {
        let (sp, cp) = libm::sincos(pan.to_radians());
        let (st, ct) = libm::sincos(tilt.to_radians());
        [ct * cp, ct * sp, st]
    };
    let (a, b) = (dir(pan0, tilt0), dir(pan1, tilt1));
    let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    libm::acos(dot.clamp(-1.0, 1.0)).to_degrees()
}

/// What the controller of `records` did over the cut [`start`, `end`).
pub fn cut_behaviour(records: &[EpisodeRecord], start: u32, end: u32) -> CutBehaviour {
    let (mut zb, mut ze, mut tu, mut cle, mut out) = (vec![], vec![], vec![], vec![], 0usize);
    for r in records {
        let at = |t: u32| r.steps.iter().find(|s| s.step == t);
        let (Some(b), Some(e)) = (at(start - 1), at(end - 1)) else {
            continue;
        };
        zb.push(b.zoom);
        ze.push(e.zoom);
        tu.push(turn(b.pan_deg, b.tilt_deg, e.pan_deg, e.tilt_deg));
        if let Some(c) = e.cle_deg {
            cle.push(c);
        }
        if at(end).is_some_and(|s| !s.visible) {
            out += 1;
        }
    }
    CutBehaviour {
        zoom_before: mean(&zb),
        zoom_end: mean(&ze),
        turn_deg: mean(&tu),
        cle_end_deg: mean(&cle),
        out_fov_pct: 100.0 * out as f64 / records.len().max(1) as f64,
        runs: records.len(),
    }
}

/// The targets of one seed: `runs` (the agent first, as `ppo`) and its `analysis`.
///
/// # Errors
/// A baseline missing from the records, or a statistic that cannot be computed.
pub fn seed_targets(runs: &Runs, analysis: &Analysis) -> Result<SeedTargets> {
    let (pid, predictive) = (index(runs, "pid")?, index(runs, "predictive")?);
    let mut stability = Vec::new();
    for row in &analysis.rows {
        let s = &row.scenario;
        let a = episode_means(&runs.stability[0], s);
        let b = episode_means(&runs.stability[pid], s);
        let c = episode_means(&runs.stability[predictive], s);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for (u, v) in a.iter().zip(&b) {
            if let (Some(u), Some(v)) = (u, v) {
                x.push(*u);
                y.push(*v);
            }
        }
        let c: Vec<f64> = c.into_iter().flatten().collect();
        let p = wilcoxon(&x, Some(&y), &WilcoxonOptions::default())
            .ok()
            .map(|w| w.pvalue);
        let delta = cliff_delta(&x, &y, &CliffOptions::default())
            .ok()
            .map(|d| d.estimate);
        stability.push(StabilityCell {
            scenario: s.clone(),
            means: (mean(&x), mean(&y), mean(&c)),
            pairs: x.len(),
            p,
            delta,
        });
    }
    let ro_of = |i: usize| analysis.ro[i].total.ro_pct.unwrap_or(f64::NAN);
    let pid_ro = PID_VARIANTS
        .iter()
        .map(|n| index(runs, n).map(ro_of))
        .collect::<Result<Vec<_>>>()?;
    let cut = aerotrack_sim::SignalCut::PAPER;
    Ok(SeedTargets {
        stability,
        image_quality: (analysis.iq[0].step_to_target, analysis.iq[0].tail_mean),
        ro: ro_of(0),
        pid_ro,
        predictive_ro: ro_of(predictive),
        cut: cut_behaviour(&runs.robustness[0], cut.start_step, cut.end_step),
    })
}

impl SeedTargets {
    /// Whether this seed meets each of [`TARGETS`].
    pub fn met(&self) -> [bool; 4] {
        let (first, tail) = self.image_quality;
        [
            self.stability.iter().all(StabilityCell::below_pid),
            self.stability.iter().all(StabilityCell::within_predictive),
            first.is_some_and(|f| f <= P_STEPS) && tail >= 0.9,
            self.ro <= RO_MAX_PCT && self.pid_ro.iter().all(|p| self.ro < *p),
        ]
    }
}

/// The seeds of `n` that must meet a target: [`SEEDS_NEEDED`] of five, the same share
/// (rounded up) of fewer or more.
pub fn seeds_needed(n: usize) -> usize {
    (SEEDS_NEEDED * n).div_ceil(5)
}

/// How many of `seeds` meet each target.
pub fn seeds_meeting(seeds: &[SeedTargets]) -> [usize; 4] {
    let mut n = [0; 4];
    for s in seeds {
        for (k, m) in s.met().iter().enumerate() {
            n[k] += usize::from(*m);
        }
    }
    n
}

fn iqm_of(v: &[f64]) -> Option<f64> {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    aerotrack_stats::iqm(&v).ok()
}

fn mark(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The page section: each target per seed and over the seeds for ours and for the paper's
/// training (`seeds` their training seeds), the stability cells and the robustness figures
/// per seed, and what ours, the paper's training and the `baselines` do during the cut.
pub fn section(
    ours: &[SeedTargets],
    paper: &[SeedTargets],
    seeds: &[u64],
    baselines: &[(String, CutBehaviour)],
) -> String {
    use crate::report::{interval, interval_text, opt, text_table};
    use std::fmt::Write as _;
    let n = ours.len();
    let need = seeds_needed(n);
    let pairs = ours
        .first()
        .and_then(|t| t.stability.first())
        .map_or(0, |c| c.pairs);
    let runs = ours.first().map_or(0, |t| t.cut.runs);
    let mut s = format!(
        "Beyond the paper's verdicts, our agent (recipe `ours`) must meet these targets; each \
         is met when at least {need} of the {n} seeds meet it on their own. The per-episode \
         means are each episode's mean CLE in degrees over its frames with the vehicle in \
         view ({pairs} paired episodes per scenario).\n\n"
    );
    let (mo, mp) = (seeds_meeting(ours), seeds_meeting(paper));
    let mut headers: Vec<String> = vec!["target".into()];
    headers.extend(seeds.iter().map(|k| format!("ours, seed {k}")));
    headers.push("ours: seeds meeting it".into());
    headers.push("met (ours)".into());
    headers.push("the paper's training: seeds meeting it".into());
    let rows: Vec<Vec<String>> = TARGETS
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let mut r = vec![(*t).to_string()];
            r.extend(ours.iter().map(|x| mark(x.met()[k]).to_string()));
            r.push(format!("{} of {n}", mo[k]));
            r.push(format!("**{}**", mark(mo[k] >= need)));
            r.push(format!("{} of {}", mp[k], paper.len()));
            r
        })
        .collect();
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    s += &text_table(&refs, &rows);
    s += "\nStability per scenario (ours as the IQM over the seeds with its 95 % interval; the \
          paper's training as the IQM; per-episode means):\n\n";
    let cells = ours.first().map_or(0, |t| t.stability.len());
    let rows: Vec<Vec<String>> = (0..cells)
        .map(|c| {
            let col = |ts: &[SeedTargets], f: &dyn Fn(&StabilityCell) -> f64| -> Vec<f64> {
                ts.iter().map(|t| f(&t.stability[c])).collect()
            };
            let o = col(ours, &|x| x.means.0);
            let first = &ours[0].stability[c];
            let below = ours.iter().filter(|t| t.stability[c].below_pid()).count();
            let within = ours
                .iter()
                .filter(|t| t.stability[c].within_predictive())
                .count();
            let ratio = iqm_of(&o).map(|v| v / first.means.2);
            let p = col(ours, &|x| x.p.unwrap_or(f64::NAN));
            let d = col(ours, &|x| x.delta.unwrap_or(f64::NAN));
            vec![
                first.scenario.clone(),
                interval_text(interval(std::slice::from_ref(&o), 300 + c as u64), 4),
                opt(iqm_of(&col(paper, &|x| x.means.0)), 4),
                format!("{:.4}", first.means.1),
                format!("{:.4}", first.means.2),
                opt(ratio, 2),
                opt(iqm_of(&p).map(|v| v.max(0.0)), 4),
                opt(iqm_of(&d), 3),
                format!("{below} of {n}"),
                format!("{within} of {n}"),
            ]
        })
        .collect();
    s += &text_table(
        &[
            "scenario",
            "ours",
            "paper's training",
            "pid",
            "predictive",
            "ours / predictive",
            "Wilcoxon p, ours vs pid (IQM)",
            "Cliff's δ, ours vs pid (IQM)",
            "seeds below pid",
            "seeds within 1.5× predictive",
        ],
        &rows,
    );
    s += "\nRobustness, total Ro (%) per seed:\n\n";
    let mut rows = Vec::new();
    for (name, ts) in [("ours", ours), ("the paper's training", paper)] {
        let mut r = vec![name.to_string()];
        r.extend(ts.iter().map(|t| format!("{:.2}", t.ro)));
        let v: Vec<f64> = ts.iter().map(|t| t.ro).collect();
        r.push(interval_text(interval(&[v], 320), 2));
        rows.push(r);
    }
    let mut headers: Vec<String> = vec!["agent".into()];
    headers.extend(seeds.iter().map(|k| format!("seed {k}")));
    headers.push("IQM [95 % CI]".into());
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    s += &text_table(&refs, &rows);
    if let Some(t) = ours.first() {
        let _ = write!(
            s,
            "\nThe baselines' total Ro: {}; `predictive` {:.2} %. The target asks for an Ro \
             below every PID variant's, which no agent can meet where a PID variant's is 0.\n",
            PID_VARIANTS
                .iter()
                .zip(&t.pid_ro)
                .map(|(n, r)| format!("`{n}` {r:.2} %"))
                .collect::<Vec<_>>()
                .join(", "),
            t.predictive_ro
        );
    }
    let _ = write!(
        s,
        "\nDuring the cut (frames 100–119; means over the {runs} robustness runs; the agents \
         as the IQM over the seeds): the zoom before and at the end of the cut, how far the optical \
          axis turned, the CLE at the cut's last frame, and the runs with the vehicle out of \
         view when the signal returns. A camera that holds turns 0°; one that follows the \
         drift keeps the CLE near its value before the cut.\n\n"
    );
    let mut rows = Vec::new();
    for (name, ts) in [("ours", ours), ("the paper's training", paper)] {
        let q = |f: &dyn Fn(&CutBehaviour) -> f64| -> Option<f64> {
            iqm_of(&ts.iter().map(|t| f(&t.cut)).collect::<Vec<_>>())
        };
        rows.push(vec![
            name.to_string(),
            opt(q(&|c| c.zoom_before), 1),
            opt(q(&|c| c.zoom_end), 1),
            opt(q(&|c| c.turn_deg), 3),
            opt(q(&|c| c.cle_end_deg), 3),
            opt(q(&|c| c.out_fov_pct), 1),
        ]);
    }
    for (name, c) in baselines {
        rows.push(vec![
            format!("`{name}`"),
            format!("{:.1}", c.zoom_before),
            format!("{:.1}", c.zoom_end),
            format!("{:.3}", c.turn_deg),
            format!("{:.3}", c.cle_end_deg),
            format!("{:.1}", c.out_fov_pct),
        ]);
    }
    s += &text_table(
        &[
            "controller",
            "zoom at frame 99",
            "zoom at frame 119",
            "axis turned (°)",
            "CLE ° at frame 119",
            "outFoV at frame 120 (%)",
        ],
        &rows,
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turn_is_the_angle_between_the_two_axes() {
        assert!(turn(10.0, -30.0, 10.0, -30.0).abs() < 1e-6);
        assert!((turn(0.0, -30.0, 0.0, -31.0) - 1.0).abs() < 1e-9);
        // at tilt −60° a pan step of 2° turns the axis by about 1°
        assert!((turn(0.0, -60.0, 2.0, -60.0) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn a_seed_meets_a_target_only_when_every_scenario_does() {
        let cell = |ppo: f64, p: f64, d: f64| StabilityCell {
            scenario: "s".into(),
            means: (ppo, 0.05, 0.06),
            pairs: 30,
            p: Some(p),
            delta: Some(d),
        };
        let mut t = SeedTargets {
            stability: vec![cell(0.04, 1e-6, -0.9), cell(0.045, 1e-3, -0.6)],
            image_quality: (Some(15), 0.98),
            ro: 2.0,
            pid_ro: vec![3.0, 4.0, 100.0],
            predictive_ro: 0.0,
            cut: CutBehaviour::default(),
        };
        assert_eq!(t.met(), [true, true, true, true]);
        t.stability.push(cell(0.095, 1e-6, -0.9));
        // lower mean than PID fails; 0.095 > 1.5 × 0.06 fails too
        assert_eq!(t.met(), [false, false, true, true]);
        t.stability.pop();
        t.stability.push(cell(0.04, 0.2, -0.9));
        assert!(!t.met()[0]);
        t.stability.pop();
        t.pid_ro[0] = 0.0;
        assert!(!t.met()[3], "an Ro of 2 % is not below PID's 0 %");
        t.image_quality = (Some(61), 0.98);
        assert!(!t.met()[2]);
        assert_eq!(seeds_meeting(&[t.clone(), t]), [2, 2, 0, 0]);
    }
}

//! What the agent must show beyond the paper's verdicts (`docs/MODEL.md` §6, "The agent's
//! targets"): a CLE in degrees below PID's in every scenario (Wilcoxon on per-episode
//! means, Cliff's δ large) and within 1.5× of `predictive`, the paper's image quality, a
//! total Ro of at most 10 % and below every PID variant's, each met by at least 4 of 5
//! seeds on their own; and what the agent does while the signal is cut. Computed per seed
//! from the records of [`Runs`], for any recipe's agents.

use aerotrack_eval::EpisodeRecord;
use aerotrack_stats::{CliffOptions, WilcoxonOptions, cliff_delta, wilcoxon};

use crate::analysis::claims::{ALPHA, Analysis, LARGE_DELTA, P_STEPS};
use crate::stages::Runs;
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

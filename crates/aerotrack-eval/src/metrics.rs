//! The metrics of the paper's §4 and of the field, computed from records alone.
//!
//! Conventions (also in `docs/EVAL.md`):
//! - Frame 0 is the reset frame (50×, aimed exactly at the vehicle). The CLE samples, the
//!   lost-frame share, AR, EL and the success rate count frames 1..=N (the paper's "30
//!   episodes, i.e. 12000 steps"); the image-quality curve starts at frame 0.
//! - CLE statistics use the frames in which the vehicle is visible by ground truth (its
//!   centroid projects inside the image); the lost-frame share counts the others.
//! - AR is the sum of the N rewards; EL is the step at which Algorithm 1's early stop would
//!   have ended the episode (r_sum < −2 with each reward clipped to [−0.01, 0.02]), N if it
//!   never fires: evaluation episodes always run all N steps, EL says how many a training
//!   episode would have lasted. The success rate is the share of frames 1..=N in view.
//! - Robustness: the class is decided at the frame where the signal comes back (120) by
//!   ground truth; Ro counts the frames after it (121..=N) with the vehicle out of view by
//!   ground truth. Detector misses while in view, and all frames without a detection
//!   (f = 0), are reported beside it.

use aerotrack_stats::quantile;
use serde::{Deserialize, Serialize};

use crate::error::{EvalError, Result, stats};
use crate::record::{CleUnit, EpisodeRecord};

/// Algorithm 1 (the paper §3.3): positive rewards count at most this much toward r_sum.
pub const R_SUM_CLIP_POSITIVE: f64 = 0.02;
/// Algorithm 1: negative rewards count at least this much toward r_sum.
pub const R_SUM_CLIP_NEGATIVE: f64 = -0.01;
/// Algorithm 1: the episode stops when r_sum falls below this.
pub const R_SUM_STOP: f64 = -2.0;
/// The image-quality target of §4.2 ("close to 1"): the first step the mean p̄ reaches it.
pub const IMAGE_QUALITY_TARGET: f64 = 0.9;
/// The image-quality tail: the mean p̄ over the last 100 steps.
pub const IMAGE_QUALITY_TAIL: u32 = 100;

/// Mean of a slice in order (NaN when empty).
pub(crate) fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The paper's usual per-episode metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// Frames after the reset frame (N).
    pub frames: u32,
    /// Of those, frames with the vehicle visible by ground truth.
    pub visible_frames: u32,
    /// AR: the sum of the rewards of frames 1..=N.
    pub accumulated_reward: f64,
    /// EL: the step at which Algorithm 1's r_sum early stop would fire, N if never.
    pub episode_length: u32,
    /// Share of frames 1..=N with the vehicle in view (NaN for an episode without frames).
    pub success_rate: f64,
}

/// AR, EL and the success rate of one episode.
pub fn episode_metrics(episode: &EpisodeRecord) -> EpisodeMetrics {
    let mut frames = 0;
    let mut visible = 0;
    let mut ar = 0.0;
    let mut r_sum = 0.0;
    let mut stop = None;
    for s in episode.frames() {
        frames += 1;
        visible += u32::from(s.visible);
        let r = s.reward.unwrap_or(0.0);
        ar += r;
        r_sum += if r > 0.0 {
            r.min(R_SUM_CLIP_POSITIVE)
        } else {
            r.max(R_SUM_CLIP_NEGATIVE)
        };
        if stop.is_none() && r_sum < R_SUM_STOP {
            stop = Some(s.step);
        }
    }
    EpisodeMetrics {
        frames,
        visible_frames: visible,
        accumulated_reward: ar,
        episode_length: stop.unwrap_or(frames),
        success_rate: f64::from(visible) / f64::from(frames),
    }
}

/// Mean and median of a CLE sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CleSummary {
    /// Number of samples.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median (type-7 quantile at 0.5).
    pub median: f64,
}

/// Mean and median of `values`; `None` when empty.
///
/// # Errors
/// [`EvalError::Stats`] for a non-finite value.
pub fn cle_summary(values: &[f64]) -> Result<Option<CleSummary>> {
    if values.is_empty() {
        return Ok(None);
    }
    let median = quantile(values, 0.5).map_err(|e| stats("median CLE", e))?;
    Ok(Some(CleSummary {
        n: values.len(),
        mean: mean(values),
        median,
    }))
}

/// The visible-frame CLE samples (frames 1..=N) of the episodes of `scenario`, in episode
/// then frame order.
pub fn visible_cles(records: &[EpisodeRecord], scenario: &str, unit: CleUnit) -> Vec<f64> {
    records
        .iter()
        .filter(|e| e.scenario == scenario)
        .flat_map(|e| e.frames().filter_map(move |s| s.visible_cle(unit)))
        .collect()
}

/// The visible-frame CLE samples (frames 1..=N) of one episode.
pub fn visible_cles_of(episode: &EpisodeRecord, unit: CleUnit) -> Vec<f64> {
    episode
        .frames()
        .filter_map(|s| s.visible_cle(unit))
        .collect()
}

/// The scenarios present in `records`, in order of first appearance.
pub fn scenarios_in(records: &[EpisodeRecord]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for e in records {
        if !names.contains(&e.scenario) {
            names.push(e.scenario.clone());
        }
    }
    names
}

/// The one controller of `records`.
///
/// # Errors
/// [`EvalError::NoRecords`] when empty, [`EvalError::Inconsistent`] when they mix
/// controllers.
pub fn controller_of(records: &[EpisodeRecord]) -> Result<String> {
    let first = records
        .first()
        .ok_or_else(|| EvalError::NoRecords("no episodes".into()))?;
    if let Some(other) = records.iter().find(|e| e.controller != first.controller) {
        return Err(EvalError::Inconsistent(format!(
            "records mix controllers '{}' and '{}'",
            first.controller, other.controller
        )));
    }
    Ok(first.controller.clone())
}

/// One controller's stability figures in one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioSummary {
    /// The controller.
    pub controller: String,
    /// The scenario.
    pub scenario: String,
    /// Episodes.
    pub episodes: usize,
    /// Frames 1..=N over all episodes.
    pub frames: usize,
    /// Of those, frames with the vehicle visible.
    pub visible_frames: usize,
    /// CLE in pixels over the visible frames; `None` when there are none.
    pub cle_px: Option<CleSummary>,
    /// CLE in degrees over the visible frames.
    pub cle_deg: Option<CleSummary>,
    /// Lost frames (not visible) / frames.
    pub lost_share: f64,
    /// Episodes with at least one lost frame.
    pub episodes_with_loss: usize,
    /// Mean AR over the episodes.
    pub accumulated_reward: f64,
    /// Mean EL over the episodes.
    pub episode_length: f64,
    /// Mean tracking success rate over the episodes.
    pub success_rate: f64,
    /// Mean zoom over the frames.
    pub mean_zoom: f64,
}

/// The stability summary of one scenario from one controller's records.
///
/// # Errors
/// [`EvalError::NoRecords`] when no episode of `scenario` has a frame after the reset
/// frame; [`EvalError::Inconsistent`] when the records mix controllers.
pub fn summarize(records: &[EpisodeRecord], scenario: &str) -> Result<ScenarioSummary> {
    let eps: Vec<&EpisodeRecord> = records.iter().filter(|e| e.scenario == scenario).collect();
    let controller = match eps.first() {
        None => {
            return Err(EvalError::NoRecords(format!(
                "no episode of scenario '{scenario}'"
            )));
        }
        Some(e) => e.controller.clone(),
    };
    if let Some(other) = eps.iter().find(|e| e.controller != controller) {
        return Err(EvalError::Inconsistent(format!(
            "scenario '{scenario}' mixes controllers '{controller}' and '{}'",
            other.controller
        )));
    }
    let metrics: Vec<EpisodeMetrics> = eps.iter().map(|e| episode_metrics(e)).collect();
    let frames: usize = metrics.iter().map(|m| m.frames as usize).sum();
    if frames == 0 {
        return Err(EvalError::NoRecords(format!(
            "scenario '{scenario}' has no frame after the reset frame"
        )));
    }
    let visible: usize = metrics.iter().map(|m| m.visible_frames as usize).sum();
    let zooms: Vec<f64> = eps
        .iter()
        .flat_map(|e| e.frames().map(|s| s.zoom))
        .collect();
    let of = |f: &dyn Fn(&EpisodeMetrics) -> f64| mean(&metrics.iter().map(f).collect::<Vec<_>>());
    Ok(ScenarioSummary {
        controller,
        scenario: scenario.to_string(),
        episodes: eps.len(),
        frames,
        visible_frames: visible,
        cle_px: cle_summary(&visible_cles(records, scenario, CleUnit::Px))?,
        cle_deg: cle_summary(&visible_cles(records, scenario, CleUnit::Deg))?,
        lost_share: (frames - visible) as f64 / frames as f64,
        episodes_with_loss: metrics
            .iter()
            .filter(|m| m.visible_frames < m.frames)
            .count(),
        accumulated_reward: of(&|m| m.accumulated_reward),
        episode_length: of(&|m| f64::from(m.episode_length)),
        success_rate: of(&|m| m.success_rate),
        mean_zoom: mean(&zooms),
    })
}

/// [`summarize`] for every scenario in the records, in order of first appearance.
///
/// # Errors
/// As [`summarize`].
pub fn summarize_all(records: &[EpisodeRecord]) -> Result<Vec<ScenarioSummary>> {
    scenarios_in(records)
        .iter()
        .map(|s| summarize(records, s))
        .collect()
}

/// The image-quality protocol's figures for one controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImageQuality {
    /// The controller.
    pub controller: String,
    /// Episodes averaged.
    pub episodes: usize,
    /// Mean p̄ at each frame (index = frame, 0 = reset frame).
    pub curve: Vec<f64>,
    /// Mean p̄ at the reset frame (the paper: ≈ 0.123 at 50×).
    pub at_start: f64,
    /// Frames in the tail.
    pub tail_steps: u32,
    /// Mean of the curve over the tail (the last `tail_steps` frames).
    pub tail_mean: f64,
    /// The target.
    pub target: f64,
    /// The first frame at which the mean curve reaches the target; `None` if never.
    pub step_to_target: Option<u32>,
}

/// The mean p̄ curve of one controller's episodes (all of the same length, frames numbered
/// 0..=N), its value at frame 0, its mean over the last `tail` frames (frames
/// max(1, N − tail + 1)..=N) and the first frame at which it reaches `target`.
///
/// # Errors
/// [`EvalError::NoRecords`] without episodes; [`EvalError::Inconsistent`] when episodes
/// differ in length, are not numbered 0..=N, have no frame after the reset frame, or mix
/// controllers.
pub fn image_quality(records: &[EpisodeRecord], tail: u32, target: f64) -> Result<ImageQuality> {
    let controller = controller_of(records)?;
    let len = records[0].steps.len();
    for e in records {
        if e.steps.len() != len {
            return Err(EvalError::Inconsistent(format!(
                "episode {} of '{}' has {} frames, episode {} of '{}' has {len}",
                e.episode,
                e.scenario,
                e.steps.len(),
                records[0].episode,
                records[0].scenario
            )));
        }
        if let Some((t, s)) = e
            .steps
            .iter()
            .enumerate()
            .find(|(t, s)| s.step as usize != *t)
        {
            return Err(EvalError::Inconsistent(format!(
                "episode {} of '{}': record {t} is frame {}, expected frame {t}",
                e.episode, e.scenario, s.step
            )));
        }
    }
    if len < 2 {
        return Err(EvalError::Inconsistent(
            "episodes have no frame after the reset frame".into(),
        ));
    }
    let curve: Vec<f64> = (0..len)
        .map(|t| {
            mean(
                &records
                    .iter()
                    .map(|e| e.steps[t].teacher_p)
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let last = len - 1;
    let tail = (tail.max(1) as usize).min(last);
    let tail_mean = mean(&curve[len - tail..]);
    Ok(ImageQuality {
        controller,
        episodes: records.len(),
        at_start: curve[0],
        tail_steps: tail as u32,
        tail_mean,
        target,
        step_to_target: curve.iter().position(|p| *p >= target).map(|t| t as u32),
        curve,
    })
}

/// Whether the vehicle is in the field of view when the signal comes back (§4.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum FovClass {
    /// Still in view at the return frame.
    #[serde(rename = "inFoV")]
    InFov,
    /// Out of view at the return frame.
    #[serde(rename = "outFoV")]
    OutFov,
}

impl FovClass {
    /// The paper's names, `inFoV` and `outFoV`.
    pub fn as_str(self) -> &'static str {
        match self {
            FovClass::InFov => "inFoV",
            FovClass::OutFov => "outFoV",
        }
    }
}

/// One robustness run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobustnessRun {
    /// Run index.
    pub episode: u32,
    /// Its seed.
    pub seed: u64,
    /// The class at the return frame, by ground truth.
    pub class: FovClass,
    /// Frames after the return frame (N − 120).
    pub frames_after: u32,
    /// Ro: % of those frames with the vehicle out of view by ground truth.
    pub ro_pct: f64,
    /// % of those frames with the vehicle in view but not detected (not counted in Ro).
    pub miss_pct: f64,
    /// % of those frames without a detection, f = 0 (out of view or missed).
    pub no_signal_pct: f64,
}

/// Classifies one run at `return_frame` and measures Ro over the frames after it.
///
/// # Errors
/// [`EvalError::Inconsistent`] when the episode has no frame `return_frame` or none after it.
pub fn robustness_run(episode: &EpisodeRecord, return_frame: u32) -> Result<RobustnessRun> {
    let at = episode
        .steps
        .iter()
        .find(|s| s.step == return_frame)
        .ok_or_else(|| {
            EvalError::Inconsistent(format!(
                "robustness run {} has no frame {return_frame}",
                episode.episode
            ))
        })?;
    let (mut n, mut out, mut miss, mut none) = (0u32, 0u32, 0u32, 0u32);
    for s in episode.steps.iter().filter(|s| s.step > return_frame) {
        n += 1;
        out += u32::from(!s.visible);
        miss += u32::from(s.visible && !s.detected);
        none += u32::from(!s.detected);
    }
    if n == 0 {
        return Err(EvalError::Inconsistent(format!(
            "robustness run {} has no frame after frame {return_frame}",
            episode.episode
        )));
    }
    let pct = |k: u32| 100.0 * f64::from(k) / f64::from(n);
    Ok(RobustnessRun {
        episode: episode.episode,
        seed: episode.seed,
        class: if at.visible {
            FovClass::InFov
        } else {
            FovClass::OutFov
        },
        frames_after: n,
        ro_pct: pct(out),
        miss_pct: pct(miss),
        no_signal_pct: pct(none),
    })
}

/// Means over the runs of one class (or all runs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassSummary {
    /// Number of runs.
    pub runs: usize,
    /// Mean Ro (%); `None` without runs.
    pub ro_pct: Option<f64>,
    /// Mean share of in-view detector misses (%).
    pub miss_pct: Option<f64>,
    /// Mean share of frames with f = 0 (%).
    pub no_signal_pct: Option<f64>,
}

impl ClassSummary {
    fn of<'a>(runs: impl Iterator<Item = &'a RobustnessRun>) -> Self {
        let runs: Vec<&RobustnessRun> = runs.collect();
        let m = |f: fn(&RobustnessRun) -> f64| {
            (!runs.is_empty()).then(|| mean(&runs.iter().map(|r| f(r)).collect::<Vec<_>>()))
        };
        Self {
            runs: runs.len(),
            ro_pct: m(|r| r.ro_pct),
            miss_pct: m(|r| r.miss_pct),
            no_signal_pct: m(|r| r.no_signal_pct),
        }
    }
}

/// The robustness protocol's figures for one controller (the paper's Table 3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Robustness {
    /// The controller.
    pub controller: String,
    /// The frame at which the signal comes back and runs are classified.
    pub return_frame: u32,
    /// Every run, in order.
    pub runs: Vec<RobustnessRun>,
    /// The inFoV runs.
    pub in_fov: ClassSummary,
    /// The outFoV runs.
    pub out_fov: ClassSummary,
    /// All runs ("Total").
    pub total: ClassSummary,
}

/// Table 3 for one controller's robustness runs.
///
/// # Errors
/// As [`robustness_run`], and [`EvalError::NoRecords`] / [`EvalError::Inconsistent`] as
/// [`controller_of`].
pub fn robustness(records: &[EpisodeRecord], return_frame: u32) -> Result<Robustness> {
    let controller = controller_of(records)?;
    let runs = records
        .iter()
        .map(|e| robustness_run(e, return_frame))
        .collect::<Result<Vec<_>>>()?;
    Ok(Robustness {
        controller,
        return_frame,
        in_fov: ClassSummary::of(runs.iter().filter(|r| r.class == FovClass::InFov)),
        out_fov: ClassSummary::of(runs.iter().filter(|r| r.class == FovClass::OutFov)),
        total: ClassSummary::of(runs.iter()),
        runs,
    })
}

/// One column of the paper's Table 3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperTable3 {
    /// The method.
    pub method: &'static str,
    /// inFoV mean Ro (%).
    pub in_fov_pct: f64,
    /// inFoV runs.
    pub in_fov_runs: usize,
    /// outFoV mean Ro (%).
    pub out_fov_pct: f64,
    /// outFoV runs.
    pub out_fov_runs: usize,
    /// Mean Ro over all 50 runs (%).
    pub total_pct: f64,
}

/// The paper's Table 3 (§4.2): PID and the paper's method.
pub const PAPER_TABLE3: [PaperTable3; 2] = [
    PaperTable3 {
        method: "PID",
        in_fov_pct: 0.20,
        in_fov_runs: 9,
        out_fov_pct: 95.69,
        out_fov_runs: 41,
        total_pct: 78.50,
    },
    PaperTable3 {
        method: "Ours",
        in_fov_pct: 0.12,
        in_fov_runs: 6,
        out_fov_pct: 2.84,
        out_fov_runs: 44,
        total_pct: 2.51,
    },
];

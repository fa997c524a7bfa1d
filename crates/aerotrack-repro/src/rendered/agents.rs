//! The paper's pipeline closed (issue 29, item 4): agents of `ours` trained engine-free with
//! the SRM that learned from the detector's p̄ as the reward's recogniser, beside agents of
//! the same recipe and seeds trained with the reproduction's SRM (the teacher's labels).
//!
//! Both families come from the reproduction's plan (its sizes, seeds, world, checkpoint
//! folder and evaluation episodes) and its stages: the teacher family is the reproduction's
//! own `ours` agents, reused from their checkpoints when `cargo xtask reproduce` (or the
//! study) has run, and a detector agent is filed under its run's identity, which holds the
//! SRM's weights hash, so the two never share a checkpoint.

use std::path::Path;
use std::time::Instant;

use aerotrack_ppo::run::Provenance;
use aerotrack_registry::error::{Result, ToolError};
use aerotrack_registry::recipes::{OURS, recipe};

use super::RenderedSettings;
use super::versus::SrmOnDetector;
use crate::analysis::claims::Analysis;
use crate::plan::{Plan, ReproduceArgs};
use crate::stages::{self, PpoOutcome, SrmOutcome};
use crate::study::AgentFigures;

/// The teacher family's label on the pages.
pub const TEACHER: &str = "ours, teacher SRM";
/// The detector family's.
pub const DETECTOR: &str = "ours, detector SRM";

/// Both families, evaluated on the same episodes beside the baselines.
pub struct Rewards {
    /// The plan they were trained and evaluated under (the reproduction's).
    pub plan: Plan,
    /// The reproduction's SRM (teacher labels) and the agents trained with it.
    pub teacher: (SrmOutcome, Vec<PpoOutcome>),
    /// The SRM on `detector_p` and the agents trained with it.
    pub detector: (SrmOutcome, Vec<PpoOutcome>),
    /// Each family's analyses, one per agent (the agent first, as `ppo`).
    pub analyses: [Vec<Analysis>; 2],
    /// Wall time of the stage, seconds.
    pub seconds: f64,
}

impl Rewards {
    /// Each agent's figures, family by family.
    pub fn figures(&self) -> [Vec<AgentFigures>; 2] {
        self.analyses
            .each_ref()
            .map(|f| f.iter().map(AgentFigures::of).collect())
    }
}

impl std::fmt::Debug for Rewards {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rewards")
            .field("teacher", &self.teacher.1.len())
            .field("detector", &self.detector.1.len())
            .field("seconds", &self.seconds)
            .finish_non_exhaustive()
    }
}

/// The plan both families use: the reproduction's default one, or its quick one (with
/// fewer episodes still) for `--quick`.
///
/// # Errors
/// As [`Plan::new`].
pub fn plan(
    s: &RenderedSettings,
    root: &Path,
    run: &aerotrack_cli::options::RunOptions,
) -> Result<Plan> {
    let quick = s.kind == "quick";
    Plan::new(
        &ReproduceArgs {
            quick,
            // chosen: the quick plan's agents train 60 episodes (the plumbing in seconds)
            episodes: quick.then_some(60),
            run: run.clone(),
            ..ReproduceArgs::default()
        },
        root,
    )
}

/// Trains (or reuses) both families and evaluates them on the reproduction's episodes.
///
/// # Errors
/// Training, checkpoint or evaluation failures.
pub fn rewards(plan: Plan, srm: &SrmOnDetector) -> Result<Rewards> {
    let t0 = Instant::now();
    let ours = recipe(OURS).ok_or_else(|| {
        ToolError::Inconsistent(format!("the recipe {OURS} is not in the registry"))
    })?;
    let (teacher_srm, _) = stages::stage_srm(&plan)?;
    let detector_srm = SrmOutcome {
        dir: srm.dir.clone(),
        samples: srm.sizes.0 + srm.sizes.1,
        epochs: aerotrack_recognition::TrainConfig::default().epochs,
        val_mae: Some(srm.val_mae),
        train_mae: None,
        weights_hash: srm.weights_hash.clone(),
        provenance: Provenance::Trained,
    };
    let mut families = Vec::new();
    for (label, s) in [(TEACHER, &teacher_srm), (DETECTOR, &detector_srm)] {
        let mut got = stages::stage_families(&plan, s, std::slice::from_ref(&ours))?;
        let (agents, detail) = got.pop().ok_or_else(|| {
            ToolError::Inconsistent("the training stage returned no family".into())
        })?;
        aerotrack_cli::cli::say(format_args!("rendered, {label}: {detail}"));
        families.push(agents);
    }
    let refs: Vec<&[PpoOutcome]> = families.iter().map(Vec::as_slice).collect();
    let (runs, _) = stages::stage_eval(&plan, &refs)?;
    let mut analyses = runs
        .iter()
        .map(|f| f.iter().map(Analysis::new).collect::<Result<Vec<_>>>())
        .collect::<Result<Vec<_>>>()?
        .into_iter();
    let (Some(a), Some(b), Some(detector), Some(teacher)) = (
        analyses.next(),
        analyses.next(),
        families.pop(),
        families.pop(),
    ) else {
        return Err(ToolError::Inconsistent(
            "the evaluation returned fewer families than it was given".into(),
        ));
    };
    Ok(Rewards {
        plan,
        teacher: (teacher_srm, teacher),
        detector: (detector_srm, detector),
        analyses: [a, b],
        seconds: t0.elapsed().as_secs_f64(),
    })
}

//! Training from Python: [`train`] runs the agent's training
//! ([`aerotrack_ppo::run::ensure`], the one owner of "train, resume or reuse") with the
//! interpreter released, reporting each episode to a Python callback, [`recipe_names`]
//! lists the reproduction's training recipes and [`train_config`] shows the config a run
//! would use.

use std::path::PathBuf;

use aerotrack_files::Reuse;
use aerotrack_ppo::TrainConfig;
use aerotrack_ppo::run::{self, Provenance, RunSpec};
use aerotrack_registry::{self as registry, CODE_HASH, ToolError, recipes};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{bad, to_py};

/// The recipes' names, with what each is.
#[pyfunction(name = "recipes")]
pub fn recipe_names() -> Vec<(String, String)> {
    recipes::RECIPES
        .iter()
        .map(|r| (r.name.to_string(), r.what.to_string()))
        .collect()
}

/// The training config that `train` would run, as a JSON object of every `TrainConfig`
/// field: recipe `recipe` (`TrainConfig`'s defaults when `None`) with the fields of the JSON
/// object `overrides` on top (the Python `aerotrack.TrainConfig` is checked against its
/// keys).
///
/// # Errors
/// `ValueError` naming an unknown recipe, an unknown field or a value out of range.
#[pyfunction]
#[pyo3(signature = (recipe=None, overrides="{}"))]
pub fn train_config(recipe: Option<&str>, overrides: &str) -> PyResult<String> {
    let (config, _) = config_of(recipe, overrides)?;
    serde_json::to_string(&config).map_err(|e| bad("config", "a training config", e))
}

/// The training config: recipe `recipe` (`ours`, `paper` or an ablation; `TrainConfig`'s
/// defaults when `None`) with the fields of the JSON object `overrides` on top.
pub(crate) fn config_of(recipe: Option<&str>, overrides: &str) -> PyResult<(TrainConfig, bool)> {
    let (base, teacher_p) = match recipe {
        None => (TrainConfig::default(), false),
        Some(name) => {
            let r = recipes::recipe(name).ok_or_else(|| {
                let names: Vec<&str> = recipes::RECIPES.iter().map(|r| r.name).collect();
                bad(
                    "recipe",
                    &format!("one of {}", names.join(", ")),
                    format!("'{name}'"),
                )
            })?;
            (r.config(&TrainConfig::default()), r.teacher_p)
        }
    };
    let mut value =
        serde_json::to_value(&base).map_err(|e| bad("config", "a training config", e))?;
    let extra: serde_json::Value =
        serde_json::from_str(overrides).map_err(|e| bad("config", "a JSON object", e))?;
    let (Some(target), Some(fields)) = (value.as_object_mut(), extra.as_object()) else {
        return Err(bad("config", "a dict of TrainConfig fields", overrides));
    };
    for (k, v) in fields {
        target.insert(k.clone(), v.clone());
    }
    let config: TrainConfig = serde_json::from_value(value).map_err(|e| {
        bad(
            "config",
            "TrainConfig fields (docs/PYTHON.md lists them)",
            e,
        )
    })?;
    config
        .validate()
        .map_err(|e| to_py(ToolError::Usage(format!("config: {e}"))))?;
    Ok((config, teacher_p))
}

/// Trains (or resumes, or reuses) the agent into `out`: `config` is a JSON object of
/// `TrainConfig` fields over the recipe `recipe`; the reward's recogniser is `recognizer`
/// (`teacher`, `srm:DIR`, or `None`: the SRM in `out/srm`, trained there first, or the
/// teacher for a recipe that uses it). `progress(done, total, message)` is called after
/// each episode. Returns a dict: `out`, `best` (the best-validating checkpoint's
/// directory, or `None`), `provenance`, `episodes`, `updates`, `score`, `seconds`.
#[pyfunction]
#[pyo3(signature = (config, out, recipe=None, world=None, recognizer=None, fresh=false, validation_episodes=None, allow_other_world=false, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn train<'py>(
    py: Python<'py>,
    config: &str,
    out: PathBuf,
    recipe: Option<&str>,
    world: Option<&str>,
    recognizer: Option<&str>,
    fresh: bool,
    validation_episodes: Option<u32>,
    allow_other_world: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (config, teacher_p) = config_of(recipe, config)?;
    let w = crate::world(world, "default")?;
    let reuse = if fresh { Reuse::Fresh } else { Reuse::Matching };
    let total = config.episodes;
    let spec = RunSpec {
        config,
        world: w,
        validation_episodes: validation_episodes.unwrap_or(run::VALIDATION_EPISODES),
    };
    let start = std::time::Instant::now();
    let outcome = py.detach(|| -> Result<run::RunOutcome, ToolError> {
        let reward = match recognizer {
            Some(name) => registry::recognizer(name, &spec.world, allow_other_world)?,
            None if teacher_p => aerotrack_ppo::RewardModel::teacher(),
            None => registry::ensure_srm(&out.join("srm"), spec.config.seed, &spec.world, reuse)?,
        };
        let mut recent = run::Recent::new(100);
        let done = std::cell::Cell::new(0u64);
        let report = |done: u64, message: String| {
            if let Some(f) = &progress {
                Python::attach(|py| {
                    if let Err(e) = f.call1(py, (done, total, message)) {
                        e.print(py);
                    }
                });
            }
        };
        Ok(run::ensure(
            &spec,
            reward,
            &out,
            CODE_HASH,
            reuse,
            &mut |d| {
                done.set(d);
                report(d, String::new());
            },
            &mut |r| {
                recent.push(r);
                done.set(done.get() + 1);
                report(done.get(), recent.message());
            },
        )?)
    });
    let outcome = outcome.map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("out", out.display().to_string())?;
    d.set_item(
        "best",
        outcome
            .best
            .map(|_| out.join(run::BEST_DIR).display().to_string()),
    )?;
    d.set_item("score", outcome.best.map(|b| b.score))?;
    d.set_item(
        "provenance",
        match outcome.provenance {
            Provenance::Trained => "trained".to_string(),
            Provenance::Resumed(k) => format!("resumed after {k} episodes"),
            Provenance::Reused => "reused".to_string(),
        },
    )?;
    d.set_item("episodes", outcome.state.train.episodes_done)?;
    d.set_item("updates", outcome.state.train.updates)?;
    d.set_item("seconds", start.elapsed().as_secs_f64())?;
    Ok(d)
}

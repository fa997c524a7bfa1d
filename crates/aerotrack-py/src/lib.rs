//! The Python bindings of aerotrack: the extension module `aerotrack._aerotrack` under the
//! `aerotrack` Python package (`python/aerotrack`), built by maturin on the stable ABI
//! (CPython 3.9 and later).
//!
//! Everything here is a thin shell over the Rust API: [`env::Env`] is one
//! [`aerotrack_sim::Env`], [`vec_env::VecEnv`] one [`aerotrack_sim::VecEnv`] stepped with the
//! interpreter released into numpy buffers it owns and reuses, [`control`] the PID baseline,
//! the trained agent and the paper's protocols ([`aerotrack_eval::evaluate`]) on Rust or
//! Python policies, [`render`] the camera's rendered frame ([`aerotrack_render`]), and
//! [`train`] the agent's training ([`aerotrack_ppo::run::ensure`]).
//! The Gymnasium classes, the registration and the Ray sweep are Python
//! (`python/aerotrack/`); `docs/PYTHON.md` is the user's guide.
//!
//! Errors: a bad argument raises `ValueError` naming the argument and what it expects;
//! anything else (a file, a failed run) raises `RuntimeError` with the Rust error's message.

// `unsafe_code = "deny"` holds here as in every crate, with no allowance: PyO3's macros
// (`#[pyclass]`, `#[pymethods]`, `#[pyfunction]`, `#[pymodule]`) expand to FFI glue the
// lint does not flag in this crate (checked with clippy -D warnings), and the crate writes
// no `unsafe` of its own; the numpy buffers are borrowed through numpy's checked
// `try_readwrite` guards and the `as_chunks_mut` views of their slices.

pub mod control;
pub mod env;
pub mod render;
pub mod train;
pub mod vec_env;

use std::path::Path;

use aerotrack_registry::{self as registry, ToolError};
use aerotrack_sim::World;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// A Python exception for a Rust error: `ValueError` for a usage or configuration error,
/// `RuntimeError` for the rest.
pub fn to_py(e: ToolError) -> PyErr {
    if e.is_usage() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// A `ValueError` naming `field`, what it expects and what it got.
pub fn bad(field: &str, expected: &str, got: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{field}: expected {expected}, got {got}"))
}

/// The world of a binding call: the world file at `path` (the paper's world when `None`)
/// with the sensor `sensor` (`default` or `ideal`), as every tool reads them.
///
/// # Errors
/// `ValueError` naming the file and field, or the unknown sensor.
pub fn world(path: Option<&str>, sensor: &str) -> PyResult<World> {
    registry::world(path.map(Path::new), sensor).map_err(to_py)
}

/// The seed of episode `episode` of environment `index` of a vector environment whose root
/// seed is `root` ([`aerotrack_sim::VecEnv::episode_seed`]).
#[pyfunction]
fn episode_seed(root: u64, index: usize, episode: u64) -> u64 {
    aerotrack_sim::VecEnv::episode_seed(root, index, episode)
}

/// The names of the world's scenarios (the paper's world when `world` is `None`).
#[pyfunction]
#[pyo3(signature = (world=None))]
fn scenario_names(world: Option<&str>) -> PyResult<Vec<String>> {
    let w = self::world(world, "default")?;
    Ok(w.scenario_names().into_iter().map(String::from).collect())
}

/// The hash of a world ([`World::hash`]) with its sensor.
#[pyfunction]
#[pyo3(signature = (world=None, sensor="default"))]
fn world_hash(world: Option<&str>, sensor: &str) -> PyResult<String> {
    Ok(self::world(world, sensor)?.hash().to_string())
}

/// The controllers, recognisers and sensors every tool knows by name.
#[pyfunction]
fn names() -> (String, String, String) {
    (
        registry::CONTROLLERS.to_string(),
        registry::RECOGNIZERS.to_string(),
        registry::SENSORS.to_string(),
    )
}

/// The extension module.
#[pymodule]
fn _aerotrack(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::Env>()?;
    m.add_class::<vec_env::VecEnv>()?;
    m.add_class::<control::Pid>()?;
    m.add_class::<control::Ppo>()?;
    m.add_class::<render::Renderer>()?;
    m.add_function(wrap_pyfunction!(episode_seed, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(world_hash, m)?)?;
    m.add_function(wrap_pyfunction!(names, m)?)?;
    m.add_function(wrap_pyfunction!(env::rollout, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_rollout, m)?)?;
    m.add_function(wrap_pyfunction!(control::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(control::stability_table, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(train::recipe_names, m)?)?;
    m.add_function(wrap_pyfunction!(train::train_config, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

#[cfg(test)]
mod tests;

//! One environment for Python: [`Env`] wraps one [`aerotrack_sim::Env`] (the Gymnasium class
//! `aerotrack.AeroTrackEnv` is built on it), the ground truth as a dict, and [`rollout`],
//! the Rust-only reference run the tests compare the bindings with.

use aerotrack_registry::{self as registry, ToolError};
use aerotrack_sim::geometry::{CameraView, PtzPose};
use aerotrack_sim::{Action, Command, StepInfo};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{bad, to_py};

/// A discrete action from four indices in 0..=4 (the Gymnasium action, value k − 2).
///
/// # Errors
/// `ValueError` naming `field` for an index out of range.
pub fn action_of(indices: [i64; 4], field: &str) -> PyResult<Action> {
    let mut a = [0u8; 4];
    for (slot, &k) in a.iter_mut().zip(&indices) {
        if !(0..=4).contains(&k) {
            return Err(bad(field, "four indices in 0..=4", format!("{indices:?}")));
        }
        *slot = k as u8;
    }
    Ok(Action::from_indices(a))
}

/// A T × 4 array of action indices (the argument `actions`) as actions, each checked by
/// [`action_of`].
pub fn actions_of(actions: &PyReadonlyArray2<'_, i64>) -> PyResult<Vec<Action>> {
    let shape = actions.shape();
    if shape[1] != 4 {
        return Err(bad("actions", "a T × 4 array", format!("{shape:?}")));
    }
    actions
        .as_array()
        .rows()
        .into_iter()
        .map(|r| action_of([r[0], r[1], r[2], r[3]], "actions"))
        .collect()
}

fn vec3<'py>(py: Python<'py>, v: [f64; 3]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &v)
}

/// The ground truth of a step as a dict of fresh Python objects (numbers, `None`, small
/// numpy arrays); the keys are `docs/PYTHON.md`'s.
///
/// # Errors
/// Only when Python cannot allocate.
pub fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", info.step)?;
    d.set_item("visible", info.visible)?;
    d.set_item("detected", info.detected)?;
    d.set_item("signal_cut", info.signal_cut)?;
    d.set_item(
        "centre_px",
        info.centre_px
            .map(|c| PyArray1::from_slice(py, &[c.x, c.y])),
    )?;
    d.set_item("cle_px", info.cle_px())?;
    d.set_item("cle_deg", info.cle_deg())?;
    d.set_item("area_px", info.area_px)?;
    d.set_item("teacher_p", info.teacher_p)?;
    d.set_item("reward_p", info.reward_p)?;
    d.set_item("range_m", info.srm.range_m)?;
    d.set_item("aspect_deg", info.srm.aspect_deg)?;
    let c = &info.camera;
    d.set_item(
        "camera",
        PyArray1::from_slice(py, &[c.pan_deg, c.tilt_deg, c.roll_deg, c.zoom]),
    )?;
    let c = &info.commanded;
    d.set_item(
        "commanded",
        PyArray1::from_slice(py, &[c.pan_deg, c.tilt_deg, c.roll_deg, c.zoom]),
    )?;
    d.set_item("zoom", info.camera.zoom)?;
    d.set_item("uav_position", vec3(py, info.uav_position.to_array()))?;
    d.set_item("uav_velocity", vec3(py, info.uav_velocity.to_array()))?;
    d.set_item(
        "vehicle_position",
        vec3(py, info.vehicle_position.to_array()),
    )?;
    d.set_item(
        "vehicle_velocity",
        PyArray1::from_slice(py, &info.vehicle_velocity.to_array()),
    )?;
    d.set_item("vehicle_heading_rad", info.vehicle_heading_rad)?;
    Ok(d)
}

/// One environment of one scenario; `reset(seed)` starts the episode of that seed, bitwise
/// the episode `aerotrack_sim::Env::reset(seed)` gives in Rust.
#[pyclass(module = "aerotrack._aerotrack")]
pub struct Env {
    env: aerotrack_sim::Env,
    scenario: String,
    world_hash: String,
    // The ground truth before the latest step (`None` after a reset): the renderer's motion
    // blur is the camera's turn between the two.
    previous: Option<StepInfo>,
}

impl Env {
    /// The Rust environment (the prototype a [`crate::vec_env::VecEnv`] copies).
    pub fn inner(&self) -> &aerotrack_sim::Env {
        &self.env
    }

    /// The ground truth before the latest step (`None` right after a reset).
    pub fn previous(&self) -> Option<&StepInfo> {
        self.previous.as_ref()
    }

    fn step_with(&mut self, a: &Action) -> aerotrack_sim::StepResult {
        self.previous = Some(*self.env.info());
        self.env.step(a)
    }
}

#[pymethods]
impl Env {
    /// Scenario `scenario` of the world file `world` (the paper's when `None`) with
    /// `sensor`, episodes of `episode_steps` steps (the world's own when `None`) and the
    /// reward's recogniser `recognizer` (`teacher` or `srm:DIR`, an SRM refused in another
    /// world than its own unless `allow_other_world`). These six arguments and their
    /// defaults are written here only: [`crate::vec_env::VecEnv`] copies an `Env`, and the
    /// Python classes pass their keyword arguments through (`aerotrack.envs.EnvOptions`).
    ///
    /// # Errors
    /// `ValueError` naming the bad argument; `RuntimeError` for an SRM that does not load.
    #[new]
    #[pyo3(signature = (scenario="s-curve", world=None, sensor="default", recognizer="teacher", episode_steps=None, allow_other_world=false))]
    fn new(
        scenario: &str,
        world: Option<&str>,
        sensor: &str,
        recognizer: &str,
        episode_steps: Option<u32>,
        allow_other_world: bool,
    ) -> PyResult<Self> {
        let w = crate::world(world, sensor)?;
        let usage = |field: &str, e: aerotrack_sim::SimError| {
            to_py(ToolError::Usage(format!("{field}: {e}")))
        };
        let sc = w.scenario(scenario).map_err(|e| usage("scenario", e))?;
        let mut base = w.base().clone();
        if let Some(n) = episode_steps {
            base.episode_steps = n;
        }
        let config = sc.apply(&base).map_err(|e| {
            usage(
                if episode_steps.is_some() {
                    "episode_steps"
                } else {
                    "world"
                },
                e,
            )
        })?;
        let reward = registry::recognizer(recognizer, &w, allow_other_world).map_err(to_py)?;
        let env = match reward.recognizer() {
            None => aerotrack_sim::Env::new(&config),
            Some(r) => aerotrack_sim::Env::with_recognizer(&config, r),
        };
        Ok(Self {
            env,
            scenario: scenario.to_string(),
            world_hash: w.hash().to_string(),
            previous: None,
        })
    }

    /// Starts the episode of `seed`; returns its first observation (a fresh array).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        self.previous = None;
        PyArray1::from_slice(py, &self.env.reset(seed).0)
    }

    /// Steps with a discrete action (four indices in 0..=4); returns (observation, reward,
    /// truncated).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: [i64; 4],
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool)> {
        let a = action_of(action, "action")?;
        let r = self.step_with(&a);
        Ok((
            PyArray1::from_slice(py, &r.observation.0),
            r.reward,
            r.truncated,
        ))
    }

    /// Steps with a continuous command [pitch, yaw, roll increments in degrees, zoom
    /// increment] (clamped to the largest discrete step, as the PID baseline's commands).
    fn step_command<'py>(
        &mut self,
        py: Python<'py>,
        command: [f64; 4],
    ) -> (Bound<'py, PyArray1<f64>>, f64, bool) {
        let a = Action::Continuous(Command {
            pitch_deg: command[0],
            yaw_deg: command[1],
            roll_deg: command[2],
            zoom: command[3],
        });
        let r = self.step_with(&a);
        (
            PyArray1::from_slice(py, &r.observation.0),
            r.reward,
            r.truncated,
        )
    }

    /// The latest ground truth as a fresh dict.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        info_dict(py, self.env.info())
    }

    /// The latest observation (a fresh array).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.env.observation().0)
    }

    /// The camera's ground footprint (4 × 2 array of x, y in m, the image corners' rays on
    /// the ground), or `None` when a corner's ray misses the ground.
    fn footprint<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let info = self.env.info();
        let c = &info.camera;
        let view = CameraView::new(
            &self.env.config().camera,
            info.uav_position,
            &PtzPose {
                pan_deg: c.pan_deg,
                tilt_deg: c.tilt_deg,
                roll_deg: c.roll_deg,
                zoom: c.zoom,
            },
        );
        let corners = view.footprint(0.0)?;
        let rows: Vec<Vec<f64>> = corners.iter().map(|p| vec![p.x, p.y]).collect();
        PyArray2::from_vec2(py, &rows).ok()
    }

    /// The image size in pixels (width, height).
    #[getter]
    fn image_size(&self) -> (u32, u32) {
        let c = &self.env.config().camera;
        (c.width(), c.height())
    }

    /// Steps per episode (the time limit).
    #[getter]
    fn episode_steps(&self) -> u32 {
        self.env.config().episode_steps
    }

    /// Steps taken in this episode.
    #[getter]
    fn steps(&self) -> u32 {
        self.env.steps()
    }

    /// The seed of this episode.
    #[getter]
    fn seed(&self) -> u64 {
        self.env.seed()
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> &str {
        &self.scenario
    }

    /// The world's hash.
    #[getter]
    fn world_hash(&self) -> &str {
        &self.world_hash
    }

    /// The zoom range (min, max).
    #[getter]
    fn zoom_range(&self) -> (f64, f64) {
        let c = &self.env.config().camera;
        (c.zoom_min(), c.zoom_max())
    }
}

/// The reference: episode `seed` of a copy of `env`'s Rust environment, run in Rust alone
/// (no binding class in the loop) with the discrete actions `actions` (T × 4 indices);
/// returns the T + 1 observations (the reset's first), the T rewards and the T time-limit
/// flags. `env` itself is left as it was.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn rollout<'py>(
    py: Python<'py>,
    env: PyRef<'py, Env>,
    seed: u64,
    actions: PyReadonlyArray2<'py, i64>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
)> {
    let acts = actions_of(&actions)?;
    let mut env = env.env.clone();
    let mut obs = vec![env.reset(seed).0.to_vec()];
    let mut rewards = Vec::with_capacity(acts.len());
    let mut truncated = Vec::with_capacity(acts.len());
    for a in &acts {
        let r = env.step(a);
        obs.push(r.observation.0.to_vec());
        rewards.push(r.reward);
        truncated.push(r.truncated);
    }
    Ok((
        PyArray2::from_vec2(py, &obs).map_err(|e| bad("actions", "rows", e))?,
        PyArray1::from_vec(py, rewards),
        PyArray1::from_vec(py, truncated),
    ))
}

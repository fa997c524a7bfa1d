//! Controllers and protocols for Python: the PID baseline ([`Pid`]), the trained agent
//! ([`Ppo`]) acting on observations, and [`evaluate`], the paper's protocols
//! ([`aerotrack_eval::evaluate`]) on Rust controllers or on a Python policy, returning the
//! same records and tables as the Rust side.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use aerotrack_eval::{ControllerFactory, EvalConfig, Protocol};
use aerotrack_pid::{LostReading, PidController, PidGains};
use aerotrack_ppo::PpoController;
use aerotrack_registry::{self as registry, ToolError};
use aerotrack_sim::{Action, Controller, Observation, SimConfig, StepInfo};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{bad, to_py};

fn pid_of(variant: &str, config: &SimConfig) -> PyResult<PidController> {
    let c = PidController::new(PidGains::paper(), config);
    Ok(match variant {
        "pid" => c,
        "pid-reset" => c.with_lost_reading(LostReading::Reset),
        "pid-corner" => c.with_lost_reading(LostReading::Corner),
        "pid-literal" => PidController::new(PidGains::literal(), config),
        other => {
            return Err(bad(
                "variant",
                "one of pid, pid-reset, pid-corner, pid-literal",
                format!("'{other}'"),
            ));
        }
    })
}

fn observation(obs: [f64; 5]) -> Observation {
    Observation(obs)
}

/// The paper's PID baseline (§4.1) for a world's camera: continuous commands on the
/// detector's pixel error.
#[pyclass(module = "aerotrack._aerotrack")]
pub struct Pid {
    variant: String,
    controller: PidController,
}

#[pymethods]
impl Pid {
    /// The PID of `variant` (`pid`, `pid-reset`, `pid-corner`, `pid-literal`) for the camera
    /// of `world` (the paper's world when `None`).
    #[new]
    #[pyo3(signature = (variant="pid", world=None))]
    fn new(variant: &str, world: Option<&str>) -> PyResult<Self> {
        let w = crate::world(world, "default")?;
        Ok(Self {
            variant: variant.to_string(),
            controller: pid_of(variant, w.base())?,
        })
    }

    /// Forgets the loop's state (call at an episode's start).
    #[pyo3(signature = (seed=0))]
    fn reset(&mut self, seed: u64) {
        self.controller.reset(seed);
    }

    /// The command for one observation: [pitch, yaw, roll increments in degrees, zoom
    /// increment] (step it with `AeroTrackEnv.step_command`).
    fn act<'py>(&mut self, py: Python<'py>, obs: [f64; 5]) -> Bound<'py, PyArray1<f64>> {
        let a = self.controller.act(&observation(obs), &StepInfo::default());
        let c = match a {
            Action::Continuous(c) => [c.pitch_deg, c.yaw_deg, c.roll_deg, c.zoom],
            Action::Discrete(d) => d.map(f64::from),
        };
        PyArray1::from_slice(py, &c)
    }

    /// Its name in tables.
    #[getter]
    fn name(&self) -> &str {
        &self.variant
    }
}

/// A trained agent (greedy, or sampling from its own seeded stream): the frozen actor and
/// its recurrent state.
#[pyclass(module = "aerotrack._aerotrack")]
pub struct Ppo {
    controller: PpoController,
    dir: PathBuf,
}

#[pymethods]
impl Ppo {
    /// The agent of the checkpoint in `dir` (a training run's directory or its `best/`),
    /// checked against `world` (the paper's when `None`) unless `allow_other_world`;
    /// sampling actions from `sampling_seed`'s stream when given.
    #[staticmethod]
    #[pyo3(signature = (dir, world=None, sensor="default", allow_other_world=false, sampling_seed=None))]
    fn load(
        dir: PathBuf,
        world: Option<&str>,
        sensor: &str,
        allow_other_world: bool,
        sampling_seed: Option<u64>,
    ) -> PyResult<Self> {
        let w = crate::world(world, sensor)?;
        let mut controller = registry::load_agent(&dir, &w, allow_other_world)
            .map_err(to_py)?
            .in_world(w.base());
        if let Some(s) = sampling_seed {
            controller = controller.sampling(s);
        }
        Ok(Self { controller, dir })
    }

    /// Clears the recurrent state (call at an episode's start; `seed` seeds the sampling).
    #[pyo3(signature = (seed=0))]
    fn reset(&mut self, seed: u64) {
        self.controller.reset(seed);
    }

    /// The action (four indices in 0..=4, the Gymnasium action) for one observation;
    /// advances the recurrent state.
    fn act<'py>(&mut self, py: Python<'py>, obs: [f64; 5]) -> Bound<'py, PyArray1<i64>> {
        let a = self.controller.policy_step(&observation(obs));
        PyArray1::from_slice(py, &a.map(i64::from))
    }

    /// Its name in tables.
    #[getter]
    fn name(&self) -> &str {
        self.controller.name()
    }

    /// The checkpoint directory.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }
}

/// A Python policy as a controller: `policy(observation) -> four indices`, with
/// `on_reset(seed)` at each episode's start when given. The first error is kept (the
/// episode goes on holding the camera) and raised when the protocol has run.
struct PyPolicy {
    name: String,
    policy: Arc<Py<PyAny>>,
    on_reset: Option<Arc<Py<PyAny>>>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl PyPolicy {
    fn keep(&self, e: PyErr) {
        if let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
    }
    fn failed(&self) -> bool {
        self.error.lock().map_or(true, |s| s.is_some())
    }
}

impl Controller for PyPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, seed: u64) {
        if let Some(f) = &self.on_reset {
            let r = Python::attach(|py| f.call1(py, (seed,)).map(drop));
            if let Err(e) = r {
                self.keep(e);
            }
        }
    }

    fn act(&mut self, observation: &Observation, _truth: &StepInfo) -> Action {
        if self.failed() {
            return Action::HOLD;
        }
        let r = Python::attach(|py| -> PyResult<Action> {
            let obs = PyArray1::from_slice(py, &observation.0);
            let out = self.policy.call1(py, (obs,))?;
            let indices: [i64; 4] = out.extract(py).map_err(|_| {
                bad(
                    "policy",
                    "four action indices in 0..=4 per observation",
                    out.bind(py)
                        .repr()
                        .map_or_else(|_| "?".to_string(), |s| s.to_string()),
                )
            })?;
            crate::env::action_of(indices, "policy's action")
        });
        r.unwrap_or_else(|e| {
            self.keep(e);
            Action::HOLD
        })
    }
}

/// What `evaluate` is handed for one controller: a name of the registry, a [`Pid`], a
/// [`Ppo`] or a Python callable.
enum Spec {
    Rust(Box<ControllerFactory<'static>>),
    Python(Py<PyAny>, Option<Py<PyAny>>),
}

fn spec_of(obj: &Bound<'_, PyAny>, world: &aerotrack_sim::World, allow: bool) -> PyResult<Spec> {
    if let Ok(p) = obj.cast::<Ppo>() {
        let agent = p.borrow().controller.for_world(world.base());
        return Ok(Spec::Rust(Box::new(move |c: &SimConfig| {
            Ok(Box::new(agent.for_world(c)) as Box<dyn Controller>)
        })));
    }
    if let Ok(p) = obj.cast::<Pid>() {
        let name = p.borrow().variant.clone();
        return Ok(Spec::Rust(
            registry::controller_factory(&name, world, allow).map_err(to_py)?,
        ));
    }
    if let Ok(name) = obj.extract::<String>() {
        return Ok(Spec::Rust(
            registry::controller_factory(&name, world, allow).map_err(to_py)?,
        ));
    }
    if obj.is_callable() {
        let reset = obj.getattr("on_reset").ok().filter(|r| r.is_callable());
        return Ok(Spec::Python(obj.clone().unbind(), reset.map(Bound::unbind)));
    }
    Err(PyValueError::new_err(
        "policy: expected a controller name, aerotrack.PID, aerotrack.PPO or a callable \
         observation -> four action indices",
    ))
}

/// Runs `protocol` (`stability`, `image-quality`, `robustness` or `all`) for one or two
/// controllers `(name, policy)` and writes every table, record and figure into `out`;
/// returns a dict: `markdown`, `files`, and JSON texts `stability`, `robustness` (the
/// per-step records of each controller) and `summaries` (the stability summaries).
#[pyfunction]
#[pyo3(signature = (policies, protocol, out, world=None, sensor="default", seed=0, stability_episodes=30, robustness_runs=50, steps=400, threads=None, allow_other_world=false))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate<'py>(
    py: Python<'py>,
    policies: Vec<(String, Bound<'py, PyAny>)>,
    protocol: &str,
    out: PathBuf,
    world: Option<&str>,
    sensor: &str,
    seed: u64,
    stability_episodes: u32,
    robustness_runs: u32,
    steps: u32,
    threads: Option<usize>,
    allow_other_world: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let protocol: Protocol = protocol
        .parse()
        .map_err(|e: String| bad("protocol", Protocol::NAMES, e))?;
    let w = crate::world(world, sensor)?;
    let error = Arc::new(Mutex::new(None::<PyErr>));
    let mut factories: Vec<Box<ControllerFactory<'static>>> = Vec::new();
    let mut any_python = false;
    for (name, obj) in &policies {
        match spec_of(obj, &w, allow_other_world)? {
            Spec::Rust(f) => {
                let name = name.clone();
                factories.push(Box::new(move |c: &SimConfig| {
                    f(c).map(|inner| {
                        Box::new(Renamed {
                            name: name.clone(),
                            inner,
                        }) as Box<dyn Controller>
                    })
                }));
            }
            Spec::Python(policy, reset) => {
                any_python = true;
                let (policy, reset) = (Arc::new(policy), reset.map(Arc::new));
                let (name, error) = (name.clone(), error.clone());
                factories.push(Box::new(move |_: &SimConfig| {
                    Ok(Box::new(PyPolicy {
                        name: name.clone(),
                        policy: policy.clone(),
                        on_reset: reset.clone(),
                        error: error.clone(),
                    }) as Box<dyn Controller>)
                }));
            }
        }
    }
    let config = EvalConfig {
        world: w,
        root_seed: seed,
        stability_episodes,
        robustness_runs,
        steps,
        // a Python policy is one object shared by the episodes: run them one at a time
        threads: if any_python { Some(1) } else { threads },
    };
    let refs: Vec<&ControllerFactory> = factories.iter().map(AsRef::as_ref).collect();
    let result =
        py.detach(|| aerotrack_eval::evaluate(&config, protocol, &refs, Path::new(&out), &|| {}));
    if let Some(e) = error.lock().ok().and_then(|mut s| s.take()) {
        return Err(e);
    }
    let ev = result.map_err(|e| to_py(ToolError::from(e)))?;
    let d = PyDict::new(py);
    d.set_item("markdown", &ev.markdown)?;
    d.set_item(
        "files",
        ev.files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("stability", json(&ev.stability)?)?;
    d.set_item("robustness", json(&ev.robustness)?)?;
    let summaries = ev
        .stability
        .iter()
        .map(|r| aerotrack_eval::summarize_all(r))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| to_py(ToolError::from(e)))?;
    d.set_item("summaries", json(&summaries)?)?;
    Ok(d)
}

/// The stability table (`aerotrack_eval`'s Markdown) of scenario summaries given as the
/// JSON `evaluate` returns (a list of summaries, or a list of lists).
#[pyfunction]
pub fn stability_table(summaries: &str) -> PyResult<String> {
    let flat: Vec<aerotrack_eval::ScenarioSummary> =
        match serde_json::from_str::<Vec<Vec<aerotrack_eval::ScenarioSummary>>>(summaries) {
            Ok(v) => v.into_iter().flatten().collect(),
            Err(_) => serde_json::from_str(summaries)
                .map_err(|e| bad("summaries", "scenario summaries as JSON", e))?,
        };
    Ok(aerotrack_eval::table::stability_markdown(&flat))
}

/// A controller under the name the caller gave it (the tables' column).
struct Renamed {
    name: String,
    inner: Box<dyn Controller>,
}

impl Controller for Renamed {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
    }
    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        self.inner.act(observation, truth)
    }
}

fn json<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

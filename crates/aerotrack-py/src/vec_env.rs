//! N environments for Python: [`VecEnv`] wraps one [`aerotrack_sim::VecEnv`] and owns the
//! numpy buffers a step writes into (observations, rewards, terminations, truncations and,
//! with the same-step auto-reset, the final observations). A step releases the interpreter
//! while Rust steps every environment and returns the same arrays each time: the caller
//! copies what it keeps. The Gymnasium class `aerotrack.AeroTrackVectorEnv` is built on it.

use aerotrack_sim::{Action, AutoReset, StepBuffers};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::bad;
use crate::env::{Env, action_of};

/// The auto-reset rule by its Gymnasium name.
fn autoreset_of(name: &str) -> PyResult<AutoReset> {
    match name {
        "next-step" | "NextStep" => Ok(AutoReset::NextStep),
        "same-step" | "SameStep" => Ok(AutoReset::SameStep),
        "disabled" | "Disabled" => Ok(AutoReset::Off),
        other => Err(bad(
            "autoreset",
            "one of next-step, same-step, disabled",
            format!("'{other}'"),
        )),
    }
}

/// The step's output buffers, owned by the vector environment and handed to Python.
struct Buffers {
    observations: Py<PyArray2<f64>>,
    rewards: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    final_observations: Py<PyArray2<f64>>,
}

/// N environments of one scenario in lock-step, bitwise N separate `aerotrack_sim::Env`s:
/// environment i's episode k runs with `episode_seed(seed, i, k)`.
#[pyclass(module = "aerotrack._aerotrack")]
pub struct VecEnv {
    inner: aerotrack_sim::VecEnv,
    proto: aerotrack_sim::Env,
    threads: usize,
    root: u64,
    mode: AutoReset,
    actions: Vec<Action>,
    buffers: Buffers,
}

impl VecEnv {
    fn rebuild(&mut self, root: u64) -> PyResult<()> {
        let n = self.inner.len();
        self.inner = make_inner(&self.proto, n, root, self.threads, self.mode)?;
        self.root = root;
        Ok(())
    }
}

fn make_inner(
    proto: &aerotrack_sim::Env,
    n: usize,
    root: u64,
    threads: usize,
    mode: AutoReset,
) -> PyResult<aerotrack_sim::VecEnv> {
    let v = aerotrack_sim::VecEnv::with_worlds(vec![proto.clone()], n, root)
        .map_err(|e| bad("num_envs", "at least 1", e))?
        .with_threads(threads)
        .map_err(|e| bad("threads", "in [1, 1024]", e))?;
    Ok(v.with_autoreset(mode))
}

#[pymethods]
impl VecEnv {
    /// `num_envs` copies of `env`'s environment (its world, scenario, sensor, recogniser
    /// and episode length: `Env`'s arguments are not repeated here), auto-reset by
    /// `autoreset` (`next-step`, `same-step` or `disabled`), stepped on `threads` threads,
    /// environment i's episode k seeded by `episode_seed(seed, i, k)`.
    #[new]
    #[pyo3(signature = (num_envs, env, seed=0, autoreset="next-step", threads=1))]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        env: PyRef<'_, Env>,
        seed: u64,
        autoreset: &str,
        threads: usize,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(bad("num_envs", "at least 1", 0));
        }
        let mode = autoreset_of(autoreset)?;
        let proto = env.inner().clone();
        let inner = make_inner(&proto, num_envs, seed, threads, mode)?;
        let n = num_envs;
        let buffers = Buffers {
            observations: PyArray2::zeros(py, [n, 5], false).unbind(),
            rewards: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            final_observations: PyArray2::zeros(py, [n, 5], false).unbind(),
        };
        Ok(Self {
            inner,
            proto,
            threads,
            root: seed,
            mode,
            actions: vec![Action::HOLD; n],
            buffers,
        })
    }

    /// Restarts every environment at its episode 0 (under root `seed` when given, which
    /// also becomes the root of the later episodes); returns the observation buffer.
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<Py<PyArray2<f64>>> {
        if let Some(s) = seed {
            self.rebuild(s)?;
        }
        let obs = self.buffers.observations.bind(py);
        let mut w = obs.try_readwrite().map_err(|e| {
            PyRuntimeError::new_err(format!("the observation buffer is in use: {e}"))
        })?;
        let flat = w
            .as_slice_mut()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let (rows, _) = flat.as_chunks_mut::<5>();
        self.inner
            .reset(rows)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        drop(w);
        self.buffers
            .truncated
            .bind(py)
            .readwrite()
            .as_slice_mut()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
            .fill(false);
        Ok(self.buffers.observations.clone_ref(py))
    }

    /// Steps every environment with its row of `actions` (N × 4 indices in 0..=4) with the
    /// interpreter released; returns the buffers (observations, rewards, terminated,
    /// truncated), overwritten in place by the next call.
    #[allow(clippy::type_complexity)]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, i64>,
    ) -> PyResult<(
        Py<PyArray2<f64>>,
        Py<PyArray1<f64>>,
        Py<PyArray1<bool>>,
        Py<PyArray1<bool>>,
    )> {
        let n = self.inner.len();
        let shape = actions.shape();
        if shape != [n, 4] {
            return Err(bad(
                "actions",
                &format!("an array of shape ({n}, 4)"),
                format!("shape {shape:?}"),
            ));
        }
        match actions.as_slice() {
            Ok(flat) => {
                for (a, row) in self.actions.iter_mut().zip(flat.chunks_exact(4)) {
                    *a = action_of([row[0], row[1], row[2], row[3]], "actions")?;
                }
            }
            Err(_) => {
                let view = actions.as_array();
                for (a, row) in self.actions.iter_mut().zip(view.rows()) {
                    *a = action_of([row[0], row[1], row[2], row[3]], "actions")?;
                }
            }
        }
        let b = &self.buffers;
        let (obs, rew, trunc, fin) = (
            b.observations.bind(py),
            b.rewards.bind(py),
            b.truncated.bind(py),
            b.final_observations.bind(py),
        );
        let in_use = |e: numpy::BorrowError| {
            PyRuntimeError::new_err(format!("a step buffer is in use elsewhere: {e}"))
        };
        let (mut wo, mut wr, mut wt, mut wf) = (
            obs.try_readwrite().map_err(in_use)?,
            rew.try_readwrite().map_err(in_use)?,
            trunc.try_readwrite().map_err(in_use)?,
            fin.try_readwrite().map_err(in_use)?,
        );
        let slice_err = |e: numpy::AsSliceError| PyRuntimeError::new_err(e.to_string());
        let observations = wo.as_slice_mut().map_err(slice_err)?.as_chunks_mut::<5>().0;
        let rewards = wr.as_slice_mut().map_err(slice_err)?;
        let truncated = wt.as_slice_mut().map_err(slice_err)?;
        let finals = wf.as_slice_mut().map_err(slice_err)?.as_chunks_mut::<5>().0;
        let same_step = self.mode == AutoReset::SameStep;
        let (inner, acts) = (&mut self.inner, &self.actions);
        py.detach(move || {
            let mut out = StepBuffers {
                observations,
                rewards,
                truncated,
                final_observations: same_step.then_some(finals),
            };
            inner.step(acts, &mut out)
        })
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        drop((wo, wr, wt, wf));
        Ok((
            b.observations.clone_ref(py),
            b.rewards.clone_ref(py),
            b.terminated.clone_ref(py),
            b.truncated.clone_ref(py),
        ))
    }

    /// The buffer of the last observations of the episodes that ended in the last step
    /// (same-step auto-reset only; rows of other environments are stale).
    #[getter]
    fn final_observations(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.buffers.final_observations.clone_ref(py)
    }

    /// The latest ground truth of every environment as a dict of fresh arrays (one entry
    /// per environment): `visible`, `detected`, `signal_cut`, `step`, `cle_px` and
    /// `cle_deg` (NaN when behind the camera), `teacher_p`, `reward_p`, `zoom`, `area_px`,
    /// `range_m`, `vehicle_position` and `uav_position` (N × 3).
    fn ground_truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.len();
        let infos: Vec<_> = (0..n).map(|i| self.inner.info(i)).collect();
        let d = PyDict::new(py);
        let col = |f: &dyn Fn(&aerotrack_sim::StepInfo) -> f64| -> Vec<f64> {
            infos.iter().map(|i| f(i)).collect()
        };
        let flag = |f: &dyn Fn(&aerotrack_sim::StepInfo) -> bool| -> Vec<bool> {
            infos.iter().map(|i| f(i)).collect()
        };
        d.set_item("visible", PyArray1::from_vec(py, flag(&|i| i.visible)))?;
        d.set_item("detected", PyArray1::from_vec(py, flag(&|i| i.detected)))?;
        d.set_item(
            "signal_cut",
            PyArray1::from_vec(py, flag(&|i| i.signal_cut)),
        )?;
        d.set_item(
            "step",
            PyArray1::from_vec(py, infos.iter().map(|i| i.step).collect::<Vec<u32>>()),
        )?;
        d.set_item(
            "cle_px",
            PyArray1::from_vec(py, col(&|i| i.cle_px().unwrap_or(f64::NAN))),
        )?;
        d.set_item(
            "cle_deg",
            PyArray1::from_vec(py, col(&|i| i.cle_deg().unwrap_or(f64::NAN))),
        )?;
        d.set_item("teacher_p", PyArray1::from_vec(py, col(&|i| i.teacher_p)))?;
        d.set_item("reward_p", PyArray1::from_vec(py, col(&|i| i.reward_p)))?;
        d.set_item("zoom", PyArray1::from_vec(py, col(&|i| i.camera.zoom)))?;
        d.set_item("area_px", PyArray1::from_vec(py, col(&|i| i.area_px)))?;
        d.set_item("range_m", PyArray1::from_vec(py, col(&|i| i.srm.range_m)))?;
        let rows = |f: &dyn Fn(&aerotrack_sim::StepInfo) -> [f64; 3]| -> Vec<Vec<f64>> {
            infos.iter().map(|i| f(i).to_vec()).collect()
        };
        d.set_item(
            "vehicle_position",
            PyArray2::from_vec2(py, &rows(&|i| i.vehicle_position.to_array()))
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        )?;
        d.set_item(
            "uav_position",
            PyArray2::from_vec2(py, &rows(&|i| i.uav_position.to_array()))
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        )?;
        Ok(d)
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// The root seed of the current episodes.
    #[getter]
    fn seed(&self) -> u64 {
        self.root
    }

    /// Steps per episode.
    #[getter]
    fn episode_steps(&self) -> u32 {
        self.proto.config().episode_steps
    }

    /// The auto-reset rule's Gymnasium name (`NextStep`, `SameStep` or `Disabled`).
    #[getter]
    fn autoreset(&self) -> &'static str {
        match self.mode {
            AutoReset::NextStep => "NextStep",
            AutoReset::SameStep => "SameStep",
            AutoReset::Off => "Disabled",
        }
    }

    /// The threads a step uses.
    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }
}

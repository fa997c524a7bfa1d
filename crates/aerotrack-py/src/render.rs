//! The rendered camera frame for Python: [`Renderer`] draws what the camera of an [`Env`]
//! sees at its latest step through `aerotrack-render` (the Gymnasium env's
//! `render_mode="rgb_array"`), and [`render_rollout`], the Rust-only reference run the
//! tests compare it with.

use aerotrack_render::{Frame, FrameState, MAX_SIDE, MIN_SIDE, RenderError, RenderSettings, Scene};
use aerotrack_sim::{SimConfig, StepInfo};
use numpy::{PyArray1, PyArray3, PyArray4, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::bad;
use crate::env::{Env, actions_of};

/// The render settings of a world's config at `width` × `height` (the rest the renderer's
/// defaults with the world's camera physics), checked.
///
/// # Errors
/// `ValueError` naming the argument (`render_width`, `render_height`) and its range.
pub fn settings_of(config: &SimConfig, width: i64, height: i64) -> PyResult<RenderSettings> {
    let side = |field: &str, v: i64| {
        u32::try_from(v)
            .map_err(|_| bad(field, &format!("an integer in [{MIN_SIDE}, {MAX_SIDE}]"), v))
    };
    let settings = RenderSettings {
        width: side("render_width", width)?,
        height: side("render_height", height)?,
        ..RenderSettings::for_config(config)
    };
    settings.validate().map_err(error)?;
    Ok(settings)
}

/// A `ValueError` for a render error; a field of the settings is named as the Python
/// argument that sets it (`render_` + the field).
fn error(e: RenderError) -> PyErr {
    match e {
        RenderError::OutOfRange {
            field,
            expected,
            got,
        } => bad(&format!("render_{field}"), &expected, got),
        e => pyo3::exceptions::PyRuntimeError::new_err(e.to_string()),
    }
}

/// The frame state of a step after `previous` (`None` at a reset).
fn state_of(info: &StepInfo, previous: Option<&StepInfo>) -> FrameState {
    FrameState::from_step(info, previous)
}

/// A frame's RGB bytes as a fresh height × width × 3 uint8 array.
fn rgb_array<'py>(py: Python<'py>, frame: &Frame) -> PyResult<Bound<'py, PyArray3<u8>>> {
    PyArray1::from_slice(py, &frame.rgb).reshape([frame.height as usize, frame.width as usize, 3])
}

/// The renderer of one environment's camera: the frame of its latest step, drawn in the
/// scene of its episode's seed (built again when the seed changes), bitwise the frame
/// `aerotrack_render::Renderer` draws for that step in Rust.
#[pyclass(module = "aerotrack._aerotrack")]
pub struct Renderer {
    settings: RenderSettings,
    // built at the first frame (its thread pool is not started for an env never rendered)
    renderer: Option<aerotrack_render::Renderer>,
    scene: Option<(u64, Scene)>,
    frame: Frame,
}

#[pymethods]
impl Renderer {
    /// A renderer of `env`'s camera at `render_width` × `render_height` pixels (default
    /// 256 × 192, a quarter of the paper's 1024 × 768 on each side), with the world's
    /// camera physics (haze, blur, noise). These arguments and their defaults are written
    /// here only: the Gymnasium env passes its keyword arguments through.
    ///
    /// # Errors
    /// `ValueError` naming the argument out of range.
    #[new]
    #[pyo3(signature = (env, render_width=256, render_height=192))]
    fn new(env: PyRef<'_, Env>, render_width: i64, render_height: i64) -> PyResult<Self> {
        Ok(Self {
            settings: settings_of(env.inner().config(), render_width, render_height)?,
            renderer: None,
            scene: None,
            frame: Frame::default(),
        })
    }

    /// The camera frame of `env`'s latest step: a fresh height × width × 3 uint8 array
    /// (8-bit sRGB).
    ///
    /// # Errors
    /// `RuntimeError` when the render thread cannot start.
    fn frame<'py>(
        &mut self,
        py: Python<'py>,
        env: PyRef<'py, Env>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let sim = env.inner();
        let config = sim.config();
        let renderer = match &mut self.renderer {
            Some(r) => r,
            slot => slot.insert(
                aerotrack_render::Renderer::new(&config.camera, &config.target, &self.settings)
                    .map_err(error)?,
            ),
        };
        let seed = sim.seed();
        let scene = match &mut self.scene {
            Some((s, scene)) if *s == seed => scene,
            slot => {
                &mut slot
                    .insert((seed, Scene::new(seed, &self.settings).map_err(error)?))
                    .1
            }
        };
        let state = state_of(sim.info(), env.previous());
        renderer.render_into(scene, &state, &mut self.frame);
        rgb_array(py, &self.frame)
    }

    /// The frame size in pixels (width, height).
    #[getter]
    fn size(&self) -> (u32, u32) {
        (self.settings.width, self.settings.height)
    }
}

/// The reference: episode `seed` of a copy of `env`'s Rust environment stepped with the
/// discrete actions `actions` (T × 4 indices) in Rust alone, each of its T + 1 steps (the
/// reset's first) rendered by a renderer and scene made here at `render_width` ×
/// `render_height`; returns the frames as a (T + 1) × height × width × 3 uint8 array.
/// `env` itself is left as it was.
///
/// # Errors
/// `ValueError` naming a bad argument; `RuntimeError` when the render thread cannot start.
#[pyfunction]
#[pyo3(signature = (env, seed, actions, render_width=256, render_height=192))]
pub fn render_rollout<'py>(
    py: Python<'py>,
    env: PyRef<'py, Env>,
    seed: u64,
    actions: PyReadonlyArray2<'py, i64>,
    render_width: i64,
    render_height: i64,
) -> PyResult<Bound<'py, PyArray4<u8>>> {
    let acts = actions_of(&actions)?;
    let mut sim = env.inner().clone();
    let config = sim.config().clone();
    let settings = settings_of(&config, render_width, render_height)?;
    let mut renderer = aerotrack_render::Renderer::new(&config.camera, &config.target, &settings)
        .map_err(error)?;
    sim.reset(seed);
    let scene = Scene::new(seed, &settings).map_err(error)?;
    let mut previous = None;
    let mut rgb = Vec::new();
    for k in 0..=acts.len() {
        if k > 0 {
            previous = Some(*sim.info());
            sim.step(&acts[k - 1]);
        }
        let frame = renderer.render(&scene, &state_of(sim.info(), previous.as_ref()));
        rgb.extend_from_slice(&frame.rgb);
    }
    let dims = [
        acts.len() + 1,
        settings.height as usize,
        settings.width as usize,
        3,
    ];
    PyArray1::from_vec(py, rgb).reshape(dims)
}

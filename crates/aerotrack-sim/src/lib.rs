//! The UE-free simulator of aerotrack: a UAV at 300 m steers a PTZ camera to keep a moving
//! ground vehicle centred and sharp.
//!
//! It replaces the paper's Unreal-Engine world with the quantities the agent actually uses:
//! the vehicle's box projected through a pinhole camera ([`aerotrack_geometry`]), vehicle
//! and UAV motion ([`aerotrack_dynamics`]), a detector model in place of YOLOv4 on rendered
//! images ([`sensor`]), and the Johnson/ACQUIRE recognition probability as the image-quality
//! teacher ([`teacher`]). It also defines the vocabulary the rest of the workspace shares:
//! [`Observation`], [`Action`], [`StepInfo`], [`Controller`] and [`Recognizer`].
//!
//! # Example
//! ```
//! use aerotrack_sim::{Controller, Env, GroundTruthController, Scenario, SimConfig};
//!
//! let config = Scenario::builtin("s-curve")?.apply(&SimConfig::default())?;
//! let mut env = Env::new(&config);
//! let mut controller = GroundTruthController::new(config.get());
//! let mut obs = env.reset(7);
//! let mut total = 0.0;
//! for _ in 0..100 {
//!     let action = controller.act(&obs, env.info());
//!     let step = env.step(&action);
//!     total += step.reward;
//!     obs = step.observation;
//! }
//! assert!(env.info().visible, "the upper bound keeps the vehicle in view");
//! assert!(env.info().camera.zoom > 300.0, "and zooms in");
//! assert!(total > 0.0);
//! # Ok::<(), aerotrack_sim::SimError>(())
//! ```
//!
//! # References
//! - The paper, §3.3 (state, action, reward), §4.2 (scenarios, start conditions).
//! - `docs/MODEL.md` §1: the world model, sensor, teacher and calibration targets C1–C5,
//!   each with its source or the reason for our choice.
//! - Vollmerhausen & Jacobs, *The Targeting Task Performance Metric* (2004), for the TTPF
//!   form P = (N/N50)^E / (1 + (N/N50)^E), E = 2.7 + 0.7·N/N50.
//! - Koschmieder's law for the contrast loss over range, σ = 3.912 / V.

pub mod config;
pub mod controllers;
pub mod env;
pub mod episode;
pub mod error;
mod handoff;
pub mod probe;
pub mod scenario;
pub mod seed;
pub mod sensor;
pub mod teacher;
pub mod types;
pub mod vec_env;
pub mod world;

pub use config::{
    GimbalConfig, RewardConfig, SensorConfig, SensorMode, SignalCut, SimConfig, StartConfig,
    TeacherConfig, ValidConfig,
};
pub use controllers::{GroundTruthController, HoldController, QuantizedTruthController};
pub use env::Env;
pub use episode::{Episode, Frame};
pub use error::{Result, SimError};
pub use scenario::{
    DISTURBANCE_SCENARIOS, MOTION_SCENARIOS, ROBUSTNESS_SCENARIO, STABILITY_SCENARIOS, Scenario,
};
pub use teacher::Teacher;
pub use types::{
    Action, CameraState, Command, Controller, Observation, RecognitionQuery, Recognizer, SrmInput,
    StepInfo, StepResult, TraceRecord, ViewTruth,
};
pub use vec_env::{AutoReset, StepBuffers, VecEnv};
pub use world::World;

/// Re-exports of the sub-models, so users need only this crate.
pub use aerotrack_dynamics as dynamics;
pub use aerotrack_geometry as geometry;

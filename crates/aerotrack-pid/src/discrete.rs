//! `pid-discrete`: the paper's PID with every command rounded to the agent's five levels.
//!
//! The PID's continuous increments are finer than anything the agent can command: at 50× one
//! of the agent's levels is α/z = 1°, while the PID moves the camera by any fraction of that.
//! This controller runs the same loop ([`PidController`], its state and its lost-state
//! reading untouched) and hands the simulator, instead of the continuous command, the
//! discrete action nearest to it: [`Action::quantize`], the one quantiser of the workspace
//! (also `quantized-truth`'s and `predictive`'s). Each angle increment goes to the nearest
//! α·a/z with a ∈ −2..=2 (z the zoom the observation reports, as the simulator's z_{t−1}),
//! the zoom increment to the nearest β·a; ties round away from zero, anything past ±2 levels
//! clamps to ±2 (as the simulator already clamps a continuous command), NaN gives 0.

use aerotrack_sim::{Action, Controller, Observation, SimConfig, StepInfo};

use crate::PidController;

/// A PID whose commands are rounded to the agent's discrete action levels, named after the
/// loop it wraps: `pid-discrete` for the default `pid` (the registry's), `pid-reset-discrete`
/// for `pid-reset`, and so on.
#[derive(Clone, Debug)]
pub struct DiscretePid {
    name: String,
    pid: PidController,
    alpha: f64,
    beta: f64,
    zoom_max: f64,
}

impl DiscretePid {
    /// `pid` with its commands rounded to the action levels of `config`'s gimbal (α, β) and
    /// camera (z_max).
    pub fn new(pid: PidController, config: &SimConfig) -> Self {
        Self {
            name: format!("{}-discrete", pid.name()),
            pid,
            alpha: config.gimbal.alpha,
            beta: config.gimbal.beta,
            zoom_max: config.camera.zoom_max(),
        }
    }

    /// The loop whose commands are rounded.
    pub fn pid(&self) -> &PidController {
        &self.pid
    }
}

impl Controller for DiscretePid {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, seed: u64) {
        self.pid.reset(seed);
    }

    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        match self.pid.act(observation, truth) {
            Action::Continuous(c) => {
                let zoom = observation.zoom_fraction() * self.zoom_max;
                Action::quantize(&c, zoom, self.alpha, self.beta)
            }
            discrete => discrete,
        }
    }
}

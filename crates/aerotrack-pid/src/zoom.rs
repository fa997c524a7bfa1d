//! `pid-zoom`: the paper's PID on pan and tilt with a zoom law that takes the camera to 400×,
//! every axis through the agent's five levels.
//!
//! Pan and tilt: the paper's loop ([`PidGains::paper`], the lost state read as `lost` says),
//! fed the pixel error scaled by `gain_scale`·50/z. The paper's gains are in pixels
//! of its 50× image; a pixel at z is 50/z of one at 50×, so the scaled error is the angle
//! error measured in 50× pixels, and the loop has the same gain in degrees (and the same
//! closed-loop poles) at every zoom instead of going unstable above ≈ 112×
//! (docs/MODEL.md §4). At 50× with `gain_scale` 1 it is exactly the `pid` loop.
//!
//! Zoom (levels of β; `r` is the detection's offset as a share of the half image on the worse
//! axis, max(|x/w|, |y/h|)/0.5, so 1 is the image's edge):
//! - detected, r ≤ `centre`: in by `in_levels` (to z_max);
//! - detected, r ≥ `edge`: out by two levels;
//! - detected in between: held;
//! - not detected for more than `coast` frames in a row: out by two levels.
//!
//! Never below 50×, the PID's own zoom, where its gains were given and the detector reports
//! the vehicle on nearly every frame.
//!
//! The command [pitch, yaw, 0, β·a_zoom] goes through [`Action::quantize`] at the zoom the
//! observation reports, as `pid-discrete`'s does. [`ZoomTuning::tuned`] holds the values
//! chosen by the grid search of `cargo run --release --example tune_pid_zoom` on episodes of
//! root seed 2000 (docs/MODEL.md §4b).

use std::fmt;

use aerotrack_sim::geometry::Num;
use aerotrack_sim::{Action, Command, Controller, Observation, SimConfig, StepInfo};
use serde::{Deserialize, Serialize};

use crate::{LostReading, PidController, PidGains};

/// The zoom at which the paper's PID works and its gains are given; `pid-zoom` never goes
/// wider.
pub const PID_ZOOM: f64 = 50.0;

/// The parameters of `pid-zoom`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZoomTuning {
    /// Multiplies the paper's three gains (applied to the angle error in 50× pixels).
    pub gain_scale: f64,
    /// Zoom in while the detection is within this share of the half image (worse axis).
    pub centre: f64,
    /// Zoom out when the detection is this share of the half image or further out.
    pub edge: f64,
    /// Levels of β one zoom-in step takes: 1 or 2.
    pub in_levels: i8,
    /// Frames without a detection before the zoom goes out.
    pub coast: u32,
    /// How the pan/tilt loop reads the lost state: `Zero` (as `pid`: the integral keeps
    /// commanding) or `Reset` (as `pid-reset`: the camera holds).
    pub lost: LostReading,
}

impl ZoomTuning {
    /// The values chosen by the grid search on root seed 2000 (docs/MODEL.md §4b).
    pub fn tuned() -> Self {
        Self {
            gain_scale: 1.5,
            centre: 0.2,
            edge: 0.4,
            in_levels: 2,
            coast: 0,
            lost: LostReading::Reset,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidTuning`] naming the first field out of its range.
    pub fn validate(&self) -> Result<(), InvalidTuning> {
        let bad = |field, expected, got: String| {
            Err(InvalidTuning {
                field,
                expected,
                got,
            })
        };
        let t = self;
        if !(t.gain_scale.is_finite() && t.gain_scale > 0.0) {
            return bad(
                "gain_scale",
                "a finite number > 0",
                Num(t.gain_scale).to_string(),
            );
        }
        if !(t.centre >= 0.0 && t.centre < 1.0) {
            return bad("centre", "a share in [0, 1)", Num(t.centre).to_string());
        }
        if !(t.edge > t.centre && t.edge <= 1.0) {
            return bad("edge", "a share in (centre, 1]", Num(t.edge).to_string());
        }
        if !(1..=Action::MAX).contains(&t.in_levels) {
            return bad("in_levels", "1 or 2", t.in_levels.to_string());
        }
        if t.lost == LostReading::Corner {
            return bad("lost", "Zero or Reset", format!("{:?}", t.lost));
        }
        Ok(())
    }
}

impl Default for ZoomTuning {
    fn default() -> Self {
        Self::tuned()
    }
}

/// A [`ZoomTuning`] field out of its range.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InvalidTuning {
    /// The field.
    pub field: &'static str,
    /// What it must be.
    pub expected: &'static str,
    /// What it was.
    pub got: String,
}

impl fmt::Display for InvalidTuning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "pid-zoom tuning: {} is {}; expected {}",
            self.field, self.got, self.expected
        )
    }
}

impl std::error::Error for InvalidTuning {}

/// The PID that also zooms (named `pid-zoom`); see the module's documentation.
#[derive(Clone, Debug)]
pub struct ZoomingPid {
    pid: PidController,
    tuning: ZoomTuning,
    alpha: f64,
    beta: f64,
    zoom_max: f64,
    floor: f64,
    lost: u32,
}

impl ZoomingPid {
    /// The controller with the tuned values for a world.
    pub fn new(config: &SimConfig) -> Self {
        Self::build(config, ZoomTuning::tuned())
    }

    /// The controller with other values.
    ///
    /// # Errors
    /// [`InvalidTuning`] naming a field out of its range.
    pub fn with_tuning(config: &SimConfig, tuning: ZoomTuning) -> Result<Self, InvalidTuning> {
        tuning.validate()?;
        Ok(Self::build(config, tuning))
    }

    fn build(config: &SimConfig, tuning: ZoomTuning) -> Self {
        let cam = &config.camera;
        Self {
            pid: PidController::new(PidGains::paper(), config).with_lost_reading(tuning.lost),
            tuning,
            alpha: config.gimbal.alpha,
            beta: config.gimbal.beta,
            zoom_max: cam.zoom_max(),
            floor: cam.clamp_zoom(PID_ZOOM),
            lost: 0,
        }
    }

    /// The values in use.
    pub fn tuning(&self) -> &ZoomTuning {
        &self.tuning
    }

    /// The zoom action (levels of β) for an observation at zoom `z`.
    fn zoom_levels(&mut self, observation: &Observation, z: f64) -> i8 {
        let t = self.tuning;
        // Out by two levels, or as many as stay at or above the floor (the margin absorbs
        // z/z_max·z_max landing a hair below a level).
        let room = ((z - self.floor) / self.beta + 1e-9).floor();
        let out = -(room.clamp(0.0, f64::from(Action::MAX)) as i8);
        if !observation.found() {
            self.lost = self.lost.saturating_add(1);
            return if self.lost > t.coast { out } else { 0 };
        }
        self.lost = 0;
        let r = 2.0 * observation.x().abs().max(observation.y().abs());
        if r >= t.edge {
            out
        } else if r <= t.centre && z < self.zoom_max {
            t.in_levels
        } else {
            0
        }
    }
}

impl Controller for ZoomingPid {
    fn name(&self) -> &str {
        "pid-zoom"
    }

    fn reset(&mut self, seed: u64) {
        self.pid.reset(seed);
        self.lost = 0;
    }

    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        let z = observation.zoom_fraction() * self.zoom_max;
        let s = self.tuning.gain_scale * PID_ZOOM / z;
        let o = observation.0;
        let scaled = Observation([o[0] * s, o[1] * s, o[2], o[3], o[4]]);
        let (pitch_deg, yaw_deg) = match self.pid.act(&scaled, truth) {
            Action::Continuous(c) => (c.pitch_deg, c.yaw_deg),
            // PidController always commands continuous increments
            Action::Discrete(_) => (0.0, 0.0),
        };
        let command = Command {
            pitch_deg,
            yaw_deg,
            roll_deg: 0.0,
            zoom: self.beta * f64::from(self.zoom_levels(observation, z)),
        };
        Action::quantize(&command, z, self.alpha, self.beta)
    }
}

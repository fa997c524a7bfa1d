//! The per-step records every metric, table, CSV file and figure is computed from.
//!
//! An [`EpisodeRecord`] holds one controller's episode of one scenario: its identity
//! (controller, scenario, episode index, seed) and one [`StepRecord`] per frame, frame 0 being
//! the reset frame (`steps[t].step == t`). Metrics read only these records, so they can be
//! tested on hand-made ones.

use aerotrack_sim::StepInfo;
use serde::{Deserialize, Serialize};

/// The ground truth and the controller's view of one frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Frame index: 0 is the reset frame, the step that produces frame t reports t.
    pub step: u32,
    /// Ground truth: the vehicle's centroid projects inside the image.
    pub visible: bool,
    /// The controller received a detection (f = 1 in its observation).
    pub detected: bool,
    /// The tracking signal was cut at this frame (robustness protocol).
    pub signal_cut: bool,
    /// Centre location error in pixels (the paper's CLE); `None` when the vehicle is behind
    /// the camera. Recorded on every frame; statistics use only visible frames.
    pub cle_px: Option<f64>,
    /// Centre location error in degrees (the angle off the optical axis).
    pub cle_deg: Option<f64>,
    /// The projected centroid's offset from the image centre (px, x right, y down).
    pub x_px: Option<f64>,
    /// See `x_px`.
    pub y_px: Option<f64>,
    /// The teacher recognition probability p̄.
    pub teacher_p: f64,
    /// The recognition probability the reward used.
    pub reward_p: f64,
    /// The reward of the step that produced this frame; `None` for the reset frame.
    pub reward: Option<f64>,
    /// Zoom (×).
    pub zoom: f64,
    /// Actual pan (degrees, CCW from east), vibration included.
    pub pan_deg: f64,
    /// Actual tilt (degrees).
    pub tilt_deg: f64,
    /// Actual roll (degrees).
    pub roll_deg: f64,
    /// Range from the camera to the vehicle's centroid (m).
    pub range_m: f64,
    /// The vehicle's centroid (m, ENU).
    pub vehicle: [f64; 3],
    /// The UAV (camera) position (m, ENU).
    pub uav: [f64; 3],
}

impl StepRecord {
    /// The record of a frame from the simulator's ground truth and the step's reward.
    pub fn from_info(info: &StepInfo, reward: Option<f64>) -> Self {
        let v = info.vehicle_position;
        let u = info.uav_position;
        Self {
            step: info.step,
            visible: info.visible,
            detected: info.detected,
            signal_cut: info.signal_cut,
            cle_px: info.cle_px(),
            cle_deg: info.cle_deg(),
            x_px: info.centre_px.map(|c| c.x),
            y_px: info.centre_px.map(|c| c.y),
            teacher_p: info.teacher_p,
            reward_p: info.reward_p,
            reward,
            zoom: info.camera.zoom,
            pan_deg: info.camera.pan_deg,
            tilt_deg: info.camera.tilt_deg,
            roll_deg: info.camera.roll_deg,
            range_m: info.srm.range_m,
            vehicle: [v.x, v.y, v.z],
            uav: [u.x, u.y, u.z],
        }
    }

    /// The CLE in `unit` when the vehicle is visible (the samples of the paper's Fig. 4).
    pub fn visible_cle(&self, unit: CleUnit) -> Option<f64> {
        if !self.visible {
            return None;
        }
        match unit {
            CleUnit::Px => self.cle_px,
            CleUnit::Deg => self.cle_deg,
        }
    }
}

/// The unit of a centre location error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CleUnit {
    /// Pixels (the paper's unit; a pixel at 400× is 8× smaller an angle than at 50×).
    Px,
    /// Degrees off the optical axis (comparable across zoom).
    Deg,
}

impl CleUnit {
    /// `px` or `deg`.
    pub fn as_str(self) -> &'static str {
        match self {
            CleUnit::Px => "px",
            CleUnit::Deg => "deg",
        }
    }
}

/// One controller's episode of one scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// The controller's name ([`aerotrack_sim::Controller::name`]).
    pub controller: String,
    /// The scenario's name.
    pub scenario: String,
    /// Episode index within the scenario (0-based).
    pub episode: u32,
    /// The episode seed (`Scenario::episode_seed(root, episode)`).
    pub seed: u64,
    /// One record per frame, the reset frame first (`steps[t].step == t`).
    pub steps: Vec<StepRecord>,
}

impl EpisodeRecord {
    /// The frames after the reset frame (frames 1..=N): the ones every metric counts.
    pub fn frames(&self) -> impl Iterator<Item = &StepRecord> {
        self.steps.iter().filter(|s| s.step >= 1)
    }
}

//! The shared vocabulary of aerotrack: what a controller sees ([`Observation`]), what it
//! does ([`Action`]), what it is told in hindsight ([`StepInfo`]), and the two traits the
//! rest of the workspace implements ([`Controller`], [`Recognizer`]).

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

/// The paper's state s_t = [x/w, y/h, z/z_max, px/(w·h), f] (§3.3); the lost state is
/// [0, 0, z/z_max, 0, 0].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation(pub [f64; 5]);

impl Observation {
    /// The number of entries (the paper's s_t has five).
    pub const DIM: usize = 5;

    /// The lost state for a camera at `zoom_fraction` = z / z_max.
    pub fn lost(zoom_fraction: f64) -> Self {
        Self([0.0, 0.0, zoom_fraction, 0.0, 0.0])
    }
    /// Horizontal offset of the reported centre, x/w (right positive).
    pub fn x(&self) -> f64 {
        self.0[0]
    }
    /// Vertical offset of the reported centre, y/h (down positive).
    pub fn y(&self) -> f64 {
        self.0[1]
    }
    /// Zoom as a fraction of the maximum.
    pub fn zoom_fraction(&self) -> f64 {
        self.0[2]
    }
    /// Reported pixel area as a fraction of the image.
    pub fn area_fraction(&self) -> f64 {
        self.0[3]
    }
    /// Whether the sensor reports the vehicle (f = 1).
    pub fn found(&self) -> bool {
        self.0[4] > 0.5
    }
    /// The five values as `f32`.
    pub fn to_f32(&self) -> [f32; 5] {
        self.0.map(|v| v as f32)
    }

    /// A network's input: the values as `f32`, each times its fixed `scale` (a learner's
    /// observation scaling, e.g. `aerotrack_ppo::TrainConfig::obs_scale`).
    pub fn scaled(&self, scale: &[f32; 5]) -> [f32; 5] {
        let o = self.to_f32();
        std::array::from_fn(|i| o[i] * scale[i])
    }
}

/// A continuous camera command for classical controllers: increments in degrees and zoom
/// units, applied like the discrete actions and subject to the same per-step limits.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// Tilt increment (degrees, positive looks up).
    pub pitch_deg: f64,
    /// Pan increment (degrees, positive turns counter-clockwise seen from above).
    pub yaw_deg: f64,
    /// Roll increment (degrees).
    pub roll_deg: f64,
    /// Zoom increment (zoom units).
    pub zoom: f64,
}

/// What a controller does in one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Action {
    /// The paper's action [pitch, yaw, roll, zoom], each in −2..=2 (§3.3): angles move by
    /// α·a/z_{t−1} degrees, the zoom by β·a. Values outside −2..=2 are clamped.
    Discrete([i8; 4]),
    /// Continuous increments, clamped to the largest discrete step (α·2/z, β·2).
    Continuous(Command),
}

impl Action {
    /// The action that changes nothing.
    pub const HOLD: Action = Action::Discrete([0; 4]);
    /// The axes of a discrete action: pitch, yaw, roll, zoom.
    pub const AXES: usize = 4;
    /// The largest discrete value (§3.3: each axis takes an integer in −2..=2).
    pub const MAX: i8 = 2;
    /// The values each axis of a discrete action takes (−2..=2).
    pub const LEVELS: usize = 2 * Self::MAX as usize + 1;

    /// The discrete action of per-axis indices 0..[`Action::LEVELS`], as a learner's
    /// categorical heads choose them: index k is the value k − 2. Indices past the last
    /// level clamp to it.
    pub fn from_indices(indices: [u8; 4]) -> Action {
        Action::Discrete(indices.map(|k| k.min(2 * Self::MAX as u8) as i8 - Self::MAX))
    }

    /// The discrete action nearest to a continuous command: each angle increment rounded to
    /// the nearest level α·a/z (a ∈ −2..=2, `zoom` the current zoom z_{t−1}), the zoom
    /// increment to the nearest β·a. Ties round away from zero; NaN components give 0.
    pub fn quantize(command: &Command, zoom: f64, alpha: f64, beta: f64) -> Action {
        let level = |v: f64, step: f64| -> i8 {
            let a = (v / step).round();
            if a.is_nan() {
                0
            } else {
                a.clamp(-f64::from(Self::MAX), f64::from(Self::MAX)) as i8
            }
        };
        let angle = alpha / zoom;
        Action::Discrete([
            level(command.pitch_deg, angle),
            level(command.yaw_deg, angle),
            level(command.roll_deg, angle),
            level(command.zoom, beta),
        ])
    }

    /// The per-axis indices of a discrete action (values clamped to −2..=2 first, as the
    /// simulator applies them); `None` for a continuous command.
    pub fn indices(&self) -> Option<[u8; 4]> {
        match self {
            Action::Discrete(a) => {
                Some(a.map(|v| (v.clamp(-Self::MAX, Self::MAX) + Self::MAX) as u8))
            }
            Action::Continuous(_) => None,
        }
    }
}

/// The state recognition model's input [Δd, ζ, θ, z, f] (§3.2).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct SrmInput {
    /// Δd: range from the camera to the vehicle's centroid (m).
    pub range_m: f64,
    /// ζ: bearing of the UAV seen from the vehicle, relative to its heading, in (−180, 180].
    pub aspect_deg: f64,
    /// θ: camera tilt (degrees, −90 = straight down).
    pub tilt_deg: f64,
    /// z: zoom.
    pub zoom: f64,
    /// f: 1 when the sensor reports the vehicle, else 0.
    pub flag: f64,
}

impl SrmInput {
    /// As the array [Δd, ζ, θ, z, f].
    pub fn to_array(&self) -> [f64; 5] {
        [
            self.range_m,
            self.aspect_deg,
            self.tilt_deg,
            self.zoom,
            self.flag,
        ]
    }
}

/// The image-formation quantities the teacher needs, from privileged ground truth.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ViewTruth {
    /// Unclipped projected area of the vehicle (px²).
    pub full_area_px: f64,
    /// Share of that area inside the image.
    pub visible_fraction: f64,
    /// Blur from the camera's angular rate over the exposure (px).
    pub motion_blur_px: f64,
    /// Focal length (px) at the current zoom.
    pub focal_px: f64,
    /// Range (m).
    pub range_m: f64,
}

/// What a recognition probability is computed from: the SRM's inputs, and the ground truth
/// that only a privileged recogniser (the teacher) may use.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct RecognitionQuery {
    /// [Δd, ζ, θ, z, f].
    pub srm: SrmInput,
    /// Privileged image-formation truth.
    pub truth: ViewTruth,
}

/// Anything that turns the camera state into a recognition probability p ∈ [0, 1]: the
/// teacher p̄ (docs/MODEL.md §1) or the trained state recognition model (§3.2).
pub trait Recognizer: Send + Sync {
    /// The probability for one query.
    fn probability(&self, query: &RecognitionQuery) -> f64;
    /// The probabilities for many queries (`out.len() == queries.len()`); override it when a
    /// batch is cheaper than its items.
    fn probability_batch(&self, queries: &[RecognitionQuery], out: &mut [f64]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = self.probability(q);
        }
    }
}

/// The camera state after a step.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraState {
    /// Pan (degrees, CCW from east), vibration included.
    pub pan_deg: f64,
    /// Tilt (degrees), vibration included.
    pub tilt_deg: f64,
    /// Roll (degrees), vibration included.
    pub roll_deg: f64,
    /// Zoom.
    pub zoom: f64,
}

/// Ground truth after a step: what evaluation measures and privileged controllers may use.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct StepInfo {
    /// Steps taken in this episode (0 right after reset).
    pub step: u32,
    /// The vehicle centroid's projection relative to the image centre (px, y down); `None`
    /// when it is behind the camera.
    pub centre_px: Option<DVec2>,
    /// Whether the centroid projects inside the image (the paper's "in the field of view").
    pub visible: bool,
    /// Projected area inside the image (px²).
    pub area_px: f64,
    /// The teacher probability p̄.
    pub teacher_p: f64,
    /// The recognition probability the reward used (p_t; equals `teacher_p` with the teacher).
    pub reward_p: f64,
    /// SRM input at this step.
    pub srm: SrmInput,
    /// Privileged image-formation truth.
    pub view: ViewTruth,
    /// Camera state (after the action, vibration included).
    pub camera: CameraState,
    /// Commanded camera state (without vibration).
    pub commanded: CameraState,
    /// Camera (UAV) position (m).
    pub uav_position: DVec3,
    /// UAV ground velocity (m/s): airspeed plus gust.
    pub uav_velocity: DVec3,
    /// Vehicle centroid (m).
    pub vehicle_position: DVec3,
    /// Vehicle ground velocity (m/s).
    pub vehicle_velocity: DVec2,
    /// Vehicle heading (rad, CCW from east).
    pub vehicle_heading_rad: f64,
    /// Whether the tracking signal is cut at this step.
    pub signal_cut: bool,
    /// Whether the sensor reported the vehicle (f of the observation).
    pub detected: bool,
}

impl StepInfo {
    /// Centre location error in pixels: the distance of the projected centroid from the
    /// image centre (the paper's CLE, §4.1); `None` when the vehicle is behind the camera.
    pub fn cle_px(&self) -> Option<f64> {
        self.centre_px.map(|c| c.length())
    }

    /// Centre location error in degrees: the angle between the optical axis and the ray to
    /// the centroid, atan(|c| / f_px) — comparable across zoom, unlike pixels. Computed on
    /// demand so the step does not pay for it.
    pub fn cle_deg(&self) -> Option<f64> {
        self.centre_px
            .map(|c| libm::atan(c.length() / self.view.focal_px).to_degrees())
    }
}

/// One frame as the `trace` example prints it (one JSON object a line): the ground truth,
/// the observation, the reward and the camera, flat and with units in the names.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceRecord {
    /// Frame number (0 = the reset frame).
    pub step: u32,
    /// Projected centre relative to the image centre (px, right positive); `None` behind
    /// the camera.
    pub x_px: Option<f64>,
    /// Projected centre relative to the image centre (px, down positive).
    pub y_px: Option<f64>,
    /// Projected area inside the image (px²).
    pub area_px: f64,
    /// 1 when the centre is inside the image.
    pub visible: u8,
    /// The observation s_t the controller receives.
    pub obs: [f64; 5],
    /// r_t (0 for the reset frame).
    pub reward: f64,
    /// The teacher p̄.
    pub teacher_p: f64,
    /// The reward's p_t when it came from another recognizer (e.g. the SRM).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub srm_p: Option<f64>,
    /// Δd (m).
    pub range_m: f64,
    /// ζ (degrees).
    pub aspect_deg: f64,
    /// Pan (degrees), vibration included.
    pub pan_deg: f64,
    /// Tilt (degrees), vibration included.
    pub tilt_deg: f64,
    /// Roll (degrees), vibration included.
    pub roll_deg: f64,
    /// Zoom.
    pub zoom: f64,
    /// Centre location error (degrees).
    pub cle_deg: Option<f64>,
    /// Vehicle centroid (m).
    pub vehicle_xyz: [f64; 3],
    /// Camera position (m).
    pub uav_xyz: [f64; 3],
    /// 1 during the signal cut.
    pub signal_cut: u8,
    /// 1 when the sensor reported the vehicle.
    pub detected: u8,
    /// The world's hash ([`crate::World::hash`]): set by the writer on the first record.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub world: Option<String>,
}

impl TraceRecord {
    /// The record of a frame; `srm` says whether the reward's p_t came from a recognizer
    /// other than the teacher (then it is reported as `srm_p`).
    pub fn new(info: &StepInfo, obs: &Observation, reward: f64, srm: bool) -> Self {
        let v = info.vehicle_position;
        let u = info.uav_position;
        Self {
            step: info.step,
            x_px: info.centre_px.map(|c| c.x),
            y_px: info.centre_px.map(|c| c.y),
            area_px: info.area_px,
            visible: u8::from(info.visible),
            obs: obs.0,
            reward,
            teacher_p: info.teacher_p,
            srm_p: srm.then_some(info.reward_p),
            range_m: info.srm.range_m,
            aspect_deg: info.srm.aspect_deg,
            pan_deg: info.camera.pan_deg,
            tilt_deg: info.camera.tilt_deg,
            roll_deg: info.camera.roll_deg,
            zoom: info.camera.zoom,
            cle_deg: info.cle_deg(),
            vehicle_xyz: [v.x, v.y, v.z],
            uav_xyz: [u.x, u.y, u.z],
            signal_cut: u8::from(info.signal_cut),
            detected: u8::from(info.detected),
            world: None,
        }
    }
}

/// What [`crate::Env::step`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepResult {
    /// s_{t+1}.
    pub observation: Observation,
    /// r_t (§3.3).
    pub reward: f64,
    /// The time limit was reached. (Nothing else ends an episode: tracking has no
    /// terminal state, and the r_sum stop belongs to training.)
    pub truncated: bool,
    /// Ground truth.
    pub info: StepInfo,
}

/// A camera controller: the PID baseline, the ground-truth upper bound, a trained agent.
pub trait Controller {
    /// A short name for tables and file names.
    fn name(&self) -> &str;
    /// Called at the start of each episode with the episode's seed.
    fn reset(&mut self, seed: u64);
    /// The next action from the observation. `truth` is the ground truth of the last step
    /// (or of the reset); only privileged controllers may read it.
    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action;
}

//! The simulator's configuration: every constant of the world in one serde tree, with a
//! `validate` that turns a [`SimConfig`] into a [`ValidConfig`] the [`crate::Env`] accepts.
//!
//! Every struct has `#[serde(default)]`, so a TOML file may name only the fields it changes;
//! unknown fields are rejected so a typo is an error, not a silently ignored setting.

use aerotrack_dynamics::{UavConfig, VehicleConfig, VibrationConfig};
use aerotrack_geometry::{Intrinsics, VehicleBox};
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError, check_open_closed, check_range, invalid};

/// The whole world: camera, gimbal, target, vehicle, UAV, vibration, sensor, teacher, reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Control period in seconds. Chosen: 0.1 s, a 10 Hz loop (the paper's detector rate is
    /// not printed; 10 Hz is what its 400-step, ≈ 40 s episodes imply).
    pub dt_s: f64,
    /// Steps per episode (paper §3.3: N = 400).
    pub episode_steps: u32,
    /// Camera intrinsics (paper §3.3: 1024 × 768, z_max = 400).
    pub camera: Intrinsics,
    /// Gimbal ranges and the action coefficients.
    pub gimbal: GimbalConfig,
    /// The tracked vehicle's box.
    pub target: VehicleBox,
    /// Vehicle motion and disturbances.
    pub vehicle: VehicleConfig,
    /// UAV flight.
    pub uav: UavConfig,
    /// Gimbal vibration (off, σ = 0, except in the vibration scenario).
    pub vibration: VibrationConfig,
    /// The simulated detector that produces the observation.
    pub sensor: SensorConfig,
    /// The teacher recognition probability p̄ (the stand-in for YOLOv4).
    pub teacher: TeacherConfig,
    /// Reward coefficients.
    pub reward: RewardConfig,
    /// Initial placement.
    pub start: StartConfig,
    /// Steps during which the tracking signal is cut (the robustness protocol).
    pub signal_cut: Option<SignalCut>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.1,
            episode_steps: 400,
            camera: Intrinsics::paper(),
            gimbal: GimbalConfig::default(),
            target: VehicleBox::paper(),
            vehicle: VehicleConfig::default(),
            uav: UavConfig::default(),
            vibration: VibrationConfig {
                sigma_deg: 0.0,
                ..VibrationConfig::default()
            },
            sensor: SensorConfig::default(),
            teacher: TeacherConfig::default(),
            reward: RewardConfig::default(),
            start: StartConfig::default(),
            signal_cut: None,
        }
    }
}

/// Gimbal ranges, the initial zoom and the action coefficients α, β.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GimbalConfig {
    /// Lowest tilt (default −90°, straight down).
    pub tilt_min_deg: f64,
    /// Highest tilt (default 0°, the horizon: a camera under a UAV never needs to look up).
    pub tilt_max_deg: f64,
    /// Roll range ±roll_max_deg (default 30°: enough to level the picture, not to turn it on
    /// its side).
    pub roll_max_deg: f64,
    /// Zoom at the start of an episode (paper §4.2: 50×).
    pub initial_zoom: f64,
    /// Angle coefficient: an action a moves an angle by α·a/z degrees (paper §3.3: α = 50).
    pub alpha: f64,
    /// Zoom coefficient: an action a moves the zoom by β·a (paper §3.3: β = 5).
    pub beta: f64,
}

impl Default for GimbalConfig {
    fn default() -> Self {
        Self {
            tilt_min_deg: -90.0,
            tilt_max_deg: 0.0,
            roll_max_deg: 30.0,
            initial_zoom: 50.0,
            alpha: 50.0,
            beta: 5.0,
        }
    }
}

/// How the observation is produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SensorMode {
    /// A simulated detector: jitter, misses and one frame of latency (docs/MODEL.md §1,
    /// sensor).
    #[default]
    Detector,
    /// The ground truth itself, with no latency.
    Ideal,
}

/// The simulated detector (the paper's observations came from YOLOv4 on rendered images;
/// this stands in for it, docs/MODEL.md §1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Detector or ideal.
    pub mode: SensorMode,
    /// Standard deviation of the centre jitter as a fraction of the box's size on each axis,
    /// and of the relative size jitter (default 5 %, chosen).
    pub jitter_fraction: f64,
    /// N50 of the detection-level transfer function (default 2.5 cycles: Johnson's one cycle
    /// for detection on the K = 20 camera it was first chosen for, scaled by 20/K with the
    /// teacher's N50 so that detection and recognition keep their ratio; docs/MODEL.md §1).
    pub detect_n50: f64,
    /// Frames of latency between the image and the observation (default 1: a detector's
    /// result arrives a frame after its image).
    pub latency_frames: u32,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            mode: SensorMode::Detector,
            jitter_fraction: 0.05,
            detect_n50: 2.5,
            latency_frames: 1,
        }
    }
}

/// The teacher p̄: Johnson/ACQUIRE target transfer probability with degradations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TeacherConfig {
    /// Cycles across the critical dimension for a 50 % recognition probability. Calibrated:
    /// 20.375 (8.15 on a K = 20 camera, scaled by 20/K = 2.5 with the image's pixels) puts
    /// the mean p̄ over 200 starts at ≈ 0.123, the paper's (target C1; docs/MODEL.md §1).
    pub n50: f64,
    /// The TTPF exponent E = e0 + e1·N/N50 (Vollmerhausen/ACQUIRE: 2.7 and 0.7).
    pub e0: f64,
    /// See `e0`.
    pub e1: f64,
    /// Meteorological visibility in km; contrast falls as exp(−3.912·R/V) (Koschmieder).
    pub visibility_km: f64,
    /// Turbulence blur angle in µrad (long-exposure, ≈ 2λ/r0 for r0 ≈ 10 cm in the visible).
    pub turbulence_blur_urad: f64,
    /// Exposure time in seconds over which slew and vibration smear the image
    /// (default 0.8 ms: 2 ms on a K = 20 camera, chosen so that slew blur, which the SRM
    /// cannot see, stays small, scaled by K/20 so the blur in pixels stays what it was;
    /// docs/MODEL.md §1, teacher).
    pub exposure_s: f64,
}

impl Default for TeacherConfig {
    fn default() -> Self {
        Self {
            n50: 20.375,
            e0: 2.7,
            e1: 0.7,
            visibility_km: 23.0,
            turbulence_blur_urad: 10.0,
            exposure_s: 0.0008,
        }
    }
}

/// Reward coefficients of §3.3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// Weight of the recognition probability (paper §3.3: m = 0.1).
    pub m: f64,
    /// Weight of the centre error and the lost penalty (paper §3.3: n = 0.1).
    pub n: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self { m: 0.1, n: 0.1 }
    }
}

/// Where episodes start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartConfig {
    /// The vehicle starts uniformly in a square of this half-size around the origin (m).
    /// Chosen: 2 km; the ground is flat, so it only decorrelates absolute positions.
    pub spawn_half_extent_m: f64,
}

impl Default for StartConfig {
    fn default() -> Self {
        Self {
            spawn_half_extent_m: 2000.0,
        }
    }
}

/// A window of steps `[start_step, end_step)` in which the controller receives the lost
/// observation whatever the camera sees (paper §4.2 robustness: [100, 120)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalCut {
    /// First step without signal.
    pub start_step: u32,
    /// First step with the signal back.
    pub end_step: u32,
}

impl SignalCut {
    /// The paper's robustness window [100, 120).
    pub const PAPER: SignalCut = SignalCut {
        start_step: 100,
        end_step: 120,
    };

    /// Whether `step` (counted from 1 for the first step after reset) is inside the cut.
    pub fn contains(&self, step: u32) -> bool {
        step >= self.start_step && step < self.end_step
    }
}

/// A [`SimConfig`] that passed [`SimConfig::validate`]; the only way to build an `Env`.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidConfig(SimConfig);

impl ValidConfig {
    /// The validated configuration.
    pub fn get(&self) -> &SimConfig {
        &self.0
    }
}

impl SimConfig {
    /// Parses a TOML document (`path` only names it in errors), then validates it.
    pub fn from_toml_str(text: &str, path: &str) -> Result<ValidConfig> {
        let cfg: SimConfig = toml::from_str(text).map_err(|e| SimError::Parse {
            path: path.to_string(),
            message: e.to_string().replace('\n', " ").trim().to_string(),
        })?;
        cfg.validate()
    }

    /// Reads and validates a TOML config file.
    pub fn load(path: &std::path::Path) -> Result<ValidConfig> {
        let text =
            aerotrack_files::read_config(path).map_err(|source| SimError::read(path, source))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks every value and the consistency between them.
    pub fn validate(&self) -> Result<ValidConfig> {
        check_range("dt_s", self.dt_s, 0.001, 1.0)?;
        if !(1..=100_000).contains(&self.episode_steps) {
            return Err(invalid(
                "episode_steps",
                "in [1, 100000]",
                self.episode_steps,
            ));
        }
        let g = &self.gimbal;
        check_range("gimbal.tilt_min_deg", g.tilt_min_deg, -90.0, 0.0)?;
        check_range("gimbal.tilt_max_deg", g.tilt_max_deg, g.tilt_min_deg, 0.0)?;
        if g.tilt_max_deg <= g.tilt_min_deg {
            return Err(invalid(
                "gimbal.tilt_max_deg",
                &format!("greater than gimbal.tilt_min_deg = {}", g.tilt_min_deg),
                g.tilt_max_deg,
            ));
        }
        check_range("gimbal.roll_max_deg", g.roll_max_deg, 0.0, 90.0)?;
        check_range(
            "gimbal.initial_zoom",
            g.initial_zoom,
            self.camera.zoom_min(),
            self.camera.zoom_max(),
        )?;
        check_open_closed("gimbal.alpha", g.alpha, 0.0, 1000.0)?;
        check_open_closed("gimbal.beta", g.beta, 0.0, 100.0)?;
        let s = &self.sensor;
        check_range("sensor.jitter_fraction", s.jitter_fraction, 0.0, 1.0)?;
        check_open_closed("sensor.detect_n50", s.detect_n50, 0.0, 100.0)?;
        if s.latency_frames > 1 {
            return Err(invalid("sensor.latency_frames", "0 or 1", s.latency_frames));
        }
        let t = &self.teacher;
        check_open_closed("teacher.n50", t.n50, 0.0, 1000.0)?;
        check_range("teacher.e0", t.e0, 0.0, 20.0)?;
        check_range("teacher.e1", t.e1, 0.0, 20.0)?;
        check_open_closed("teacher.visibility_km", t.visibility_km, 0.0, 1000.0)?;
        check_range(
            "teacher.turbulence_blur_urad",
            t.turbulence_blur_urad,
            0.0,
            1e4,
        )?;
        check_range("teacher.exposure_s", t.exposure_s, 0.0, 1.0)?;
        check_range("reward.m", self.reward.m, 0.0, 1e3)?;
        check_range("reward.n", self.reward.n, 0.0, 1e3)?;
        check_range(
            "start.spawn_half_extent_m",
            self.start.spawn_half_extent_m,
            0.0,
            1e6,
        )?;
        if let Some(cut) = self.signal_cut
            && (cut.end_step <= cut.start_step || cut.end_step > self.episode_steps)
        {
            return Err(invalid(
                "signal_cut",
                &format!(
                    "start_step < end_step <= episode_steps = {}",
                    self.episode_steps
                ),
                format!("[{}, {})", cut.start_step, cut.end_step),
            ));
        }
        self.vehicle
            .validate()
            .map_err(|e| SimError::Model(format!("vehicle.{e}")))?;
        self.uav
            .validate()
            .map_err(|e| SimError::Model(format!("uav.{e}")))?;
        self.vibration
            .validate()
            .map_err(|e| SimError::Model(format!("vibration.{e}")))?;
        Ok(ValidConfig(self.clone()))
    }
}

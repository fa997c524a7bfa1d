//! A predictive classical baseline that sees only what the agent sees: a constant-velocity
//! Kalman filter on the line of sight to the vehicle, commands aimed at where it will be at
//! the next frame and rounded to the agent's discrete actions, a zoom that goes to 400× while
//! the vehicle stays comfortably in view, and a coast-then-search behaviour when the
//! detector loses it.
//!
//! [`PredictiveController`] reads only the [`Observation`] (the `truth` argument of
//! [`Controller::act`] is ignored) and what a camera knows of itself: the commands it gave
//! since the reset, the initial zoom, and the world's constants (focal length per zoom, α, β,
//! dt, the detector's latency and jitter, the UAV's altitude and standoff range for a prior
//! on the tilt). Its actions are always [`Action::Discrete`], built with
//! [`Action::quantize`].
//!
//! # Example
//! ```
//! use aerotrack_predictive::PredictiveController;
//! use aerotrack_sim::{Controller, Env, World};
//!
//! let config = World::paper().config("normal")?;
//! let mut controller = PredictiveController::new(config.get());
//! let mut env = Env::new(&config);
//! let mut obs = env.reset(3);
//! for _ in 0..200 {
//!     let action = controller.act(&obs, env.info());
//!     obs = env.step(&action).observation;
//!     assert!(env.info().visible);
//! }
//! assert!(env.info().camera.zoom > 300.0, "it zooms in");
//! # Ok::<(), aerotrack_sim::SimError>(())
//! ```
//!
//! # The model
//!
//! Each image axis has an [`AxisFilter`] on an absolute line-of-sight angle: the pan of the
//! ray to the vehicle (degrees, counted from the pan at the reset, which the controller
//! calls 0) and its tilt (degrees, from a prior on the tilt at the reset plus the pitch
//! commands since). A detection is turned into those two angles by casting the ray through
//! its pixel from the pose the camera had when that frame was taken (one frame before the
//! observation arrives). The command aims the next frame's pose at the filter's prediction
//! for that frame. docs/MODEL.md §4a has every constant and rule.
//!
//! [`Controller::act`] is [`PredictiveController::observe`], then
//! [`PredictiveController::plan`], then [`PredictiveController::commit`] of the planned
//! levels; called one by one, they let an agent that commands the camera itself keep the
//! same filter on its own commands and read it ([`PredictiveController::estimate`], the
//! inputs `observation-action-estimate` and `observation-estimate` of a PPO agent).

mod filter;

pub use filter::AxisFilter;

use aerotrack_sim::geometry::Intrinsics;
use aerotrack_sim::{Action, Command, Controller, Observation, SimConfig, StepInfo};
use serde::{Deserialize, Serialize};

/// The tunable constants of [`PredictiveController`]; [`PredictiveTuning::default`] is the
/// tuned set (each value's reason is on its field and in docs/MODEL.md §4a).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictiveTuning {
    /// Process noise q of both axes (degrees² per second³), the spectral density of the
    /// line-of-sight rate's random walk.
    pub accel_noise: f64,
    /// Process noise while the vehicle is not detected (degrees² per second³): larger, so the
    /// uncertainty the zoom rule sees grows quickly when the prediction is all there is.
    pub accel_noise_lost: f64,
    /// A detection's bounding-box side per √(reported area): the detector's jitter is 5 % of
    /// the box's width and height, and the observation carries only the hull area.
    pub box_per_sqrt_area: f64,
    /// A floor under the measurement's standard deviation (degrees), for what the jitter
    /// model leaves out (gimbal vibration, the clipped box at the image's edge).
    pub noise_floor_deg: f64,
    /// The rate's standard deviation at the reset (degrees per second).
    pub initial_rate_sigma_deg_s: f64,
    /// How many standard deviations of the predicted line of sight must fit in the view,
    /// beside the predicted offset, for the zoom to go on in.
    pub fit_sigmas: f64,
    /// The share of the half field of view that the predicted offset and its
    /// [`fit_sigmas`](Self::fit_sigmas) may fill.
    pub fov_fill: f64,
    /// How much more than the correction the next step needs one maximal step (α·2/z) must
    /// turn before the zoom goes on in.
    pub slew_margin: f64,
    /// Frames without a detection during which the camera only coasts on the prediction
    /// (misses happen while the vehicle is still in view) before it zooms out to search.
    pub coast_frames: u32,
    /// The widest zoom the search goes to: wide enough to hold the prediction's
    /// uncertainty after a cut, narrow enough for the detector to see the vehicle.
    pub search_zoom: f64,
    /// The zoom the controller aims for while tracking comfortably.
    pub max_zoom: f64,
}

impl Default for PredictiveTuning {
    fn default() -> Self {
        Self {
            accel_noise: ACCEL_NOISE,
            accel_noise_lost: ACCEL_NOISE_LOST,
            box_per_sqrt_area: BOX_PER_SQRT_AREA,
            noise_floor_deg: NOISE_FLOOR_DEG,
            initial_rate_sigma_deg_s: INITIAL_RATE_SIGMA_DEG_S,
            fit_sigmas: FIT_SIGMAS,
            fov_fill: FOV_FILL,
            slew_margin: SLEW_MARGIN,
            coast_frames: COAST_FRAMES,
            search_zoom: SEARCH_ZOOM,
            max_zoom: 400.0,
        }
    }
}

/// Process noise q (degrees² per second³). Tuned on the simulator (episodes of another root
/// seed than the tests'): the line of sight turns at ≈ 1 °/s, steadily (the UAV's orbit),
/// with slow changes of rate from the UAV's gusts and lagged velocity loop, so a small q
/// keeps the rate estimate steady through the 5 % box jitter; 0.02–0.03 gave the lowest
/// mean CLE, 0.01 lags behind the rate changes, 0.1 is 4 % worse.
pub const ACCEL_NOISE: f64 = 0.03;

/// Process noise while the vehicle is not detected (degrees² per second³). Chosen larger
/// than [`ACCEL_NOISE`], as for a manoeuvring vehicle, so that a prediction coasted through
/// a cut carries a large uncertainty: the first detection after it moves the estimate to
/// the measurement at once, and the fit rule keeps the zoom out until the filter settles.
pub const ACCEL_NOISE_LOST: f64 = 1.0;

/// Bounding-box side per √(hull area). Chosen: the hull of a box seen from 35–55° above
/// fills ≈ 60–70 % of its bounding box, so the box side is ≈ 1.2–1.3·√area.
pub const BOX_PER_SQRT_AREA: f64 = 1.25;

/// Measurement noise floor (degrees), added in quadrature to the jitter's. Tuned: 0.02–0.04
/// gave the same mean CLE and 0 a slightly larger one; 0.02 is a fifth of the vibration
/// scenario's σ and about the jitter itself (≈ 0.015–0.03° at any zoom).
pub const NOISE_FLOOR_DEG: f64 = 0.02;

/// The rate's standard deviation at the reset (degrees per second). Chosen: the line of
/// sight turns at up to ≈ 2.5 °/s in this world, ≈ 1 °/s typically.
pub const INITIAL_RATE_SIGMA_DEG_S: f64 = 2.0;

/// Standard deviations of the prediction that must fit in the view. Chosen: 3σ, so the
/// vehicle leaves the view by the filter's error alone on well under 1 % of frames.
pub const FIT_SIGMAS: f64 = 3.0;

/// Share of the half field of view the offset and its spread may fill. Chosen: 0.6, a
/// margin for what the filter does not model (a turn starting between frames).
pub const FOV_FILL: f64 = 0.6;

/// Slew margin. Chosen as the ground-truth controller's 1.25: at 400× one maximal step
/// (0.25°) then covers a line of sight turning at up to 2 °/s (pan degrees) including one
/// standard deviation of the rate estimate. Tuned: 1.0–1.25 gave the same CLE, 1.5 zooms
/// out too often (mean tail zoom 374×, CLE 3 % worse).
pub const SLEW_MARGIN: f64 = 1.25;

/// Frames of coasting before the search. Chosen: 5 (0.5 s); the detector misses a frame now
/// and then while the vehicle is still in view, and a miss streak of five is rare.
pub const COAST_FRAMES: u32 = 5;

/// The widest zoom of the search. Chosen: 50×, the start zoom, at which the detector
/// reports the vehicle on nearly every frame and the half field of view (≈ 6.8° vertically)
/// holds a 2 s coast's error many times over (paper's world, K = 8).
pub const SEARCH_ZOOM: f64 = 50.0;

/// A commanded camera pose as the controller integrates it: pan from the reset's pan
/// (degrees); tilt from the prior (degrees), kept within the gimbal's tilt range as the
/// camera's command is (in the prior's frame: the true tilt at the reset is unknown, so
/// near a limit the clamp is off by the prior's error, where without it a pose pitched past
/// the limit would drift without bound); roll (degrees, 0 at the reset as the camera's,
/// within ± its limit; only an agent that commands roll moves it); zoom.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Pose {
    pan: f64,
    tilt: f64,
    roll: f64,
    zoom: f64,
}

/// The predictive controller (name `predictive`). See the crate documentation.
#[derive(Clone, Debug)]
pub struct PredictiveController {
    tuning: PredictiveTuning,
    camera: Intrinsics,
    dt: f64,
    alpha: f64,
    beta: f64,
    jitter: f64,
    initial_zoom: f64,
    tilt_prior_deg: f64,
    /// The gimbal's tilt range and roll limit (degrees), as the camera clamps its command.
    tilt_range: (f64, f64),
    roll_max: f64,
    /// Observations since the reset: the frame the next one belongs to.
    calls: u32,
    /// The frame the filters describe.
    filter_frame: u32,
    pose: Pose,
    pose_prev: Pose,
    pan: AxisFilter,
    tilt: AxisFilter,
    misses: u32,
    /// The prediction's horizon (seconds) and process noise of the latest observation.
    horizon: f64,
    q: f64,
}

/// What [`PredictiveController::plan`] decides from the filters: the discrete levels of
/// pitch, yaw and zoom, and the aim and zoom room behind them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// The pitch, yaw and zoom levels (−2..=2).
    pub levels: [i8; 3],
    /// The predicted line of sight at the next frame less the present pose (pitch, yaw;
    /// degrees).
    pub aim_deg: [f64; 2],
    /// The zoom the fit and slew rules allow (the search's rule applied, before the step's
    /// limit).
    pub zoom_goal: f64,
    /// The zoom the camera is at (as the controller integrates it).
    pub zoom: f64,
}

/// What the filters say before a command, in the units an agent reads (the inputs
/// `observation-action-estimate` and `observation-estimate` of a PPO agent;
/// `docs/MODEL.md` §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The aim (pitch, yaw) in maximal steps at the present zoom (α·2/z degrees).
    pub aim_steps: [f64; 2],
    /// log2 of the zoom the rules allow over the present zoom: > 0 the view may narrow,
    /// < 0 it must widen.
    pub zoom_room_log2: f64,
    /// Frames since the last detection.
    pub misses: u32,
}

impl PredictiveController {
    /// The controller for a world, with the tuned constants.
    pub fn new(config: &SimConfig) -> Self {
        Self::with_tuning(config, PredictiveTuning::default())
    }

    /// The controller for a world with other constants.
    pub fn with_tuning(config: &SimConfig, tuning: PredictiveTuning) -> Self {
        let uav = &config.uav;
        let standoff = 0.5 * (uav.standoff_min_m + uav.standoff_max_m);
        // within the gimbal's range, as the camera's tilt at the reset is
        let tilt_prior_deg = (-libm::atan(uav.altitude_m / standoff).to_degrees())
            .clamp(config.gimbal.tilt_min_deg, config.gimbal.tilt_max_deg);
        let mut c = Self {
            tuning,
            camera: config.camera,
            dt: config.dt_s,
            alpha: config.gimbal.alpha,
            beta: config.gimbal.beta,
            jitter: config.sensor.jitter_fraction,
            initial_zoom: config.gimbal.initial_zoom,
            tilt_prior_deg,
            tilt_range: (config.gimbal.tilt_min_deg, config.gimbal.tilt_max_deg),
            roll_max: config.gimbal.roll_max_deg,
            calls: 0,
            filter_frame: 0,
            pose: Pose {
                pan: 0.0,
                tilt: tilt_prior_deg,
                roll: 0.0,
                zoom: config.gimbal.initial_zoom,
            },
            pose_prev: Pose {
                pan: 0.0,
                tilt: tilt_prior_deg,
                roll: 0.0,
                zoom: config.gimbal.initial_zoom,
            },
            pan: AxisFilter::new(0.0, 0.0, 0.0),
            tilt: AxisFilter::new(0.0, 0.0, 0.0),
            misses: 0,
            horizon: 0.0,
            q: 0.0,
        };
        c.reset(0);
        c
    }

    /// The constants in use.
    pub fn tuning(&self) -> &PredictiveTuning {
        &self.tuning
    }

    /// Folds `observation` into the filters (one call per frame, before [`Self::plan`]):
    /// the first half of [`Controller::act`], for a caller that commands the camera itself
    /// and tells the controller what it did with [`Self::commit`].
    pub fn observe(&mut self, observation: &Observation) {
        let t = self.tuning;
        let k = self.calls;
        self.calls += 1;
        // The observation at frame k ≥ 1 describes frame k − 1 (one frame of latency); the
        // first two both describe the reset frame, so the second brings nothing new.
        let described = k.saturating_sub(1);
        let fresh = k != 1;
        let q = if self.misses > 0 {
            t.accel_noise_lost
        } else {
            t.accel_noise
        };
        while self.filter_frame < described {
            self.pan.predict(self.dt, q);
            self.tilt.predict(self.dt, q);
            self.filter_frame += 1;
        }
        if fresh {
            if observation.found() {
                let pose = if k == 0 { self.pose } else { self.pose_prev };
                self.measure(observation, &pose);
                self.misses = 0;
            } else {
                self.misses += 1;
            }
        }
        self.horizon = f64::from(k + 1 - described) * self.dt;
        self.q = q;
    }

    /// The command the controller would give after the latest [`Self::observe`]: aim the
    /// next frame's pose at the prediction for it, zoom as far in as the rules allow.
    pub fn plan(&self) -> Plan {
        // Aim the next frame's pose at the prediction for it.
        let (t, horizon, q) = (self.tuning, self.horizon, self.q);
        let pose = self.pose;
        let target_pan = self.pan.angle_at(horizon);
        let target_tilt = self.tilt.angle_at(horizon);
        let wanted = Command {
            pitch_deg: target_tilt - pose.tilt,
            yaw_deg: target_pan - pose.pan,
            roll_deg: 0.0,
            zoom: 0.0,
        };
        let Action::Discrete([a_pitch, a_yaw, _, _]) =
            Action::quantize(&wanted, pose.zoom, self.alpha, self.beta)
        else {
            unreachable!("quantize gives a discrete action")
        };
        let level = self.alpha / pose.zoom;
        let next_pan = pose.pan + f64::from(a_yaw) * level;
        let next_tilt =
            (pose.tilt + f64::from(a_pitch) * level).clamp(self.tilt_range.0, self.tilt_range.1);

        // The zoom: as far in as the predicted offset and spread fit the view and one step
        // can still follow the line of sight; out to search after a coast.
        let q_h = q * horizon.powi(3) / 3.0;
        let sig_pan = (self.pan.sigma_at(horizon).powi(2) + q_h).sqrt();
        let sig_tilt = (self.tilt.sigma_at(horizon).powi(2) + q_h).sqrt();
        let cos_tilt = libm::cos(target_tilt.to_radians()).max(0.05);
        let e_pan = (target_pan - next_pan).abs();
        let e_tilt = (target_tilt - next_tilt).abs();
        let need_h = (e_pan + t.fit_sigmas * sig_pan) * cos_tilt / t.fov_fill;
        let need_v = (e_tilt + t.fit_sigmas * sig_tilt) / t.fov_fill;
        let half = self.camera.half_extent_px();
        let fpz = self.camera.focal_px(1.0);
        let fit = |need_deg: f64, half_px: f64| -> f64 {
            let tan = libm::tan(need_deg.to_radians());
            if tan > 0.0 {
                half_px / (fpz * tan)
            } else {
                f64::INFINITY
            }
        };
        let z_fit = fit(need_h, half.x).min(fit(need_v, half.y));
        // The motion one step must follow: the predicted rate and one standard deviation of
        // it. The rounding residual is left out: the aim is absolute, so it never builds up.
        let step_pan = (self.pan.rate.abs() + self.pan.sigma_rate()) * self.dt;
        let step_tilt = (self.tilt.rate.abs() + self.tilt.sigma_rate()) * self.dt;
        let needed = step_pan.max(step_tilt);
        let z_slew = if needed > 0.0 {
            self.alpha * f64::from(Action::MAX) / (t.slew_margin * needed)
        } else {
            f64::INFINITY
        };
        let mut goal = t.max_zoom.min(z_fit).min(z_slew);
        if self.misses > t.coast_frames {
            goal = goal.min(pose.zoom - 2.0 * self.beta);
        }
        let goal = goal.max(t.search_zoom.min(pose.zoom));
        let max_dz = 2.0 * self.beta;
        let dz = (goal - pose.zoom).clamp(-max_dz, max_dz);
        // Rounded down: zooming in stops short of the limit rather than passing it, zooming
        // out goes at least as wide as it needs.
        let a_zoom = ((dz / self.beta).floor() as i8).clamp(-Action::MAX, Action::MAX);
        Plan {
            levels: [a_pitch, a_yaw, a_zoom],
            aim_deg: [wanted.pitch_deg, wanted.yaw_deg],
            zoom_goal: goal,
            zoom: pose.zoom,
        }
    }

    /// The filters' state after the latest [`Self::observe`], as an agent's inputs.
    pub fn estimate(&self) -> Estimate {
        let plan = self.plan();
        let max_step = self.alpha * f64::from(Action::MAX) / plan.zoom;
        Estimate {
            aim_steps: plan.aim_deg.map(|a| a / max_step),
            zoom_room_log2: libm::log2(plan.zoom_goal / plan.zoom),
            misses: self.misses,
        }
    }

    /// Integrates the pose through the command the camera was given after the latest
    /// [`Self::observe`]: the discrete action's four levels, clamped as the gimbal clamps
    /// them (tilt to its range, in the prior's frame; roll to ± its limit; zoom to the
    /// lens's), so that an agent that rolls keeps the filter's pose the camera's and one that
    /// pitches past a limit does not drift beyond it. A continuous action holds the pose.
    pub fn commit(&mut self, action: &Action) {
        let levels = match action {
            Action::Discrete(a) => a.map(|v| v.clamp(-Action::MAX, Action::MAX)),
            Action::Continuous(_) => [0; 4],
        };
        self.commit_levels(levels);
    }

    /// The pitch, yaw, roll and zoom levels as the camera applies them.
    fn commit_levels(&mut self, [a_pitch, a_yaw, a_roll, a_zoom]: [i8; 4]) {
        let pose = self.pose;
        let level = self.alpha / pose.zoom;
        let (tilt_min, tilt_max) = self.tilt_range;
        self.pose_prev = pose;
        self.pose = Pose {
            pan: pose.pan + f64::from(a_yaw) * level,
            tilt: (pose.tilt + f64::from(a_pitch) * level).clamp(tilt_min, tilt_max),
            roll: (pose.roll + f64::from(a_roll) * level).clamp(-self.roll_max, self.roll_max),
            zoom: self
                .camera
                .clamp_zoom(pose.zoom + f64::from(a_zoom) * self.beta),
        };
    }

    /// The line-of-sight filters (pan, tilt) as of the frame the last observation described.
    pub fn filters(&self) -> (&AxisFilter, &AxisFilter) {
        (&self.pan, &self.tilt)
    }

    /// Frames since the last detection (0 while the vehicle is reported).
    pub fn misses(&self) -> u32 {
        self.misses
    }

    /// The line of sight (pan, tilt in degrees, the controller's frame) of the ray through
    /// pixel (`x`, `y`) (relative to the image centre, y down) of a camera at `pose`.
    fn ray_angles(&self, pose: &Pose, x: f64, y: f64) -> (f64, f64) {
        // A rolled picture turns the pixel by the roll (`aerotrack_geometry`'s sign: the
        // level picture's pixel is (cos·x − sin·y, sin·x + cos·y)); a level pose skips it,
        // so a controller that never rolls reads the pixel exactly as given.
        let (x, y) = if pose.roll == 0.0 {
            (x, y)
        } else {
            let (s, c) = libm::sincos(pose.roll.to_radians());
            (c * x - s * y, s * x + c * y)
        };
        let f = self.camera.focal_px(pose.zoom);
        let (st, ct) = libm::sincos(pose.tilt.to_radians());
        // The ray f·forward + x·right + y·down in a frame turned to the camera's pan.
        let ahead = f * ct + y * st;
        let left = -x;
        let up = f * st - y * ct;
        let d_pan = libm::atan2(left, ahead).to_degrees();
        let tilt = libm::atan2(up, libm::hypot(ahead, left)).to_degrees();
        (pose.pan + d_pan, tilt)
    }

    /// Folds a detection of the frame taken at `pose` into the filters.
    fn measure(&mut self, obs: &Observation, pose: &Pose) {
        let half = self.camera.half_extent_px();
        let (w, h) = (2.0 * half.x, 2.0 * half.y);
        let (x, y) = (obs.x() * w, obs.y() * h);
        let area = (obs.area_fraction() * w * h).max(0.0);
        let (pan, tilt) = self.ray_angles(pose, x, y);
        let f = self.camera.focal_px(pose.zoom);
        let sigma_px = self.jitter * self.tuning.box_per_sqrt_area * area.sqrt();
        let sigma_deg = libm::atan(sigma_px / f).to_degrees();
        let floor = self.tuning.noise_floor_deg;
        let r_tilt = sigma_deg * sigma_deg + floor * floor;
        let cos_tilt = libm::cos(tilt.to_radians()).max(0.05);
        let r_pan = r_tilt / (cos_tilt * cos_tilt);
        self.pan.update(pan, r_pan);
        self.tilt.update(tilt, r_tilt);
    }
}

impl Controller for PredictiveController {
    fn name(&self) -> &str {
        "predictive"
    }

    fn reset(&mut self, _seed: u64) {
        let pose = Pose {
            pan: 0.0,
            tilt: self.tilt_prior_deg,
            roll: 0.0,
            zoom: self.initial_zoom,
        };
        self.pose = pose;
        self.pose_prev = pose;
        self.calls = 0;
        self.filter_frame = 0;
        self.misses = 0;
        self.horizon = 0.0;
        self.q = 0.0;
        // The camera starts aimed exactly at the vehicle: the line of sight is the pose.
        let rate = self.tuning.initial_rate_sigma_deg_s;
        self.pan = AxisFilter::new(pose.pan, 1e-3, rate);
        self.tilt = AxisFilter::new(pose.tilt, 1e-3, rate);
    }

    fn act(&mut self, observation: &Observation, _truth: &StepInfo) -> Action {
        self.observe(observation);
        let [a_pitch, a_yaw, a_zoom] = self.plan().levels;
        self.commit_levels([a_pitch, a_yaw, 0, a_zoom]);
        Action::Discrete([a_pitch, a_yaw, 0, a_zoom])
    }
}

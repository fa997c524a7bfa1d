//! The UE-free simulator: one episode of a UAV's PTZ camera tracking a ground vehicle.
//!
//! A step applies the action to the gimbal, advances the vehicle, the UAV and the gimbal
//! vibration by dt, renders the frame geometrically (the vehicle's box projected through the
//! pinhole), computes the teacher p̄, passes the frame through the detector and returns the
//! paper's observation and reward (§3.3) with the ground truth beside them. The step does
//! not allocate and never fails: everything fallible was checked by [`SimConfig::validate`].

use std::sync::Arc;

use aerotrack_dynamics::{Uav, Vehicle, VehicleState, Vibration};
use aerotrack_geometry::{BoxProjection, CameraView, PtzPose, aim_at, project_box_along, wrap_deg};
use glam::{DVec2, DVec3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::config::{SimConfig, ValidConfig};
use crate::seed::{derive_seed, stream};
use crate::sensor::{Detection, Sensor};
use crate::teacher::{FrameProbabilities, Teacher};
use crate::types::{
    Action, CameraState, Observation, RecognitionQuery, Recognizer, SrmInput, StepInfo, StepResult,
    ViewTruth,
};

/// The first half of a frame ([`Env::frame_geometry`]), what its second half
/// ([`Env::frame_report`]) reads.
#[derive(Clone, Copy, Debug)]
struct FrameGeometry {
    camera: CameraState,
    centroid: DVec3,
    proj: BoxProjection,
    view_truth: ViewTruth,
    probabilities: FrameProbabilities,
    aspect_deg: f64,
}

/// One simulated episode at a time; `reset(seed)` starts the next.
#[derive(Clone)]
pub struct Env {
    cfg: SimConfig,
    teacher: Teacher,
    recognizer: Option<Arc<dyn Recognizer>>,
    sensor: Sensor,
    vehicle: Vehicle,
    uav: Uav,
    vibration: Vibration,
    rng_vehicle: Pcg64Mcg,
    rng_uav: Pcg64Mcg,
    rng_vibration: Pcg64Mcg,
    rng_sensor: Pcg64Mcg,
    commanded: CameraState,
    prev_forward: DVec3,
    step: u32,
    seed: u64,
    observation: Observation,
    info: StepInfo,
    /// The first half of the frame under way, between [`Env::observe_geometry`] and
    /// [`Env::observe_report`].
    pending: Option<FrameGeometry>,
}

impl std::fmt::Debug for Env {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Env")
            .field("seed", &self.seed)
            .field("step", &self.step)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

impl Env {
    /// An environment whose reward uses the teacher p̄ (reset with seed 0).
    pub fn new(config: &ValidConfig) -> Self {
        Self::build(config, None)
    }

    /// An environment whose reward's p_t comes from `recognizer` (the trained SRM in
    /// training); the teacher p̄ is still reported in [`StepInfo::teacher_p`].
    pub fn with_recognizer(config: &ValidConfig, recognizer: Arc<dyn Recognizer>) -> Self {
        Self::build(config, Some(recognizer))
    }

    fn build(config: &ValidConfig, recognizer: Option<Arc<dyn Recognizer>>) -> Self {
        let cfg = config.get().clone();
        let teacher = Teacher::new(&cfg.teacher);
        let sensor = Sensor::new(&cfg.sensor, cfg.camera.half_extent_px());
        let mut rng = Pcg64Mcg::seed_from_u64(0);
        let v0 = VehicleState {
            position: DVec2::ZERO,
            heading_rad: 0.0,
            speed_mps: cfg.vehicle.nominal_speed_mps,
            turn_rate_rad_s: 0.0,
        };
        let vehicle = Vehicle::new(&cfg.vehicle, v0, &mut rng);
        let uav = Uav::new(&cfg.uav, vehicle.state(), &mut rng);
        let vibration = Vibration::new(&cfg.vibration, cfg.dt_s, &mut rng);
        let mut env = Self {
            cfg,
            teacher,
            recognizer,
            sensor,
            vehicle,
            uav,
            vibration,
            rng_vehicle: rng.clone(),
            rng_uav: rng.clone(),
            rng_vibration: rng.clone(),
            rng_sensor: rng,
            commanded: CameraState::default(),
            prev_forward: DVec3::NEG_Z,
            step: 0,
            seed: 0,
            observation: Observation::lost(0.0),
            info: StepInfo::default(),
            pending: None,
        };
        env.reset(0);
        env
    }

    /// The configuration this environment runs.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Steps taken in the current episode.
    pub fn steps(&self) -> u32 {
        self.step
    }

    /// The latest observation.
    pub fn observation(&self) -> &Observation {
        &self.observation
    }

    /// The latest ground truth.
    pub fn info(&self) -> &StepInfo {
        &self.info
    }

    /// The teacher that labels this world.
    pub fn teacher(&self) -> &Teacher {
        &self.teacher
    }

    /// Starts a new episode: random vehicle position and heading, the UAV on its standoff,
    /// the camera at the initial zoom aimed exactly at the vehicle (paper §4.2).
    pub fn reset(&mut self, seed: u64) -> Observation {
        self.seed = seed;
        self.step = 0;
        self.pending = None;
        let mut init = Pcg64Mcg::seed_from_u64(derive_seed(seed, stream::INIT));
        self.rng_vehicle = Pcg64Mcg::seed_from_u64(derive_seed(seed, stream::VEHICLE));
        self.rng_uav = Pcg64Mcg::seed_from_u64(derive_seed(seed, stream::UAV));
        self.rng_vibration = Pcg64Mcg::seed_from_u64(derive_seed(seed, stream::VIBRATION));
        self.rng_sensor = Pcg64Mcg::seed_from_u64(derive_seed(seed, stream::SENSOR));

        let half = self.cfg.start.spawn_half_extent_m;
        let position = if half > 0.0 {
            DVec2::new(
                init.random_range(-half..=half),
                init.random_range(-half..=half),
            )
        } else {
            DVec2::ZERO
        };
        let heading = init.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let v0 = VehicleState {
            position,
            heading_rad: heading,
            speed_mps: self.cfg.vehicle.nominal_speed_mps,
            turn_rate_rad_s: 0.0,
        };
        self.vehicle = Vehicle::new(&self.cfg.vehicle, v0, &mut self.rng_vehicle);
        self.uav = Uav::new(&self.cfg.uav, self.vehicle.state(), &mut self.rng_uav);
        self.vibration =
            Vibration::new(&self.cfg.vibration, self.cfg.dt_s, &mut self.rng_vibration);

        let centroid = self.vehicle_centroid();
        let (pan, tilt) = aim_at(self.uav.state().position, centroid);
        let g = &self.cfg.gimbal;
        self.commanded = CameraState {
            pan_deg: pan,
            tilt_deg: tilt.clamp(g.tilt_min_deg, g.tilt_max_deg),
            roll_deg: 0.0,
            zoom: g.initial_zoom,
        };
        self.prev_forward = self.view().forward();
        self.sensor.clear();
        self.render(None);
        self.observation
    }

    /// Puts the camera at `camera` (clamped to the gimbal's ranges) and re-renders the
    /// current frame without advancing time, as if the camera had been there all along (no
    /// slew blur, the detector's latency slot holds this frame). For sampling camera states
    /// — the state recognition model's data — and for tests; returns the new observation.
    pub fn set_camera(&mut self, camera: CameraState) -> Observation {
        let g = &self.cfg.gimbal;
        let finite = |v: f64, d: f64| if v.is_finite() { v } else { d };
        let c = self.commanded;
        self.commanded = CameraState {
            pan_deg: wrap_deg(finite(camera.pan_deg, c.pan_deg)),
            tilt_deg: finite(camera.tilt_deg, c.tilt_deg).clamp(g.tilt_min_deg, g.tilt_max_deg),
            roll_deg: finite(camera.roll_deg, c.roll_deg).clamp(-g.roll_max_deg, g.roll_max_deg),
            zoom: self.cfg.camera.clamp_zoom(finite(camera.zoom, c.zoom)),
        };
        self.prev_forward = self.view().forward();
        self.render(None);
        self.observation
    }

    /// Applies `action`, advances the world by dt and returns s_{t+1}, r_t and the truth.
    pub fn step(&mut self, action: &Action) -> StepResult {
        let (observation, reward, truncated) = self.advance(action);
        StepResult {
            observation,
            reward,
            truncated,
            info: self.info,
        }
    }

    /// [`Env::step`] without the copy of the truth (read it with [`Env::info`]): s_{t+1},
    /// r_t and whether the time limit is reached.
    #[inline]
    pub(crate) fn advance(&mut self, action: &Action) -> (Observation, f64, bool) {
        self.move_vehicle(action);
        self.move_uav();
        self.observe_report()
    }

    /// The first part of a step: the gimbal command and the vehicle. [`crate::VecEnv`]
    /// runs [`Env::move_vehicle`], [`Env::move_uav`], [`Env::observe_geometry`] and
    /// [`Env::observe_report`] each over its environments in turn, so that the processor
    /// overlaps the independent chains of neighbouring environments; each environment does
    /// the same operations in the same order as [`Env::advance`].
    #[inline]
    pub(crate) fn move_vehicle(&mut self, action: &Action) {
        self.apply(action);
        self.vehicle.step(self.cfg.dt_s, &mut self.rng_vehicle);
    }

    /// The second part of a step: the UAV, the gimbal vibration, the step count.
    #[inline]
    pub(crate) fn move_uav(&mut self) {
        let vs = self.vehicle.state();
        self.uav.step_with_velocity(
            vs.position,
            self.vehicle.velocity(),
            self.cfg.dt_s,
            &mut self.rng_uav,
        );
        self.vibration.step(&mut self.rng_vibration);
        self.step += 1;
    }

    /// The third part of a step, for the passes of [`crate::VecEnv`]: the first half of
    /// the frame, kept for [`Env::observe_report`].
    #[inline]
    pub(crate) fn observe_geometry(&mut self) {
        self.pending = Some(self.frame_geometry());
    }

    /// The last part of a step: the rest of the frame after [`Env::observe_geometry`] (the
    /// whole frame without it), the observation and the reward.
    #[inline]
    pub(crate) fn observe_report(&mut self) -> (Observation, f64, bool) {
        let geometry = match self.pending.take() {
            Some(g) => g,
            None => self.frame_geometry(),
        };
        self.frame_report(&geometry, Some(self.step));
        self.outcome()
    }

    /// s_{t+1}, r_t and whether the time limit is reached, of the frame just rendered.
    #[inline]
    fn outcome(&self) -> (Observation, f64, bool) {
        (
            self.observation,
            self.reward(&self.observation, self.info.reward_p),
            self.step >= self.cfg.episode_steps,
        )
    }

    /// The reward of §3.3: m·p_t − n·√((x/w)² + (y/h)²) when the vehicle is reported, −n
    /// when it is not.
    fn reward(&self, obs: &Observation, p: f64) -> f64 {
        let r = &self.cfg.reward;
        if obs.found() {
            r.m * p - r.n * (obs.x() * obs.x() + obs.y() * obs.y()).sqrt()
        } else {
            -r.n
        }
    }

    /// Updates the commanded gimbal state: angles by α·a/z_{t−1}, then the zoom by β·a.
    fn apply(&mut self, action: &Action) {
        let g = &self.cfg.gimbal;
        let z = self.commanded.zoom;
        let max_angle = g.alpha * f64::from(Action::MAX) / z;
        let max_zoom = g.beta * f64::from(Action::MAX);
        let (dp, dy, dr, dz) = match *action {
            Action::Discrete(a) => {
                let c = |v: i8| f64::from(v.clamp(-Action::MAX, Action::MAX));
                let k = g.alpha / z;
                (k * c(a[0]), k * c(a[1]), k * c(a[2]), g.beta * c(a[3]))
            }
            Action::Continuous(c) => {
                let lim = |v: f64, m: f64| if v.is_finite() { v.clamp(-m, m) } else { 0.0 };
                (
                    lim(c.pitch_deg, max_angle),
                    lim(c.yaw_deg, max_angle),
                    lim(c.roll_deg, max_angle),
                    lim(c.zoom, max_zoom),
                )
            }
        };
        let cam = &mut self.commanded;
        cam.tilt_deg = (cam.tilt_deg + dp).clamp(g.tilt_min_deg, g.tilt_max_deg);
        cam.pan_deg = wrap_deg(cam.pan_deg + dy);
        cam.roll_deg = (cam.roll_deg + dr).clamp(-g.roll_max_deg, g.roll_max_deg);
        cam.zoom = self.cfg.camera.clamp_zoom(cam.zoom + dz);
    }

    fn vehicle_centroid(&self) -> DVec3 {
        let p = self.vehicle.state().position;
        self.cfg.target.centroid(DVec3::new(p.x, p.y, 0.0))
    }

    /// The actual camera state: the command plus the gimbal vibration.
    fn actual_camera(&self) -> CameraState {
        let (dt, dr) = self.vibration.offsets_deg();
        let c = self.commanded;
        CameraState {
            pan_deg: c.pan_deg,
            tilt_deg: (c.tilt_deg + dt).clamp(-90.0, 90.0),
            roll_deg: c.roll_deg + dr,
            zoom: c.zoom,
        }
    }

    fn view(&self) -> CameraView {
        self.view_of(&self.actual_camera())
    }

    /// The camera posed at `c` (the actual camera state) on the UAV.
    #[inline]
    fn view_of(&self, c: &CameraState) -> CameraView {
        CameraView::new(
            &self.cfg.camera,
            self.uav.state().position,
            &PtzPose {
                pan_deg: c.pan_deg,
                tilt_deg: c.tilt_deg,
                roll_deg: c.roll_deg,
                zoom: c.zoom,
            },
        )
    }

    /// Renders the current frame into `self.observation` and `self.info`: ground truth,
    /// teacher, detector, observation. `step` is `None` at reset (the latency slot is primed
    /// with the reset frame's report).
    fn render(&mut self, step: Option<u32>) {
        let geometry = self.frame_geometry();
        self.frame_report(&geometry, step);
    }

    /// The first half of [`Env::render`]: the camera, the vehicle's projection, the view's
    /// truth, the teacher's and the detector's probabilities and the aspect ζ (moves
    /// `prev_forward` on to this frame's axis).
    #[inline]
    fn frame_geometry(&mut self) -> FrameGeometry {
        let camera = self.actual_camera();
        let view = self.view_of(&camera);
        let vs = *self.vehicle.state();
        let us = *self.uav.state();
        let ground = DVec3::new(vs.position.x, vs.position.y, 0.0);
        let centroid = self.cfg.target.centroid(ground);
        let proj: BoxProjection =
            project_box_along(&view, &self.cfg.target, ground, self.vehicle.direction());

        // Motion blur: the camera's angular rate (slew and vibration) over the exposure. The
        // chord between unit axes is the angle to within θ³/24 (< 1e-5 relative for the
        // ≤ 2° a step that the gimbal moves), and needs no atan2.
        let forward = view.forward();
        let rate = (forward - self.prev_forward).length() / self.cfg.dt_s;
        self.prev_forward = forward;
        let rel = centroid - us.position;
        let range = rel.length();
        let view_truth = ViewTruth {
            full_area_px: proj.full_area_px,
            visible_fraction: proj.visible_fraction,
            motion_blur_px: rate * self.cfg.teacher.exposure_s * view.focal_px(),
            focal_px: view.focal_px(),
            range_m: range,
        };
        let probabilities = self.teacher.frame_ln(
            &view_truth,
            self.sensor.detect_n50(),
            self.sensor.ln_detect_n50(),
        );

        // SRM input's aspect ζ in the vehicle's frame: one atan2 of (left, ahead)
        // components, already in [−180°, 180°]; −180 is mapped to 180 to keep the
        // half-open range.
        let to_uav = DVec2::new(us.position.x - vs.position.x, us.position.y - vs.position.y);
        let dir = self.vehicle.direction();
        let aspect = libm::atan2(dir.perp_dot(to_uav), dir.dot(to_uav)).to_degrees();
        FrameGeometry {
            camera,
            centroid,
            proj,
            view_truth,
            probabilities,
            aspect_deg: if aspect <= -180.0 { 180.0 } else { aspect },
        }
    }

    /// The second half of [`Env::render`]: the detector's report, the observation and
    /// the ground truth of the frame `geometry` describes, into `self.observation` and
    /// `self.info`.
    #[inline]
    fn frame_report(&mut self, geometry: &FrameGeometry, step: Option<u32>) {
        let FrameGeometry {
            camera,
            centroid,
            proj,
            view_truth,
            probabilities: frame,
            aspect_deg: aspect,
        } = *geometry;
        let vs = *self.vehicle.state();
        let us = *self.uav.state();
        let teacher_p = frame.teacher;

        // The detector (or the ideal sensor), latency, and the signal cut.
        let report = if self.sensor.is_ideal() {
            match proj.centre_px {
                Some(c) if proj.centre_in_image => Some(Detection {
                    centre_px: c,
                    area_px: proj.area_px,
                }),
                _ => None,
            }
        } else {
            let now = self
                .sensor
                .detect(&proj, frame.detect, &mut self.rng_sensor);
            match step {
                None => {
                    self.sensor.prime(now);
                    now
                }
                Some(_) => self.sensor.deliver(now),
            }
        };
        let cut = match (step, self.cfg.signal_cut) {
            (Some(s), Some(window)) => window.contains(s),
            _ => false,
        };
        let cam = &self.cfg.camera;
        let half = cam.half_extent_px();
        let zoom_fraction = camera.zoom / cam.zoom_max();
        let observation = match report {
            Some(d) if !cut => Observation([
                d.centre_px.x / (2.0 * half.x),
                d.centre_px.y / (2.0 * half.y),
                zoom_fraction,
                d.area_px / (4.0 * half.x * half.y),
                1.0,
            ]),
            _ => Observation::lost(zoom_fraction),
        };

        // SRM input: range, aspect ζ, tilt, zoom, f.
        let srm = SrmInput {
            range_m: view_truth.range_m,
            aspect_deg: aspect,
            tilt_deg: camera.tilt_deg,
            zoom: camera.zoom,
            flag: observation.0[4],
        };
        let reward_p = match &self.recognizer {
            None => teacher_p,
            Some(r) => r.probability(&RecognitionQuery {
                srm,
                truth: view_truth,
            }),
        };
        self.observation = observation;
        self.info = StepInfo {
            step: self.step,
            centre_px: proj.centre_px,
            visible: proj.centre_in_image,
            area_px: proj.area_px,
            teacher_p,
            reward_p,
            srm,
            view: view_truth,
            camera,
            commanded: self.commanded,
            uav_position: us.position,
            uav_velocity: us.ground_velocity(),
            vehicle_position: centroid,
            vehicle_velocity: self.vehicle.velocity(),
            vehicle_heading_rad: vs.heading_rad,
            signal_cut: cut,
            detected: observation.found(),
        };
    }
}

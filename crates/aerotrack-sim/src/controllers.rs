//! Three reference controllers: [`GroundTruthController`], which aims and zooms from
//! privileged state (the upper bound for every table), [`QuantizedTruthController`], the
//! same aim with its commands rounded to the agent's discrete action set (the best a
//! discrete agent could do knowing the truth), and [`HoldController`], which never moves
//! (the lower bound, and calibration target C3).

use aerotrack_geometry::{aim_at, wrap_deg};

use crate::config::SimConfig;

use crate::types::{Action, Command, Controller, Observation, StepInfo};

/// How much more than the needed correction one step of the ground-truth controller must be
/// able to turn before it zooms in further. Chosen: 1.25 keeps it at 400× while the line of
/// sight turns at ≤ 2°/s (0.25° a step / 1.25) and zooms out before it falls behind.
pub const SLEW_MARGIN: f64 = 1.25;

/// Aims at where the vehicle will be after the next step, seen from where the UAV will be,
/// and zooms in at the largest rate toward `target_zoom` — but no further than the zoom at
/// which one step's largest correction (α·2/z degrees) still covers [`SLEW_MARGIN`] times the
/// correction it needs, so a sudden line-of-sight rate (an arbitrary turn) makes it zoom out
/// rather than lose the vehicle. It obeys the discrete actions' limits (at most α·2/z degrees
/// and β·2 zoom a step); it does not know the gimbal vibration.
#[derive(Clone, Debug)]
pub struct GroundTruthController {
    dt: f64,
    alpha: f64,
    beta: f64,
    target_zoom: f64,
    slew_margin: f64,
    hold_when_lost: bool,
}

impl GroundTruthController {
    /// The controller for a world, zooming to its maximum zoom.
    pub fn new(config: &SimConfig) -> Self {
        Self {
            dt: config.dt_s,
            alpha: config.gimbal.alpha,
            beta: config.gimbal.beta,
            target_zoom: config.camera.zoom_max(),
            slew_margin: SLEW_MARGIN,
            hold_when_lost: false,
        }
    }

    /// The same controller holding its pose on every frame whose observation is lost
    /// (f = 0), as during the signal cut: `ground-truth-hold`, the camera of calibration
    /// target C5 in Table 3 (it aims from the truth, but knows of the cut only what the
    /// observation says).
    pub fn holding_when_lost(mut self) -> Self {
        self.hold_when_lost = true;
        self
    }

    /// The same controller with another zoom target (e.g. 50× to compare with PID).
    pub fn with_target_zoom(mut self, zoom: f64) -> Self {
        self.target_zoom = zoom;
        self
    }

    /// The same controller with another slew margin; 0 zooms to the target whatever the
    /// line-of-sight rate (a camera that tracks but never backs off its zoom).
    pub fn with_slew_margin(mut self, margin: f64) -> Self {
        self.slew_margin = margin.max(0.0);
        self
    }
}

impl Controller for GroundTruthController {
    fn name(&self) -> &str {
        if self.hold_when_lost {
            "ground-truth-hold"
        } else {
            "ground-truth"
        }
    }

    fn reset(&mut self, _seed: u64) {}

    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        if self.hold_when_lost && !observation.found() {
            return Action::HOLD;
        }
        // Constant-velocity prediction of both bodies one step ahead.
        let dt = self.dt;
        let vehicle = truth.vehicle_position + truth.vehicle_velocity.extend(0.0) * dt;
        let uav = truth.uav_position + truth.uav_velocity * dt;
        let (pan, tilt) = aim_at(uav, vehicle);
        let cmd = truth.commanded;
        let max_angle = self.alpha * f64::from(Action::MAX) / cmd.zoom;
        let max_zoom = self.beta * f64::from(Action::MAX);
        let lim = |v: f64| v.clamp(-max_angle, max_angle);
        let d_tilt = tilt - cmd.tilt_deg;
        let d_pan = wrap_deg(pan - cmd.pan_deg);
        // The angle the optical axis must turn (a pan step turns it by cos(tilt) of itself).
        let needed = libm::hypot(d_tilt, d_pan * libm::cos(tilt.to_radians()));
        let zoom_cap = if needed > 0.0 && self.slew_margin > 0.0 {
            self.alpha * f64::from(Action::MAX) / (self.slew_margin * needed)
        } else {
            f64::INFINITY
        };
        let zoom_goal = self.target_zoom.min(zoom_cap);
        Action::Continuous(Command {
            pitch_deg: lim(d_tilt),
            yaw_deg: lim(d_pan),
            roll_deg: lim(-cmd.roll_deg),
            zoom: (zoom_goal - cmd.zoom).clamp(-max_zoom, max_zoom),
        })
    }
}

/// The ground-truth aim with every command rounded to the paper's discrete action set
/// ([`Action::quantize`]: α·a/z degrees and β·a zoom, a ∈ −2..=2): what a discrete agent that
/// knew the exact centroid could do. Its floor is the rounding: a correction smaller than half
/// a level (α/(2z), 0.0625° at 400×) is not made.
#[derive(Clone, Debug)]
pub struct QuantizedTruthController {
    truth: GroundTruthController,
    alpha: f64,
    beta: f64,
}

impl QuantizedTruthController {
    /// The controller for a world, zooming to its maximum zoom.
    pub fn new(config: &SimConfig) -> Self {
        Self {
            truth: GroundTruthController::new(config),
            alpha: config.gimbal.alpha,
            beta: config.gimbal.beta,
        }
    }
}

impl Controller for QuantizedTruthController {
    fn name(&self) -> &str {
        "quantized-truth"
    }

    fn reset(&mut self, seed: u64) {
        self.truth.reset(seed);
    }

    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        match self.truth.act(observation, truth) {
            Action::Continuous(c) => {
                Action::quantize(&c, truth.commanded.zoom, self.alpha, self.beta)
            }
            discrete => discrete,
        }
    }
}

/// Never moves the camera.
#[derive(Clone, Copy, Debug, Default)]
pub struct HoldController;

impl Controller for HoldController {
    fn name(&self) -> &str {
        "hold"
    }

    fn reset(&mut self, _seed: u64) {}

    fn act(&mut self, _observation: &Observation, _truth: &StepInfo) -> Action {
        Action::HOLD
    }
}

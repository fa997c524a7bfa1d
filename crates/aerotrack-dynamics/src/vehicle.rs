//! The ground vehicle: a kinematic unicycle with bounded acceleration, turn rate and turn
//! acceleration, driven by one of three motions (rectilinear, S-curve, random) and one
//! disturbance (none, random speed changes, arbitrary new headings).
//!
//! One [`Vehicle::step`] does, in this order:
//! 1. fire the disturbance events due in (t, t + dt] (Poisson: the next event time is drawn
//!    once, as an exponential inter-arrival, so a step costs no draw without an event);
//! 2. form the turn-rate command: the heading target of a direction disturbance if one is
//!    active (proportional, saturated), else the motion's command;
//! 3. slew the speed toward its command by at most `max_accel·dt` and the turn rate toward
//!    its command by at most `max_turn_accel·dt`;
//! 4. move along the exact circular arc for the step's mean speed and mean turn rate.

use std::f64::consts::{PI, TAU};

use crate::noise::{Exp1, StandardNormal};
use glam::DVec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::angle::{cos_sin_sinc, rotate, rotate_unit, wrap_angle};
use crate::check::Interval;
use crate::error::Result;

/// A direction-disturbance target counts as reached when the heading is this close to it
/// (chosen: 0.5°, well inside what the camera can notice, and reached in about one
/// heading-loop time constant after the turn-rate saturation ends).
const HEADING_REACHED_RAD: f64 = 0.5 * PI / 180.0;

/// The vehicle's physical limits. Angles are in degrees in the config, radians in the state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleLimits {
    /// Maximum speed (m/s), in (0, 100]. Default 25 (chosen above the paper's 20 m/s
    /// disturbance range).
    pub max_speed_mps: f64,
    /// Maximum |d speed / dt| (m/s²), in (0, 20]. Default 3 (chosen: a brisk car).
    pub max_accel_mps2: f64,
    /// Maximum |turn rate| (°/s), in (0, 180]. Default 25 (chosen: a road vehicle at
    /// 12 m/s turning on a ≈ 27 m radius).
    pub max_turn_rate_deg_s: f64,
    /// Maximum |d turn rate / dt| (°/s²), in (0, 720]. Default 30 (chosen: the turn rate
    /// reaches its limit in under a second, so the heading stays smooth).
    pub max_turn_accel_deg_s2: f64,
}

impl Default for VehicleLimits {
    fn default() -> Self {
        Self {
            max_speed_mps: 25.0,
            max_accel_mps2: 3.0,
            max_turn_rate_deg_s: 25.0,
            max_turn_accel_deg_s2: 30.0,
        }
    }
}

impl VehicleLimits {
    /// Checks every field; error paths are relative to this struct (`max_speed_mps`, …).
    pub fn validate(&self) -> Result<()> {
        Interval::open_closed(0.0, 100.0).check("max_speed_mps", self.max_speed_mps, None)?;
        Interval::open_closed(0.0, 20.0).check("max_accel_mps2", self.max_accel_mps2, None)?;
        Interval::open_closed(0.0, 180.0).check(
            "max_turn_rate_deg_s",
            self.max_turn_rate_deg_s,
            None,
        )?;
        Interval::open_closed(0.0, 720.0).check(
            "max_turn_accel_deg_s2",
            self.max_turn_accel_deg_s2,
            None,
        )
    }
}

/// How the vehicle steers when no disturbance overrides it (the paper §4.2's three motions).
///
/// Serialised with a `kind` tag: `{ kind = "s-curve", amplitude_deg = 30, period_s = 20 }`;
/// omitted parameters take their defaults.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Motion {
    /// Straight ahead: turn-rate command 0.
    #[default]
    Rectilinear,
    /// Sinusoidal heading h0 + A·sin(2πt/T) around the initial heading h0, commanded as its
    /// derivative plus a proportional correction toward it.
    SCurve {
        /// Heading amplitude A (°), in [0, 90]. Default 30 (chosen).
        #[serde(default = "default_s_amplitude")]
        amplitude_deg: f64,
        /// Period T (s), in (0, 3600]. Default 20 (chosen: two periods per 400-step episode).
        #[serde(default = "default_s_period")]
        period_s: f64,
    },
    /// Turn-rate command from an Ornstein–Uhlenbeck process, clamped to the limit.
    Random {
        /// Stationary standard deviation of the turn-rate command (°/s), in [0, 180].
        /// Default 8 (chosen).
        #[serde(default = "default_random_sigma")]
        sigma_deg_s: f64,
        /// Correlation time (s), in (0, 3600]. Default 4 (chosen).
        #[serde(default = "default_random_tau")]
        tau_s: f64,
    },
}

fn default_s_amplitude() -> f64 {
    30.0
}
fn default_s_period() -> f64 {
    20.0
}
fn default_random_sigma() -> f64 {
    8.0
}
fn default_random_tau() -> f64 {
    4.0
}
fn default_speed_min() -> f64 {
    0.0
}
fn default_speed_max() -> f64 {
    20.0
}
fn default_speed_interval() -> f64 {
    5.0
}
fn default_direction_interval() -> f64 {
    8.0
}

impl Motion {
    /// The S-curve with its defaults (A = 30°, T = 20 s).
    pub fn s_curve() -> Self {
        Self::SCurve {
            amplitude_deg: default_s_amplitude(),
            period_s: default_s_period(),
        }
    }

    /// The random motion with its defaults (σ = 8°/s, τ = 4 s).
    pub fn random() -> Self {
        Self::Random {
            sigma_deg_s: default_random_sigma(),
            tau_s: default_random_tau(),
        }
    }

    /// Checks the parameters; error paths are relative to this enum (`amplitude_deg`, …).
    pub fn validate(&self) -> Result<()> {
        match *self {
            Self::Rectilinear => Ok(()),
            Self::SCurve {
                amplitude_deg,
                period_s,
            } => {
                Interval::closed(0.0, 90.0).check("amplitude_deg", amplitude_deg, None)?;
                Interval::open_closed(0.0, 3600.0).check("period_s", period_s, None)
            }
            Self::Random { sigma_deg_s, tau_s } => {
                Interval::closed(0.0, 180.0).check("sigma_deg_s", sigma_deg_s, None)?;
                Interval::open_closed(0.0, 3600.0).check("tau_s", tau_s, None)
            }
        }
    }
}

/// A disturbance of the vehicle's speed or direction (the paper §4.2: "the speed changes
/// randomly in the range of 0 to 20 m/s and the direction turns arbitrarily"). Events come
/// at the times of a Poisson process.
///
/// Serialised with a `kind` tag: `{ kind = "speed", min_mps = 0, max_mps = 20 }`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum VehicleDisturbance {
    /// No disturbance: the speed command stays at the nominal speed.
    #[default]
    None,
    /// At each event the speed command is re-drawn uniformly in [min, max]; the speed moves
    /// toward it within `max_accel`.
    Speed {
        /// Lowest speed command (m/s), in [0, limits.max_speed_mps]. Default 0 (the paper §4.2).
        #[serde(default = "default_speed_min")]
        min_mps: f64,
        /// Highest speed command (m/s), in [min_mps, limits.max_speed_mps]. Default 20
        /// (the paper §4.2).
        #[serde(default = "default_speed_max")]
        max_mps: f64,
        /// Mean time between events (s), in [0.1, 1e6]. Default 5 (chosen: several changes
        /// per 40 s episode, each mostly completed before the next).
        #[serde(default = "default_speed_interval")]
        mean_interval_s: f64,
    },
    /// At each event a new heading target is drawn uniformly in (−π, π]; the vehicle turns
    /// toward it the shortest way (proportional command saturated at the turn-rate limit),
    /// overriding the motion until it is reached.
    Direction {
        /// Mean time between events (s), in [0.1, 1e6]. Default 8 (chosen: a half turn takes
        /// ≈ 10 s at the limits, so most targets are reached).
        #[serde(default = "default_direction_interval")]
        mean_interval_s: f64,
    },
}

impl VehicleDisturbance {
    /// The speed disturbance with its defaults ([0, 20] m/s, every 5 s on average).
    pub fn speed() -> Self {
        Self::Speed {
            min_mps: default_speed_min(),
            max_mps: default_speed_max(),
            mean_interval_s: default_speed_interval(),
        }
    }

    /// The direction disturbance with its default (every 8 s on average).
    pub fn direction() -> Self {
        Self::Direction {
            mean_interval_s: default_direction_interval(),
        }
    }

    /// Checks the parameters against `max_speed_mps` (the vehicle's limit); error paths are
    /// relative to this enum (`min_mps`, …).
    pub fn validate(&self, max_speed_mps: f64) -> Result<()> {
        // chosen: 0.1 s is one 10 Hz step; shorter intervals are noise, not a disturbance.
        let interval = Interval::closed(0.1, 1e6);
        match *self {
            Self::None => Ok(()),
            Self::Speed {
                min_mps,
                max_mps,
                mean_interval_s,
            } => {
                Interval::closed(0.0, max_speed_mps).check(
                    "min_mps",
                    min_mps,
                    Some("at most limits.max_speed_mps"),
                )?;
                Interval::closed(min_mps, max_speed_mps).check(
                    "max_mps",
                    max_mps,
                    Some("at least min_mps and at most limits.max_speed_mps"),
                )?;
                interval.check("mean_interval_s", mean_interval_s, None)
            }
            Self::Direction { mean_interval_s } => {
                interval.check("mean_interval_s", mean_interval_s, None)
            }
        }
    }
}

/// Everything about the vehicle: nominal speed, limits, motion and disturbance.
///
/// `validate()` reports field paths relative to this struct (`limits.max_accel_mps2`,
/// `motion.period_s`, `disturbance.max_mps`); prefix them with where the config lives
/// (e.g. [`crate::DynamicsError::prefixed`] with `"vehicle"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleConfig {
    /// Speed command without a speed disturbance (m/s), in [0, limits.max_speed_mps].
    /// Default 12 (the paper §4.2).
    pub nominal_speed_mps: f64,
    /// Physical limits.
    pub limits: VehicleLimits,
    /// The motion (default rectilinear).
    pub motion: Motion,
    /// The disturbance (default none).
    pub disturbance: VehicleDisturbance,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            nominal_speed_mps: 12.0,
            limits: VehicleLimits::default(),
            motion: Motion::default(),
            disturbance: VehicleDisturbance::default(),
        }
    }
}

impl VehicleConfig {
    /// Checks every field and their consistency; see the type's docs for the error paths.
    pub fn validate(&self) -> Result<()> {
        self.limits.validate().map_err(|e| e.prefixed("limits"))?;
        Interval::closed(0.0, self.limits.max_speed_mps).check(
            "nominal_speed_mps",
            self.nominal_speed_mps,
            Some("at most limits.max_speed_mps"),
        )?;
        self.motion.validate().map_err(|e| e.prefixed("motion"))?;
        self.disturbance
            .validate(self.limits.max_speed_mps)
            .map_err(|e| e.prefixed("disturbance"))
    }
}

/// The vehicle's kinematic state on the ground plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    /// Position (m), world ENU x (east), y (north).
    pub position: DVec2,
    /// Heading (rad, CCW from +x/east), in (−π, π] once stepped.
    pub heading_rad: f64,
    /// Speed (m/s), in [0, max_speed].
    pub speed_mps: f64,
    /// Turn rate (rad/s, CCW positive), |·| ≤ max_turn_rate.
    pub turn_rate_rad_s: f64,
}

impl VehicleState {
    /// Velocity (m/s) = speed·(cos heading, sin heading). Costs a `sin_cos`;
    /// [`Vehicle::velocity`] gives the same vector without one.
    #[inline]
    pub fn velocity(&self) -> DVec2 {
        DVec2::from_angle(self.heading_rad) * self.speed_mps
    }
}

/// Constants of one step that depend on dt, recomputed only when dt changes.
#[derive(Clone, Copy, Debug)]
struct StepConstants {
    dt_bits: u64,
    /// Largest speed change in one step (m/s).
    dv_max: f64,
    /// Largest turn-rate change in one step (rad/s).
    dr_max: f64,
    /// Gain of the heading loops (1/s).
    heading_gain: f64,
    /// Random motion: OU coefficients a = exp(−dt/τ) and σ·√(1 − a²) (rad/s).
    ou_a: f64,
    ou_b: f64,
    /// S-curve: (cos, sin) of the phase advance 2π·dt/T.
    phase_step: DVec2,
}

impl StepConstants {
    fn new(config: &VehicleConfig, max_turn_rate: f64, max_turn_accel: f64, dt: f64) -> Self {
        let (ou_a, ou_b) = match config.motion {
            Motion::Random { sigma_deg_s, tau_s } => {
                let a = libm::exp(-dt / tau_s);
                (a, sigma_deg_s.to_radians() * (1.0 - a * a).sqrt())
            }
            _ => (0.0, 0.0),
        };
        let phase_step = match config.motion {
            Motion::SCurve { period_s, .. } => DVec2::from_angle(TAU * dt / period_s),
            _ => DVec2::X,
        };
        Self {
            dt_bits: dt.to_bits(),
            dv_max: config.limits.max_accel_mps2 * dt,
            dr_max: max_turn_accel * dt,
            // chosen: k·max_turn_rate = max_turn_accel, so a saturated turn rate can follow
            // the proportional command k·error down without lag or overshoot; k·dt ≤ 0.5
            // keeps the discrete loop well damped for coarse steps.
            heading_gain: (max_turn_accel / max_turn_rate).min(0.5 / dt),
            ou_a,
            ou_b,
            phase_step,
        }
    }
}

/// The simulated ground vehicle. Cheap to clone; stepping allocates nothing.
///
/// Invariants (kept by [`Vehicle::step`]): speed in [0, max_speed], |turn rate| ≤
/// max_turn_rate, heading in (−π, π], each step changes the speed by at most
/// max_accel·dt and the turn rate by at most max_turn_accel·dt.
#[derive(Clone, Debug)]
pub struct Vehicle {
    config: VehicleConfig,
    state: VehicleState,
    time_s: f64,
    /// Unit heading vector, rotated with the heading so the step needs no trig.
    direction: DVec2,
    max_turn_rate: f64,
    max_turn_accel: f64,
    speed_command: f64,
    turn_rate_command: f64,
    /// Active direction-disturbance target (rad).
    heading_target: Option<f64>,
    /// Time of the next disturbance event (s); +∞ without a disturbance.
    next_event_s: f64,
    /// S-curve centre heading h0 (rad), re-based after each direction-disturbance turn.
    s_centre: f64,
    /// S-curve phase 2πt/T as a unit vector (cos, sin).
    phase: DVec2,
    /// Random motion: the OU turn-rate process (rad/s), before clamping.
    ou: f64,
    consts: StepConstants,
}

impl Vehicle {
    /// A vehicle starting from `initial` at time 0.
    ///
    /// `config` must be valid ([`VehicleConfig::validate`]; checked in debug builds). The
    /// initial speed and turn rate are clamped to the limits and the heading wrapped into
    /// (−π, π]. Draws, in this order: the random motion's initial OU value (stationary
    /// N(0, σ²)), then the first disturbance event time (exponential).
    pub fn new<R: Rng + ?Sized>(
        config: &VehicleConfig,
        initial: VehicleState,
        rng: &mut R,
    ) -> Self {
        debug_assert!(config.validate().is_ok(), "{:?}", config.validate());
        let max_turn_rate = config.limits.max_turn_rate_deg_s.to_radians();
        let max_turn_accel = config.limits.max_turn_accel_deg_s2.to_radians();
        let state = VehicleState {
            position: initial.position,
            heading_rad: wrap_angle(initial.heading_rad),
            speed_mps: initial.speed_mps.clamp(0.0, config.limits.max_speed_mps),
            turn_rate_rad_s: initial.turn_rate_rad_s.clamp(-max_turn_rate, max_turn_rate),
        };
        let ou = match config.motion {
            Motion::Random { sigma_deg_s, .. } => {
                sigma_deg_s.to_radians() * rng.sample::<f64, _>(StandardNormal)
            }
            _ => 0.0,
        };
        let next_event_s = match config.disturbance {
            VehicleDisturbance::None => f64::INFINITY,
            VehicleDisturbance::Speed {
                mean_interval_s, ..
            }
            | VehicleDisturbance::Direction { mean_interval_s } => {
                mean_interval_s * rng.sample::<f64, _>(Exp1)
            }
        };
        Self {
            config: *config,
            state,
            time_s: 0.0,
            direction: DVec2::from_angle(state.heading_rad),
            max_turn_rate,
            max_turn_accel,
            speed_command: config.nominal_speed_mps,
            turn_rate_command: 0.0,
            heading_target: None,
            next_event_s,
            s_centre: state.heading_rad,
            phase: DVec2::X,
            ou,
            consts: StepConstants::new(config, max_turn_rate, max_turn_accel, 0.1),
        }
    }

    /// Advances the vehicle by `dt` seconds (`dt` > 0 and finite; the simulator uses 0.1).
    ///
    /// Draws per step: one normal for the random motion; one uniform and one exponential per
    /// disturbance event, nothing else (a step without an event draws nothing for it).
    pub fn step<R: Rng + ?Sized>(&mut self, dt: f64, rng: &mut R) {
        debug_assert!(dt > 0.0 && dt.is_finite(), "dt = {dt}");
        if dt.to_bits() != self.consts.dt_bits {
            self.consts =
                StepConstants::new(&self.config, self.max_turn_rate, self.max_turn_accel, dt);
        }
        let c = self.consts;
        let t_end = self.time_s + dt;

        // 1. Disturbance events in (t, t + dt].
        while self.next_event_s <= t_end {
            match self.config.disturbance {
                VehicleDisturbance::None => self.next_event_s = f64::INFINITY,
                VehicleDisturbance::Speed {
                    min_mps,
                    max_mps,
                    mean_interval_s,
                } => {
                    self.speed_command = min_mps + (max_mps - min_mps) * rng.random::<f64>();
                    self.next_event_s += mean_interval_s * rng.sample::<f64, _>(Exp1);
                }
                VehicleDisturbance::Direction { mean_interval_s } => {
                    // random() is in [0, 1), so the target is in (−π, π].
                    self.heading_target = Some(PI - TAU * rng.random::<f64>());
                    self.next_event_s += mean_interval_s * rng.sample::<f64, _>(Exp1);
                }
            }
        }

        // 2. Turn-rate command.
        let heading = self.state.heading_rad;
        let mut target_error = None;
        if let Some(target) = self.heading_target {
            let error = wrap_angle(target - heading);
            if error.abs() <= HEADING_REACHED_RAD {
                self.heading_target = None;
                if let Motion::SCurve { amplitude_deg, .. } = self.config.motion {
                    // Continue the S-curve around the new heading, without a jump.
                    self.s_centre = target - amplitude_deg.to_radians() * self.phase.y;
                }
            } else {
                target_error = Some(error);
            }
        }
        let motion_command = match self.config.motion {
            Motion::Rectilinear => 0.0,
            Motion::SCurve {
                amplitude_deg,
                period_s,
            } => {
                let amplitude = amplitude_deg.to_radians();
                let omega = TAU / period_s;
                let commanded = self.s_centre + amplitude * self.phase.y;
                let feed_forward = amplitude * omega * self.phase.x;
                self.phase = rotate_unit(self.phase, c.phase_step.x, c.phase_step.y);
                feed_forward + c.heading_gain * wrap_angle(commanded - heading)
            }
            Motion::Random { .. } => {
                self.ou = c.ou_a * self.ou + c.ou_b * rng.sample::<f64, _>(StandardNormal);
                self.ou
            }
        };
        let command = match target_error {
            Some(error) => c.heading_gain * error,
            None => motion_command,
        }
        .clamp(-self.max_turn_rate, self.max_turn_rate);
        self.turn_rate_command = command;

        // 3. Slew speed and turn rate within their acceleration limits.
        let v0 = self.state.speed_mps;
        let v1 = (v0 + (self.speed_command - v0).clamp(-c.dv_max, c.dv_max))
            .clamp(0.0, self.config.limits.max_speed_mps);
        let r0 = self.state.turn_rate_rad_s;
        let r1 = (r0 + (command - r0).clamp(-c.dr_max, c.dr_max))
            .clamp(-self.max_turn_rate, self.max_turn_rate);

        // 4. Exact arc for the mean speed and turn rate: the chord of an arc turning by φ
        //    points along the midpoint heading and is v̄·dt·sinc(φ/2) long.
        let half_turn = 0.25 * (r0 + r1) * dt;
        let (cos_h, sin_h, sinc_h) = cos_sin_sinc(half_turn);
        let mid = rotate(self.direction, cos_h, sin_h);
        self.state.position += mid * (0.5 * (v0 + v1) * dt * sinc_h);
        // Double angle: the full turn, applied to the old direction in one rotation.
        let (cos_f, sin_f) = (cos_h * cos_h - sin_h * sin_h, 2.0 * cos_h * sin_h);
        self.direction = rotate_unit(self.direction, cos_f, sin_f);
        self.state.heading_rad = wrap_angle(heading + 2.0 * half_turn);
        self.state.speed_mps = v1;
        self.state.turn_rate_rad_s = r1;
        self.time_s = t_end;
    }

    /// The current state.
    #[inline]
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// Time since construction (s).
    #[inline]
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The configuration the vehicle was built with.
    pub fn config(&self) -> &VehicleConfig {
        &self.config
    }

    /// Unit heading vector (cos heading, sin heading), kept without trig.
    #[inline]
    pub fn direction(&self) -> DVec2 {
        self.direction
    }

    /// Velocity (m/s); equals [`VehicleState::velocity`] to rounding, without a `sin_cos`.
    #[inline]
    pub fn velocity(&self) -> DVec2 {
        self.direction * self.state.speed_mps
    }

    /// The turn-rate command of the last step (rad/s), after saturation; 0 before any step.
    pub fn turn_rate_command_rad_s(&self) -> f64 {
        self.turn_rate_command
    }

    /// The active direction-disturbance heading target (rad), if any.
    pub fn heading_target_rad(&self) -> Option<f64> {
        self.heading_target
    }

    /// Time of the next disturbance event (s); +∞ without a disturbance.
    pub fn next_event_s(&self) -> f64 {
        self.next_event_s
    }
}

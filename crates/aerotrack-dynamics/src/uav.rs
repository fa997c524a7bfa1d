//! The UAV: holds its altitude and a standoff from the vehicle on a slowly orbiting bearing,
//! through a first-order velocity lag, with a speed limit and wind gusts.
//!
//! Per episode the UAV draws a standoff s (uniform in [standoff_min, standoff_max]), an orbit
//! rate ω (uniform in [orbit_rate_min, orbit_rate_max], random sign) and an initial bearing β
//! (uniform in (−π, π]). Each step:
//! 1. β += ω·dt (kept as a unit vector rotated without trig);
//! 2. desired = vehicle + s·(cos β, sin β); command
//!    v_cmd = vehicle velocity + ω × (s·(cos β, sin β)) + k_p·(desired − position);
//! 3. v ← v + (v_cmd − v)·(1 − exp(−dt/τ)), then |v| clamped to max_speed;
//! 4. gust g ← a·g + σ·√(1 − a²)·N(0, I₂) with a = exp(−dt/τ_g), |g| clamped to 4σ;
//! 5. position += (v + g)·dt, altitude held exactly.
//!
//! `velocity` is the UAV's own (air-relative) velocity, bounded by `max_speed_mps`; the ground
//! velocity is `velocity + gust`, bounded by `max_speed_mps + 4·gust_sigma_mps`.

use std::f64::consts::{PI, TAU};

use crate::noise::normal_pair;
use glam::{DVec2, DVec3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::angle::{rotate_unit, wrap_angle};
use crate::check::Interval;
use crate::error::Result;
use crate::vehicle::VehicleState;

/// Gusts are clamped to this many σ in magnitude (chosen: P(|g| > 4σ) = e⁻⁸ ≈ 3·10⁻⁴ for a
/// 2-D Gaussian, so the clamp hardly alters the process, and it bounds the ground speed).
pub const GUST_CLAMP_SIGMAS: f64 = 4.0;

/// What the UAV does during an episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UavMode {
    /// Follows the vehicle on its standoff orbit (the default; docs/MODEL.md §3).
    #[default]
    Follow,
    /// Holds the position where the episode starts (on the standoff, at rest), against the
    /// gusts, with the same velocity loop and position gain; the vehicle drives away from it.
    /// A point of the claims map (`cargo xtask sweep`): the paper does not say whether its
    /// UAV moved.
    Hover,
}

/// The UAV's flight: altitude, standoff and orbit ranges, autopilot and gusts.
///
/// `validate()` reports field paths relative to this struct (`standoff_max_m`, …).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UavConfig {
    /// Follow the vehicle (default) or hover where the episode starts.
    pub mode: UavMode,
    /// Altitude above the ground plane (m), in (0, 10000]. Default 300 (the paper §4.2).
    pub altitude_m: f64,
    /// Smallest horizontal standoff from the vehicle (m), in (0, 100000]. Default 200
    /// (chosen: a tracking UAV keeps its target a few hundred metres away; docs/MODEL.md §3).
    pub standoff_min_m: f64,
    /// Largest horizontal standoff (m), in [standoff_min_m, 100000]. Default 450 (chosen
    /// with the smallest).
    pub standoff_max_m: f64,
    /// Smallest |orbit rate| (°/s), in [0, 30]. Default 0.5 (chosen: the slow drift of the
    /// bearing turns the line of sight, which is what makes tracking necessary; docs/MODEL.md
    /// §3).
    pub orbit_rate_min_deg_s: f64,
    /// Largest |orbit rate| (°/s), in [orbit_rate_min_deg_s, 30]. Default 2 (chosen with the
    /// smallest).
    pub orbit_rate_max_deg_s: f64,
    /// Velocity lag time constant (s), in (0, 60]. Default 2 (chosen: a UAV's velocity loop
    /// settles in seconds, not in one step).
    pub tau_s: f64,
    /// Position feedback gain k_p (1/s), in [0, 10]. Default 0.2 (chosen: well below 1/τ, so
    /// the lagged loop is damped, and still fast enough to remove a 50 m error in ≈ 10 s).
    pub position_gain: f64,
    /// Maximum horizontal air speed (m/s), in (0, 200]. Default 30 (chosen: a plausible
    /// top speed for a small surveillance UAV, above the vehicle's 20 m/s disturbance range).
    pub max_speed_mps: f64,
    /// Stationary standard deviation of each horizontal gust component (m/s), in [0, 20];
    /// 0 turns gusts off. Default 1 (chosen: light wind turbulence).
    pub gust_sigma_mps: f64,
    /// Gust correlation time (s), in (0, 600]. Default 3 (chosen).
    pub gust_tau_s: f64,
}

impl Default for UavConfig {
    fn default() -> Self {
        Self {
            mode: UavMode::Follow,
            altitude_m: 300.0,
            standoff_min_m: 200.0,
            standoff_max_m: 450.0,
            orbit_rate_min_deg_s: 0.5,
            orbit_rate_max_deg_s: 2.0,
            tau_s: 2.0,
            position_gain: 0.2,
            max_speed_mps: 30.0,
            gust_sigma_mps: 1.0,
            gust_tau_s: 3.0,
        }
    }
}

impl UavConfig {
    /// Checks every field and their consistency; error paths are relative to this struct.
    pub fn validate(&self) -> Result<()> {
        Interval::open_closed(0.0, 10_000.0).check("altitude_m", self.altitude_m, None)?;
        Interval::open_closed(0.0, 100_000.0).check("standoff_min_m", self.standoff_min_m, None)?;
        Interval::closed(self.standoff_min_m, 100_000.0).check(
            "standoff_max_m",
            self.standoff_max_m,
            Some("at least standoff_min_m"),
        )?;
        Interval::closed(0.0, 30.0).check(
            "orbit_rate_min_deg_s",
            self.orbit_rate_min_deg_s,
            None,
        )?;
        Interval::closed(self.orbit_rate_min_deg_s, 30.0).check(
            "orbit_rate_max_deg_s",
            self.orbit_rate_max_deg_s,
            Some("at least orbit_rate_min_deg_s"),
        )?;
        Interval::open_closed(0.0, 60.0).check("tau_s", self.tau_s, None)?;
        Interval::closed(0.0, 10.0).check("position_gain", self.position_gain, None)?;
        Interval::open_closed(0.0, 200.0).check("max_speed_mps", self.max_speed_mps, None)?;
        Interval::closed(0.0, 20.0).check("gust_sigma_mps", self.gust_sigma_mps, None)?;
        Interval::open_closed(0.0, 600.0).check("gust_tau_s", self.gust_tau_s, None)
    }

    /// Upper bound of the horizontal ground speed (m/s): max_speed + 4·gust σ.
    pub fn max_ground_speed_mps(&self) -> f64 {
        self.max_speed_mps + GUST_CLAMP_SIGMAS * self.gust_sigma_mps
    }
}

/// The UAV's state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UavState {
    /// Position (m), world ENU; z = altitude exactly.
    pub position: DVec3,
    /// Air-relative velocity (m/s); horizontal norm ≤ max_speed, z = 0.
    pub velocity: DVec3,
    /// Bearing β of the UAV seen from the vehicle (rad, world frame, CCW from east), in (−π, π].
    pub bearing_rad: f64,
    /// Horizontal standoff s from the vehicle (m), fixed per episode.
    pub standoff_m: f64,
    /// Orbit rate ω = dβ/dt (rad/s, signed), fixed per episode.
    pub orbit_rate_rad_s: f64,
    /// Horizontal gust (wind) velocity (m/s), |·| ≤ 4·gust σ.
    pub gust: DVec2,
}

impl UavState {
    /// Ground velocity (m/s): the air-relative velocity plus the gust.
    #[inline]
    pub fn ground_velocity(&self) -> DVec3 {
        self.velocity + self.gust.extend(0.0)
    }
}

/// Constants of one step that depend on dt, recomputed only when dt changes.
#[derive(Clone, Copy, Debug)]
struct StepConstants {
    dt_bits: u64,
    /// (cos, sin) of the bearing advance ω·dt.
    bearing_step: DVec2,
    /// 1 − exp(−dt/τ).
    lag: f64,
    /// Gust AR(1): a = exp(−dt/τ_g) and σ·√(1 − a²).
    gust_a: f64,
    gust_b: f64,
}

impl StepConstants {
    fn new(config: &UavConfig, orbit_rate: f64, dt: f64) -> Self {
        let gust_a = libm::exp(-dt / config.gust_tau_s);
        Self {
            dt_bits: dt.to_bits(),
            bearing_step: DVec2::from_angle(orbit_rate * dt),
            lag: -libm::expm1(-dt / config.tau_s),
            gust_a,
            gust_b: config.gust_sigma_mps * (1.0 - gust_a * gust_a).sqrt(),
        }
    }
}

/// The simulated UAV. Cheap to clone; stepping allocates nothing and calls no trig function
/// ([`Uav::step`] calls one `sin_cos` for the vehicle's velocity;
/// [`Uav::step_with_velocity`] none).
#[derive(Clone, Debug)]
pub struct Uav {
    config: UavConfig,
    state: UavState,
    /// Unit vector (cos β, sin β).
    bearing_dir: DVec2,
    gust_bound: f64,
    consts: StepConstants,
    /// Where a hovering UAV holds (its start).
    anchor: DVec2,
}

impl Uav {
    /// A UAV for a new episode, placed exactly at its desired position relative to `vehicle`
    /// with its velocity equal to the command there (no transient; clamped to max_speed if
    /// the command exceeds it). `config` must be valid (checked in debug builds).
    ///
    /// Draws, in this order: bearing (uniform), standoff (uniform), orbit rate magnitude
    /// (uniform), its sign (fair coin), the gust's x and y (stationary normals).
    pub fn new<R: Rng + ?Sized>(config: &UavConfig, vehicle: &VehicleState, rng: &mut R) -> Self {
        debug_assert!(config.validate().is_ok(), "{:?}", config.validate());
        let bearing = PI - TAU * rng.random::<f64>();
        let standoff = config.standoff_min_m
            + (config.standoff_max_m - config.standoff_min_m) * rng.random::<f64>();
        let rate_deg = config.orbit_rate_min_deg_s
            + (config.orbit_rate_max_deg_s - config.orbit_rate_min_deg_s) * rng.random::<f64>();
        let orbit_rate = if rng.random::<bool>() {
            rate_deg.to_radians()
        } else {
            -rate_deg.to_radians()
        };
        let gust_bound = GUST_CLAMP_SIGMAS * config.gust_sigma_mps;
        let gust = if config.gust_sigma_mps > 0.0 {
            let g = DVec2::from_array(normal_pair(rng)) * config.gust_sigma_mps;
            g.clamp_length_max(gust_bound)
        } else {
            DVec2::ZERO
        };
        let bearing_dir = DVec2::from_angle(bearing);
        let offset = bearing_dir * standoff;
        let velocity = match config.mode {
            UavMode::Follow => (vehicle.velocity() + offset.perp() * orbit_rate)
                .clamp_length_max(config.max_speed_mps),
            UavMode::Hover => DVec2::ZERO,
        };
        let state = UavState {
            position: (vehicle.position + offset).extend(config.altitude_m),
            velocity: velocity.extend(0.0),
            bearing_rad: bearing,
            standoff_m: standoff,
            orbit_rate_rad_s: orbit_rate,
            gust,
        };
        Self {
            config: *config,
            state,
            bearing_dir,
            gust_bound,
            consts: StepConstants::new(config, orbit_rate, 0.1),
            anchor: vehicle.position + offset,
        }
    }

    /// Advances the UAV by `dt` seconds (> 0, finite) while it follows `vehicle`.
    #[inline]
    pub fn step<R: Rng + ?Sized>(&mut self, vehicle: &VehicleState, dt: f64, rng: &mut R) {
        self.step_with_velocity(vehicle.position, vehicle.velocity(), dt, rng);
    }

    /// [`Uav::step`] with the vehicle's velocity given (e.g. [`crate::Vehicle::velocity`],
    /// which needs no trig). Draws two normals per step when gusts are on, none otherwise.
    pub fn step_with_velocity<R: Rng + ?Sized>(
        &mut self,
        vehicle_position: DVec2,
        vehicle_velocity: DVec2,
        dt: f64,
        rng: &mut R,
    ) {
        debug_assert!(dt > 0.0 && dt.is_finite(), "dt = {dt}");
        if dt.to_bits() != self.consts.dt_bits {
            self.consts = StepConstants::new(&self.config, self.state.orbit_rate_rad_s, dt);
        }
        let c = self.consts;
        let s = &mut self.state;

        let position = s.position.truncate();
        let command = match self.config.mode {
            UavMode::Follow => {
                // 1. Orbit.
                self.bearing_dir =
                    rotate_unit(self.bearing_dir, c.bearing_step.x, c.bearing_step.y);
                s.bearing_rad = wrap_angle(s.bearing_rad + s.orbit_rate_rad_s * dt);
                // 2. Velocity command: feed-forward of the vehicle and the orbit, plus
                // position feedback.
                let offset = self.bearing_dir * s.standoff_m;
                let desired = vehicle_position + offset;
                vehicle_velocity
                    + offset.perp() * s.orbit_rate_rad_s
                    + (desired - position) * self.config.position_gain
            }
            // Station keeping: position feedback to the start only (bearing and standoff
            // keep their start values).
            UavMode::Hover => (self.anchor - position) * self.config.position_gain,
        };

        // 3. First-order lag and speed limit.
        let mut velocity = s.velocity.truncate();
        velocity += (command - velocity) * c.lag;
        let max_speed = self.config.max_speed_mps;
        if velocity.length_squared() > max_speed * max_speed {
            velocity = velocity.clamp_length_max(max_speed);
        }

        // 4. Gust.
        if self.config.gust_sigma_mps > 0.0 {
            let noise = DVec2::from_array(normal_pair(rng));
            let mut gust = s.gust * c.gust_a + noise * c.gust_b;
            if gust.length_squared() > self.gust_bound * self.gust_bound {
                gust = gust.clamp_length_max(self.gust_bound);
            }
            s.gust = gust;
        }

        // 5. Move; altitude held.
        let position = position + (velocity + s.gust) * dt;
        s.position = position.extend(self.config.altitude_m);
        s.velocity = velocity.extend(0.0);
    }

    /// The current state.
    #[inline]
    pub fn state(&self) -> &UavState {
        &self.state
    }

    /// The configuration the UAV was built with.
    pub fn config(&self) -> &UavConfig {
        &self.config
    }

    /// Unit vector (cos β, sin β) of the current bearing, kept without trig.
    #[inline]
    pub fn bearing_direction(&self) -> DVec2 {
        self.bearing_dir
    }
}

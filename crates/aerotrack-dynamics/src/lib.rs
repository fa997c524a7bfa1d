//! Motion models of the aerotrack world: the ground vehicle (a kinematic unicycle with
//! bounded acceleration and turn rate, three motions and two disturbances), the UAV that
//! follows it at 300 m on a slow orbit with a lagged autopilot and gusts, and the gimbal's
//! tilt/roll vibration.
//!
//! The models are built per episode from validated serde configs and stepped on the
//! simulator's hot path: `f64` and glam vectors, no allocation, no trig call in a step
//! (headings and bearings are unit vectors rotated by series-evaluated small angles), few
//! random draws (Poisson events by drawing the next event time once), and all randomness
//! from a caller-supplied [`rand::Rng`], so the same stream gives bitwise the same states.
//!
//! Config `validate()` methods report dotted field paths relative to the struct validated
//! (`limits.max_accel_mps2 must be in (0, 20], got -1`); embed them with
//! [`DynamicsError::prefixed`] or by prefixing the message.
//!
//! # Example
//!
//! ```
//! use aerotrack_dynamics::{
//!     Motion, Uav, UavConfig, Vehicle, VehicleConfig, VehicleState, Vibration, VibrationConfig,
//! };
//! use glam::DVec2;
//! use rand::SeedableRng;
//!
//! let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
//! let config = VehicleConfig { motion: Motion::s_curve(), ..VehicleConfig::default() };
//! config.validate()?;
//! let start = VehicleState {
//!     position: DVec2::ZERO,
//!     heading_rad: 0.0,
//!     speed_mps: config.nominal_speed_mps,
//!     turn_rate_rad_s: 0.0,
//! };
//! let mut vehicle = Vehicle::new(&config, start, &mut rng);
//! let mut uav = Uav::new(&UavConfig::default(), vehicle.state(), &mut rng);
//! let mut vibration = Vibration::new(&VibrationConfig::default(), 0.1, &mut rng);
//! for _ in 0..400 {
//!     vehicle.step(0.1, &mut rng);
//!     uav.step_with_velocity(vehicle.state().position, vehicle.velocity(), 0.1, &mut rng);
//!     let (tilt, roll) = vibration.step(&mut rng);
//!     assert!(tilt.abs() <= 0.4 && roll.abs() <= 0.4);
//! }
//! let range = (uav.state().position.truncate() - vehicle.state().position).length();
//! assert!((range - uav.state().standoff_m).abs() < 60.0);
//! assert_eq!(uav.state().position.z, 300.0);
//! # Ok::<(), aerotrack_dynamics::DynamicsError>(())
//! ```
//!
//! # References
//!
//! - The paper §4.2: vehicle at 12 m/s, UAV at 300 m, the rectilinear, S-curve and random
//!   motions, speed changes in [0, 20] m/s, arbitrary direction turns, slight pitch/roll
//!   vibration.
//! - Our choices where the paper is silent, each with its reason in `docs/MODEL.md` §3:
//!   limits, standoff 200–450 m, orbit 0.5–2 °/s, τ ≈ 2 s, 30 m/s, vibration ≈ 0.1°.
//! - Ornstein–Uhlenbeck exact discretisation (Gillespie, *Phys. Rev. E* 54, 2084, 1996):
//!   x ← a·x + σ·√(1 − a²)·N(0, 1), a = exp(−dt/τ), as used for the turn-rate, gust and
//!   vibration processes.
//! - `docs/MODEL.md` §3: every modelling choice and constant with its source.

mod angle;
mod check;
pub mod error;
pub mod noise;
mod uav;
mod vehicle;
mod vibration;

pub use angle::wrap_angle;
pub use error::{DynamicsError, Result};
pub use uav::{GUST_CLAMP_SIGMAS, Uav, UavConfig, UavMode, UavState};
pub use vehicle::{
    Motion, Vehicle, VehicleConfig, VehicleDisturbance, VehicleLimits, VehicleState,
};
pub use vibration::{VIBRATION_CLAMP_SIGMAS, Vibration, VibrationConfig};

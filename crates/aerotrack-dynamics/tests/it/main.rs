//! Integration tests of aerotrack-dynamics: bounds, determinism, behaviour, configs.

mod behaviour;
mod bounds;
mod config;
mod determinism;
mod vibration;

use aerotrack_dynamics::{
    Motion, Uav, UavConfig, Vehicle, VehicleConfig, VehicleDisturbance, VehicleState,
};
use glam::{DVec2, DVec3};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// The simulator's step (docs/MODEL.md §1: 10 Hz).
pub const DT: f64 = 0.1;

/// The test RNG (docs/MODEL.md §0: one seeded stream per test, never `thread_rng`).
pub fn rng(seed: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed)
}

/// A vehicle at the origin heading `heading_rad` at the config's nominal speed.
pub fn start(config: &VehicleConfig, heading_rad: f64) -> VehicleState {
    VehicleState {
        position: DVec2::ZERO,
        heading_rad,
        speed_mps: config.nominal_speed_mps,
        turn_rate_rad_s: 0.0,
    }
}

/// The vehicle configurations of the paper's seven scenarios (disturbances are applied on
/// the rectilinear motion, docs/MODEL.md §3; normal and vibration share the rectilinear
/// vehicle).
pub fn scenarios() -> Vec<(&'static str, VehicleConfig)> {
    let with = |motion, disturbance| VehicleConfig {
        motion,
        disturbance,
        ..VehicleConfig::default()
    };
    vec![
        (
            "rectilinear",
            with(Motion::Rectilinear, VehicleDisturbance::None),
        ),
        ("s-curve", with(Motion::s_curve(), VehicleDisturbance::None)),
        ("random", with(Motion::random(), VehicleDisturbance::None)),
        (
            "speed",
            with(Motion::Rectilinear, VehicleDisturbance::speed()),
        ),
        (
            "direction",
            with(Motion::Rectilinear, VehicleDisturbance::direction()),
        ),
    ]
}

/// One episode of vehicle + UAV: the (vehicle, UAV) states after each of `steps` steps, the
/// initial ones first.
pub fn episode(
    vehicle_config: &VehicleConfig,
    uav_config: &UavConfig,
    seed: u64,
    steps: usize,
) -> (Vec<VehicleState>, Vec<aerotrack_dynamics::UavState>) {
    let mut r = rng(seed);
    let heading = rand::Rng::random_range(&mut r, -3.0..3.0);
    let mut vehicle = Vehicle::new(vehicle_config, start(vehicle_config, heading), &mut r);
    let mut uav = Uav::new(uav_config, vehicle.state(), &mut r);
    let mut vs = vec![*vehicle.state()];
    let mut us = vec![*uav.state()];
    for _ in 0..steps {
        vehicle.step(DT, &mut r);
        uav.step(vehicle.state(), DT, &mut r);
        vs.push(*vehicle.state());
        us.push(*uav.state());
    }
    (vs, us)
}

/// Angle (rad) between two non-zero vectors, robust for small angles.
pub fn angle_between(a: DVec3, b: DVec3) -> f64 {
    libm::atan2(a.cross(b).length(), a.dot(b))
}

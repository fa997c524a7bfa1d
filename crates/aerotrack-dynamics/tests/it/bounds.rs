//! Property tests: no state ever leaves its physical bounds, whatever the seed and the
//! (valid) configuration.

use aerotrack_dynamics::{
    GUST_CLAMP_SIGMAS, Motion, Uav, UavConfig, UavMode, Vehicle, VehicleConfig, VehicleDisturbance,
    VehicleLimits, VehicleState, Vibration, VibrationConfig,
};
use glam::DVec2;
use proptest::prelude::*;
use std::f64::consts::PI;

use crate::rng;

fn limits() -> impl Strategy<Value = VehicleLimits> {
    (5.0..50.0f64, 0.5..10.0f64, 5.0..120.0f64, 5.0..300.0f64).prop_map(|(v, a, r, ra)| {
        VehicleLimits {
            max_speed_mps: v,
            max_accel_mps2: a,
            max_turn_rate_deg_s: r,
            max_turn_accel_deg_s2: ra,
        }
    })
}

fn motion() -> impl Strategy<Value = Motion> {
    prop_oneof![
        Just(Motion::Rectilinear),
        (0.0..90.0f64, 2.0..60.0f64).prop_map(|(amplitude_deg, period_s)| Motion::SCurve {
            amplitude_deg,
            period_s
        }),
        (0.0..60.0f64, 0.2..20.0f64)
            .prop_map(|(sigma_deg_s, tau_s)| Motion::Random { sigma_deg_s, tau_s }),
    ]
}

/// A disturbance, with speeds as fractions of the (not yet known) max speed.
fn disturbance() -> impl Strategy<Value = (u8, f64, f64, f64)> {
    (0u8..3, 0.0..1.0f64, 0.0..1.0f64, 0.1..20.0f64)
}

fn vehicle_config() -> impl Strategy<Value = VehicleConfig> {
    (limits(), 0.0..1.0f64, motion(), disturbance()).prop_map(
        |(limits, nominal, motion, (kind, f1, f2, interval))| {
            let v = limits.max_speed_mps;
            let disturbance = match kind {
                0 => VehicleDisturbance::None,
                1 => VehicleDisturbance::Speed {
                    min_mps: f1.min(f2) * v,
                    max_mps: f1.max(f2) * v,
                    mean_interval_s: interval,
                },
                _ => VehicleDisturbance::Direction {
                    mean_interval_s: interval,
                },
            };
            VehicleConfig {
                nominal_speed_mps: nominal * v,
                limits,
                motion,
                disturbance,
            }
        },
    )
}

fn uav_config() -> impl Strategy<Value = UavConfig> {
    (
        (50.0..3000.0f64, 10.0..1000.0f64, 0.0..1.0f64),
        (0.0..10.0f64, 0.0..1.0f64),
        (0.1..10.0f64, 0.0..2.0f64, 5.0..80.0f64),
        (0.0..5.0f64, 0.1..20.0f64, any::<bool>()),
    )
        .prop_map(
            |((altitude_m, smin, sfrac), (rmin, rfrac), (tau_s, gain, vmax), (gs, gt, hover))| {
                UavConfig {
                    mode: if hover {
                        UavMode::Hover
                    } else {
                        UavMode::Follow
                    },
                    altitude_m,
                    standoff_min_m: smin,
                    standoff_max_m: smin + sfrac * 500.0,
                    orbit_rate_min_deg_s: rmin,
                    orbit_rate_max_deg_s: rmin + rfrac * 10.0,
                    tau_s,
                    position_gain: gain,
                    max_speed_mps: vmax,
                    gust_sigma_mps: gs,
                    gust_tau_s: gt,
                }
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn vehicle_and_uav_stay_within_bounds(
        vc in vehicle_config(),
        uc in uav_config(),
        seed in any::<u64>(),
        steps in 400usize..2000,
        dt in prop_oneof![Just(0.1), 0.01..0.5f64],
        (h, v, r) in (-10.0..10.0f64, -5.0..80.0f64, -3.0..3.0f64),
    ) {
        prop_assert!(vc.validate().is_ok(), "{:?}", vc.validate());
        prop_assert!(uc.validate().is_ok(), "{:?}", uc.validate());
        let mut rng = rng(seed);
        let initial = VehicleState {
            position: DVec2::new(100.0, -50.0),
            heading_rad: h,
            speed_mps: v,
            turn_rate_rad_s: r,
        };
        let mut vehicle = Vehicle::new(&vc, initial, &mut rng);
        let mut uav = Uav::new(&uc, vehicle.state(), &mut rng);
        let vmax = vc.limits.max_speed_mps;
        let rmax = vc.limits.max_turn_rate_deg_s.to_radians();
        let dv = vc.limits.max_accel_mps2 * dt + 1e-9;
        let dr = vc.limits.max_turn_accel_deg_s2.to_radians() * dt + 1e-12;
        let gust_max = GUST_CLAMP_SIGMAS * uc.gust_sigma_mps * (1.0 + 1e-12);
        for i in 0..=steps {
            let before = *vehicle.state();
            if i > 0 {
                vehicle.step(dt, &mut rng);
                uav.step_with_velocity(vehicle.state().position, vehicle.velocity(), dt, &mut rng);
            }
            let s = *vehicle.state();
            prop_assert!(s.position.is_finite() && s.heading_rad.is_finite());
            prop_assert!((0.0..=vmax).contains(&s.speed_mps), "speed {}", s.speed_mps);
            prop_assert!(s.turn_rate_rad_s.abs() <= rmax, "turn rate {}", s.turn_rate_rad_s);
            prop_assert!(s.heading_rad > -PI && s.heading_rad <= PI);
            if i > 0 {
                prop_assert!((s.speed_mps - before.speed_mps).abs() <= dv);
                prop_assert!((s.turn_rate_rad_s - before.turn_rate_rad_s).abs() <= dr);
            }
            prop_assert!((vehicle.direction().length() - 1.0).abs() < 1e-12);
            prop_assert!((vehicle.velocity() - s.velocity()).length() < 1e-9 * (1.0 + s.speed_mps));

            let u = *uav.state();
            prop_assert!(u.position.is_finite() && u.velocity.is_finite() && u.gust.is_finite());
            prop_assert_eq!(u.position.z, uc.altitude_m);
            prop_assert_eq!(u.velocity.z, 0.0);
            prop_assert!(u.velocity.truncate().length() <= uc.max_speed_mps * (1.0 + 1e-12));
            prop_assert!(u.gust.length() <= gust_max);
            prop_assert!(
                u.ground_velocity().truncate().length()
                    <= uc.max_ground_speed_mps() * (1.0 + 1e-12)
            );
            prop_assert!(u.bearing_rad > -PI && u.bearing_rad <= PI);
            prop_assert!((uc.standoff_min_m..=uc.standoff_max_m).contains(&u.standoff_m));
            let rate = u.orbit_rate_rad_s.abs().to_degrees();
            prop_assert!(rate >= uc.orbit_rate_min_deg_s - 1e-9 && rate <= uc.orbit_rate_max_deg_s + 1e-9);
        }
    }

    #[test]
    fn vibration_stays_within_four_sigma(
        sigma in prop_oneof![Just(0.0), 0.0..5.0f64],
        tau in 0.01..60.0f64,
        dt in prop_oneof![Just(0.1), 0.01..0.5f64],
        seed in any::<u64>(),
        steps in 400usize..2000,
    ) {
        let config = VibrationConfig { sigma_deg: sigma, tau_s: tau };
        prop_assert!(config.validate().is_ok());
        let mut rng = rng(seed);
        let mut vibration = Vibration::new(&config, dt, &mut rng);
        let bound = 4.0 * sigma;
        let mut last = vibration.offsets_deg();
        for _ in 0..steps {
            let (tilt, roll) = vibration.step(&mut rng);
            prop_assert!(tilt.is_finite() && roll.is_finite());
            prop_assert!(tilt.abs() <= bound && roll.abs() <= bound);
            prop_assert_eq!((tilt, roll), vibration.offsets_deg());
            let (rt, rr) = vibration.rates_deg_s();
            prop_assert!((rt - (tilt - last.0) / dt).abs() <= 1e-9 * (1.0 + rt.abs()));
            prop_assert!((rr - (roll - last.1) / dt).abs() <= 1e-9 * (1.0 + rr.abs()));
            last = (tilt, roll);
        }
    }
}

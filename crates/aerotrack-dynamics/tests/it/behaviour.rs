//! Behaviour of the motions, disturbances and UAV over long runs, and the line-of-sight rate
//! they produce (printed for the calibration notes in `docs/MODEL.md` §3).

use aerotrack_dynamics::{
    Motion, UavConfig, UavMode, Vehicle, VehicleConfig, VehicleDisturbance, wrap_angle,
};
use glam::DVec3;

use crate::{DT, angle_between, episode, rng, scenarios, start};

fn config(motion: Motion, disturbance: VehicleDisturbance) -> VehicleConfig {
    VehicleConfig {
        motion,
        disturbance,
        ..VehicleConfig::default()
    }
}

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

fn lag1_autocorrelation(xs: &[f64]) -> f64 {
    let (mean, std) = mean_std(xs);
    let cov = xs
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / (xs.len() - 1) as f64;
    cov / (std * std)
}

#[test]
fn rectilinear_keeps_the_heading_constant() {
    let c = config(Motion::Rectilinear, VehicleDisturbance::None);
    for (seed, heading) in [(1, 0.0), (2, 1.0), (3, -2.5), (4, std::f64::consts::PI)] {
        let mut r = rng(seed);
        let mut vehicle = Vehicle::new(&c, start(&c, heading), &mut r);
        let h0 = vehicle.state().heading_rad;
        let dir = vehicle.direction();
        for _ in 0..2000 {
            vehicle.step(DT, &mut r);
            let s = vehicle.state();
            assert_eq!(s.heading_rad.to_bits(), h0.to_bits());
            assert_eq!(s.turn_rate_rad_s, 0.0);
            assert_eq!(s.speed_mps, 12.0);
        }
        // 2000 steps at 12 m/s: 2400 m along the initial heading, no sideways drift.
        let p = vehicle.state().position;
        assert!((p.dot(dir) - 2400.0).abs() < 1e-8, "{p}");
        assert!(p.perp_dot(dir).abs() < 1e-8, "{p}");
    }
}

#[test]
fn s_curve_heading_stays_within_its_amplitude() {
    let c = config(Motion::s_curve(), VehicleDisturbance::None);
    let amplitude = 30f64.to_radians();
    let margin = 3f64.to_radians();
    for seed in 0..10 {
        let mut r = rng(seed);
        let h0 = f64::from(seed as u32) * 0.6 - 3.0;
        let mut vehicle = Vehicle::new(&c, start(&c, h0), &mut r);
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for _ in 0..2000 {
            vehicle.step(DT, &mut r);
            let deviation = wrap_angle(vehicle.state().heading_rad - h0);
            lo = lo.min(deviation);
            hi = hi.max(deviation);
        }
        assert!(
            hi <= amplitude + margin && lo >= -amplitude - margin,
            "[{lo}, {hi}]"
        );
        assert!(
            hi >= amplitude - margin && lo <= -amplitude + margin,
            "[{lo}, {hi}]"
        );
    }
}

#[test]
fn speed_disturbance_spans_most_of_its_range() {
    let c = config(Motion::Rectilinear, VehicleDisturbance::speed());
    let mut r = rng(11);
    let mut vehicle = Vehicle::new(&c, start(&c, 0.0), &mut r);
    let mut bins = [0usize; 10];
    let steps = 40_000;
    for _ in 0..steps {
        vehicle.step(DT, &mut r);
        let v = vehicle.state().speed_mps;
        assert!(v <= 20.0 + 1e-12);
        bins[((v / 2.0) as usize).min(9)] += 1;
    }
    // Every 2 m/s band of [0, 20] holds at least 3 % of the time (uniform: 10 %).
    for (i, &n) in bins.iter().enumerate() {
        assert!(n * 100 >= 3 * steps, "band {i}: {bins:?}");
    }
}

#[test]
fn direction_disturbance_turns_to_every_quadrant() {
    let c = config(Motion::Rectilinear, VehicleDisturbance::direction());
    let max_rate = c.limits.max_turn_rate_deg_s.to_radians();
    let mut r = rng(12);
    let mut vehicle = Vehicle::new(&c, start(&c, 0.0), &mut r);
    let mut quadrants = [0usize; 4];
    let (mut peak_rate, mut reached) = (0.0f64, 0usize);
    let steps = 40_000;
    for _ in 0..steps {
        let active = vehicle.heading_target_rad().is_some();
        vehicle.step(DT, &mut r);
        if active && vehicle.heading_target_rad().is_none() {
            reached += 1;
        }
        let h = vehicle.state().heading_rad;
        quadrants[((h + std::f64::consts::PI) / std::f64::consts::FRAC_PI_2) as usize % 4] += 1;
        peak_rate = peak_rate.max(vehicle.state().turn_rate_rad_s.abs());
    }
    for (i, &n) in quadrants.iter().enumerate() {
        assert!(n * 100 >= 12 * steps, "quadrant {i}: {quadrants:?}");
    }
    assert!(
        peak_rate >= 0.999 * max_rate,
        "turns at the limit: {peak_rate}"
    );
    // ≈ 500 events in 4000 s; most targets are reached before the next event.
    assert!(reached >= 200, "reached {reached}");
}

#[test]
fn random_motion_turn_rate_command_is_an_ou_process() {
    let c = config(Motion::random(), VehicleDisturbance::None);
    let mut r = rng(13);
    let mut vehicle = Vehicle::new(&c, start(&c, 0.0), &mut r);
    let commands: Vec<f64> = (0..100_000)
        .map(|_| {
            vehicle.step(DT, &mut r);
            vehicle.turn_rate_command_rad_s().to_degrees()
        })
        .collect();
    let (mean, std) = mean_std(&commands);
    let rho = lag1_autocorrelation(&commands);
    eprintln!("random motion: command mean {mean:.3} °/s, std {std:.3} °/s, lag-1 ρ {rho:.4}");
    // σ = 8 °/s, clamped at 25 °/s (3.1σ) which trims the std by well under 1 %.
    assert!((std - 8.0).abs() < 0.15 * 8.0, "std {std}");
    assert!(mean.abs() < 1.0, "mean {mean}");
    assert!((rho - libm::exp(-DT / 4.0)).abs() < 0.01, "rho {rho}");
}

#[test]
fn uav_keeps_its_standoff_and_orbits_at_its_rate() {
    let uav = UavConfig::default();
    for (name, vc) in scenarios() {
        let mut worst = 0.0f64;
        let mut worst_rate_error = 0.0f64;
        for seed in 0..40 {
            let (vs, us) = episode(&vc, &uav, 100 + seed, 2000);
            let mut swept = 0.0;
            let mut last_bearing = None;
            for (v, u) in vs.iter().zip(&us) {
                let offset = u.position.truncate() - v.position;
                worst = worst.max((offset.length() - u.standoff_m).abs());
                let bearing = libm::atan2(offset.y, offset.x);
                if let Some(b) = last_bearing {
                    swept += wrap_angle(bearing - b);
                }
                last_bearing = Some(bearing);
            }
            let rate = swept / (2000.0 * DT);
            worst_rate_error = worst_rate_error.max((rate - us[0].orbit_rate_rad_s).abs());
        }
        eprintln!(
            "UAV {name}: worst |range − standoff| {worst:.1} m, worst |mean bearing rate − ω| \
             {:.3} °/s",
            worst_rate_error.to_degrees()
        );
        // At the nominal 12 m/s the UAV is never far from its station. (With the speed
        // disturbance the vehicle reaches 20 m/s, plus up to 15.7 m/s of orbit, above the
        // UAV's 30 m/s: it falls behind for a while, by design.)
        if vc.disturbance == VehicleDisturbance::None {
            assert!(worst <= 60.0, "{name}: {worst}");
            assert!(
                worst_rate_error.to_degrees() < 0.1,
                "{name}: {worst_rate_error}"
            );
        }
    }
}

#[test]
fn a_hovering_uav_holds_its_start_while_the_vehicle_drives_away() {
    let uav = UavConfig {
        mode: UavMode::Hover,
        ..UavConfig::default()
    };
    let follow = UavConfig::default();
    let (_, vc) = &scenarios()[0];
    let mut far = 0;
    for seed in 0..20 {
        let (vs, us) = episode(vc, &uav, 300 + seed, 400);
        let (_, uf) = episode(vc, &follow, 300 + seed, 400);
        // The same draws: both start at the same point on the standoff.
        assert_eq!(us[0].position, uf[0].position, "seed {seed}");
        let start = us[0].position;
        let drift = us
            .iter()
            .map(|u| (u.position - start).length())
            .fold(0.0, f64::max);
        // Gusts of σ = 1 m/s against a position loop of gain 0.2/s: a few metres.
        assert!(drift < 15.0, "seed {seed}: drifted {drift} m");
        assert!(us.iter().all(|u| u.position.z == uav.altitude_m));
        // The vehicle drives on: seen from the hovering UAV it moves as far as it drives.
        let rel = |k: usize| vs[k].position - us[k].position.truncate();
        let moved = (rel(400) - rel(0)).length();
        let driven = (vs[400].position - vs[0].position).length();
        assert!(
            (moved - driven).abs() < 15.0,
            "seed {seed}: {moved} {driven}"
        );
        far += usize::from(driven > 150.0);
        // The follower keeps its standoff instead.
        let standoff = |k: usize| (vs[k].position - uf[k].position.truncate()).length();
        assert!(
            (standoff(400) - uf[0].standoff_m).abs() < 60.0,
            "seed {seed}"
        );
    }
    assert!(
        far >= 15,
        "the vehicle drove > 150 m in only {far} of 20 episodes"
    );
}

#[test]
fn line_of_sight_rate_is_that_of_a_slow_orbit() {
    // The camera has to turn at this rate to keep the vehicle centred (the world is meant to
    // give ≈ 0.5–3 °/s: docs/MODEL.md §3, line-of-sight rate).
    let uav = UavConfig::default();
    for (name, vc) in scenarios() {
        let mut episode_means = Vec::new();
        let mut peak = 0.0f64;
        for seed in 0..200 {
            let (vs, us) = episode(&vc, &uav, 1000 + seed, 400);
            let los: Vec<DVec3> = vs
                .iter()
                .zip(&us)
                .map(|(v, u)| v.position.extend(0.0) - u.position)
                .collect();
            let rates: Vec<f64> = los
                .windows(2)
                .map(|w| angle_between(w[0], w[1]).to_degrees() / DT)
                .collect();
            peak = peak.max(rates.iter().copied().fold(0.0, f64::max));
            episode_means.push(rates.iter().sum::<f64>() / rates.len() as f64);
        }
        let (mean, _) = mean_std(&episode_means);
        episode_means.sort_by(f64::total_cmp);
        let q = |p: f64| episode_means[((episode_means.len() - 1) as f64 * p).round() as usize];
        eprintln!(
            "LOS rate {name}: mean {mean:.2} °/s; episode means p10 {:.2}, p50 {:.2}, p90 {:.2}; \
             peak step {peak:.2} °/s",
            q(0.1),
            q(0.5),
            q(0.9)
        );
        assert!((0.3..=4.0).contains(&mean), "{name}: {mean}");
    }
}

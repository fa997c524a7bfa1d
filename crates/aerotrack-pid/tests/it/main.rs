//! Tests of the PID baseline: stability analysis and behaviour in the simulator.

mod fair;

use aerotrack_pid::{LostReading, PidController, PidGains, closed_loop_poles};
use aerotrack_sim::{
    Controller, Env, STABILITY_SCENARIOS, Scenario, SimConfig, StepInfo, ValidConfig,
};

fn scenario(name: &str) -> ValidConfig {
    Scenario::builtin(name)
        .and_then(|s| s.apply(&SimConfig::default()))
        .unwrap()
}

fn run(env: &mut Env, c: &mut dyn Controller, seed: u64, steps: u32) -> Vec<StepInfo> {
    env.episode(c, seed, steps).map(|f| f.info).collect()
}

/// Plant gain (px per degree of command) at a zoom on the paper's camera.
fn g(zoom: f64) -> f64 {
    SimConfig::default().camera.focal_px(zoom).to_radians()
}

fn max_pole(gains: &PidGains, zoom: f64, latency: usize) -> f64 {
    closed_loop_poles(gains, g(zoom), latency)
        .iter()
        .map(|p| p.norm())
        .fold(0.0, f64::max)
}

#[test]
fn poles_of_a_pure_proportional_loop_are_exact() {
    // No latency, Kp only: (z − 1)² z − g Kp (z − 1) z = z (z − 1)(z − 1 − g Kp):
    // poles 0, 1 and 1 + g·Kp.
    let gains = PidGains {
        kp: -0.01,
        ki: 0.0,
        kd: 0.0,
    };
    let poles = closed_loop_poles(&gains, 20.0, 0);
    // A cubic has three roots: a missing or an extra one must fail, not be zipped away.
    assert_eq!(poles.len(), 3, "{poles:?}");
    assert!(
        poles.iter().all(|c| c.im.abs() < 1e-9),
        "real poles: {poles:?}"
    );
    let mut p: Vec<f64> = poles.iter().map(|c| c.re).collect();
    p.sort_by(f64::total_cmp);
    let expected = [0.0, 0.8, 1.0];
    for (a, b) in p.iter().zip(expected) {
        assert!((a - b).abs() < 1e-9, "{p:?}");
    }
}

#[test]
fn sign_corrected_gains_are_stable_at_50x_and_literal_ones_are_not() {
    let paper = max_pole(&PidGains::paper(), 50.0, 1);
    let literal = max_pole(&PidGains::literal(), 50.0, 1);
    eprintln!("max |pole| at 50x, one frame latency: paper {paper:.3}, literal {literal:.3}");
    assert!(paper < 1.0, "default PID unstable at 50x: {paper}");
    assert!(literal > 1.0, "literal PID stable at 50x: {literal}");
    // The default loses stability as the zoom (the plant gain) grows.
    assert!(max_pole(&PidGains::paper(), 400.0, 1) > 1.0);
}

#[test]
fn default_pid_keeps_the_vehicle_in_view_in_every_stability_scenario() {
    for name in STABILITY_SCENARIOS {
        let cfg = scenario(name);
        let s = Scenario::builtin(name).unwrap();
        let mut env = Env::new(&cfg);
        let mut pid = PidController::new(PidGains::paper(), cfg.get());
        for ep in 0..10 {
            let infos = run(&mut env, &mut pid, s.episode_seed(42, ep), 400);
            let lost = infos.iter().filter(|i| !i.visible).count();
            assert_eq!(lost, 0, "{name} episode {ep}: {lost} lost frames");
            assert!(
                infos.iter().all(|i| i.camera.zoom == 50.0),
                "zoom held at 50x"
            );
        }
    }
}

#[test]
fn literal_pid_diverges_at_10_hz() {
    let cfg = scenario("normal");
    let s = Scenario::builtin("normal").unwrap();
    let mut env = Env::new(&cfg);
    let mut pid = PidController::new(PidGains::literal(), cfg.get());
    assert_eq!(pid.name(), "pid-literal");
    let mut lost_episodes = 0;
    for ep in 0..10 {
        let infos = run(&mut env, &mut pid, s.episode_seed(42, ep), 400);
        lost_episodes += usize::from(infos.iter().any(|i| !i.visible));
    }
    eprintln!("literal PID lost the vehicle in {lost_episodes}/10 episodes");
    assert!(
        lost_episodes >= 8,
        "literal PID lost only {lost_episodes}/10"
    );
}

#[test]
fn pid_acts_on_the_lost_observation_with_its_integral() {
    let cfg = scenario("normal");
    let mut pid = PidController::new(PidGains::paper(), cfg.get());
    let info = StepInfo::default();
    let seen = aerotrack_sim::Observation([0.01, 0.02, 0.125, 1e-4, 1.0]);
    pid.act(&seen, &info);
    let lost = aerotrack_sim::Observation::lost(0.125);
    let aerotrack_sim::Action::Continuous(c) = pid.act(&lost, &info) else {
        panic!("continuous command expected on the first lost frame");
    };
    // e = 0 now; Σe = 10.24 px (x), 15.36 px (y); Δe = −Σe: u = Ki·Σe + Kd·Δe = 0.
    let (sum_x, sum_y) = (0.01 * 1024.0, 0.02 * 768.0);
    let expected = -0.003 * sum_x + -0.003 * (0.0 - sum_x);
    assert!((c.yaw_deg - expected).abs() < 1e-12, "{c:?}");
    let expected = -0.003 * sum_y + -0.003 * (0.0 - sum_y);
    assert!((c.pitch_deg - expected).abs() < 1e-12, "{c:?}");
    assert_eq!(c.roll_deg, 0.0, "roll held");
    assert_eq!(c.zoom, 0.0, "zoom held");
    // Still lost: Δe = 0, and the integral still holds its state and keeps commanding.
    let third = pid.act(&lost, &info);
    let aerotrack_sim::Action::Continuous(c3) = third else {
        panic!("continuous command expected on the second lost frame, got {third:?}");
    };
    assert!((c3.yaw_deg - (-0.003 * sum_x)).abs() < 1e-12, "{c3:?}");
    assert!((c3.pitch_deg - (-0.003 * sum_y)).abs() < 1e-12, "{c3:?}");
    assert_eq!(c3.roll_deg, 0.0, "roll held");
    assert_eq!(c3.zoom, 0.0, "zoom held");
}

#[test]
fn default_pid_stability_limit_lies_between_50x_and_400x() {
    // Printed for docs/MODEL.md: max |pole| with one frame of latency by zoom.
    let zooms = [25.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 400.0];
    for z in zooms {
        eprintln!(
            "zoom {z:5.0}: paper {:.3}  literal {:.3}  (no latency: paper {:.3})",
            max_pole(&PidGains::paper(), z, 1),
            max_pole(&PidGains::literal(), z, 1),
            max_pole(&PidGains::paper(), z, 0),
        );
    }
    // The bracket: stable at 50x (the paper's zoom for PID), unstable at 400x, so a crossing
    // lies between them.
    let stable = |z: f64| max_pole(&PidGains::paper(), z, 1) < 1.0;
    assert!(stable(50.0), "default PID unstable at 50x");
    assert!(!stable(400.0), "default PID stable at 400x");
    // Bisect the zoom at which the default loop loses stability.
    let (mut lo, mut hi) = (50.0, 400.0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    eprintln!("default PID unstable above {lo:.1}x");
    // Stable at every zoom of the table below the crossing and just under it.
    for z in [25.0, 50.0, 75.0, 100.0, 0.999 * lo] {
        assert!(
            stable(z),
            "default PID unstable at {z}x, below the limit {lo:.1}x"
        );
    }
    // docs/MODEL.md §4 quotes the limit: 111.9x with one frame of latency (the plant gain
    // is f_px·π/180 ∝ z/K, so the limit is K/20 of the 279.8x of a K = 20 camera).
    assert!(
        (lo - 111.9_f64).abs() < 0.05,
        "stability limit {lo:.3}x, docs/MODEL.md §4 says 111.9x"
    );
}

#[test]
fn pid_reset_holds_the_camera_and_restarts_its_loop_while_lost() {
    let cfg = scenario("normal");
    let mut pid =
        PidController::new(PidGains::paper(), cfg.get()).with_lost_reading(LostReading::Reset);
    assert_eq!(pid.name(), "pid-reset");
    let info = StepInfo::default();
    let seen = aerotrack_sim::Observation([0.01, 0.02, 0.125, 1e-4, 1.0]);
    let first = pid.act(&seen, &info);
    let lost = aerotrack_sim::Observation::lost(0.125);
    for _ in 0..3 {
        let aerotrack_sim::Action::Continuous(c) = pid.act(&lost, &info) else {
            panic!("continuous command expected");
        };
        assert_eq!(
            (c.pitch_deg, c.yaw_deg, c.roll_deg, c.zoom),
            (0.0, 0.0, 0.0, 0.0)
        );
    }
    // Seen again: the loop starts as at an episode's start (same command as the first).
    assert_eq!(pid.act(&seen, &info), first);
}

#[test]
fn pid_corner_reads_the_lost_state_as_the_top_left_corner() {
    let cfg = scenario("normal");
    let mut pid =
        PidController::new(PidGains::paper(), cfg.get()).with_lost_reading(LostReading::Corner);
    assert_eq!(pid.name(), "pid-corner");
    let mut fresh = PidController::new(PidGains::paper(), cfg.get());
    let info = StepInfo::default();
    let lost = aerotrack_sim::Observation::lost(0.125);
    let corner = aerotrack_sim::Observation([-0.5, -0.5, 0.125, 1e-4, 1.0]);
    // The lost state reads as a detection at pixel (0, 0), i.e. (−512, −384) from the centre.
    for _ in 0..4 {
        assert_eq!(pid.act(&lost, &info), fresh.act(&corner, &info));
    }
    // Seen, it is the default PID.
    let seen = aerotrack_sim::Observation([0.01, 0.02, 0.125, 1e-4, 1.0]);
    assert_eq!(pid.act(&seen, &info), fresh.act(&seen, &info));
}

#[test]
fn the_lost_readings_split_in_the_robustness_protocol() {
    // The three readings on the same 30 robustness runs: the camera's pose at frame 120 and
    // whether the vehicle is in view then and at the end. Only the reading differs.
    let cfg = scenario("robustness");
    let s = Scenario::builtin("robustness").unwrap();
    let mut env = Env::new(&cfg);
    let mut summary = Vec::new();
    for lost in [LostReading::Zero, LostReading::Reset, LostReading::Corner] {
        let (mut in_at_120, mut in_at_end) = (0, 0);
        for ep in 0..30 {
            let mut pid = PidController::new(PidGains::paper(), cfg.get()).with_lost_reading(lost);
            let infos = run(&mut env, &mut pid, s.episode_seed(13, ep), 400);
            in_at_120 += usize::from(infos[120].visible);
            in_at_end += usize::from(infos[300..].iter().all(|i| i.visible));
        }
        eprintln!(
            "{lost:?}: in view at frame 120 in {in_at_120}/30, through the last 100 frames in {in_at_end}/30"
        );
        summary.push((in_at_120, in_at_end));
    }
    // Holding through the cut at 50× (18° of view) keeps the vehicle in view; driving to the
    // corner for 20 steps at up to 2° a step does not.
    assert!(summary[1].0 >= 28, "pid-reset: {:?}", summary[1]);
    assert!(summary[2].0 <= 5, "pid-corner: {:?}", summary[2]);
    assert!(
        summary[2].1 <= 5,
        "pid-corner never finds it again: {:?}",
        summary[2]
    );
}

//! The step's contract: action increments, the observation and lost state of §3.3, the
//! reward formula, the ideal sensor, the signal cut, and physical bounds under any actions.

use aerotrack_sim::{
    Action, Command, Env, GroundTruthController, Observation, SensorMode, SimConfig, StepResult,
};
use proptest::prelude::*;

use crate::{run, scenario};

fn ideal(name: &str) -> aerotrack_sim::ValidConfig {
    let mut cfg = scenario(name).get().clone();
    cfg.sensor.mode = SensorMode::Ideal;
    cfg.validate().unwrap()
}

/// Checks one discrete action's effect on the commanded state from a fresh reset (50×).
fn check_increment(action: [i8; 4], expected: [f64; 4]) {
    let mut env = Env::new(&scenario("normal"));
    env.reset(11);
    let before = env.info().commanded;
    let after = env.step(&Action::Discrete(action)).info.commanded;
    let got = [
        after.tilt_deg - before.tilt_deg,
        aerotrack_sim::geometry::wrap_deg(after.pan_deg - before.pan_deg),
        after.roll_deg - before.roll_deg,
        after.zoom - before.zoom,
    ];
    for k in 0..4 {
        assert!(
            (got[k] - expected[k]).abs() < 1e-9,
            "action {action:?}: axis {k} moved {} (expected {})",
            got[k],
            expected[k]
        );
    }
}

#[test]
fn discrete_actions_move_by_alpha_over_zoom_and_beta() {
    // §3.3 at z = 50: α·a/z = 50·a/50 = a degrees; zoom β·a = 5·a.
    check_increment([1, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]);
    check_increment([0, -2, 0, 0], [0.0, -2.0, 0.0, 0.0]);
    check_increment([0, 0, 2, 0], [0.0, 0.0, 2.0, 0.0]);
    check_increment([0, 0, 0, 2], [0.0, 0.0, 0.0, 10.0]);
    check_increment([0, 0, 0, -2], [0.0, 0.0, 0.0, -10.0]);
    // Out-of-range values are clamped to ±2.
    check_increment([0, 0, 0, 9], [0.0, 0.0, 0.0, 10.0]);
}

#[test]
fn continuous_commands_obey_the_discrete_limits() {
    let mut env = Env::new(&scenario("normal"));
    env.reset(1);
    let before = env.info().commanded;
    let cmd = Command {
        pitch_deg: 0.0,
        yaw_deg: 30.0,
        roll_deg: f64::NAN,
        zoom: 100.0,
    };
    let after = env.step(&Action::Continuous(cmd)).info.commanded;
    let dpan = aerotrack_sim::geometry::wrap_deg(after.pan_deg - before.pan_deg);
    assert!(
        (dpan - 2.0).abs() < 1e-9,
        "yaw clamped to α·2/z = 2°, got {dpan}"
    );
    assert_eq!(after.roll_deg, before.roll_deg, "a NaN command is ignored");
    assert!((after.zoom - 60.0).abs() < 1e-9, "zoom clamped to β·2 = 10");
}

#[test]
fn zoom_takes_35_steps_from_50_to_400() {
    let mut env = Env::new(&scenario("normal"));
    env.reset(2);
    for k in 1..=35 {
        let z = env.step(&Action::Discrete([0, 0, 0, 2])).info.camera.zoom;
        if k < 35 {
            assert!(z < 400.0);
        } else {
            assert_eq!(z, 400.0);
        }
    }
}

#[test]
fn ideal_sensor_reports_the_ground_truth() {
    let cfg = ideal("s-curve");
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    let mut obs = env.reset(5);
    for _ in 0..200 {
        let a = aerotrack_sim::Controller::act(&mut gt, &obs, env.info());
        let StepResult {
            observation,
            reward,
            info,
            ..
        } = env.step(&a);
        obs = observation;
        let c = info.centre_px.unwrap();
        assert!(info.visible && obs.found());
        assert_eq!(obs.x(), c.x / 1024.0);
        assert_eq!(obs.y(), c.y / 768.0);
        assert_eq!(obs.zoom_fraction(), info.camera.zoom / 400.0);
        assert_eq!(obs.area_fraction(), info.area_px / (1024.0 * 768.0));
        // §3.3 with m = n = 0.1.
        let expected = 0.1 * info.teacher_p - 0.1 * (obs.x().powi(2) + obs.y().powi(2)).sqrt();
        assert!((reward - expected).abs() < 1e-12);
    }
}

#[test]
fn lost_state_and_penalty_when_the_vehicle_is_out_of_view() {
    let mut env = Env::new(&ideal("normal"));
    env.reset(9);
    // Pan away by 2° a step until the vehicle leaves the 18.2° view.
    let mut r = env.step(&Action::Discrete([0, 2, 0, 0]));
    for _ in 0..30 {
        r = env.step(&Action::Discrete([0, 2, 0, 0]));
    }
    assert!(!r.info.visible);
    assert_eq!(r.observation, Observation::lost(50.0 / 400.0));
    assert_eq!(r.reward, -0.1);
}

#[test]
fn signal_cut_gives_the_lost_state_whatever_the_camera_sees() {
    let cfg = scenario("robustness");
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    let infos = run(&mut env, &mut gt, 3, 130);
    for (t, i) in infos.iter().enumerate() {
        let cut = (100..120).contains(&t);
        assert_eq!(i.signal_cut, cut, "step {t}");
        if cut {
            assert!(i.visible && !i.detected, "step {t}: in view, but no signal");
        }
    }
    // The detector's one-frame latency brings the vehicle back at 120 or 121.
    assert!(infos[121].detected);
}

/// Every frame of the cut [100, 120) delivers exactly [0, 0, z/z_max, 0, 0]; frame 120, the
/// first after it, carries the detector's report of frame 119 (the detector keeps running
/// through the cut and its one-frame latency slot fills before the cut's mask; only the link
/// was down). Checked against the same episode without the cut, whose frame 120 is that report.
#[test]
fn the_cut_delivers_the_exact_lost_state_and_frame_120_carries_frame_119() {
    let cut = scenario("robustness");
    let mut open = cut.get().clone();
    open.signal_cut = None;
    let open = open.validate().unwrap();
    for seed in 0..20 {
        // The same camera path in both worlds: the ground truth tracks at 400x (no slew cap),
        // then the camera holds from frame 100.
        let frames = |cfg: &aerotrack_sim::ValidConfig| {
            let mut env = Env::new(cfg);
            let mut gt = GroundTruthController::new(cfg.get()).with_slew_margin(0.0);
            let mut obs = env.reset(seed);
            let mut out = vec![(obs, *env.info())];
            for t in 0..125u32 {
                let a = if t >= 100 {
                    Action::HOLD
                } else {
                    aerotrack_sim::Controller::act(&mut gt, &obs, env.info())
                };
                let r = env.step(&a);
                obs = r.observation;
                out.push((obs, r.info));
            }
            out
        };
        let (with, without) = (frames(&cut), frames(&open));
        for (t, (obs, info)) in with.iter().enumerate().take(120).skip(100) {
            let z = info.camera.zoom / 400.0;
            assert_eq!(obs.0, [0.0, 0.0, z, 0.0, 0.0], "seed {seed}, frame {t}");
            assert_eq!(
                obs.0.map(f64::to_bits),
                Observation::lost(z).0.map(f64::to_bits)
            );
        }
        assert!(!with[99].1.signal_cut && with[99].0 == without[99].0);
        // Frame 120 is frame 119's detection (or the lost state if frame 119 had none).
        assert_eq!(with[120].0, without[120].0, "seed {seed}: frame 120");
        assert!(!with[120].1.signal_cut);
    }
}

#[test]
fn default_detector_jitters_and_lags_by_one_frame() {
    let cfg = scenario("normal");
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    let mut obs = env.reset(4);
    let (mut err_now, mut err_prev, mut n) = (0.0, 0.0, 0.0);
    let mut prev_truth = env.info().centre_px.unwrap();
    for _ in 0..300 {
        let a = aerotrack_sim::Controller::act(&mut gt, &obs, env.info());
        let r = env.step(&a);
        obs = r.observation;
        let truth = r.info.centre_px.unwrap();
        if obs.found() {
            let rep = glam::DVec2::new(obs.x() * 1024.0, obs.y() * 768.0);
            err_now += (rep - truth).length();
            err_prev += (rep - prev_truth).length();
            n += 1.0;
        }
        prev_truth = truth;
    }
    assert!(
        n > 250.0,
        "the detector sees the tracked vehicle almost always ({n})"
    );
    assert!(
        err_prev < err_now,
        "reports match the previous frame better"
    );
    assert!(err_prev / n > 0.1, "and are jittered ({})", err_prev / n);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// No action sequence drives the camera or the outputs out of their ranges.
    #[test]
    fn any_actions_keep_the_state_in_bounds(
        seed in any::<u64>(),
        name in prop::sample::select(aerotrack_sim::Scenario::builtin_names()),
        actions in prop::collection::vec(prop::array::uniform4(-2i8..=2), 50..200),
    ) {
        let cfg = scenario(name);
        let mut env = Env::new(&cfg);
        env.reset(seed);
        for a in &actions {
            let r = env.step(&Action::Discrete(*a));
            let c = r.info.commanded;
            prop_assert!((-90.0..=0.0).contains(&c.tilt_deg));
            prop_assert!((-30.0..=30.0).contains(&c.roll_deg));
            prop_assert!((1.0..=400.0).contains(&c.zoom));
            prop_assert!(c.pan_deg > -180.0 && c.pan_deg <= 180.0);
            prop_assert!((0.0..=1.0).contains(&r.info.teacher_p));
            prop_assert!(r.reward.is_finite() && r.reward >= -0.1 - 0.1 * 2f64.sqrt() / 2.0);
            prop_assert!(r.reward <= 0.1);
            for v in r.observation.0 {
                prop_assert!(v.is_finite() && (-0.5..=1.0).contains(&v));
            }
            prop_assert!((r.info.uav_position.z - 300.0).abs() < 1e-9);
        }
    }
}

#[test]
fn set_camera_rerenders_without_advancing_time() {
    let mut env = Env::new(&ideal("normal"));
    env.reset(21);
    let before = *env.info();
    let mut cam = before.commanded;
    cam.zoom = 400.0;
    let obs = env.set_camera(cam);
    let after = *env.info();
    assert_eq!(after.step, 0);
    assert_eq!(after.vehicle_position, before.vehicle_position);
    assert_eq!(after.camera.zoom, 400.0);
    assert!(after.teacher_p > 0.9 && before.teacher_p < 0.3);
    assert_eq!(after.view.motion_blur_px, 0.0);
    assert!(obs.found());
    // Out-of-range and NaN requests are clamped or ignored.
    cam.tilt_deg = 40.0;
    cam.zoom = f64::NAN;
    env.set_camera(cam);
    assert_eq!(env.info().commanded.tilt_deg, 0.0);
    assert_eq!(env.info().commanded.zoom, 400.0);
}

#[test]
fn default_config_round_trips_through_toml() {
    let cfg = SimConfig::default();
    let text = toml::to_string(&cfg).unwrap();
    let back = SimConfig::from_toml_str(&text, "roundtrip.toml").unwrap();
    assert_eq!(back.get(), &cfg);
}

#[test]
fn quantize_rounds_each_axis_to_the_nearest_discrete_level() {
    let c = |p, y, r, z| Command {
        pitch_deg: p,
        yaw_deg: y,
        roll_deg: r,
        zoom: z,
    };
    // At 400× a level is 50/400 = 0.125°; at 50× it is 1°.
    let q = |cmd, zoom| Action::quantize(&cmd, zoom, 50.0, 5.0);
    assert_eq!(
        q(c(0.06, -0.07, 0.2, 3.0), 400.0),
        Action::Discrete([0, -1, 2, 1])
    );
    assert_eq!(
        q(c(0.0625, -0.0625, 9.0, -7.4), 400.0),
        Action::Discrete([1, -1, 2, -1])
    );
    assert_eq!(
        q(c(1.49, -1.51, 0.0, 12.6), 50.0),
        Action::Discrete([1, -2, 0, 2])
    );
    assert_eq!(q(c(f64::NAN, 0.0, 0.0, f64::NAN), 50.0), Action::HOLD);
}

#[test]
fn quantized_truth_tracks_at_400_with_discrete_actions_only() {
    use aerotrack_sim::{Controller, QuantizedTruthController};
    let cfg = scenario("random");
    let mut env = Env::new(&cfg);
    let mut q = QuantizedTruthController::new(cfg.get());
    // It zooms out on purpose when a sudden turn leaves more lag than it can correct, and
    // back in after: 0.33 % of the steps after the first 100 over 1,000 random-motion
    // episodes (0.26 % with rand_distr's normal sampler, a difference within the few dozen
    // events' noise), one zoom-out lasting some 50 steps. So the share of those steps below
    // 350× is bounded over many episodes, not zero in each.
    let (mut low, mut counted) = (0usize, 0usize);
    for seed in 0..200 {
        let mut obs = env.reset(seed);
        let mut cle = Vec::new();
        for t in 0..400 {
            let a = q.act(&obs, env.info());
            assert!(matches!(a, Action::Discrete(_)), "step {t}");
            let r = env.step(&a);
            obs = r.observation;
            assert!(r.info.visible, "seed {seed}, step {t}");
            if t >= 100 {
                counted += 1;
                if r.info.camera.zoom <= 350.0 {
                    low += 1;
                }
                cle.push(r.info.cle_deg().unwrap());
            }
        }
        // The rounding leaves up to half a level (0.0625°) per axis, and the vehicle moves
        // between the rounded corrections.
        let mean = cle.iter().sum::<f64>() / cle.len() as f64;
        assert!(mean < 0.08, "seed {seed}: mean CLE {mean}°");
    }
    assert!(
        low * 100 < counted,
        "{low} of {counted} steps below 350× (the bound is 1 %)"
    );
}

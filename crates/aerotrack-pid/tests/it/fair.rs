//! The fair-actuator PIDs: `pid-discrete` (the PID rounded to the agent's five levels) and
//! `pid-zoom` (the PID with a zoom law, every axis on those levels).

use aerotrack_pid::{
    DiscretePid, LostReading, PID_ZOOM, PidController, PidGains, ZoomTuning, ZoomingPid,
};
use aerotrack_sim::{
    Action, Controller, Env, Observation, STABILITY_SCENARIOS, Scenario, StepInfo,
};

use crate::{run, scenario};

/// One episode's frames: ground truth and the action that led to each (reset frame first).
fn episode(env: &mut Env, c: &mut dyn Controller, seed: u64) -> Vec<(StepInfo, Option<Action>)> {
    env.episode(c, seed, 400)
        .map(|f| (f.info, f.action))
        .collect()
}

/// Asserts that an action is discrete with every axis in −2..=2.
fn assert_levels(a: &Action, what: &str) {
    let Action::Discrete(d) = a else {
        panic!("{what}: a continuous command {a:?}");
    };
    assert!(d.iter().all(|v| (-2..=2).contains(v)), "{what}: {d:?}");
}

#[test]
fn pid_discrete_sends_the_pids_command_rounded_to_one_of_the_five_levels() {
    for name in STABILITY_SCENARIOS.into_iter().chain(["robustness"]) {
        let cfg = scenario(name);
        let s = Scenario::builtin(name).unwrap();
        let g = &cfg.get().gimbal;
        let mut env = Env::new(&cfg);
        let mut discrete =
            DiscretePid::new(PidController::new(PidGains::paper(), cfg.get()), cfg.get());
        assert_eq!(discrete.name(), "pid-discrete");
        // A twin `pid` fed the same observations: its command, rounded, is what was sent.
        let mut twin = PidController::new(PidGains::paper(), cfg.get());
        let (mut moves, mut steps) = (0, 0);
        for ep in 0..3 {
            let seed = s.episode_seed(42, ep);
            twin.reset(seed);
            let mut zoom = cfg.get().gimbal.initial_zoom;
            let mut obs = None;
            for f in env.episode(&mut discrete, seed, 400) {
                if let (Some(o), Some(a)) = (obs, f.action) {
                    assert_levels(&a, name);
                    let Action::Continuous(c) = twin.act(&o, &f.info) else {
                        panic!("pid commands continuous increments");
                    };
                    assert_eq!(
                        a,
                        Action::quantize(&c, zoom, g.alpha, g.beta),
                        "{name} {ep}"
                    );
                    moves += usize::from(a != Action::HOLD);
                    steps += 1;
                }
                assert_eq!(f.info.camera.zoom, PID_ZOOM, "{name}: the zoom is held");
                zoom = f.info.commanded.zoom;
                obs = Some(f.observation);
            }
        }
        eprintln!("{name}: pid-discrete moved on {moves} of {steps} steps");
        assert!(moves > 0 && moves < steps, "{name}: {moves} of {steps}");
    }
}

#[test]
fn quantize_rounds_to_the_nearest_level_with_ties_away_from_zero() {
    // The rule docs/MODEL.md §4b states for both controllers: at 50× a level is 1°.
    let cfg = scenario("normal");
    let mut pid = DiscretePid::new(PidController::new(PidGains::paper(), cfg.get()), cfg.get());
    let info = StepInfo::default();
    // kp·e alone on the first step (Σe = e, Δe = e): u = (kp + ki + kd)·e = −0.011·e px.
    let u = |px: f64| -0.011 * px;
    for (px, level) in [
        (0.0, 0),
        (40.0, 0),
        (50.0, -1),
        (140.0, -2),
        (-140.0, 2),
        (-50.0, 1),
    ] {
        pid.reset(0);
        let o = Observation([px / 1024.0, 0.0, 0.125, 1e-4, 1.0]);
        let a = pid.act(&o, &info);
        assert_eq!(
            a,
            Action::Discrete([0, level, 0, 0]),
            "{px} px → u = {}°",
            u(px)
        );
    }
    // A tie (exactly half a level) goes away from zero.
    let half = aerotrack_sim::Command {
        yaw_deg: 0.5,
        pitch_deg: -0.5,
        ..Default::default()
    };
    assert_eq!(
        Action::quantize(&half, 50.0, 50.0, 5.0),
        Action::Discrete([-1, 1, 0, 0])
    );
}

#[test]
fn pid_zoom_reaches_400x_on_a_steady_scenario_through_the_five_levels() {
    let cfg = scenario("normal");
    let s = Scenario::builtin("normal").unwrap();
    let mut env = Env::new(&cfg);
    let mut c = ZoomingPid::new(cfg.get());
    assert_eq!(c.name(), "pid-zoom");
    for ep in 0..10 {
        let frames = episode(&mut env, &mut c, s.episode_seed(42, ep));
        frames
            .iter()
            .filter_map(|(_, a)| a.as_ref())
            .for_each(|a| assert_levels(a, "pid-zoom"));
        let first = frames.iter().position(|(i, _)| i.camera.zoom == 400.0);
        let tail: f64 = frames[301..]
            .iter()
            .map(|(i, _)| i.camera.zoom)
            .sum::<f64>()
            / 100.0;
        let lost = frames.iter().filter(|(i, _)| !i.visible).count();
        eprintln!(
            "normal {ep}: 400x at frame {first:?}, tail zoom {tail:.1}, {lost} frames out of view"
        );
        // 50× to 400× takes 35 steps of two levels at the least.
        assert!(first.is_some_and(|f| (35..=100).contains(&f)), "{first:?}");
        assert!(tail > 380.0, "tail zoom {tail}");
        assert_eq!(lost, 0);
    }
}

#[test]
fn pid_zoom_zooms_out_on_a_loss_and_not_below_50x() {
    let cfg = scenario("robustness");
    let s = Scenario::builtin("robustness").unwrap();
    let beta = cfg.get().gimbal.beta;
    let mut env = Env::new(&cfg);
    let mut c = ZoomingPid::new(cfg.get());
    for ep in 0..10 {
        let f = episode(&mut env, &mut c, s.episode_seed(42, ep));
        // The controller sees the cut from frame 100 on (coast 0): each lost observation
        // takes the zoom out by two levels, to 50× at the widest.
        for k in 100..120 {
            let (z0, z1) = (f[k].0.camera.zoom, f[k + 1].0.camera.zoom);
            assert_eq!(
                z1,
                (z0 - 2.0 * beta).max(PID_ZOOM),
                "episode {ep}, frame {k}"
            );
        }
        assert!(f[120].0.camera.zoom < f[100].0.camera.zoom, "episode {ep}");
        assert!(f.iter().all(|(i, _)| i.camera.zoom >= PID_ZOOM));
    }
    // By hand: lost at 400×, at 55× and at 50×.
    let info = StepInfo::default();
    for (fraction, level) in [(1.0, -2), (55.0 / 400.0, -1), (0.125, 0)] {
        let mut c = ZoomingPid::new(cfg.get());
        let Action::Discrete(a) = c.act(&Observation::lost(fraction), &info) else {
            panic!("a discrete action expected");
        };
        assert_eq!(a[3], level, "lost at {}x", fraction * 400.0);
    }
}

#[test]
fn pid_zoom_at_50x_and_unit_gain_is_the_pid_rounded() {
    // Before the first zoom step, with gain_scale 1, the pan/tilt loop is `pid-reset`'s.
    let cfg = scenario("s-curve");
    let info = StepInfo::default();
    let t = ZoomTuning {
        gain_scale: 1.0,
        centre: 0.0,
        ..ZoomTuning::tuned()
    };
    let mut zoom = ZoomingPid::with_tuning(cfg.get(), t).unwrap();
    let pid =
        PidController::new(PidGains::paper(), cfg.get()).with_lost_reading(LostReading::Reset);
    let mut discrete = DiscretePid::new(pid, cfg.get());
    assert_eq!(discrete.name(), "pid-reset-discrete");
    // Offsets between the centre (0) and the edge (0.4), so the zoom is held at 50×.
    for k in 0..50 {
        let x = 0.1 + 0.05 * libm::sin(0.3 * f64::from(k));
        let o = Observation([x, -0.5 * x, 0.125, 1e-3, 1.0]);
        assert_eq!(zoom.act(&o, &info), discrete.act(&o, &info), "step {k}");
    }
}

/// A controller for a world.
type Make = fn(&aerotrack_sim::SimConfig) -> Box<dyn Controller>;

#[test]
fn both_are_deterministic() {
    let cfg = scenario("robustness");
    let s = Scenario::builtin("robustness").unwrap();
    let mut env = Env::new(&cfg);
    let make: [Make; 2] = [
        |c| {
            Box::new(DiscretePid::new(
                PidController::new(PidGains::paper(), c),
                c,
            ))
        },
        |c| Box::new(ZoomingPid::new(c)),
    ];
    for m in make {
        let mut c = m(cfg.get());
        let a = episode(&mut env, c.as_mut(), s.episode_seed(42, 3));
        let _other = run(&mut env, c.as_mut(), s.episode_seed(42, 4), 400);
        let b = episode(&mut env, c.as_mut(), s.episode_seed(42, 3));
        let fresh = episode(&mut env, m(cfg.get()).as_mut(), s.episode_seed(42, 3));
        assert!(a == b && a == fresh, "{}: episodes differ", c.name());
    }
}

#[test]
fn a_bad_tuning_is_refused_naming_the_field() {
    let cfg = scenario("normal");
    let t = ZoomTuning::tuned();
    let cases = [
        (
            "gain_scale",
            ZoomTuning {
                gain_scale: f64::NAN,
                ..t
            },
        ),
        (
            "gain_scale",
            ZoomTuning {
                gain_scale: 0.0,
                ..t
            },
        ),
        ("centre", ZoomTuning { centre: -0.1, ..t }),
        (
            "edge",
            ZoomTuning {
                edge: t.centre,
                ..t
            },
        ),
        ("edge", ZoomTuning { edge: 1.5, ..t }),
        ("in_levels", ZoomTuning { in_levels: 3, ..t }),
        ("in_levels", ZoomTuning { in_levels: 0, ..t }),
        (
            "lost",
            ZoomTuning {
                lost: LostReading::Corner,
                ..t
            },
        ),
    ];
    for (field, bad) in cases {
        let e = ZoomingPid::with_tuning(cfg.get(), bad).unwrap_err();
        assert_eq!(e.field, field, "{bad:?}");
        assert!(
            e.to_string().contains(field) && e.to_string().contains("expected"),
            "{e}"
        );
    }
    assert!(ZoomingPid::with_tuning(cfg.get(), t).is_ok());
}

#[test]
fn pid_zooms_scheduled_loop_is_stable_at_the_tuned_gain() {
    // The loop sees the pixel error × gain_scale·50/z: its plant gain is g(z)·50/z = g(50)
    // at every zoom, so its poles are those of the paper's gains × gain_scale at 50×.
    let p = PidGains::paper();
    let s = ZoomTuning::tuned().gain_scale;
    let scaled = PidGains {
        kp: s * p.kp,
        ki: s * p.ki,
        kd: s * p.kd,
    };
    let g50 = crate::g(PID_ZOOM);
    for z in [50.0, 100.0, 200.0, 400.0] {
        let gz = crate::g(z) * PID_ZOOM / z;
        assert!(
            (gz - g50).abs() < 1e-9 * g50,
            "plant gain at {z}x: {gz} against {g50}"
        );
    }
    let largest = |gains: &PidGains| {
        aerotrack_pid::closed_loop_poles(gains, g50, 1)
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max)
    };
    let (tuned, unit) = (largest(&scaled), largest(&p));
    eprintln!(
        "pid-zoom's loop, one frame latency: largest |pole| {tuned:.3} (gain_scale {s}), {unit:.3} at 1"
    );
    assert!(tuned < 1.0, "gain_scale {s}: largest |pole| {tuned}");
}

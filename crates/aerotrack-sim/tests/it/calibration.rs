//! The calibration targets C1–C5 (stated, with their reasons, in docs/MODEL.md §1). Measured
//! values are printed (run with `--nocapture`) and recorded in docs/MODEL.md.

use aerotrack_sim::{
    Action, Controller, Env, GroundTruthController, HoldController, Observation,
    STABILITY_SCENARIOS, Scenario, SimConfig, StepInfo,
};

use crate::{run, scenario};

/// C1: at the start (50×, centred, random geometry) the mean teacher p̄ over 203 starts
/// (29 per stability scenario) is within 20 % of the paper's 0.123.
#[test]
fn c1_start_probability_matches_paper() {
    let mut sum = 0.0;
    let mut n = 0.0;
    for name in STABILITY_SCENARIOS {
        let s = Scenario::builtin(name).unwrap();
        let cfg = scenario(name);
        // the camera is aimed at the vehicle; the gimbal's vibration (stationary from the
        // first frame, clamped at 4σ) moves the line of sight off it by up to that clamp
        let vibration = aerotrack_dynamics::VIBRATION_CLAMP_SIGMAS * cfg.get().vibration.sigma_deg;
        let mut env = Env::new(&cfg);
        for ep in 0..200 / 7 + 1 {
            env.reset(s.episode_seed(2026, ep));
            let info = env.info();
            assert!(
                info.visible && info.cle_deg().unwrap() < 0.2 + vibration,
                "aimed at the start: {name} episode {ep}, CLE {:?}°",
                info.cle_deg()
            );
            assert_eq!(info.camera.zoom, 50.0);
            sum += info.teacher_p;
            n += 1.0;
        }
    }
    let mean = sum / n;
    eprintln!("C1: mean teacher p at the start over {n} starts = {mean:.4} (paper 0.123)");
    assert!(
        (0.123 * 0.8..=0.123 * 1.2).contains(&mean),
        "C1: mean p at start = {mean}"
    );
}

/// C2: the ground-truth controller at 400×: mean p̄ over the last 100 steps ≥ 0.99 in every
/// scenario, with the whole vehicle inside the 400× frame on every one of those frames.
#[test]
fn c2_ground_truth_reaches_high_probability_in_every_scenario() {
    for name in STABILITY_SCENARIOS {
        let cfg = scenario(name);
        let s = Scenario::builtin(name).unwrap();
        let mut env = Env::new(&cfg);
        let mut gt = GroundTruthController::new(cfg.get());
        let (mut sum, mut n) = (0.0, 0.0);
        let (mut zoom, mut clipped) = (0.0, 0);
        for ep in 0..30 {
            let infos = run(&mut env, &mut gt, s.episode_seed(7, ep), 400);
            for i in &infos[301..] {
                sum += i.teacher_p;
                n += 1.0;
                zoom += i.camera.zoom;
                clipped += usize::from(i.view.visible_fraction < 1.0);
            }
        }
        let (mean, zoom) = (sum / n, zoom / n);
        eprintln!("C2: {name:12} mean p over the last 100 steps = {mean:.4} (mean zoom {zoom:.1})");
        assert!(
            zoom > 350.0,
            "{name}: the upper bound works at 400x (mean {zoom})"
        );
        assert_eq!(clipped, 0, "{name}: the vehicle fits the 400x frame");
        assert!(mean >= 0.99, "C2 {name}: mean p over the tail = {mean}");
    }
}

/// C3: a camera that holds still loses the vehicle within 400 steps in most episodes; the
/// ground-truth controller never does.
#[test]
fn c3_hold_loses_the_vehicle_ground_truth_never_does() {
    let (mut hold_lost, mut episodes) = (0, 0);
    for name in STABILITY_SCENARIOS {
        let cfg = scenario(name);
        let s = Scenario::builtin(name).unwrap();
        let mut env = Env::new(&cfg);
        let mut gt = GroundTruthController::new(cfg.get());
        for ep in 0..30 {
            let seed = s.episode_seed(3, ep);
            if ep < 10 {
                let held = run(&mut env, &mut HoldController, seed, 400);
                hold_lost += usize::from(held.iter().any(|i| !i.visible));
                episodes += 1;
            }
            let tracked = run(&mut env, &mut gt, seed, 400);
            let lost = tracked.iter().filter(|i| !i.visible).count();
            assert_eq!(lost, 0, "C3: ground truth lost {name} episode {ep}");
        }
    }
    let share = hold_lost as f64 / episodes as f64;
    eprintln!("C3: hold loses the vehicle in {hold_lost}/{episodes} episodes ({share:.2})");
    assert!(share > 0.5, "C3: hold lost only {hold_lost}/{episodes}");
}

/// Per-step image motion of the vehicle (px) for a camera holding still at 400×.
fn image_motion_at_400(info: &[StepInfo]) -> Vec<f64> {
    info.windows(2)
        .filter_map(|w| match (w[0].centre_px, w[1].centre_px) {
            (Some(a), Some(b)) if w[0].visible && w[1].visible => Some((b - a).length()),
            _ => None,
        })
        .collect()
}

/// Aims like the ground-truth controller while zooming straight to 400× (no slew cap), then
/// (from `hold_from`) holds still.
struct ZoomThenHold {
    gt: GroundTruthController,
    hold_from: u32,
}

impl Controller for ZoomThenHold {
    fn name(&self) -> &str {
        "zoom-then-hold"
    }
    fn reset(&mut self, _seed: u64) {}
    fn act(&mut self, obs: &Observation, truth: &StepInfo) -> Action {
        if truth.step >= self.hold_from {
            Action::HOLD
        } else {
            self.gt.act(obs, truth)
        }
    }
}

/// C4: at 400× one maximal correction (0.25°, ≈ 112 px in tilt at K = 8) exceeds the typical
/// per-step image motion of the vehicle (0.05–0.2° a step at 0.5–2°/s of line-of-sight rate).
#[test]
fn c4_one_correction_outruns_the_image_motion_at_full_zoom() {
    let cfg = scenario("normal");
    let cam = &cfg.get().camera;
    let correction_px = cam.focal_px(400.0) * libm::tan(0.25f64.to_radians());
    assert!(
        (correction_px - 111.7).abs() < 0.5,
        "0.25 deg at 400x = {correction_px} px"
    );
    // Pixels of image motion at 400× per degree of line of sight.
    let px_per_deg = cam.focal_px(400.0) * (1.0f64).to_radians();
    let s = Scenario::builtin("normal").unwrap();
    let mut env = Env::new(&cfg);
    let mut motion = Vec::new();
    for ep in 0..40 {
        let mut c = ZoomThenHold {
            gt: GroundTruthController::new(cfg.get()).with_slew_margin(0.0),
            hold_from: 40,
        };
        let infos = run(&mut env, &mut c, s.episode_seed(4, ep), 60);
        motion.extend(image_motion_at_400(&infos[41..]));
    }
    motion.sort_by(f64::total_cmp);
    let median = motion[motion.len() / 2];
    let p90 = motion[motion.len() * 9 / 10];
    eprintln!(
        "C4: per-step image motion at 400x: median {median:.1} px ({:.3} deg), p90 {p90:.1} px; \
         max correction {correction_px:.1} px",
        median / px_per_deg
    );
    assert!(
        (0.05..=0.2).contains(&(median / px_per_deg)),
        "C4: median motion {median} px"
    );
    assert!(
        p90 < correction_px,
        "C4: p90 motion {p90} vs {correction_px}"
    );
}

/// C5: a camera that tracks until frame 100 and then holds its pose at 400× through the
/// signal cut [100, 120) of the robustness scenario has the vehicle out of view at frame 120 in
/// 75–95 % of 200 runs (the paper: 41 and 44 of 50 runs outFoV, 82–88 %). The target that
/// calibrated K (docs/MODEL.md §1).
#[test]
fn c5_a_held_camera_loses_the_vehicle_during_the_cut() {
    let cfg = scenario("robustness");
    let s = Scenario::builtin("robustness").unwrap();
    let mut env = Env::new(&cfg);
    let mut out = 0;
    for ep in 0..200 {
        let mut c = ZoomThenHold {
            gt: GroundTruthController::new(cfg.get()).with_slew_margin(0.0),
            hold_from: 100,
        };
        let infos = run(&mut env, &mut c, s.episode_seed(5, ep), 120);
        assert!(infos[100].visible, "tracked until the cut");
        assert!(infos[100].camera.zoom > 399.0, "held at 400x");
        assert!(infos[100].signal_cut && infos[119].signal_cut && !infos[99].signal_cut);
        out += usize::from(!infos[120].visible);
    }
    let share = out as f64 / 200.0;
    eprintln!("C5: out of view at frame 120 in {out}/200 runs ({share:.3}; paper 0.82-0.88)");
    assert!((0.75..=0.95).contains(&share), "C5: {out}/200 out of view");
}

/// The wide-field world (`configs/worlds/wide-fov.toml`, the world before K was calibrated)
/// differs from the default only in the camera's K and in the three constants scaled with it,
/// and its held camera keeps the vehicle in view through the cut in most runs: why C5 needed
/// the calibration.
#[test]
fn the_wide_field_world_is_the_uncalibrated_one() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../configs/worlds/wide-fov.toml"
    );
    let wide = aerotrack_sim::World::load(std::path::Path::new(path)).unwrap();
    let base = wide.base();
    assert_eq!(base.camera.k(), 20.0);
    assert_eq!(base.teacher.n50, 8.15);
    assert_eq!(base.sensor.detect_n50, 1.0);
    assert_eq!(base.teacher.exposure_s, 0.002);
    let back = wide
        .with_base(|b| {
            let d = SimConfig::default();
            b.camera = d.camera;
            b.teacher.n50 = d.teacher.n50;
            b.sensor.detect_n50 = d.sensor.detect_n50;
            b.teacher.exposure_s = d.teacher.exposure_s;
        })
        .unwrap();
    assert!(back.is_paper(), "nothing else differs");
    let cfg = wide.config("robustness").unwrap();
    let s = wide.scenario("robustness").unwrap();
    let mut env = Env::new(&cfg);
    let mut out = 0;
    for ep in 0..50 {
        let mut c = ZoomThenHold {
            gt: GroundTruthController::new(cfg.get()).with_slew_margin(0.0),
            hold_from: 100,
        };
        out += usize::from(!run(&mut env, &mut c, s.episode_seed(5, ep), 120)[120].visible);
    }
    eprintln!("wide-fov C5: out of view at frame 120 in {out}/50 runs");
    assert!(out < 15, "wide-fov: {out}/50 out of view");
}

/// `ground-truth-hold` is C5's camera in the robustness protocol: it aims from the truth,
/// holds while the observation is lost, and so finds the vehicle out of view at frame 120 in
/// most runs.
#[test]
fn ground_truth_hold_holds_through_the_cut() {
    let cfg = scenario("robustness");
    let s = Scenario::builtin("robustness").unwrap();
    let mut env = Env::new(&cfg);
    let mut out = 0;
    for ep in 0..50 {
        let mut c = GroundTruthController::new(cfg.get()).holding_when_lost();
        assert_eq!(c.name(), "ground-truth-hold");
        let infos = run(&mut env, &mut c, s.episode_seed(5, ep), 120);
        // No command from frame 100 (the first lost observation) to 119.
        assert_eq!(infos[101].commanded, infos[119].commanded, "run {ep}");
        out += usize::from(!infos[120].visible);
    }
    eprintln!("ground-truth-hold: out of view at frame 120 in {out}/50 runs");
    assert!(out > 25, "{out}/50");
}

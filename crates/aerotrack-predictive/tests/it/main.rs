//! Tests of the predictive baseline: it keeps the vehicle in view in the stability protocol,
//! zooms in, beats the PID's angular error, recovers after the signal cut, never reads the
//! ground truth, and is deterministic. Every measured number is printed (`--nocapture`).

mod tune;

use aerotrack_pid::{PidController, PidGains};
use aerotrack_predictive::PredictiveController;
use aerotrack_sim::{
    Action, Controller, Env, GroundTruthController, Observation, QuantizedTruthController,
    STABILITY_SCENARIOS, Scenario, StepInfo, ValidConfig, World,
};

/// The root seed of the tests' episodes (the tuning in `tune.rs` uses another).
pub const ROOT: u64 = 42;

/// The validated config of a scenario of the paper's world.
pub fn config(name: &str) -> ValidConfig {
    World::paper()
        .config(name)
        .expect("a scenario of the paper's world")
}

/// The world as it was committed before the camera's recalibration to K = 8: K = 20, with
/// the detector's and the teacher's N50 and the exposure at their values for that camera.
pub fn wide_world() -> World {
    World::paper()
        .with_base(|c| {
            c.camera = aerotrack_sim::geometry::Intrinsics::new(1024, 768, 1.0, 400.0, 20.0)
                .expect("a valid camera");
            c.sensor.detect_n50 = 1.0;
            c.teacher.n50 = 8.15;
            c.teacher.exposure_s = 0.002;
        })
        .expect("a valid world")
}

/// The seed of episode `episode` of scenario `name` under `root`.
pub fn seed(name: &str, root: u64, episode: u64) -> u64 {
    Scenario::builtin(name).unwrap().episode_seed(root, episode)
}

/// One episode: every frame's ground truth (reset frame first) and every action.
pub fn run(env: &mut Env, c: &mut dyn Controller, seed: u64) -> (Vec<StepInfo>, Vec<Action>) {
    let mut infos = Vec::with_capacity(401);
    let mut actions = Vec::with_capacity(400);
    for frame in env.episode(c, seed, 400) {
        infos.push(frame.info);
        actions.extend(frame.action);
    }
    (infos, actions)
}

/// What the tests measure over a set of episodes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Summary {
    /// Episodes run.
    pub episodes: usize,
    /// Mean CLE over every frame after the reset (degrees).
    pub cle_deg: f64,
    /// Mean CLE over the last 100 frames (degrees).
    pub cle_tail_deg: f64,
    /// Frames with the centroid out of view.
    pub lost_frames: usize,
    /// Episodes with any such frame.
    pub lost_episodes: usize,
    /// Mean zoom over the last 100 frames.
    pub zoom_tail: f64,
}

/// Runs `episodes` episodes of scenario `name` under `root` and summarises them.
pub fn summarise(
    world: &World,
    name: &str,
    root: u64,
    episodes: u64,
    make: &dyn Fn(&ValidConfig) -> Box<dyn Controller>,
) -> Summary {
    let cfg = world.config(name).unwrap();
    let mut env = Env::new(&cfg);
    let mut c = make(&cfg);
    let mut s = Summary::default();
    let (mut cle, mut n, mut cle_tail, mut n_tail, mut zoom) = (0.0, 0usize, 0.0, 0usize, 0.0);
    for ep in 0..episodes {
        let (infos, _) = run(&mut env, c.as_mut(), seed(name, root, ep));
        let lost = infos.iter().filter(|i| !i.visible).count();
        s.lost_frames += lost;
        s.lost_episodes += usize::from(lost > 0);
        for (t, i) in infos.iter().enumerate().skip(1) {
            let e = i.cle_deg().unwrap_or(90.0);
            cle += e;
            n += 1;
            if t > 300 {
                cle_tail += e;
                n_tail += 1;
                zoom += i.camera.zoom;
            }
        }
    }
    s.episodes = episodes as usize;
    s.cle_deg = cle / n as f64;
    s.cle_tail_deg = cle_tail / n_tail as f64;
    s.zoom_tail = zoom / n_tail as f64;
    s
}

fn predictive(cfg: &ValidConfig) -> Box<dyn Controller> {
    Box::new(PredictiveController::new(cfg.get()))
}

fn quantized_truth(cfg: &ValidConfig) -> Box<dyn Controller> {
    Box::new(QuantizedTruthController::new(cfg.get()))
}

fn ground_truth(cfg: &ValidConfig) -> Box<dyn Controller> {
    Box::new(GroundTruthController::new(cfg.get()))
}

fn pid(cfg: &ValidConfig) -> Box<dyn Controller> {
    Box::new(PidController::new(PidGains::paper(), cfg.get()))
}

#[test]
fn name_and_actions_are_the_agents() {
    let cfg = config("normal");
    let mut c = PredictiveController::new(cfg.get());
    assert_eq!(c.name(), "predictive");
    let mut env = Env::new(&cfg);
    let (_, actions) = run(&mut env, &mut c, seed("normal", ROOT, 0));
    for a in actions {
        let Action::Discrete(v) = a else {
            panic!("continuous action {a:?}");
        };
        assert!(v.iter().all(|x| (-2..=2).contains(x)), "{v:?}");
        assert_eq!(v[2], 0, "roll held at 0");
    }
}

/// The stability protocol in `world`: per scenario the predictive controller's summary, the
/// PID's, the quantised truth's and the ground truth's, printed as a table.
fn stability_table(world: &World, label: &str) -> Vec<(&'static str, [Summary; 4])> {
    const EPISODES: u64 = 10;
    eprintln!("{label}");
    eprintln!(
        "{:<12} {:>8} {:>9} {:>6} {:>6} {:>8} {:>6} {:>8} {:>8}",
        "scenario", "CLE°", "tail CLE°", "zoom", "lost", "PID CLE°", "ratio", "QT CLE°", "GT CLE°"
    );
    let mut rows = Vec::new();
    for name in STABILITY_SCENARIOS {
        let p = summarise(world, name, ROOT, EPISODES, &predictive);
        let q = summarise(world, name, ROOT, EPISODES, &pid);
        let qt = summarise(world, name, ROOT, EPISODES, &quantized_truth);
        let gt = summarise(world, name, ROOT, EPISODES, &ground_truth);
        eprintln!(
            "{name:<12} {:>8.4} {:>9.4} {:>6.1} {:>6} {:>8.4} {:>6.3} {:>8.4} {:>8.4}",
            p.cle_deg,
            p.cle_tail_deg,
            p.zoom_tail,
            p.lost_frames,
            q.cle_deg,
            p.cle_deg / q.cle_deg,
            qt.cle_deg,
            gt.cle_deg,
        );
        rows.push((name, [p, q, qt, gt]));
    }
    rows
}

#[test]
fn loses_nothing_and_zooms_in_in_the_stability_protocol() {
    let rows = stability_table(
        &World::paper(),
        "the paper's world (K = 8), 10 episodes each",
    );
    for (name, [p, q, qt, _]) in rows {
        assert_eq!(
            p.lost_frames, 0,
            "{name}: {} frames out of view",
            p.lost_frames
        );
        assert!(p.zoom_tail > 300.0, "{name}: zoom {:.1}", p.zoom_tail);
        // The rounding to the action set is the floor (the quantised truth's CLE); the
        // filter's error adds at most a third to it.
        assert!(
            p.cle_deg < 1.35 * qt.cle_deg,
            "{name}: CLE {:.4}° against the quantised truth's {:.4}°",
            p.cle_deg,
            qt.cle_deg
        );
        // At K = 8 a continuous PID at 50× is as close as the rounding at 400× allows
        // (docs/MODEL.md §4a); under vibration the prediction wins.
        if name == "vibration" {
            assert!(
                p.cle_deg < 0.9 * q.cle_deg,
                "{name}: {:.4}° vs {:.4}°",
                p.cle_deg,
                q.cle_deg
            );
        }
    }
}

#[test]
fn beats_pid_well_in_the_k20_world() {
    let rows = stability_table(&wide_world(), "the K = 20 world, 10 episodes each");
    for (name, [p, q, _, _]) in rows {
        assert_eq!(
            p.lost_frames, 0,
            "{name}: {} frames out of view",
            p.lost_frames
        );
        assert!(p.zoom_tail > 300.0, "{name}: zoom {:.1}", p.zoom_tail);
        assert!(
            p.cle_deg < 0.75 * q.cle_deg,
            "{name}: CLE {:.4}° against PID's {:.4}°",
            p.cle_deg,
            q.cle_deg
        );
    }
}

/// Tracks with the predictive controller until the cut, then holds the camera still while the
/// signal is lost: the comparison for the recovery test.
struct HoldThroughCut {
    inner: PredictiveController,
    holding: bool,
}

impl Controller for HoldThroughCut {
    fn name(&self) -> &str {
        "hold-through-cut"
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
        self.holding = false;
    }
    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        // Test-only: the comparison reads the truth to know the cut has begun.
        self.holding |= truth.signal_cut;
        if self.holding {
            Action::HOLD
        } else {
            self.inner.act(observation, truth)
        }
    }
}

#[test]
fn recovers_after_the_signal_cut_in_most_runs() {
    const RUNS: u64 = 50;
    let name = "robustness";
    let cfg = config(name);
    let mut env = Env::new(&cfg);
    let mut c = PredictiveController::new(cfg.get());
    let mut hold = HoldThroughCut {
        inner: PredictiveController::new(cfg.get()),
        holding: false,
    };
    let (mut recovered, mut in_view_120, mut hold_out_120, mut lost_frames) = (0, 0, 0, 0);
    let (mut zoom_min_sum, mut zoom_tail) = (0.0, 0.0);
    let mut reacquired_at = Vec::new();
    for run_ in 0..RUNS {
        let s = seed(name, ROOT, run_);
        let (infos, _) = run(&mut env, &mut c, s);
        let tail_ok = infos[301..].iter().all(|i| i.visible);
        let detected_late = infos[301..].iter().filter(|i| i.detected).count() >= 90;
        recovered += usize::from(tail_ok && detected_late);
        in_view_120 += usize::from(infos[120].visible);
        lost_frames += infos[120..].iter().filter(|i| !i.visible).count();
        zoom_min_sum += infos[100..200]
            .iter()
            .map(|i| i.camera.zoom)
            .fold(f64::INFINITY, f64::min);
        zoom_tail += infos[301..].iter().map(|i| i.camera.zoom).sum::<f64>() / 100.0;
        if let Some(t) = infos[120..].iter().position(|i| i.detected) {
            reacquired_at.push(120 + t);
        }
        let (held, _) = run(&mut env, &mut hold, s);
        hold_out_120 += usize::from(!held[120].visible);
    }
    reacquired_at.sort_unstable();
    let median = reacquired_at.get(reacquired_at.len() / 2).copied();
    eprintln!(
        "robustness ({RUNS} runs): recovered (in view and detected over the last 100 frames) \
         {recovered}; in view at frame 120 {in_view_120}; frames out of view after 120 \
         {lost_frames}; re-detected in {} runs, median frame {median:?}; mean lowest zoom in \
         frames 100–199 {:.1}, mean zoom over the last 100 frames {:.1}; holding still \
         through the cut: out of view at 120 in {hold_out_120}",
        reacquired_at.len(),
        zoom_min_sum / RUNS as f64,
        zoom_tail / RUNS as f64,
    );
    assert!(
        recovered * 10 >= 9 * RUNS as usize,
        "recovered {recovered}/{RUNS}"
    );
    // Holding still through the cut loses the vehicle in most runs; predicting does not.
    assert!(
        hold_out_120 * 2 > RUNS as usize,
        "a held camera should mostly lose the vehicle: {hold_out_120}/{RUNS}"
    );
}

/// Robustness runs with a cut of `frames` frames from frame 100: (runs in view and detected
/// over the last 100 frames, runs in view when the signal returns, the mean lowest zoom).
fn longer_cut(frames: u32, runs: u64) -> (usize, usize, f64) {
    let mut cfg = config("robustness").get().clone();
    cfg.signal_cut = Some(aerotrack_sim::SignalCut {
        start_step: 100,
        end_step: 100 + frames,
    });
    let cfg = cfg.validate().unwrap();
    let mut env = Env::new(&cfg);
    let mut c = PredictiveController::new(cfg.get());
    let (mut recovered, mut back_in_view, mut zoom_min) = (0, 0, 0.0);
    for r in 0..runs {
        let (infos, _) = run(&mut env, &mut c, seed("robustness", ROOT, r));
        let tail_ok = infos[301..].iter().all(|i| i.visible);
        let detected = infos[301..].iter().filter(|i| i.detected).count() >= 90;
        recovered += usize::from(tail_ok && detected);
        back_in_view += usize::from(infos[(100 + frames) as usize].visible);
        zoom_min += infos[100..300]
            .iter()
            .map(|i| i.camera.zoom)
            .fold(f64::INFINITY, f64::min)
            / runs as f64;
    }
    (recovered, back_in_view, zoom_min)
}

#[test]
fn searches_and_recovers_after_longer_cuts() {
    for frames in [20, 40, 60, 100] {
        let (recovered, in_view, zoom) = longer_cut(frames, 50);
        eprintln!(
            "cut of {frames} frames from 100: recovered {recovered}/50, in view when the \
             signal returns {in_view}/50, mean lowest zoom {zoom:.1}"
        );
        if frames <= 40 {
            assert!(
                recovered >= 45,
                "{frames}-frame cut: recovered {recovered}/50"
            );
        }
    }
}

#[test]
fn never_reads_the_truth() {
    for name in ["random", "robustness", "vibration"] {
        let cfg = config(name);
        let mut env = Env::new(&cfg);
        let mut c = PredictiveController::new(cfg.get());
        let s = seed(name, ROOT, 3);
        let mut observations = Vec::new();
        let mut actions = Vec::new();
        let mut obs = env.reset(s);
        c.reset(s);
        for _ in 0..400 {
            let a = c.act(&obs, env.info());
            observations.push(obs);
            actions.push(a);
            obs = env.step(&a).observation;
        }
        // The same observations with a default and with a garbage ground truth.
        let mut garbage = StepInfo {
            step: 7,
            visible: true,
            centre_px: Some(glam::DVec2::new(1e6, -1e6)),
            signal_cut: true,
            ..StepInfo::default()
        };
        garbage.camera.zoom = 1.0;
        garbage.commanded.tilt_deg = 45.0;
        garbage.vehicle_velocity.x = 1e9;
        for truth in [StepInfo::default(), garbage] {
            let mut d = PredictiveController::new(cfg.get());
            d.reset(s);
            let replay: Vec<Action> = observations.iter().map(|o| d.act(o, &truth)).collect();
            assert_eq!(
                replay, actions,
                "{name}: actions depend on the ground truth"
            );
        }
    }
}

#[test]
fn is_deterministic_and_reset_clears_its_state() {
    let cfg = config("direction");
    let mut env = Env::new(&cfg);
    let (a, b) = (seed("direction", ROOT, 0), seed("direction", ROOT, 1));
    let mut c = PredictiveController::new(cfg.get());
    let (_, first) = run(&mut env, &mut c, a);
    let (_, _) = run(&mut env, &mut c, b);
    let (_, again) = run(&mut env, &mut c, a);
    let mut fresh = PredictiveController::new(cfg.get());
    let (_, fresh_run) = run(&mut env, &mut fresh, a);
    assert_eq!(first, again, "same seed after another episode");
    assert_eq!(first, fresh_run, "same seed on a fresh controller");
}

/// Driven from outside (observe, plan, commit: how a PPO agent's filter is driven) the
/// controller gives the actions of its own `act`, through the cut and the reacquisition;
/// its estimate points where its plan aims, and an agent whose commands differ moves the
/// filter's pose with them.
#[test]
fn observe_plan_commit_is_act_in_steps() {
    let cfg = config("robustness");
    let mut env = Env::new(&cfg);
    let mut whole = PredictiveController::new(cfg.get());
    let mut parts = PredictiveController::new(cfg.get());
    let s = seed("robustness", ROOT, 0);
    let mut obs = env.reset(s);
    whole.reset(s);
    parts.reset(s);
    let mut lost = 0;
    for _ in 0..cfg.get().episode_steps {
        let a = whole.act(&obs, env.info());
        parts.observe(&obs);
        let plan = parts.plan();
        let e = parts.estimate();
        let [p, y, z] = plan.levels;
        assert_eq!(a, Action::Discrete([p, y, 0, z]));
        assert_eq!(e.misses, whole.misses());
        // the aim in maximal steps rounds to the levels where it is within reach
        for (aim, level) in e.aim_steps.iter().zip([p, y]) {
            if aim.abs() < 0.5 {
                assert!(level.abs() <= 1, "{aim} {level}");
            }
            if aim.abs() > 1.5 {
                assert_eq!(level.signum(), aim.signum() as i8, "{aim} {level}");
            }
        }
        // zooming in only with room to, out only without it
        if z > 0 {
            assert!(e.zoom_room_log2 > 0.0, "{e:?}");
        }
        if z < 0 {
            assert!(e.zoom_room_log2 < 0.0, "{e:?}");
        }
        lost += u32::from(!obs.found());
        parts.commit(&a);
        obs = env.step(&a).observation;
    }
    assert!(lost >= 20, "the cut is seen: {lost}");
    // a command of another controller moves the pose the next aim is taken from
    let mut other = parts.clone();
    parts.observe(&obs);
    other.observe(&obs);
    other.commit(&Action::Discrete([0, 2, 0, 0]));
    parts.commit(&Action::Discrete([0, 0, 0, 0]));
    let next = env.step(&Action::HOLD).observation;
    parts.observe(&next);
    other.observe(&next);
    let (a, b) = (parts.estimate().aim_steps[1], other.estimate().aim_steps[1]);
    assert!(
        (a - b - 1.0).abs() < 1e-9,
        "two levels of yaw are one maximal step: {a} {b}"
    );
}

/// The filter's pose follows the gimbal's: an agent's roll turns the pixels it reads back
/// (checked against the camera model's own projection of the same point), each level is
/// α/z degrees at the zoom reached, and tilt and roll stop at the gimbal's limits as the
/// camera's command does.
#[test]
fn the_filter_mirrors_roll_and_the_gimbal_limits() {
    use aerotrack_sim::geometry::{CameraView, PtzPose};
    use glam::DVec3;
    let world = config("robustness");
    let cfg = world.get();
    let g = &cfg.gimbal;
    let lost = Observation::lost(g.initial_zoom / cfg.camera.zoom_max());
    // three steps of zoom in first, so that a level is not one degree
    let zoom_in = [Action::Discrete([0, 0, 0, 2]); 3];
    let zoom = g.initial_zoom + 3.0 * 2.0 * g.beta;
    let level = g.alpha / zoom;
    assert_eq!((zoom, level, g.roll_max_deg), (80.0, 0.625, 30.0));
    // each filter: a lost first frame, the zoom, then `commits`, each command followed by a
    // lost frame; then a hold and a detection taken at the pose those commands left
    let drive = |commits: &[Action], seen: Observation| {
        let mut f = PredictiveController::new(cfg);
        f.reset(0);
        f.observe(&lost);
        for a in zoom_in.iter().chain(commits) {
            f.commit(a);
            f.observe(&lost);
        }
        f.commit(&Action::HOLD);
        f.observe(&seen);
        f.estimate()
    };
    let steps = |a: [i8; 4], n: usize| vec![Action::Discrete(a); n];
    let hold = |n| vec![Action::HOLD; n];
    let standoff = 0.5 * (cfg.uav.standoff_min_m + cfg.uav.standoff_max_m);
    let tilt = -libm::atan(cfg.uav.altitude_m / standoff).to_degrees();
    let point = DVec3::new(standoff, 25.0, -cfg.uav.altitude_m + 10.0);
    let pixel = |roll_deg: f64| {
        let pose = PtzPose {
            pan_deg: 0.0,
            tilt_deg: tilt,
            roll_deg,
            zoom,
        };
        let view = CameraView::new(&cfg.camera, DVec3::ZERO, &pose);
        let px = view.project(point).expect("in front of the camera");
        assert!(view.in_image(px), "{px}");
        let half = cfg.camera.half_extent_px();
        Observation([
            px.x / (2.0 * half.x),
            px.y / (2.0 * half.y),
            zoom / cfg.camera.zoom_max(),
            1e-4,
            1.0,
        ])
    };
    let flat = drive(&hold(40), pixel(0.0));
    let close = |a: &aerotrack_predictive::Estimate, b: &aerotrack_predictive::Estimate| {
        a.misses == b.misses
            && a.aim_steps
                .iter()
                .zip(b.aim_steps)
                .all(|(x, y)| (x - y).abs() < 1e-9)
    };
    // 12 steps of two levels: 15°; 40 steps stop at the 30° limit
    for (n, roll_deg) in [(12, 15.0), (40, 30.0)] {
        let seen = pixel(roll_deg);
        let rolled = drive(&[steps([0, 0, 2, 0], n), hold(40 - n)].concat(), seen);
        assert!(close(&rolled, &flat), "{n} roll steps: {rolled:?} {flat:?}");
        // read as level, the rolled pixel points elsewhere
        let unrolled = drive(&hold(40), seen);
        assert!(!close(&unrolled, &flat), "{n}: {unrolled:?}");
    }
    // pitching past a limit stops there: as many steps as reach it, or twice that, leave
    // the same pose; one step fewer does not
    assert_eq!((g.tilt_min_deg, g.tilt_max_deg), (-90.0, 0.0));
    for (sign, to_limit) in [(2, -tilt), (-2, 90.0 + tilt)] {
        let reach = (to_limit / (2.0 * level)).ceil() as usize;
        let at = |n: usize| {
            drive(
                &[steps([sign, 0, 0, 0], n), hold(2 * reach - n)].concat(),
                pixel(0.0),
            )
        };
        assert_eq!(at(2 * reach), at(reach), "pitch {sign}");
        assert_ne!(at(reach - 1), at(reach), "pitch {sign}");
    }
}

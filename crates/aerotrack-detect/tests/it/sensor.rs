//! The detector as the sensor: the simulator's latency and signal-cut contract with the
//! detector's readings, the same observations from the same seed, and any controller
//! behind it.

use std::sync::{Arc, Mutex};

use aerotrack_detect::calibrate::ZoomCalibration;
use aerotrack_detect::sensor::{DetectorSensor, Reading, Seeing, SensorSettings, Sink};
use aerotrack_detect::train::{Detector, TrainSettings, train};
use aerotrack_sim::{
    Action, Controller, Env, HoldController, Observation, ROBUSTNESS_SCENARIO, StepInfo, World,
};

/// A detector trained for a few steps: its boxes are poor, but every frame has some, which
/// is all the contract needs.
fn toy() -> Arc<Detector> {
    let s = TrainSettings {
        steps: 3,
        batch: 2,
        crop: 32,
        levels: 2,
        ..TrainSettings::default()
    };
    let mut det = train(&crate::train::frames(), &s, |_, _| {}).unwrap();
    det.calibration = ZoomCalibration::IDENTITY;
    Arc::new(det)
}

/// Holds the camera and records what it was shown.
struct Recorder {
    inner: HoldController,
    seen: Arc<Mutex<Vec<(Observation, bool)>>>,
}

impl Controller for Recorder {
    fn name(&self) -> &str {
        "recorder"
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
    }
    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        self.seen
            .lock()
            .unwrap()
            .push((*observation, truth.signal_cut));
        self.inner.act(observation, truth)
    }
}

/// The observations and readings of one robustness episode (the cut is frames 100–119).
fn run(det: &Arc<Detector>, seed: u64) -> (Vec<(Observation, bool)>, Vec<Reading>) {
    let world = World::paper();
    let cfg = world.config(ROBUSTNESS_SCENARIO).unwrap();
    let settings = SensorSettings {
        width: 64,
        found_score: 0.0,
        min_score: 0.0,
        ..SensorSettings::default()
    };
    let sink: Sink = Arc::default();
    let sensor = DetectorSensor::new(det.clone(), cfg.get(), settings)
        .unwrap()
        .with_sink(sink.clone());
    let seen = Arc::default();
    let recorder = Recorder {
        inner: HoldController,
        seen: Arc::clone(&seen),
    };
    let mut seeing = Seeing::new(Box::new(recorder), sensor);
    assert_eq!(seeing.name(), "recorder+detector");
    let mut env = Env::new(&cfg);
    let frames = env.episode(&mut seeing, seed, 124).count();
    assert_eq!(frames, 125);
    assert!(seeing.failure().is_none());
    let seen = seen.lock().unwrap().clone();
    let readings = sink.lock().unwrap().clone();
    (seen, readings)
}

#[test]
fn the_observation_is_the_previous_frames_reading_and_the_cut_is_exact() {
    let det = toy();
    let (seen, readings) = run(&det, 3);
    // the controller acts at the reset frame and after each step but the last
    assert_eq!(seen.len(), 124);
    assert_eq!(readings.len(), 124);
    for (t, r) in readings.iter().enumerate() {
        assert_eq!((r.seed, r.step), (3, t as u32));
        assert!(
            r.top.is_some(),
            "frame {t}: the toy detector reports a box at 0"
        );
    }
    let box_entries = |r: &Reading| {
        let (d, _) = r.top.unwrap();
        let (cx, cy) = d.bbox.centre();
        [(cx - 32.0) / 64.0, (cy - 24.0) / 48.0]
    };
    for (t, (obs, cut)) in seen.iter().enumerate() {
        assert_eq!(obs, &readings[t].observation, "frame {t}: the sink's copy");
        if *cut {
            assert_eq!(&obs.0[..2], &[0.0, 0.0], "frame {t}: the cut's lost state");
            assert_eq!([obs.0[3], obs.0[4]], [0.0, 0.0]);
            continue;
        }
        // at reset the frame's own reading, then the frame before's
        let source = &readings[t.saturating_sub(1)];
        assert_eq!(&obs.0[..2], &box_entries(source), "frame {t}");
        assert_eq!(obs.0[4], 1.0);
    }
    let cut: Vec<usize> = (0..seen.len()).filter(|&t| seen[t].1).collect();
    assert_eq!((cut[0], cut[cut.len() - 1]), (100, 119), "the paper's cut");
    // the first frame after the cut carries the detector's reading of its last frame
    assert_eq!(&seen[120].0.0[..2], &box_entries(&readings[119]));
}

#[test]
fn the_same_seed_gives_the_same_observations_and_another_seed_others() {
    let det = toy();
    let bits = |s: &[(Observation, bool)]| -> Vec<u64> {
        s.iter().flat_map(|(o, _)| o.0.map(f64::to_bits)).collect()
    };
    let (a, _) = run(&det, 5);
    let (b, _) = run(&det, 5);
    let (c, _) = run(&det, 6);
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn a_frame_read_before_reset_is_an_error() {
    let world = World::paper();
    let cfg = world.config("rectilinear").unwrap();
    let mut env = Env::new(&cfg);
    env.reset(0);
    let mut sensor = DetectorSensor::new(toy(), cfg.get(), SensorSettings::default()).unwrap();
    let e = sensor.observe(env.info()).unwrap_err().to_string();
    assert!(e.contains("before reset"), "{e}");
    let bad = SensorSettings {
        width: 4,
        ..SensorSettings::default()
    };
    let e = DetectorSensor::new(toy(), cfg.get(), bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("width"), "{e}");
}

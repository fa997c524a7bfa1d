//! The rendered world's detector as a sensor of `trace` and `evaluate`
//! (`--sensor detector:DIR`): each line carries the detector's reading and the controller's
//! observation is the reading of the frame before; a checkpoint that does not load is a
//! usage error naming the option.

use std::path::{Path, PathBuf};
use std::process::Command;

use aerotrack_detect::data::{DataSettings, generate};
use aerotrack_detect::train::{TrainSettings, train};
use aerotrack_sim::World;

fn bin(name: &str) -> Command {
    let exe = std::env::current_exe().unwrap();
    let debug = exe.parent().and_then(Path::parent).unwrap();
    let mut cmd = Command::new(debug.join("examples").join(name));
    cmd.env("CANDLE_NUM_THREADS", "1")
        .env("RAYON_NUM_THREADS", "1");
    cmd
}

/// A detector trained for three steps on twelve small frames, saved under the temporary
/// directory: poor, but it reports boxes, which is all the plumbing needs.
fn toy_detector() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aerotrack-sensor-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let world = World::paper();
    let render = aerotrack_detect::data::frame_settings(&world, 128, 1).unwrap();
    let data = DataSettings {
        frames: 12,
        frames_per_episode: 12,
        ..DataSettings::default()
    };
    let frames = generate(&data, &world, &render).unwrap();
    let settings = TrainSettings {
        steps: 3,
        batch: 2,
        crop: 32,
        levels: 2,
        ..TrainSettings::default()
    };
    let det = train(&frames, &settings, |_, _| {}).unwrap();
    aerotrack_detect::checkpoint::save(&det, &dir).unwrap();
    dir
}

#[test]
fn trace_sees_through_the_detector_one_frame_late() {
    let dir = toy_detector();
    let sensor = format!("detector:{}", dir.display());
    let out = bin("trace")
        .args(["--sensor", &sensor, "--steps", "6", "--controller", "pid"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 7, "the reset frame and six steps");
    for (t, line) in lines.iter().enumerate() {
        let d = &line["detector"];
        assert!(
            d["p"].is_f64() && d["sim_obs"].is_array(),
            "frame {t}: {line}"
        );
        // the observation is the reading of the frame before (of this one at reset)
        let source = &lines[t.saturating_sub(1)]["detector"];
        let obs = line["obs"].as_array().unwrap();
        let found = source["score"].as_f64().is_some_and(|s| s >= 0.5);
        assert_eq!(
            obs[4].as_f64(),
            Some(if found { 1.0 } else { 0.0 }),
            "frame {t}"
        );
        if found {
            let b: Vec<f64> = source["box"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let x = ((b[0] + b[2]) / 2.0 - 256.0) / 512.0;
            assert!((obs[0].as_f64().unwrap() - x).abs() < 1e-12, "frame {t}");
        }
        assert_eq!(
            obs[2], line["detector"]["sim_obs"][2],
            "the zoom is current"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_detector_that_does_not_load_is_a_usage_error_naming_the_option() {
    let missing = std::env::temp_dir().join("aerotrack-no-such-detector");
    let sensor = format!("detector:{}", missing.display());
    for (name, extra) in [
        ("trace", vec!["--steps", "2"]),
        ("evaluate", vec!["--controller", "pid", "--episodes", "1"]),
    ] {
        let out = bin(name)
            .args(["--sensor", &sensor])
            .args(&extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains("--sensor") && err.contains("detector.json"),
            "{name}: {err}"
        );
    }
}

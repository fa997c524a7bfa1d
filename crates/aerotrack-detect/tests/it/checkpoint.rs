//! Checkpoints: a saved detector loads with the same bits, settings and calibration, and
//! detects the same boxes; edited or foreign files are errors that name what is wrong.

use aerotrack_detect::calibrate::ZoomCalibration;
use aerotrack_detect::checkpoint::{META_FILE, WEIGHTS_FILE, load, save, weights_hash};
use aerotrack_detect::train::{TrainSettings, train};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("aerotrack-detect-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn trained() -> (
    aerotrack_detect::train::Detector,
    Vec<aerotrack_detect::data::FrameSample>,
) {
    let frames = crate::train::frames();
    let s = TrainSettings {
        steps: 3,
        batch: 2,
        crop: 32,
        levels: 2,
        ..TrainSettings::default()
    };
    let mut det = train(&frames, &s, |_, _| {}).unwrap();
    det.calibration = ZoomCalibration {
        bias: -0.25,
        score: 1.5,
        zoom: 0.5,
        score_by_zoom: 0.25,
        hinges: [0.5, -0.25, 0.125, 0.0, -0.5, 0.75],
    };
    (det, frames)
}

#[test]
fn a_saved_detector_loads_bitwise_and_detects_the_same() {
    let (det, frames) = trained();
    let dir = tmp("round-trip");
    save(&det, &dir).unwrap();
    let back = load(&dir).unwrap();
    assert_eq!(
        weights_hash(&back.net).unwrap(),
        weights_hash(&det.net).unwrap()
    );
    assert_eq!(back.settings, det.settings);
    assert_eq!(back.calibration, det.calibration);
    let f = &frames[0];
    let dims = (f.width as usize, f.height as usize);
    let (a, b) = (
        det.detect(&f.rgb, dims, 0.0).unwrap(),
        back.detect(&f.rgb, dims, 0.0).unwrap(),
    );
    assert!(!a.is_empty());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    let (top, p) = back.probability(&f.rgb, dims, 80.0, 0.0).unwrap().unwrap();
    assert_eq!(format!("{top:?}"), format!("{:?}", a[0]));
    assert_eq!(p, det.calibration.apply(a[0].score, 80.0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn edited_or_missing_files_are_errors_naming_them() {
    let (det, _) = trained();
    let dir = tmp("edited");
    save(&det, &dir).unwrap();
    let live = aerotrack_files::resolve(&dir).unwrap();
    assert!(live.is_committed(), "saved as a committed folder");
    // a weight changed after saving: the folder's manifest refuses the file
    let path = live.dir.join(WEIGHTS_FILE);
    let good = std::fs::read(&path).unwrap();
    let mut bytes = good.clone();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x01;
    std::fs::write(&path, &bytes).unwrap();
    let e = load(&dir).unwrap_err().to_string();
    assert!(e.contains(WEIGHTS_FILE) && e.contains("manifest"), "{e}");
    // the same files as a plain directory: the weights' own hash refuses them
    let plain = tmp("plain");
    std::fs::create_dir_all(&plain).unwrap();
    std::fs::copy(live.dir.join(META_FILE), plain.join(META_FILE)).unwrap();
    std::fs::write(plain.join(WEIGHTS_FILE), &good).unwrap();
    assert_eq!(
        weights_hash(&load(&plain).unwrap().net).unwrap(),
        weights_hash(&det.net).unwrap()
    );
    std::fs::write(plain.join(WEIGHTS_FILE), &bytes).unwrap();
    let e = load(&plain).unwrap_err().to_string();
    assert!(
        e.contains("weights hash") && e.contains(WEIGHTS_FILE),
        "{e}"
    );
    // a truncated file
    std::fs::write(plain.join(WEIGHTS_FILE), &good[..good.len() / 2]).unwrap();
    let e = load(&plain).unwrap_err().to_string();
    assert!(e.contains("not a valid safetensors file"), "{e}");
    // bad JSON, then no files at all
    std::fs::write(plain.join(META_FILE), "{ not json").unwrap();
    let e = load(&plain).unwrap_err().to_string();
    assert!(e.contains(META_FILE), "{e}");
    let _ = std::fs::remove_dir_all(&plain);
    let e = load(&plain).unwrap_err().to_string();
    assert!(e.contains(META_FILE), "{e}");
    // saving again replaces the generation whole: the edit is gone
    save(&det, &dir).unwrap();
    assert_eq!(
        weights_hash(&load(&dir).unwrap().net).unwrap(),
        weights_hash(&det.net).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

//! The detector's stage: train it on rendered frames of root seed 0 (zooms 20–400×, where a
//! vehicle is there to be found), fit its zoom calibration on frames of root seed 2 and
//! judge it on frames of root seed 1 (both over the camera's whole 1–400×), beside the
//! classical floor on the same frames; or reuse both from the cache.

use std::path::Path;
use std::time::Instant;

use aerotrack_detect::boxes::Detection;
use aerotrack_detect::calibrate::{CalibrationReport, ZOOM_BANDS, calibration_report};
use aerotrack_detect::classical::ContrastDetector;
use aerotrack_detect::data::{DataSettings, FrameSample, generate};
use aerotrack_detect::metrics::{BandJudged, SIZE_BANDS, judge_band, top_boxes};
use aerotrack_detect::train::{Detector, TrainSettings, train};
use aerotrack_registry::error::{Result, write_atomic};
use aerotrack_render::RenderSettings;
use aerotrack_sim::World;
use serde::{Deserialize, Serialize};

use super::{RenderedSettings, detect_error};

/// One band's line: the network's figures and the floor's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BandLine {
    /// The band's bounds (size at 1024 × 768 in pixels, or zoom).
    pub band: (f64, f64),
    /// The trained detector.
    pub network: BandJudged,
    /// The local-contrast floor.
    pub floor: BandJudged,
}

/// What the stage measured, kept beside the cached detector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Judgement {
    /// By the vehicle's size ([`SIZE_BANDS`]).
    pub sizes: Vec<BandLine>,
    /// By the camera's zoom ([`ZOOM_BANDS`]).
    pub zooms: Vec<BandLine>,
    /// The calibration fitted on the seed-2 frames, judged on the held-out ones.
    pub calibration: CalibrationReport,
    /// Frames rendered: training, calibration, held out.
    pub frames: (usize, usize, usize),
    /// The network's mean time per held-out frame, milliseconds (machine-dependent).
    pub latency_ms: f64,
    /// The floor's, milliseconds.
    pub floor_latency_ms: f64,
    /// The stage's wall time when it ran, seconds (machine-dependent).
    pub seconds: f64,
    /// The detector's weights hash.
    pub weights_hash: String,
}

/// The detector with its judgement, and whether this run made it.
#[derive(Debug)]
pub struct Judged {
    /// The calibrated detector.
    pub detector: std::sync::Arc<Detector>,
    /// Its figures.
    pub judgement: Judgement,
    /// Whether this run trained it (else it came from the cache).
    pub trained: bool,
}

const JUDGEMENT_FILE: &str = "judgement.json";

/// The render settings of every frame of the stage.
pub(crate) fn render_settings(s: &RenderedSettings, world: &World) -> Result<RenderSettings> {
    aerotrack_detect::data::frame_settings(world, s.width, s.threads).map_err(detect_error)
}

/// The cached detector and judgement in `cache` if both load (and `fresh` is off), else a
/// new one trained, calibrated, judged and cached.
///
/// # Errors
/// Rendering, training or writing failures.
pub fn ensure(s: &RenderedSettings, world: &World, cache: &Path, fresh: bool) -> Result<Judged> {
    let dir = cache.join("detector");
    let file = cache.join(JUDGEMENT_FILE);
    if !fresh
        && let Ok(detector) = aerotrack_detect::checkpoint::load(&dir)
        && let Ok(text) = std::fs::read_to_string(&file)
        && let Ok(judgement) = serde_json::from_str::<Judgement>(&text)
        && aerotrack_detect::checkpoint::weights_hash(&detector.net)
            .ok()
            .as_ref()
            == Some(&judgement.weights_hash)
    {
        aerotrack_cli::cli::say(format_args!("detector: reused from {}", dir.display()));
        return Ok(Judged {
            detector: std::sync::Arc::new(detector),
            judgement,
            trained: false,
        });
    }
    let t0 = Instant::now();
    let render = render_settings(s, world)?;
    let design = |frames: usize, seed: u64, zoom_min: f64| DataSettings {
        frames,
        seed,
        zoom: [zoom_min, DataSettings::default().zoom[1]],
        ..DataSettings::default()
    };
    let train_frames = generate(
        &design(s.train_frames, 0, DataSettings::default().zoom[0]),
        world,
        &render,
    )
    .map_err(detect_error)?;
    aerotrack_cli::cli::say(format_args!(
        "detector: {} training frames rendered ({:.0} s); training {} steps",
        train_frames.len(),
        t0.elapsed().as_secs_f64(),
        s.steps
    ));
    let settings = TrainSettings {
        steps: s.steps,
        mine_every: s.mine_every,
        ..TrainSettings::default()
    };
    let mut detector = train(&train_frames, &settings, |_, _| {}).map_err(detect_error)?;
    drop(train_frames);
    let calibration =
        generate(&design(s.judge_frames, 2, 1.0), world, &render).map_err(detect_error)?;
    let held = generate(&design(s.judge_frames, 1, 1.0), world, &render).map_err(detect_error)?;
    let mut judgement = judge(&detector, &calibration, &held)?;
    judgement.frames = (s.train_frames, calibration.len(), held.len());
    judgement.seconds = t0.elapsed().as_secs_f64();
    detector.calibration = judgement.calibration.zoom;
    aerotrack_detect::checkpoint::save(&detector, &dir).map_err(detect_error)?;
    judgement.weights_hash =
        aerotrack_detect::checkpoint::weights_hash(&detector.net).map_err(detect_error)?;
    let json = serde_json::to_string_pretty(&judgement)
        .map_err(|e| aerotrack_registry::ToolError::Inconsistent(e.to_string()))?;
    write_atomic(&file, json.as_bytes())?;
    aerotrack_cli::cli::say(format_args!(
        "detector: trained, calibrated and judged in {:.0} s → {}",
        judgement.seconds,
        dir.display()
    ));
    Ok(Judged {
        detector: std::sync::Arc::new(detector),
        judgement,
        trained: true,
    })
}

/// Each frame's boxes by `f`, and the mean time a frame in milliseconds.
fn timed<F>(frames: &[FrameSample], mut f: F) -> Result<(Vec<Vec<Detection>>, f64)>
where
    F: FnMut(&FrameSample) -> Result<Vec<Detection>>,
{
    let t = Instant::now();
    let out = frames.iter().map(&mut f).collect::<Result<Vec<_>>>()?;
    Ok((
        out,
        1000.0 * t.elapsed().as_secs_f64() / frames.len().max(1) as f64,
    ))
}

/// The calibration fitted on `calibration`'s top boxes, and the network and the floor
/// judged on `held` by size and by zoom.
fn judge(det: &Detector, calibration: &[FrameSample], held: &[FrameSample]) -> Result<Judgement> {
    let dims = |f: &FrameSample| (f.width as usize, f.height as usize);
    let run = |f: &FrameSample| det.detect(&f.rgb, dims(f), 0.05).map_err(detect_error);
    let (on_calibration, _) = timed(calibration, run)?;
    let (net, latency_ms) = timed(held, run)?;
    let contrast = ContrastDetector::default();
    let (floor, floor_latency_ms) = timed(held, |f| Ok(contrast.detect(&f.rgb, dims(f))))?;
    let line = |band: (f64, f64), by_zoom: bool| BandLine {
        band,
        network: judge_band(&net, held, band, by_zoom),
        floor: judge_band(&floor, held, band, by_zoom),
    };
    Ok(Judgement {
        sizes: SIZE_BANDS.iter().map(|&b| line(b, false)).collect(),
        zooms: ZOOM_BANDS.iter().map(|&b| line(b, true)).collect(),
        calibration: calibration_report(
            &top_boxes(&on_calibration, calibration),
            &top_boxes(&net, held),
        ),
        frames: (0, calibration.len(), held.len()),
        latency_ms,
        floor_latency_ms,
        seconds: 0.0,
        weights_hash: String::new(),
    })
}

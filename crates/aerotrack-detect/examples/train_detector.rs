//! A trial of the detector: `cargo run --release -p aerotrack-detect --example
//! train_detector -- [TRAIN_FRAMES] [STEPS] [WIDTH] [MINE_EVERY] [OUT_DIR] [ZOOM_MIN]` renders
//! training frames
//! (root seed 0), calibration frames (root seed 2) and held-out frames (root seed 1),
//! trains (mining hard negatives every MINE_EVERY steps, 0 for none), and prints AP50 and
//! false positives per frame by the vehicle's size (√ of its hull area at 1024 × 768, the
//! issue's bands), the top box's calibration (one Platt scaling and the zoom calibration
//! fitted on the calibration frames, their errors on the held-out ones by zoom band) and
//! how often the top box is a confuser; with
//! OUT_DIR it saves the calibrated detector there (`aerotrack_detect::checkpoint`). Every
//! set's zooms are drawn log-uniformly from ZOOM_MIN (default the design's 20×) to 400×.

use aerotrack_detect::boxes::Detection;
use aerotrack_detect::calibrate::calibration_report;
use aerotrack_detect::classical::ContrastDetector;
use aerotrack_detect::data::{DataSettings, FrameSample, generate};
use aerotrack_detect::metrics::{SIZE_BANDS, judge_band, top_boxes};
use aerotrack_detect::train::{TrainSettings, train};
use aerotrack_sim::World;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(Ok(600), |s| s.parse())?;
    let steps: usize = args.get(1).map_or(Ok(1000), |s| s.parse())?;
    let width: u32 = args.get(2).map_or(Ok(256), |s| s.parse())?;
    let mine_every: usize = args.get(3).map_or(Ok(0), |s| s.parse())?;
    let out = args.get(4).map(std::path::PathBuf::from);
    let design = DataSettings {
        zoom: [
            args.get(5)
                .map_or(Ok(DataSettings::default().zoom[0]), |s| s.parse())?,
            DataSettings::default().zoom[1],
        ],
        ..DataSettings::default()
    };
    let world = World::paper();
    let render = aerotrack_detect::data::frame_settings(&world, width, 2)?;
    let t0 = std::time::Instant::now();
    let train_frames = generate(
        &DataSettings {
            frames: n,
            ..design.clone()
        },
        &world,
        &render,
    )?;
    let held_out = |seed: u64| {
        let settings = DataSettings {
            frames: 300,
            seed,
            ..design.clone()
        };
        generate(&settings, &world, &render)
    };
    let (test, calibration) = (held_out(1)?, held_out(2)?);
    println!(
        "rendered {} + {} + {} frames in {:.1} s",
        train_frames.len(),
        calibration.len(),
        test.len(),
        t0.elapsed().as_secs_f64()
    );
    let t1 = std::time::Instant::now();
    let settings = TrainSettings {
        steps,
        mine_every,
        ..TrainSettings::default()
    };
    let mut avg = 0.0;
    let mut det = train(&train_frames, &settings, |step, loss| {
        avg = if step == 0 {
            loss
        } else {
            0.98 * avg + 0.02 * loss
        };
        if step % 100 == 99 {
            println!(
                "step {:5} loss {avg:.4} ({:.1} s)",
                step + 1,
                t1.elapsed().as_secs_f64()
            );
        }
    })?;
    println!("{} parameters", det.net.parameters());
    // every frame judged once by each detector
    let dims = |f: &FrameSample| (f.width as usize, f.height as usize);
    let run = |frames: &[FrameSample]| {
        frames
            .iter()
            .map(|f| det.detect(&f.rgb, dims(f), 0.05))
            .collect::<Result<Vec<_>, _>>()
    };
    let (net, on_calibration) = (run(&test)?, run(&calibration)?);
    let contrast = ContrastDetector::default();
    let floor: Vec<Vec<Detection>> = test
        .iter()
        .map(|f| contrast.detect(&f.rgb, dims(f)))
        .collect();
    show_some(&net, &test);
    let report = calibration_report(
        &top_boxes(&on_calibration, &calibration),
        &top_boxes(&net, &test),
    );
    print!("{report}");
    for band in SIZE_BANDS {
        for (name, d) in [("network", &net), ("contrast", &floor)] {
            let j = judge_band(d, &test, band, false);
            println!(
                "{name:8} size at 1024 x 768 {:>4.0}-{:<4.0} px: {:4} frames, AP50 {:.3}, FP/frame at 0.5 {:.3}; at <= 0.05 FP/frame: threshold {:.3}, recall {:.3}",
                band.0,
                band.1.min(9999.0),
                j.frames,
                j.ap50,
                j.fp_per_frame,
                j.operating.map_or(f64::NAN, |o| o.threshold),
                j.operating.map_or(f64::NAN, |o| o.recall)
            );
        }
    }
    det.calibration = report.zoom;
    if let Some(dir) = out {
        aerotrack_detect::checkpoint::save(&det, &dir)?;
        println!("saved the calibrated detector to {}", dir.display());
    }
    Ok(())
}

/// The top box of the first twelve held-out frames with a vehicle at least half visible.
fn show_some(dets: &[Vec<Detection>], test: &[FrameSample]) {
    let with_vehicle = test
        .iter()
        .zip(dets)
        .filter(|(f, _)| f.truth.is_some() && f.visible_fraction >= 0.5);
    for (f, d) in with_vehicle.take(12) {
        let t = f
            .truth
            .unwrap_or(aerotrack_detect::boxes::BBox::centred(0.0, 0.0, 0.0, 0.0));
        let top = d.first().map(|x| {
            (
                x.score,
                x.bbox.centre(),
                x.bbox.x1 - x.bbox.x0,
                x.bbox.y1 - x.bbox.y0,
                x.bbox.iou(&t),
            )
        });
        println!(
            "truth {:?} {:.0}x{:.0}: top {top:.2?} of {}",
            t.centre(),
            t.x1 - t.x0,
            t.y1 - t.y0,
            d.len()
        );
    }
}

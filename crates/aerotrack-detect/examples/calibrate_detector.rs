//! Refits a saved detector's calibration: `cargo run --release -p aerotrack-detect --example
//! calibrate_detector -- DETECTOR_DIR [FRAMES] [WIDTH] [ZOOM_MIN]` renders FRAMES (default
//! 1,500) calibration frames of root seed 2 and as many held-out ones of root seed 1 at
//! WIDTH × 3/4 (default 512), their zooms log-uniform from ZOOM_MIN (default 1×, the
//! camera's widest, as the SRM's states) to 400×, runs the detector once on each, fits one
//! Platt scaling and the zoom calibration on the first set's top boxes, prints both judged
//! on the second by zoom band, and saves the detector with the zoom calibration back into
//! DETECTOR_DIR (a new generation; the weights are unchanged). The top boxes are kept in
//! `target/detector-top-boxes/` under the weights' hash and the arguments, so a refit of
//! the same detector on the same frames renders nothing.

use aerotrack_detect::calibrate::calibration_report;
use aerotrack_detect::data::{DataSettings, FrameSample, generate};
use aerotrack_detect::metrics::{TopBox, top_boxes};
use aerotrack_sim::World;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = std::path::PathBuf::from(
        args.first()
            .ok_or("usage: calibrate_detector DETECTOR_DIR [FRAMES] [WIDTH] [ZOOM_MIN]")?,
    );
    let frames: usize = args.get(1).map_or(Ok(1500), |s| s.parse())?;
    let width: u32 = args.get(2).map_or(Ok(512), |s| s.parse())?;
    let zoom_min: f64 = args.get(3).map_or(Ok(1.0), |s| s.parse())?;
    let mut det = aerotrack_detect::checkpoint::load(&dir)?;
    let world = World::paper();
    let render = aerotrack_detect::data::frame_settings(&world, width, 2)?;
    let t0 = std::time::Instant::now();
    let mut judged = Vec::new();
    let hash = aerotrack_detect::checkpoint::weights_hash(&det.net)?;
    for seed in [2, 1] {
        let cache = std::path::PathBuf::from(format!(
            "target/detector-top-boxes/{hash}-seed{seed}-{frames}-{width}-{zoom_min}.csv"
        ));
        if let Some(boxes) = read_cache(&cache) {
            println!(
                "root seed {seed}: {} top boxes from {}",
                boxes.len(),
                cache.display()
            );
            judged.push(boxes);
            continue;
        }
        let settings = DataSettings {
            frames,
            seed,
            zoom: [zoom_min, DataSettings::default().zoom[1]],
            ..DataSettings::default()
        };
        let set: Vec<FrameSample> = generate(&settings, &world, &render)?;
        let dets = set
            .iter()
            .map(|f| det.detect(&f.rgb, (f.width as usize, f.height as usize), 0.05))
            .collect::<Result<Vec<_>, _>>()?;
        let boxes = top_boxes(&dets, &set);
        write_cache(&cache, &boxes)?;
        judged.push(boxes);
        println!(
            "root seed {seed}: {} frames rendered and judged ({:.1} s)",
            set.len(),
            t0.elapsed().as_secs_f64()
        );
    }
    let report = calibration_report(&judged[0], &judged[1]);
    print!("{report}");
    det.calibration = report.zoom;
    aerotrack_detect::checkpoint::save(&det, &dir)?;
    println!(
        "saved the detector with its zoom calibration to {}",
        dir.display()
    );
    Ok(())
}

/// The cached top boxes (score, zoom, vehicle, confuser a line), if the file is there and
/// every line parses.
fn read_cache(path: &std::path::Path) -> Option<Vec<TopBox>> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines()
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let [score, zoom, vehicle, confuser] = f[..] else {
                return None;
            };
            Some(TopBox {
                score: score.parse().ok()?,
                zoom: zoom.parse().ok()?,
                vehicle: vehicle == "1",
                confuser: confuser == "1",
            })
        })
        .collect()
}

fn write_cache(path: &std::path::Path, boxes: &[TopBox]) -> std::io::Result<()> {
    let mut text = String::new();
    for b in boxes {
        // `{}` of an f64 prints the shortest form that reads back to the same bits
        text.push_str(&format!(
            "{},{},{},{}\n",
            b.score,
            b.zoom,
            u8::from(b.vehicle),
            u8::from(b.confuser)
        ));
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    aerotrack_files::write_atomic(path, text.as_bytes())
}

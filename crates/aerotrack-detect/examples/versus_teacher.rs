//! A first look at the detector against the teacher (issue 29, item 3), on the states of the
//! SRM's own data set: `cargo run --release -p aerotrack-detect --example versus_teacher --
//! DETECTOR_DIR [EVERY] [WIDTH] [CSV] [NOISE_SEED]` draws the default design's 24,000 states
//! (`aerotrack_recognition::generate_visiting`, root seed 0, as the reproduction's SRM),
//! renders every EVERY-th (default 10) at WIDTH × 3/4 (default 512) with its episode's scene
//! and judges it with the saved detector: `detector_p` (the top box's calibrated probability,
//! 0 without a box) beside the teacher's p̄. It prints Spearman's rank correlation, both
//! means by stratum and by zoom band, and how often the top box is the vehicle, and writes
//! every state to CSV (default `target/versus_teacher.csv`), its index in the data set
//! first. NOISE_SEED (default 0) renders the same states with another draw of the sensor
//! noise (`RenderSettings::noise_seed`), for the spread of `detector_p` the noise alone
//! makes. The CSV is written every 500 states and a rerun with the same detector and
//! arguments resumes from it (its first line records them; other ones are refused).

use std::collections::{BTreeMap, HashMap};
use std::error::Error;

use aerotrack_detect::train::Detector;
use aerotrack_recognition::{DataConfig, SampleKind, Visit, generate_visiting};
use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene};
use aerotrack_sim::{STABILITY_SCENARIOS, World};

/// One judged state.
struct Row {
    scenario: &'static str,
    kind: SampleKind,
    zoom: f64,
    range_m: f64,
    blur_px: f64,
    visible: f64,
    teacher: f64,
    detector: f64,
    top_is_vehicle: bool,
}

/// The renderers of the scenarios met so far, and the scene of the episode being visited
/// (the data set visits its episodes one after the other, so one scene at a time).
struct Cameras {
    width: u32,
    noise_seed: u64,
    renderers: HashMap<&'static str, (Renderer, RenderSettings)>,
    scene: Option<(u64, Scene)>,
}

impl Cameras {
    fn judge(
        &mut self,
        world: &World,
        det: &Detector,
        v: &Visit<'_>,
    ) -> Result<Row, Box<dyn Error>> {
        if !self.renderers.contains_key(v.scenario) {
            let cfg = world.config(v.scenario)?;
            let render = RenderSettings {
                width: self.width,
                height: self.width * 3 / 4,
                threads: 2,
                noise_seed: self.noise_seed,
                ..RenderSettings::for_config(cfg.get())
            };
            let sim = cfg.get();
            let r = Renderer::new(&sim.camera, &sim.target, &render)?;
            self.renderers.insert(v.scenario, (r, render));
        }
        let (renderer, render) = self.renderers.get_mut(v.scenario).ok_or("renderer")?;
        if self.scene.as_ref().is_none_or(|(seed, _)| *seed != v.seed) {
            self.scene = Some((v.seed, Scene::new(v.seed, render)?));
        }
        let scene = &self.scene.as_ref().ok_or("scene")?.1;
        let frame = renderer.render(scene, &FrameState::from_step(v.info, v.previous));
        let dims = (frame.width as usize, frame.height as usize);
        let top = det.probability(&frame.rgb, dims, v.info.camera.zoom, 0.05)?;
        let truth = aerotrack_detect::data::truth_box(&frame);
        let top_is_vehicle = match (top, truth) {
            (Some((d, _)), Some(t)) => t.iou(&d.bbox) >= 0.5,
            _ => false,
        };
        Ok(Row {
            scenario: v.scenario,
            kind: v.sample.kind,
            zoom: v.info.camera.zoom,
            range_m: v.info.view.range_m,
            blur_px: v.info.view.motion_blur_px,
            visible: v.info.view.visible_fraction,
            teacher: v.sample.label,
            detector: top.map_or(0.0, |(_, p)| p),
            top_is_vehicle,
        })
    }
}

/// Ranks from 1 with ties given their mean rank.
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        for &k in &idx[i..=j] {
            r[k] = (i + j) as f64 / 2.0 + 1.0;
        }
        i = j + 1;
    }
    r
}

/// Spearman's ρ: Pearson's correlation of the ranks.
fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

fn summary(label: &str, rows: &[&Row]) {
    if rows.is_empty() {
        println!("{label:>22}: no states");
        return;
    }
    let n = rows.len() as f64;
    let mean = |f: fn(&Row) -> f64| rows.iter().map(|r| f(r)).sum::<f64>() / n;
    println!(
        "{label:>22}: {:5} states, teacher p̄ {:.3}, detector p̄ {:.3}, top box the vehicle {:.3}",
        rows.len(),
        mean(|r| r.teacher),
        mean(|r| r.detector),
        mean(|r| f64::from(u8::from(r.top_is_vehicle)))
    );
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = args
        .first()
        .ok_or("usage: versus_teacher DETECTOR_DIR [EVERY] [WIDTH] [CSV] [NOISE_SEED]")?;
    let every: usize = args.get(1).map_or(Ok(10), |s| s.parse())?;
    let width: u32 = args.get(2).map_or(Ok(512), |s| s.parse())?;
    let csv = args
        .get(3)
        .map_or("target/versus_teacher.csv", String::as_str);
    let noise_seed: u64 = args.get(4).map_or(Ok(0), |s| s.parse())?;
    let det = aerotrack_detect::checkpoint::load(std::path::Path::new(dir))?;
    let world = World::paper();
    let mut cameras = Cameras {
        width,
        noise_seed,
        renderers: HashMap::new(),
        scene: None,
    };
    let stamp = format!(
        "# weights {} calibration {} width {width} noise_seed {noise_seed} every {every}",
        aerotrack_detect::checkpoint::weights_hash(&det.net)?,
        serde_json::to_string(&det.calibration)?
    );
    let mut lines = resume(csv, &stamp)?;
    let (before, mut index, mut failed) = (lines.len(), 0usize, None);
    let t0 = std::time::Instant::now();
    generate_visiting(&DataConfig::default(), &world, &mut |v| {
        index += 1;
        let i = index - 1;
        if i % every.max(1) != 0 || failed.is_some() || lines.contains_key(&i) {
            return;
        }
        match cameras.judge(&world, &det, v) {
            Ok(row) => {
                lines.insert(i, csv_line(i, &row));
                if (lines.len() - before) % 500 == 0
                    && let Err(e) = write_csv(csv, &stamp, &lines)
                {
                    failed = Some(e.to_string());
                }
            }
            Err(e) => failed = Some(e.to_string()),
        }
    })?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    println!(
        "{} states judged in {:.1} s ({before} from {csv})",
        lines.len() - before,
        t0.elapsed().as_secs_f64()
    );
    write_csv(csv, &stamp, &lines)?;
    let rows = lines
        .values()
        .map(|l| parse_row(l))
        .collect::<Option<Vec<Row>>>();
    report(&rows.ok_or("a row of the CSV does not parse")?);
    println!("wrote {csv}");
    Ok(())
}

const HEADER: &str =
    "index,scenario,kind,zoom,range_m,blur_px,visible_fraction,teacher_p,detector_p,top_is_vehicle";

/// The rows of an earlier run of the same detector and arguments (`stamp`), by index; none
/// when the file is missing.
fn resume(path: &str, stamp: &str) -> Result<BTreeMap<usize, String>, Box<dyn Error>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(BTreeMap::new());
    };
    let mut it = text.lines();
    if it.next() != Some(stamp) || it.next() != Some(HEADER) {
        return Err(
            format!("{path} holds another run's states (remove it to start afresh)").into(),
        );
    }
    let mut out = BTreeMap::new();
    for line in it {
        let i = line.split(',').next().and_then(|f| f.parse().ok());
        let i = i.ok_or_else(|| format!("{path}: a row without an index: {line}"))?;
        out.insert(i, line.to_string());
    }
    Ok(out)
}

fn csv_line(i: usize, r: &Row) -> String {
    format!(
        "{i},{},{},{:.3},{:.2},{:.3},{:.4},{:.6},{:.6},{}",
        r.scenario,
        r.kind.as_str(),
        r.zoom,
        r.range_m,
        r.blur_px,
        r.visible,
        r.teacher,
        r.detector,
        u8::from(r.top_is_vehicle)
    )
}

fn parse_row(line: &str) -> Option<Row> {
    let f: Vec<&str> = line.split(',').collect();
    let [
        _,
        scenario,
        kind,
        zoom,
        range,
        blur,
        visible,
        teacher,
        detector,
        top,
    ] = f[..]
    else {
        return None;
    };
    Some(Row {
        scenario: STABILITY_SCENARIOS.iter().find(|s| **s == scenario)?,
        kind: *SampleKind::ALL.iter().find(|k| k.as_str() == kind)?,
        zoom: zoom.parse().ok()?,
        range_m: range.parse().ok()?,
        blur_px: blur.parse().ok()?,
        visible: visible.parse().ok()?,
        teacher: teacher.parse().ok()?,
        detector: detector.parse().ok()?,
        top_is_vehicle: top == "1",
    })
}

fn write_csv(path: &str, stamp: &str, lines: &BTreeMap<usize, String>) -> std::io::Result<()> {
    let mut out = format!("{stamp}\n{HEADER}\n");
    for l in lines.values() {
        out.push_str(l);
        out.push('\n');
    }
    aerotrack_files::write_atomic(std::path::Path::new(path), out.as_bytes())
}

fn report(rows: &[Row]) {
    let t: Vec<f64> = rows.iter().map(|r| r.teacher).collect();
    let d: Vec<f64> = rows.iter().map(|r| r.detector).collect();
    println!(
        "Spearman's rho (teacher p̄, detector p̄): {:.3}",
        spearman(&t, &d)
    );
    summary("all", &rows.iter().collect::<Vec<_>>());
    for kind in SampleKind::ALL {
        let of: Vec<&Row> = rows.iter().filter(|r| r.kind == kind).collect();
        summary(kind.as_str(), &of);
    }
    for (lo, hi) in [
        (0.0, 25.0),
        (25.0, 45.0),
        (45.0, 55.0),
        (55.0, 100.0),
        (100.0, 200.0),
        (200.0, 350.0),
        (350.0, 401.0),
    ] {
        let of: Vec<&Row> = rows
            .iter()
            .filter(|r| r.kind == SampleKind::Tracking && r.zoom >= lo && r.zoom < hi)
            .collect();
        summary(&format!("tracking, zoom {lo:.0}-{hi:.0}"), &of);
    }
}

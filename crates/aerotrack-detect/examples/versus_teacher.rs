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
//! makes.

use std::collections::HashMap;
use std::error::Error;

use aerotrack_detect::train::Detector;
use aerotrack_recognition::{DataConfig, SampleKind, Visit, generate_visiting};
use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene};
use aerotrack_sim::World;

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
    let (mut rows, mut index, mut failed) = (Vec::new(), 0usize, None);
    let t0 = std::time::Instant::now();
    generate_visiting(&DataConfig::default(), &world, &mut |v| {
        index += 1;
        if (index - 1) % every.max(1) != 0 || failed.is_some() {
            return;
        }
        match cameras.judge(&world, &det, v) {
            Ok(row) => rows.push((index - 1, row)),
            Err(e) => failed = Some(e.to_string()),
        }
    })?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    println!(
        "{} states judged in {:.1} s",
        rows.len(),
        t0.elapsed().as_secs_f64()
    );
    write_csv(csv, &rows)?;
    let rows: Vec<Row> = rows.into_iter().map(|(_, r)| r).collect();
    report(&rows);
    println!("wrote {csv}");
    Ok(())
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

fn write_csv(path: &str, rows: &[(usize, Row)]) -> Result<(), Box<dyn Error>> {
    let mut out = String::from(
        "index,scenario,kind,zoom,range_m,blur_px,visible_fraction,teacher_p,detector_p,top_is_vehicle\n",
    );
    for (i, r) in rows {
        out.push_str(&format!(
            "{i},{},{},{:.3},{:.2},{:.3},{:.4},{:.6},{:.6},{}\n",
            r.scenario,
            r.kind.as_str(),
            r.zoom,
            r.range_m,
            r.blur_px,
            r.visible,
            r.teacher,
            r.detector,
            u8::from(r.top_is_vehicle)
        ));
    }
    aerotrack_files::write_atomic(std::path::Path::new(path), out.as_bytes())?;
    Ok(())
}

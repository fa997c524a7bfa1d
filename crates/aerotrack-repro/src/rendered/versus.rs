//! The detector against the teacher on the SRM's own states, and the SRM trained on the
//! detector's p̄ (the paper's §3.2 from pixels).
//!
//! The SRM's default data set (root seed 0, the reproduction's 24,000 states) is drawn
//! again (`aerotrack_recognition::generate_visiting`); every `every`-th state is rendered
//! in its episode's scene as the simulator left it (a tracking state with its step's slew
//! blur, a probe as if the camera had been there all along) and read by the detector, and
//! every `every · noise_every`-th also with another draw of the sensor noise (noise seed 1).
//! Each noise seed's states go to a CSV in the cache, stamped with the detector and the
//! settings and written every 500 states, so a killed run resumes.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::time::Instant;

use aerotrack_detect::train::Detector;
use aerotrack_recognition::train::{TrainConfig, Trainer, constant_baseline_mae, inputs, mae};
use aerotrack_recognition::{
    CheckpointMeta, DataConfig, Dataset, Normalization, SampleKind, Srm, Visit, generate_visiting,
};
use aerotrack_registry::error::{Result, ToolError, io, write_atomic};
use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene};
use aerotrack_sim::{STABILITY_SCENARIOS, World};

use super::{RenderedSettings, detect_error};

/// One state as the detector and the teacher see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateRow {
    /// Its index in the data set.
    pub index: usize,
    /// The scenario.
    pub scenario: &'static str,
    /// The stratum it was drawn from.
    pub kind: SampleKind,
    /// The camera's zoom.
    pub zoom: f64,
    /// Range to the vehicle, metres.
    pub range_m: f64,
    /// The frame's motion blur, pixels.
    pub blur_px: f64,
    /// The share of the vehicle in view and not hidden.
    pub visible: f64,
    /// The teacher's p̄ (the reproduction's SRM label).
    pub teacher: f64,
    /// `detector_p` (0 without a box).
    pub detector: f64,
    /// Whether the top box is the vehicle (IoU ≥ 0.5 with the truth box).
    pub top_is_vehicle: bool,
}

/// The states read, with the data set they come from.
#[derive(Debug)]
pub struct States {
    /// The data set (teacher labels).
    pub data: Dataset,
    /// Every `every`-th state, noise seed 0.
    pub rows: Vec<StateRow>,
    /// Every `every · noise_every`-th, noise seed 1: (index, `detector_p`).
    pub noise: Vec<(usize, f64)>,
    /// States rendered by this run (the rest came from the cache).
    pub rendered: usize,
    /// Wall time of the stage, seconds.
    pub seconds: f64,
}

/// CSV header of the states.
pub const HEADER: &str =
    "index,scenario,kind,zoom,range_m,blur_px,visible_fraction,teacher_p,detector_p,top_is_vehicle";

/// The renderers of the scenarios met so far and the scene of the episode being visited,
/// for one noise seed, with the states read so far (CSV lines by index).
struct Camera {
    width: u32,
    threads: usize,
    noise_seed: u64,
    renderers: HashMap<&'static str, (Renderer, RenderSettings)>,
    scene: Option<(u64, Scene)>,
    path: PathBuf,
    stamp: String,
    lines: BTreeMap<usize, String>,
    new: usize,
}

impl Camera {
    fn open(s: &RenderedSettings, det: &Detector, cache: &Path, noise_seed: u64) -> Result<Self> {
        let calibration = serde_json::to_string(&det.calibration)
            .map_err(|e| ToolError::Inconsistent(e.to_string()))?;
        let every = if noise_seed == 0 {
            s.every
        } else {
            s.every * s.noise_every
        };
        let stamp = format!(
            "# weights {} calibration {calibration} width {} noise_seed {noise_seed} every {every}",
            aerotrack_detect::checkpoint::weights_hash(&det.net).map_err(detect_error)?,
            s.width
        );
        let path = cache.join(format!("states-noise{noise_seed}.csv"));
        let lines = resume(&path, &stamp)?;
        Ok(Self {
            width: s.width,
            threads: s.threads,
            noise_seed,
            renderers: HashMap::new(),
            scene: None,
            path,
            stamp,
            lines,
            new: 0,
        })
    }

    /// Renders and reads the state `v` (index `i`), unless it is already read; writes the
    /// CSV every 500 new states.
    fn read(&mut self, world: &World, det: &Detector, i: usize, v: &Visit<'_>) -> Result<()> {
        if self.lines.contains_key(&i) {
            return Ok(());
        }
        if !self.renderers.contains_key(v.scenario) {
            let cfg = world.config(v.scenario)?;
            let render = RenderSettings {
                width: self.width,
                height: self.width * 3 / 4,
                threads: self.threads,
                noise_seed: self.noise_seed,
                ..RenderSettings::for_config(cfg.get())
            };
            let sim = cfg.get();
            let r = Renderer::new(&sim.camera, &sim.target, &render)
                .map_err(|e| ToolError::Inconsistent(format!("renderer: {e}")))?;
            self.renderers.insert(v.scenario, (r, render));
        }
        let Some((renderer, render)) = self.renderers.get_mut(v.scenario) else {
            return Err(ToolError::Inconsistent(
                "no renderer for the scenario".into(),
            ));
        };
        if self.scene.as_ref().is_none_or(|(seed, _)| *seed != v.seed) {
            let scene = Scene::new(v.seed, render)
                .map_err(|e| ToolError::Inconsistent(format!("scene: {e}")))?;
            self.scene = Some((v.seed, scene));
        }
        let Some((_, scene)) = self.scene.as_ref() else {
            return Err(ToolError::Inconsistent("no scene".into()));
        };
        let frame = renderer.render(scene, &FrameState::from_step(v.info, v.previous));
        let dims = (frame.width as usize, frame.height as usize);
        let top = det
            .probability(&frame.rgb, dims, v.info.camera.zoom, 0.05)
            .map_err(detect_error)?;
        let truth = aerotrack_detect::data::truth_box(&frame);
        let row = StateRow {
            index: i,
            scenario: v.scenario,
            kind: v.sample.kind,
            zoom: v.info.camera.zoom,
            range_m: v.info.view.range_m,
            blur_px: v.info.view.motion_blur_px,
            visible: v.info.view.visible_fraction,
            teacher: v.sample.label,
            detector: top.map_or(0.0, |(_, p)| p),
            top_is_vehicle: matches!((top, truth), (Some((d, _)), Some(t)) if t.iou(&d.bbox) >= 0.5),
        };
        self.lines.insert(i, csv_line(&row));
        self.new += 1;
        if self.new.is_multiple_of(500) {
            self.write()?;
        }
        Ok(())
    }

    fn write(&self) -> Result<()> {
        write_atomic(&self.path, self.csv().as_bytes())
    }

    /// The states as the CSV of the cache and of the page.
    fn csv(&self) -> String {
        let mut out = format!("{}\n{HEADER}\n", self.stamp);
        for l in self.lines.values() {
            out.push_str(l);
            out.push('\n');
        }
        out
    }

    fn rows(&self) -> Result<Vec<StateRow>> {
        self.lines
            .values()
            .map(|l| {
                parse_row(l).ok_or_else(|| {
                    ToolError::Inconsistent(format!(
                        "{}: a row does not parse: {l}",
                        self.path.display()
                    ))
                })
            })
            .collect()
    }
}

/// The rows of an earlier run of the same detector and settings (`stamp`), by index; none
/// when the file is missing or holds another run's states (it is then rewritten).
fn resume(path: &Path, stamp: &str) -> Result<BTreeMap<usize, String>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => return Err(io(path, e)),
    };
    let mut it = text.lines();
    if it.next() != Some(stamp) || it.next() != Some(HEADER) {
        return Ok(BTreeMap::new());
    }
    Ok(it
        .filter_map(|line| {
            let i = line.split(',').next()?.parse().ok()?;
            parse_row(line).map(|_| (i, line.to_string()))
        })
        .collect())
}

/// A state's CSV line.
pub fn csv_line(r: &StateRow) -> String {
    format!(
        "{},{},{},{:.3},{:.2},{:.3},{:.4},{:.6},{:.6},{}",
        r.index,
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

/// A state from its CSV line.
pub fn parse_row(line: &str) -> Option<StateRow> {
    let f: Vec<&str> = line.split(',').collect();
    let [
        index,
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
    Some(StateRow {
        index: index.parse().ok()?,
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

/// Reads the SRM's states with `det` (those the cache does not hold yet).
///
/// # Errors
/// Rendering, detection or writing failures.
pub fn states(s: &RenderedSettings, world: &World, cache: &Path, det: &Detector) -> Result<States> {
    let t0 = Instant::now();
    let mut cameras = [
        Camera::open(s, det, cache, 0)?,
        Camera::open(s, det, cache, 1)?,
    ];
    let before: usize = cameras.iter().map(|c| c.lines.len()).sum();
    let (mut index, mut failed) = (0usize, None);
    let every = [s.every.max(1), (s.every * s.noise_every).max(1)];
    let data = generate_visiting(&DataConfig::default(), world, &mut |v| {
        let i = index;
        index += 1;
        for (camera, k) in cameras.iter_mut().zip(every) {
            if failed.is_none() && i % k == 0 {
                failed = camera.read(world, det, i, v).err();
            }
        }
    })?;
    if let Some(e) = failed {
        return Err(e);
    }
    for c in &cameras {
        c.write()?;
    }
    let rows = cameras[0].rows()?;
    let noise = cameras[1]
        .rows()?
        .iter()
        .map(|r| (r.index, r.detector))
        .collect();
    let after: usize = cameras.iter().map(|c| c.lines.len()).sum();
    aerotrack_cli::cli::say(format_args!(
        "states: {} read ({} this run) in {:.0} s",
        after,
        after - before,
        t0.elapsed().as_secs_f64()
    ));
    Ok(States {
        data,
        rows,
        noise,
        rendered: after - before,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The SRM trained on `detector_p`, judged, and saved as a checkpoint (the reward of the
/// agents of [`super::agents`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SrmOnDetector {
    /// Training and validation states.
    pub sizes: (usize, usize),
    /// Whether it was trained on every state of the data set (else on those read: `--quick`).
    pub every_state: bool,
    /// Validation MAE against the detector's labels.
    pub val_mae: f64,
    /// The best constant's.
    pub constant_mae: f64,
    /// The SRM's MAE against the teacher's p̄ on the same states.
    pub teacher_mae: f64,
    /// The label-noise floor: mean |p − p'| over the validation states rendered with both
    /// noise seeds, and how many.
    pub noise_floor: (f64, usize),
    /// The SRM against the other noise seed's labels on those states.
    pub srm_vs_noise: f64,
    /// Its weights hash.
    pub weights_hash: String,
    /// Its checkpoint directory (`srm-detector` in the cache).
    pub dir: PathBuf,
}

/// The checkpoint directory of the SRM on `detector_p` in a cache.
pub const SRM_DIR: &str = "srm-detector";

/// Trains the SRM exactly as `aerotrack_recognition::pipeline` does (the same split,
/// normalisation, initialisation and training) on the detector's labels and saves it into
/// `cache`/[`SRM_DIR`] (the training is deterministic: a rerun writes the same bits). The
/// default run reads every state; `--quick` trains on the states it read (the plumbing);
/// `None` for any other run that did not read every state.
///
/// # Errors
/// The SRM's training or its checkpoint.
pub fn srm_on_detector(
    s: &RenderedSettings,
    world: &World,
    states: &States,
    cache: &Path,
) -> Result<Option<SrmOnDetector>> {
    let every_state = states.rows.len() == states.data.samples.len();
    if !every_state && s.kind != "quick" {
        return Ok(None);
    }
    // the states read, in data-set order, each labelled with its detector_p
    let mut data = Dataset {
        config: states.data.config.clone(),
        samples: Vec::with_capacity(states.rows.len()),
    };
    let mut index = Vec::with_capacity(states.rows.len());
    for row in &states.rows {
        let mut sample = states.data.samples[row.index];
        sample.label = row.detector;
        data.samples.push(sample);
        index.push(row.index);
    }
    let config = TrainConfig::default();
    let split = data.split(config.val_fraction)?;
    let (train, val) = (data.select(&split.train), data.select(&split.val));
    let norm = Normalization::fit(train.iter().map(|s| &s.input))?;
    let mut trainer = Trainer::new(Srm::init(norm, config.init_seed())?, config.clone())?;
    trainer.fit(&train, &val, |_| {})?;
    let pred = trainer.srm().predict(&inputs(&val))?;
    let teacher = &states.data.samples;
    let n = val.len().max(1) as f64;
    let teacher_mae = split
        .val
        .iter()
        .zip(&pred)
        .map(|(&i, &q)| (f64::from(q) - teacher[index[i]].label).abs())
        .sum::<f64>()
        / n;
    let other: HashMap<usize, f64> = states.noise.iter().copied().collect();
    let (mut floor, mut vs, mut count) = (0.0, 0.0, 0usize);
    for (&i, &q) in split.val.iter().zip(&pred) {
        if let Some(&p2) = other.get(&index[i]) {
            floor += (states.rows[i].detector - p2).abs();
            vs += (f64::from(q) - p2).abs();
            count += 1;
        }
    }
    let c = count.max(1) as f64;
    let meta = CheckpointMeta::new(
        trainer.srm(),
        &DataConfig::default(),
        &config,
        trainer.log(),
        world.hash(),
        &format!(
            "rendered {} (labels: detector_p)",
            crate::provenance::rendered_cache_hash()
        ),
    )?;
    let dir = cache.join(SRM_DIR);
    aerotrack_recognition::save(&dir, trainer.srm(), &meta)?;
    Ok(Some(SrmOnDetector {
        sizes: (train.len(), val.len()),
        every_state,
        val_mae: mae(&pred, &val),
        constant_mae: constant_baseline_mae(&train, &val),
        teacher_mae,
        noise_floor: (floor / c, count),
        srm_vs_noise: vs / c,
        weights_hash: meta.weights_hash,
        dir,
    }))
}

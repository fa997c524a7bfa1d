//! The paper's "> 9×" measured against our own renderer (issue 29, item 6), an analogue of
//! its ratio of training in Unreal Engine to training in its engine-free simulator, and
//! labelled so: Algorithm 1 (the `paper` recipe) for the same episodes and seeds, once with
//! the simulator's own sensor and once seeing through the rendered camera and the detector
//! ([`aerotrack_ppo::sight::Sight`]), each with the r_sum early stop on and off (the paper's
//! figure mixes the simulator with its training strategy).
//!
//! Each run's time is split as the trainer and the sensor see it: the simulator's steps,
//! the policy's actions, the updates, and the sight's rendering and detection. Every figure
//! is of this machine and thread count (the page says which); the runs are cached in the
//! run's cache so the page can be written again without timing them again.

use std::path::Path;
use std::sync::Arc;

use aerotrack_detect::sensor::{DetectorSensor, SensorSettings};
use aerotrack_detect::train::Detector;
use aerotrack_ppo::sight::{Sight, Timings};
use aerotrack_ppo::{RewardModel, TrainConfig, Trainer};
use aerotrack_registry::error::{Result, ToolError, write_atomic};
use aerotrack_registry::recipes::{PAPER, recipe};
use aerotrack_sim::{Observation, SimConfig, StepInfo, World};
use serde::{Deserialize, Serialize};

use super::RenderedSettings;

/// A sight's result: its error is one line.
type Sighted<T> = std::result::Result<T, String>;

/// Training episodes extrapolated to (the paper's and the reproduction's length).
pub const EXTRAPOLATED_EPISODES: u64 = 8000;

/// The rendered camera and the detector as a training run's sight: a sensor per
/// (environment, world), made when first needed.
struct DetectorSight {
    detector: Arc<Detector>,
    settings: SensorSettings,
    sensors: Vec<Vec<Option<DetectorSensor>>>,
    current: Vec<usize>,
}

impl DetectorSight {
    fn new(detector: Arc<Detector>, settings: SensorSettings) -> Self {
        Self {
            detector,
            settings,
            sensors: Vec::new(),
            current: Vec::new(),
        }
    }

    fn sensor(&mut self, slot: usize) -> Sighted<&mut DetectorSensor> {
        let world = *self
            .current
            .get(slot)
            .ok_or("a frame seen before its reset")?;
        self.sensors[slot][world]
            .as_mut()
            .ok_or_else(|| "a frame seen before its reset".to_string())
    }
}

impl Sight for DetectorSight {
    fn reset(
        &mut self,
        slot: usize,
        world: usize,
        config: &SimConfig,
        seed: u64,
        info: &StepInfo,
    ) -> Sighted<Observation> {
        if self.sensors.len() <= slot {
            self.sensors.resize_with(slot + 1, Vec::new);
            self.current.resize(slot + 1, 0);
        }
        let row = &mut self.sensors[slot];
        if row.len() <= world {
            row.resize_with(world + 1, || None);
        }
        if row[world].is_none() {
            let made = DetectorSensor::new(self.detector.clone(), config, self.settings.clone());
            row[world] = Some(made.map_err(|e| e.to_string())?);
        }
        self.current[slot] = world;
        let sensor = self.sensor(slot)?;
        sensor.reset(seed).map_err(|e| e.to_string())?;
        Ok(sensor.observe(info).map_err(|e| e.to_string())?.observation)
    }

    fn see(&mut self, slot: usize, info: &StepInfo) -> Sighted<Observation> {
        let sensor = self.sensor(slot)?;
        Ok(sensor.observe(info).map_err(|e| e.to_string())?.observation)
    }

    fn seconds(&self) -> Vec<(&'static str, f64)> {
        let (mut render, mut detect) = (0.0, 0.0);
        for s in self.sensors.iter().flatten().flatten() {
            let (r, d) = s.seconds();
            render += r;
            detect += d;
        }
        vec![("render", render), ("detect", detect)]
    }
}

/// One timed training run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Timed {
    /// `engine-free` or `rendered`.
    pub world: String,
    /// Whether the r_sum early stop was on.
    pub rsum_stop: bool,
    /// Episodes trained.
    pub episodes: u64,
    /// The trainer's split of the time (its `sight` is the rendered camera's).
    pub timings: Timings,
    /// The sight's own split: rendering and detection (empty engine-free).
    pub sight: Vec<(String, f64)>,
    /// Episodes the r_sum rule stopped.
    pub stopped: u64,
}

impl Timed {
    /// Environment steps a second.
    pub fn steps_per_second(&self) -> f64 {
        self.timings.env_steps as f64 / self.timings.total.max(1e-12)
    }

    /// Wall time per training episode, seconds.
    pub fn per_episode(&self) -> f64 {
        self.timings.total / self.episodes.max(1) as f64
    }

    /// The sight's part named `name`, seconds (0 when it has none).
    pub fn sight_part(&self, name: &str) -> f64 {
        self.sight
            .iter()
            .find(|(n, _)| n == name)
            .map_or(0.0, |(_, s)| *s)
    }
}

/// The four runs (engine-free and rendered, r_sum stop on and off) and the machine.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Speed {
    /// Training episodes of each run.
    pub episodes: u64,
    /// The runs.
    pub runs: Vec<Timed>,
    /// Logical cores the machine had.
    pub cores: usize,
    /// Rendering threads of the sensor.
    pub render_threads: usize,
}

impl Speed {
    /// The run of `world` with the stop `rsum_stop`.
    pub fn run(&self, world: &str, rsum_stop: bool) -> Option<&Timed> {
        self.runs
            .iter()
            .find(|r| r.world == world && r.rsum_stop == rsum_stop)
    }
}

/// One run of Algorithm 1: `episodes` of the `paper` recipe (seed 0) rewarded by the SRM of
/// `srm_dir`, through `detector` when given.
fn timed(
    world: &World,
    srm_dir: &Path,
    episodes: u64,
    rsum_stop: bool,
    detector: Option<(&Arc<Detector>, &SensorSettings)>,
) -> Result<Timed> {
    let paper = recipe(PAPER).ok_or_else(|| {
        ToolError::Inconsistent(format!("the recipe {PAPER} is not in the registry"))
    })?;
    let mut cfg = paper.config(&TrainConfig {
        seed: 0,
        episodes,
        checkpoint_every: episodes,
        ..TrainConfig::default()
    });
    if !rsum_stop {
        // the lowest value the config accepts: r_sum never gets there in 400 steps
        cfg.rsum_stop = -1e9;
    }
    let mut trainer = Trainer::new(cfg, RewardModel::srm(srm_dir)?, world)?;
    if let Some((d, s)) = detector {
        trainer = trainer.with_sight(Box::new(DetectorSight::new(d.clone(), s.clone())));
    }
    let mut stopped = 0;
    trainer.train(&mut |r| stopped += u64::from(r.rsum_stop), &mut |_| Ok(()))?;
    Ok(Timed {
        world: if detector.is_some() {
            "rendered"
        } else {
            "engine-free"
        }
        .into(),
        rsum_stop,
        episodes,
        timings: trainer.timings().clone(),
        sight: trainer
            .sight_seconds()
            .into_iter()
            .map(|(n, s)| (n.to_string(), s))
            .collect(),
        stopped,
    })
}

/// The speed measurement, timed here or read from `cache` unless `fresh` (the timings are
/// this machine's; a cached measurement is reused so the page is written the same again).
///
/// # Errors
/// Training or rendering failures; a cache file that cannot be read or written.
pub fn measure(
    s: &RenderedSettings,
    world: &World,
    srm_dir: &Path,
    detector: &Arc<Detector>,
    cache: &Path,
    fresh: bool,
) -> Result<Speed> {
    let path = cache.join("speed.json");
    if !fresh
        && let Ok(text) = std::fs::read_to_string(&path)
        && let Ok(speed) = serde_json::from_str::<Speed>(&text)
    {
        aerotrack_cli::cli::say(format_args!("speed: reused from {}", path.display()));
        return Ok(speed);
    }
    let sensor = SensorSettings {
        width: s.width,
        threads: s.threads,
        ..SensorSettings::default()
    };
    let mut runs = Vec::new();
    for rsum_stop in [true, false] {
        for rendered in [false, true] {
            let got = timed(
                world,
                srm_dir,
                s.speed_episodes,
                rsum_stop,
                rendered.then_some((detector, &sensor)),
            )?;
            aerotrack_cli::cli::say(format_args!(
                "speed: {}, r_sum stop {}: {} episodes, {} steps in {:.1} s",
                got.world,
                if rsum_stop { "on" } else { "off" },
                got.episodes,
                got.timings.env_steps,
                got.timings.total
            ));
            runs.push(got);
        }
    }
    let speed = Speed {
        episodes: s.speed_episodes,
        runs,
        cores: std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
        render_threads: s.threads,
    };
    let text =
        serde_json::to_string_pretty(&speed).map_err(|e| ToolError::Inconsistent(e.to_string()))?;
    write_atomic(&path, text.as_bytes())?;
    Ok(speed)
}

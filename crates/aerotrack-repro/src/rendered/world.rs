//! The agent in the rendered world (issue 29, item 5): the paper's stability,
//! image-quality and robustness protocols with every controller seeing through the
//! detector (each simulator frame rendered and read, [`aerotrack_detect::sensor::Seeing`]),
//! beside the same protocols, episodes and controllers in the engine-free simulator with
//! its own sensor.
//!
//! CLE and Ro are the simulator's truth in both worlds (the same vehicle, the same camera);
//! the image quality of the rendered world is the detector's `detector_p` of each frame
//! read (the paper's p̄ is its detector's), with the teacher's p̄ of the same frames beside
//! it. The frame after an episode's last action is not rendered, so the rendered world's
//! stability episodes end one frame earlier (their CLE and p̄ over frames 0 … steps − 1).
//! Each agent's claims are judged in both worlds as the reproduction judges them.
//!
//! Each (controller, scenario) is cached in the run's cache as JSON under a key of the
//! controller's identity, the protocol's sizes and the detector, so a killed run resumes
//! where it stopped at that granularity.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use aerotrack_detect::sensor::{DetectorSensor, Seeing, SensorSettings, Sink};
use aerotrack_detect::train::Detector;
use aerotrack_eval::metrics::{IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET};
use aerotrack_eval::{ControllerFactory, EpisodeRecord, EvalConfig, run_scenarios};
use aerotrack_registry as registry;
use aerotrack_registry::error::{Result, ToolError, io, write_atomic};
use aerotrack_sim::{ROBUSTNESS_SCENARIO, STABILITY_SCENARIOS};
use serde::{Deserialize, Serialize};

use super::RenderedSettings;
use super::agents::Rewards;
use crate::analysis::claims::{Analysis, Claim};
use crate::stages::{PpoOutcome, Runs};

/// `controller` (made for the world `config`) behind `detector`: its own rendered camera
/// for that world, every reading copied to `sink` when there is one.
///
/// # Errors
/// The sensor's, as one line.
pub fn behind_detector(
    controller: Box<dyn aerotrack_sim::Controller>,
    config: &aerotrack_sim::SimConfig,
    detector: &Arc<Detector>,
    settings: &SensorSettings,
    sink: Option<&Sink>,
) -> std::result::Result<Box<dyn aerotrack_sim::Controller>, String> {
    let mut sensor = DetectorSensor::new(detector.clone(), config, settings.clone())
        .map_err(|e| e.to_string())?;
    if let Some(s) = sink {
        sensor = sensor.with_sink(s.clone());
    }
    Ok(Box::new(Seeing::new(controller, sensor)))
}

/// `inner`'s controllers behind `detector` ([`behind_detector`]): each episode's
/// controller gets its own rendered camera for the episode's world.
pub fn seeing_factory(
    inner: Box<ControllerFactory<'static>>,
    detector: Arc<Detector>,
    settings: SensorSettings,
) -> Box<ControllerFactory<'static>> {
    Box::new(move |config: &aerotrack_sim::SimConfig| {
        behind_detector(inner(config)?, config, &detector, &settings, None)
    })
}

/// One controller's episodes of one scenario in the rendered world, as cached.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Seen {
    /// The episodes, the simulator's records (truth, the teacher's p̄).
    pub records: Vec<EpisodeRecord>,
    /// Per episode, `detector_p` of each frame read (frames 0 … steps − 1).
    pub detector_p: Vec<Vec<f64>>,
    /// Wall time when it ran, seconds (machine-dependent).
    pub seconds: f64,
}

/// One controller's figures in one world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// Mean CLE in degrees over the stability scenarios (each scenario's mean).
    pub cle_deg: f64,
    /// Total Ro (%).
    pub ro: f64,
    /// Robustness runs out of view when the signal returns.
    pub out_fov: usize,
    /// Mean p̄ over the stability episodes' last frames (`detector_p` in the rendered
    /// world, the teacher's engine-free).
    pub p_tail: f64,
    /// The first step the mean p̄ reaches the target.
    pub p_reach: Option<u32>,
    /// The teacher's p̄ over the same frames (the rendered world's only).
    pub teacher_tail: Option<f64>,
}

/// A controller judged in both worlds.
#[derive(Clone, Debug)]
pub struct Compared {
    /// Its name on the page.
    pub name: String,
    /// Engine-free, with the simulator's sensor.
    pub engine_free: Figures,
    /// Rendered, through the detector.
    pub rendered: Figures,
}

/// One agent's verdicts on the paper's claims in both worlds, as the reproduction judges
/// them (the agent as `ppo` beside `pid` and `ground-truth` of the same world), or why there
/// are none.
#[derive(Clone, Debug)]
pub struct Verdicts {
    /// The agent's name on the page.
    pub agent: String,
    /// Engine-free.
    pub engine_free: std::result::Result<Vec<Claim>, String>,
    /// Rendered, through the detector (image quality: `detector_p`).
    pub rendered: std::result::Result<Vec<Claim>, String>,
}

/// Both worlds' figures for every controller, with what the stage did.
#[derive(Clone, Debug)]
pub struct Worlds {
    /// The protocols' sizes (both worlds).
    pub config: EvalConfig,
    /// Per controller.
    pub controllers: Vec<Compared>,
    /// Per agent.
    pub verdicts: Vec<Verdicts>,
    /// (controller, scenario) units rendered by this run, and all of them.
    pub rendered_units: (usize, usize),
    /// Wall time of the stage, seconds.
    pub seconds: f64,
    /// Rendering and reading time of the units run here, seconds (machine-dependent).
    pub render_seconds: f64,
}

/// The protocols' sizes in both worlds: the reproduction's episodes (root seed, steps,
/// world) with the rendered run's counts.
pub fn config(s: &RenderedSettings, base: &EvalConfig) -> EvalConfig {
    EvalConfig {
        stability_episodes: s.world_episodes,
        robustness_runs: s.world_runs,
        steps: s.world_steps,
        ..base.clone()
    }
}

/// The controllers of item 5 (name on the page, identity for the cache, factory): one agent
/// of each of the reproduction's recipes, of the detector's reward and of the recovering
/// agent's recipe (the first training seed), PID, the ground-truth tracker (the verdicts'
/// third controller), `predictive` and `quantized-truth`.
fn controllers(
    rewards: &Rewards,
    paper: &PpoOutcome,
    recovery: &PpoOutcome,
) -> Result<Vec<(String, String, Box<ControllerFactory<'static>>)>> {
    let world = &rewards.plan.world;
    let mut out = Vec::new();
    let agents = [
        ("ours", rewards.teacher.1.first()),
        ("paper", Some(paper)),
        ("ours, detector SRM", rewards.detector.1.first()),
        (aerotrack_registry::recipes::RECOVERY, Some(recovery)),
    ];
    for (label, agent) in agents {
        let a = agent.ok_or_else(|| ToolError::Inconsistent(format!("no agent of {label}")))?;
        out.push((
            format!("{label} (seed {})", a.seed),
            format!("ppo {}", a.hash),
            registry::agent_factory(&a.selected, world, false, "ppo")?,
        ));
    }
    for name in ["pid", "ground-truth", "predictive", "quantized-truth"] {
        out.push((
            name.to_string(),
            name.to_string(),
            registry::controller_factory(name, world, false)?,
        ));
    }
    Ok(out)
}

/// The scenarios of both protocols with their episode counts.
fn units(config: &EvalConfig) -> Vec<(&'static str, u32)> {
    let mut u: Vec<(&'static str, u32)> = STABILITY_SCENARIOS
        .iter()
        .map(|s| (*s, config.stability_episodes))
        .collect();
    u.push((ROBUSTNESS_SCENARIO, config.robustness_runs));
    u
}

/// Runs one unit through the detector, or loads it from `path`.
fn seen_unit(
    config: &EvalConfig,
    scenario: &str,
    episodes: u32,
    factory: &ControllerFactory<'_>,
    detector: &Arc<Detector>,
    sensor: &SensorSettings,
    path: &Path,
) -> Result<(Seen, bool)> {
    if let Ok(text) = std::fs::read_to_string(path)
        && let Ok(seen) = serde_json::from_str::<Seen>(&text)
    {
        return Ok((seen, false));
    }
    let t0 = Instant::now();
    let sink = Sink::default();
    let seeing = |c: &aerotrack_sim::SimConfig| {
        behind_detector(factory(c)?, c, detector, sensor, Some(&sink))
    };
    let records = run_scenarios(config, &[scenario], episodes, &seeing, &|| {})?;
    let readings = sink
        .lock()
        .map_err(|_| ToolError::Inconsistent("the detector's readings were lost".into()))?
        .clone();
    let mut by_episode: std::collections::HashMap<u64, Vec<(u32, f64)>> =
        std::collections::HashMap::new();
    for r in readings {
        by_episode
            .entry(r.seed)
            .or_default()
            .push((r.step, r.detector_p));
    }
    let mut detector_p = Vec::with_capacity(records.len());
    for e in &records {
        let mut got = by_episode.remove(&e.seed).unwrap_or_default();
        got.sort_by_key(|&(step, _)| step);
        let want = config.steps as usize;
        if got.len() != want || got.iter().enumerate().any(|(k, &(s, _))| s as usize != k) {
            return Err(ToolError::Inconsistent(format!(
                "{scenario} episode {} (seed {}): the detector read {} frames, expected {want} \
                 (a sensor failed)",
                e.episode,
                e.seed,
                got.len()
            )));
        }
        detector_p.push(got.into_iter().map(|(_, p)| p).collect());
    }
    let seen = Seen {
        records,
        detector_p,
        seconds: t0.elapsed().as_secs_f64(),
    };
    let text = serde_json::to_string(&seen).map_err(|e| ToolError::Inconsistent(e.to_string()))?;
    write_atomic(path, text.as_bytes())?;
    Ok((seen, true))
}

/// The stability records with each frame's p̄ replaced by `detector_p` (the frames read).
fn with_detector_p(seen: &[&Seen]) -> Vec<EpisodeRecord> {
    seen.iter()
        .flat_map(|s| s.records.iter().zip(&s.detector_p))
        .map(|(e, ps)| {
            let mut e = e.clone();
            e.steps.truncate(ps.len());
            for (step, &p) in e.steps.iter_mut().zip(ps) {
                step.teacher_p = p;
            }
            e
        })
        .collect()
}

/// A controller's figures from its stability records (CLE and p̄ from the same records),
/// its robustness records, and the stability records whose p̄ is the teacher's when the
/// first ones' is not.
fn figures(
    config: &EvalConfig,
    stability: &[EpisodeRecord],
    robustness: &[EpisodeRecord],
    teacher: Option<&[EpisodeRecord]>,
) -> Result<Figures> {
    use aerotrack_eval::metrics::{image_quality, robustness as ro_of, summarize_all};
    let summaries = summarize_all(stability)?;
    let cles: Vec<f64> = summaries
        .iter()
        .filter_map(|s| s.cle_deg.as_ref().map(|c| c.mean))
        .collect();
    let iq = image_quality(stability, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET)?;
    let ro = ro_of(robustness, config.return_frame())?;
    let teacher_tail = match teacher {
        Some(t) => Some(image_quality(t, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET)?.tail_mean),
        None => None,
    };
    Ok(Figures {
        cle_deg: cles.iter().sum::<f64>() / cles.len().max(1) as f64,
        ro: ro.total.ro_pct.unwrap_or(f64::NAN),
        out_fov: ro.out_fov.runs,
        p_tail: iq.tail_mean,
        p_reach: iq.step_to_target,
        teacher_tail,
    })
}

/// What every unit of the rendered world shares.
struct Camera<'a> {
    config: &'a EvalConfig,
    detector: &'a Arc<Detector>,
    sensor: &'a SensorSettings,
    dir: &'a Path,
    weights: &'a str,
}

impl Camera<'_> {
    /// One controller's units (the stability scenarios, then the robustness one), each run
    /// through the detector or loaded from its cache file; with how many ran and their time.
    fn controller(
        &self,
        name: &str,
        identity: &str,
        factory: &ControllerFactory<'_>,
    ) -> Result<(Vec<Seen>, usize, f64)> {
        let (config, sensor, weights) = (self.config, self.sensor, self.weights);
        let (mut seen, mut ran, mut secs) = (Vec::new(), 0, 0.0);
        for (scenario, episodes) in units(config) {
            let key = {
                let mut h = aerotrack_files::Fnv64::new();
                h.write(
                    format!(
                        "{identity}\n{scenario} {episodes} {} {} {weights} {sensor:?}",
                        config.root_seed, config.steps
                    )
                    .as_bytes(),
                );
                h.hex()
            };
            let path = self.dir.join(format!("{scenario}-{key}.json"));
            let (unit, fresh) = seen_unit(
                config,
                scenario,
                episodes,
                factory,
                self.detector,
                sensor,
                &path,
            )?;
            if fresh {
                ran += 1;
                secs += unit.seconds;
                aerotrack_cli::cli::say(format_args!(
                    "rendered world: {name}, {scenario}: {episodes} episodes in {:.0} s",
                    unit.seconds
                ));
            }
            seen.push(unit);
        }
        Ok((seen, ran, secs))
    }
}

/// Runs (or loads) every controller in both worlds.
///
/// # Errors
/// A controller that cannot be built, an evaluation or a sensor failure, the cache.
pub fn worlds(
    s: &RenderedSettings,
    rewards: &Rewards,
    detector: &Arc<Detector>,
    cache: &Path,
) -> Result<Worlds> {
    let t0 = Instant::now();
    let plan = &rewards.plan;
    let config = config(s, &plan.sizes.eval);
    // the first seed of the recipes not in `rewards` (trained or reused as the study's)
    let agent = |name: &str| -> Result<PpoOutcome> {
        let recipe = aerotrack_registry::recipes::recipe(name).ok_or_else(|| {
            ToolError::Inconsistent(format!("the recipe {name} is not in the registry"))
        })?;
        Ok(crate::stages::stage_ppo(plan, &rewards.teacher.0, &recipe, plan.seed)?.0)
    };
    let paper = agent(aerotrack_registry::recipes::PAPER)?;
    let recovery = agent(aerotrack_registry::recipes::RECOVERY)?;
    let sensor = SensorSettings {
        width: s.width,
        ..SensorSettings::default()
    };
    let dir = cache.join("world");
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    let weights =
        aerotrack_detect::checkpoint::weights_hash(&detector.net).map_err(super::detect_error)?;
    let controllers = controllers(rewards, &paper, &recovery)?;
    let mut out = Vec::new();
    let (mut fresh, mut total, mut render_seconds) = (0, 0, 0.0);
    for (name, identity, factory) in &controllers {
        let here = Camera {
            config: &config,
            detector,
            sensor: &sensor,
            dir: &dir,
            weights: &weights,
        };
        let (seen, ran, secs) = here.controller(name, identity, factory.as_ref())?;
        total += seen.len();
        fresh += ran;
        render_seconds += secs;
        let (stab, robust) = seen.split_at(STABILITY_SCENARIOS.len());
        let stability: Vec<EpisodeRecord> = stab.iter().flat_map(|u| u.records.clone()).collect();
        let robustness: Vec<EpisodeRecord> =
            robust.iter().flat_map(|u| u.records.clone()).collect();
        // the rendered world's stability episodes end at the last frame read
        let p_records = with_detector_p(&stab.iter().collect::<Vec<_>>());
        let teacher: Vec<EpisodeRecord> = stability
            .iter()
            .map(|e| {
                let mut e = e.clone();
                e.steps.truncate(config.steps as usize);
                e
            })
            .collect();
        let rendered = figures(&config, &p_records, &robustness, Some(&teacher))?;
        out.push((name.clone(), rendered, (p_records, robustness)));
    }
    // the engine-free world: the same controllers, episodes and sizes, the simulator's sensor
    let mut controllers_out = Vec::new();
    let mut records = Vec::new();
    for ((name, rendered, seen), (_, _, factory)) in out.into_iter().zip(&controllers) {
        let stability =
            aerotrack_eval::run_stability(&config, factory.as_ref(), &aerotrack_eval::no_progress)?;
        let robustness = aerotrack_eval::run_robustness(
            &config,
            factory.as_ref(),
            &aerotrack_eval::no_progress,
        )?;
        let engine_free = figures(&config, &stability, &robustness, None)?;
        controllers_out.push(Compared {
            name,
            engine_free,
            rendered,
        });
        records.push([(stability, robustness), seen]);
    }
    let verdicts = verdicts(&config, &controllers_out, &records);
    Ok(Worlds {
        config,
        controllers: controllers_out,
        verdicts,
        rendered_units: (fresh, total),
        seconds: t0.elapsed().as_secs_f64(),
        render_seconds,
    })
}

/// Each agent's claims in each world: the agent as `ppo` beside `pid` and `ground-truth`
/// ([`Analysis::new`]); `records[c][w]` is controller `c`'s (stability, robustness) in world
/// `w` (0 engine-free, 1 rendered), the controllers in [`controllers`]' order (the four
/// agents, then `pid` and `ground-truth`).
fn verdicts(
    config: &EvalConfig,
    controllers: &[Compared],
    records: &[[(Vec<EpisodeRecord>, Vec<EpisodeRecord>); 2]],
) -> Vec<Verdicts> {
    let judge = |agent: usize, world: usize| -> std::result::Result<Vec<Claim>, String> {
        let (pid, gt) = (AGENTS, AGENTS + 1);
        let pick = |i: usize| &records[i][world];
        let runs = Runs {
            config: config.clone(),
            names: vec!["ppo".into(), "pid".into(), "ground-truth".into()],
            stability: [agent, pid, gt]
                .iter()
                .map(|&i| Arc::new(pick(i).0.clone()))
                .collect(),
            robustness: [agent, pid, gt]
                .iter()
                .map(|&i| Arc::new(pick(i).1.clone()))
                .collect(),
        };
        Analysis::new(&runs)
            .map(|a| a.claims)
            .map_err(|e| e.to_string())
    };
    (0..AGENTS.min(controllers.len()))
        .map(|a| Verdicts {
            agent: controllers[a].name.clone(),
            engine_free: judge(a, 0),
            rendered: judge(a, 1),
        })
        .collect()
}

/// The agents lead the controller list.
const AGENTS: usize = 4;

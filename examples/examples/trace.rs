//! `trace`: runs one episode and writes one JSON object per frame to stdout — the
//! simulator's ground truth, the observation, the reward — so others can check the model.
//! The reset frame's line also names the world (`"world": HASH`).
//!
//! `cargo run --release --example trace -- [--world FILE.toml] [--scenario normal] [--seed 0]
//! [--steps 400] [--controller ground-truth] [--sensor default|ideal]
//! [--recognizer teacher|srm:DIR] [--allow-other-world]`
//!
//! With `--sensor detector:DIR` the controller sees through the rendered world's detector
//! (frames at 512 × 384; the line's `detector`: `aerotrack_examples::detector_trace_line`);
//! the reward stays the one of the simulator's sensor: the simulator computes it.

use std::io::Write;
use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, failure, parse_args, stdout_failed};
use aerotrack_examples::{
    DETECTOR_SENSOR, detector_of, detector_trace_line, traced_episode, world_sensor,
};
use aerotrack_registry::{self as registry, RECOGNIZERS, SENSORS};
use aerotrack_sim::{Env, TraceRecord};
use clap::Parser;

#[derive(Parser)]
#[command(about = "One episode of the simulator as JSON lines (step 0 is the reset frame)")]
struct Args {
    /// The world, seed, length and controller of the episode.
    #[command(flatten)]
    episode: aerotrack_cli::options::EpisodeOptions,
    /// A scenario of the world: rectilinear, s-curve, random, normal, speed, direction,
    /// vibration, robustness, or one the world file adds.
    #[arg(long, default_value = "normal")]
    scenario: String,
    #[arg(long, default_value = "default", help = format!("Sensor: {SENSORS} (default: the simulator's detector model; ideal: the ground truth), or {DETECTOR_SENSOR} (the rendered world's detector)"))]
    sensor: String,
    #[arg(long, default_value = "teacher", help = format!("The reward's recognizer: {RECOGNIZERS}; with an SRM each line gains srm_p and the reward uses it, as in training"))]
    recognizer: String,
    /// Use a checkpoint trained in another world.
    #[arg(long)]
    allow_other_world: bool,
}

fn main() -> ExitCode {
    let a: Args = parse_args();
    let built =
        registry::world(a.episode.world.as_deref(), world_sensor(&a.sensor)).and_then(|world| {
            let config = world.config(&a.scenario)?;
            let factory =
                registry::controller_factory(&a.episode.controller, &world, a.allow_other_world)?;
            let reward = registry::recognizer(&a.recognizer, &world, a.allow_other_world)?;
            let detector = detector_of(&a.sensor, "--sensor")?;
            Ok((world, config, factory, reward, detector))
        });
    let (world, config, factory, reward, detector) = match built {
        Ok(b) => b,
        Err(e) => return exit_with(&e),
    };
    let controller = match factory(config.get()) {
        Ok(c) => c,
        Err(e) => return failure(e),
    };
    let srm = reward.recognizer();
    let mut env = match &srm {
        None => Env::new(&config),
        Some(r) => Env::with_recognizer(&config, r.clone()),
    };
    let run = (a.episode.seed, a.episode.steps);
    let (frames, readings) = match traced_episode(&mut env, controller, detector, config.get(), run)
    {
        Ok(r) => r,
        Err(e) => return failure(e),
    };
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (i, frame) in frames.iter().enumerate() {
        let mut record = TraceRecord::new(
            &frame.info,
            &frame.observation,
            frame.reward.unwrap_or(0.0),
            srm.is_some(),
        );
        if frame.step == 0 {
            record.world = Some(world.hash().to_string());
        }
        let line = match readings.get(i) {
            None => serde_json::to_value(&record),
            Some(r) => detector_trace_line(record, r, frame.observation.0),
        };
        if let Err(e) = line
            .and_then(|v| serde_json::to_writer(&mut out, &v))
            .map_err(std::io::Error::from)
            .and_then(|()| writeln!(out))
        {
            return stdout_failed(&e);
        }
    }
    match out.flush() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => stdout_failed(&e),
    }
}

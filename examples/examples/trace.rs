//! `trace`: runs one episode and writes one JSON object per frame to stdout — the
//! simulator's ground truth, the observation, the reward — so others can check the model.
//! The reset frame's line also names the world (`"world": HASH`).
//!
//! `cargo run --release --example trace -- [--world FILE.toml] [--scenario normal] [--seed 0]
//! [--steps 400] [--controller ground-truth] [--sensor default|ideal]
//! [--recognizer teacher|srm:DIR] [--allow-other-world]`

use std::io::Write;
use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, failure, parse_args, stdout_failed};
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
    #[arg(long, default_value = "default", help = format!("Sensor: {SENSORS} (default: the detector; ideal: the ground truth)"))]
    sensor: String,
    #[arg(long, default_value = "teacher", help = format!("The reward's recognizer: {RECOGNIZERS}; with an SRM each line gains srm_p and the reward uses it, as in training"))]
    recognizer: String,
    /// Use a checkpoint trained in another world.
    #[arg(long)]
    allow_other_world: bool,
}

fn main() -> ExitCode {
    let a: Args = parse_args();
    let built = registry::world(a.episode.world.as_deref(), &a.sensor).and_then(|world| {
        let config = world.config(&a.scenario)?;
        let factory =
            registry::controller_factory(&a.episode.controller, &world, a.allow_other_world)?;
        let reward = registry::recognizer(&a.recognizer, &world, a.allow_other_world)?;
        Ok((world, config, factory, reward))
    });
    let (world, config, factory, reward) = match built {
        Ok(b) => b,
        Err(e) => return exit_with(&e),
    };
    let mut controller = match factory(config.get()) {
        Ok(c) => c,
        Err(e) => return failure(e),
    };
    let srm = reward.recognizer();
    let mut env = match &srm {
        None => Env::new(&config),
        Some(r) => Env::with_recognizer(&config, r.clone()),
    };
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for frame in env.episode(controller.as_mut(), a.episode.seed, a.episode.steps) {
        let mut record = TraceRecord::new(
            &frame.info,
            &frame.observation,
            frame.reward.unwrap_or(0.0),
            srm.is_some(),
        );
        if frame.step == 0 {
            record.world = Some(world.hash().to_string());
        }
        if let Err(e) = serde_json::to_writer(&mut out, &record)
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

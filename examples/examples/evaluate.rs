//! `evaluate`: puts a controller through the paper's experiments (§4) — stability, image
//! quality, robustness — prints the tables and writes CSV, Markdown and SVG files (and the
//! world, `world.toml`) to `--out`, replacing the folder's previous files as a whole.
//!
//! `cargo run --release --example evaluate -- --controller pid [--compare ground-truth]
//! [--protocol all] [--world FILE.toml] [--sensor default|ideal|detector:DIR] [--episodes N]
//! [--out DIR] [--seed 0] [--threads N] [--allow-other-world]`
//!
//! With `--sensor detector:DIR` every controller sees through the rendered world's detector
//! (frames at 512 × 384); p̄ and CLE in the tables stay the simulator's truth.

use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, failure, parse_args, say, usage_error, writable_dir};
use aerotrack_cli::progress::Progress;
use aerotrack_eval::{ControllerFactory, EvalConfig, EvalError, Protocol, evaluate};
use aerotrack_examples::{DETECTOR_SENSOR, factories_seeing, world_sensor};
use aerotrack_registry::ToolError;
use aerotrack_registry::{self as registry, CONTROLLERS, SENSORS};
use clap::Parser;

#[derive(Parser)]
#[command(about = "The paper's stability, image-quality and robustness protocols")]
struct Args {
    #[arg(long, help = format!("Controller: {CONTROLLERS}"))]
    controller: String,
    #[arg(long, help = format!("A second controller to compare the first with (comparison tables, paired tests): {CONTROLLERS}"))]
    compare: Option<String>,
    #[arg(long, default_value = "all", value_parser = |s: &str| s.parse::<Protocol>(), help = format!("Protocol: {}", Protocol::NAMES))]
    protocol: Protocol,
    /// The world file (as configs/world.toml; default: the paper's world).
    #[arg(long, value_name = "FILE.toml")]
    world: Option<std::path::PathBuf>,
    #[arg(long, default_value = "default", help = format!("Sensor: {SENSORS}, or {DETECTOR_SENSOR} (the rendered world's detector)"))]
    sensor: String,
    /// Episodes per stability scenario and robustness runs (default: the paper's 30 and 50).
    #[arg(long)]
    episodes: Option<u32>,
    /// Output directory.
    #[arg(long, default_value = "target/aerotrack/eval")]
    out: std::path::PathBuf,
    /// Root seed of the episodes.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Use a checkpoint trained in another world.
    #[arg(long)]
    allow_other_world: bool,
}

fn main() -> ExitCode {
    let a: Args = parse_args();
    if let Err(e) = writable_dir(&a.out, "--out") {
        return exit_with(&e);
    }
    let names: Vec<String> = std::iter::once(a.controller).chain(a.compare).collect();
    let built = registry::world(a.world.as_deref(), world_sensor(&a.sensor)).and_then(|world| {
        let factories = factories_seeing(&names, &world, a.allow_other_world, &a.sensor)?;
        Ok((world, factories))
    });
    let (world, factories) = match built {
        Ok(b) => b,
        Err(e) => return exit_with(&e),
    };
    let mut config = EvalConfig {
        world,
        root_seed: a.seed,
        threads: a.threads,
        ..EvalConfig::paper()
    };
    if let Some(n) = a.episodes {
        (config.stability_episodes, config.robustness_runs) = (n, n);
    }
    let refs: Vec<&ControllerFactory> = factories.iter().map(|f| f.as_ref()).collect();
    let len = a.protocol.episodes(&config) * names.len() as u64;
    let bar = Progress::new(len, &names.join(" vs "), "episodes");
    let result = evaluate(&config, a.protocol, &refs, &a.out, &|| bar.inc(1));
    bar.finish();
    match result {
        Ok(e) => {
            say(&e.markdown);
            say(format_args!(
                "wrote {} files to {}",
                e.files.len(),
                a.out.display()
            ));
            ExitCode::SUCCESS
        }
        // the folder (locked, replaced as a whole): named by the option
        Err(EvalError::OutputDir { reason, .. }) => {
            usage_error(format!("--out {}: {reason}", a.out.display()))
        }
        Err(EvalError::Io { path, source }) if path == a.out => {
            failure(format!("--out {}: {source}", a.out.display()))
        }
        Err(e) => exit_with(&ToolError::Eval(e)),
    }
}

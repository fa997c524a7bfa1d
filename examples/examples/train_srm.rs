//! `train_srm`: generates the state recognition model's data from the simulator, trains it
//! (paper §3.2), and writes the checkpoint, the world, the CSVs and the figures to `--out`.
//! A directory that already holds this SRM (same settings, world and code) is reused;
//! one that holds another is refused unless `--fresh`.
//!
//! `cargo run --release --example train_srm -- [--samples 24000] [--epochs 30] [--seed 0]
//! [--world FILE.toml] [--out DIR] [--fresh]`

use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, parse_args, say, say_raw, writable_dir};
use aerotrack_files::Reuse;
use aerotrack_recognition::{EpochLog, PipelineConfig, pipeline};
use aerotrack_registry::{self as registry, CODE_HASH, ToolError};
use clap::Parser;

#[derive(Parser)]
#[command(
    about = "Generate SRM data from the simulator, train the SRM, write checkpoint + figures"
)]
struct Args {
    /// Samples to generate (paper §3.2: 24,000).
    #[arg(long, default_value_t = 24_000)]
    samples: usize,
    /// Training epochs (paper §3.2: 30).
    #[arg(long, default_value_t = 30)]
    epochs: usize,
    /// Root seed of the data, the initialisation and the shuffles.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The world file the data come from (as configs/world.toml; default: the paper's).
    #[arg(long, value_name = "FILE.toml")]
    world: Option<std::path::PathBuf>,
    /// Output directory: srm.safetensors, srm.json, world.toml, samples.csv, epochs.csv,
    /// validation.csv and the SVG figures.
    #[arg(long, default_value = "target/aerotrack/srm")]
    out: std::path::PathBuf,
    /// Train even when --out holds a matching SRM, and replace one of other settings.
    #[arg(long)]
    fresh: bool,
}

fn main() -> ExitCode {
    if let Some(code) = aerotrack_examples::single_threaded_candle() {
        return code;
    }
    let a: Args = parse_args();
    let world =
        match writable_dir(&a.out, "--out").and(registry::world(a.world.as_deref(), "default")) {
            Ok(w) => w,
            Err(e) => return exit_with(&e),
        };
    let config = PipelineConfig::new(a.samples, a.epochs, a.seed, &world, &a.out);
    let reuse = if a.fresh {
        Reuse::Fresh
    } else {
        Reuse::Matching
    };
    say(EpochLog::TABLE_HEADER);
    match pipeline::ensure(&config, CODE_HASH, reuse, |e| say(e)) {
        Ok(e) => {
            match e.trained {
                Some(report) => say_raw(report),
                None => say(format_args!(
                    "reused the SRM in {} (validation MAE {}; --fresh trains again)",
                    a.out.display(),
                    e.meta.val_mae.map_or("—".into(), |v| format!("{v:.5}"))
                )),
            }
            ExitCode::SUCCESS
        }
        // another SRM in --out: the wrong folder (exit 2, naming the option)
        Err(e) => exit_with(&ToolError::Srm(e).naming_folder("--out")),
    }
}

//! `train_srm`: generates the state recognition model's data from the simulator, trains it
//! (paper §3.2), and writes the checkpoint, the CSVs and the figures.
//!
//! `cargo run --release --example train_srm -- [--samples 24000] [--epochs 30] [--seed S]
//! [--out DIR]`

use std::process::ExitCode;

use aerotrack_examples::{parse_args, usage_error};
use aerotrack_recognition::{EpochLog, PipelineConfig, SrmError, pipeline};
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
    /// Output directory: srm.safetensors, srm.json, samples.csv, epochs.csv,
    /// validation.csv and the SVG figures.
    #[arg(long, default_value = "target/aerotrack/srm")]
    out: std::path::PathBuf,
}

fn main() -> ExitCode {
    if let Some(code) = aerotrack_examples::single_threaded_candle() {
        return code;
    }
    let args: Args = parse_args();
    let config = PipelineConfig::new(args.samples, args.epochs, args.seed, &args.out);
    if let Err(e) = config.validate() {
        return usage_error(e);
    }
    println!("{}", EpochLog::TABLE_HEADER);
    let row = |e: &EpochLog| println!("{e}");
    let report = match pipeline::run(&config, row) {
        Ok(r) => r,
        Err(e @ (SrmError::Invalid { .. } | SrmError::Io { .. })) => return usage_error(e),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    print!("{report}");
    ExitCode::SUCCESS
}

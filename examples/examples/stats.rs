//! `stats`: the aerotrack-stats tests from the command line.
//!
//! - `stats json` reads one JSON request per line on stdin and writes one JSON response per
//!   line (formats in `aerotrack_stats::json`); a bad line gets `{"error":"…"}` and the tool
//!   goes on. Blank lines are skipped.
//! - `stats sk-esd FILE.csv` ranks the treatments of a wide CSV file (a header row of names,
//!   one column of values per treatment) with Scott-Knott ESD and prints a rank table.
//!
//! A bad option exits with code 2; a file that cannot be read or ranked, with code 1.

use std::path::PathBuf;
use std::process::ExitCode;

use aerotrack_cli::cli::{failure, parse_args, say, say_raw, stdout_failed};
use aerotrack_stats::{SkOptions, SkPairs, SkVersion, json::serve, read_wide_csv, sk_esd};
use clap::{Parser, Subcommand};

/// Wilcoxon, Cliff's delta, Cohen's d and Scott-Knott ESD as in scipy and R.
#[derive(Parser)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve JSON requests, one per line on stdin, one response per line on stdout.
    Json,
    /// Rank the treatments (columns) of a wide CSV file with Scott-Knott ESD.
    SkEsd {
        /// CSV file: a header row of treatment names, then one column per treatment.
        file: PathBuf,
        /// p (means, Cohen's d), np (medians, Cliff's delta) or o (original chi-square).
        #[arg(long, default_value = "p")]
        version: SkVersion,
        /// Effect-size checks on the node's endpoints or on all its pairs.
        #[arg(long, default_value = "endpoints")]
        pairs: SkPairs,
        /// Significance level of version o.
        #[arg(long, default_value_t = 0.05)]
        alpha: f64,
        /// Also print the decision at every node.
        #[arg(long)]
        trace: bool,
    },
}

fn main() -> ExitCode {
    match parse_args::<Args>().command {
        Command::Json => match serve(std::io::stdin().lock(), std::io::stdout().lock()) {
            Ok(()) => ExitCode::SUCCESS,
            // a closed stdout just means nobody is listening any more (exit 0)
            Err(e) => stdout_failed(&e),
        },
        Command::SkEsd {
            file,
            version,
            pairs,
            alpha,
            trace,
        } => {
            let options = SkOptions {
                version,
                pairs,
                alpha,
            };
            let result = std::fs::read_to_string(&file)
                .map_err(|e| e.to_string())
                .and_then(|text| read_wide_csv(&text).map_err(|e| e.to_string()))
                .and_then(|columns| sk_esd(&columns, &options).map_err(|e| e.to_string()));
            match result {
                Ok(result) => {
                    say_raw(result.table());
                    if trace {
                        result.trace.iter().for_each(say);
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => failure(format!("{}: {e}", file.display())),
            }
        }
    }
}

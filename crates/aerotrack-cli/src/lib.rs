//! The command-line dialect of aerotrack's binaries (the examples and `cargo xtask`): argument
//! parsing with one-line errors and exit code 2 ([`cli::parse_args`]), the exits
//! ([`cli::exit_with`]), standard output that ends quietly on a closed pipe ([`cli::say`]),
//! the option groups several tools share ([`options`], flattened into each tool's clap
//! struct), and progress on stderr ([`progress::Progress`]). Only binaries and the
//! reproduction they run depend on it; the Python binding does not (it links
//! `aerotrack-registry` only), so neither clap nor indicatif is in its tree.
//!
//! # Example
//! ```
//! use aerotrack_cli::progress::Progress;
//!
//! let p = Progress::new(3, "training", "episodes");
//! p.inc(3);
//! p.finish();
//! let e = aerotrack_registry::ToolError::Usage("--seeds: expected at least 1".into());
//! assert_eq!(aerotrack_cli::cli::exit_with(&e), std::process::ExitCode::from(2));
//! ```

pub mod cli;
pub mod options;
pub mod progress;

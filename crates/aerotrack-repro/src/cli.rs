//! The command-line conventions every tool of aerotrack shares: a bad option or setting
//! is one line on stderr and exit code 2; any other failure is one line and exit code 1.

use std::process::ExitCode;

use crate::error::ReproError;

/// Parses the command line; on a bad option prints a one-line error and exits with code 2
/// (`--help` still prints the full help and exits 0). A forced SIMD level
/// (`AEROTRACK_SIMD`) that is not a level or that this CPU lacks is a usage error too.
pub fn parse_args<T: clap::Parser>() -> T {
    match T::try_parse() {
        Ok(args) => {
            if let Err(message) = aerotrack_kernels::cpu::check_forced() {
                eprintln!("error: {}", one_line(message));
                std::process::exit(2);
            }
            args
        }
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                e.exit();
            }
            // clap's message runs until the first blank line (a required argument's name is
            // on the second line); the usage hint after it is dropped.
            let text = e.to_string();
            let line: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            let line = if line.is_empty() {
                "invalid arguments".to_string()
            } else {
                line.join(" ")
            };
            eprintln!("{line}");
            std::process::exit(2);
        }
    }
}

fn one_line(message: impl std::fmt::Display) -> String {
    message.to_string().replace('\n', " ")
}

/// Prints `error: {message}` on one line and returns exit code 2 (a usage or config error).
pub fn usage_error(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {}", one_line(message));
    ExitCode::from(2)
}

/// Prints `error: {message}` on one line and returns exit code 1 (the work failed).
pub fn failure(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {}", one_line(message));
    ExitCode::FAILURE
}

/// The exit for `e`: [`usage_error`] when it is a usage or config error
/// ([`ReproError::is_usage`]), else [`failure`].
pub fn exit_with(e: &ReproError) -> ExitCode {
    if e.is_usage() {
        usage_error(e)
    } else {
        failure(e)
    }
}

//! The examples package: thin command-line front ends to the aerotrack crates, and the
//! little they share (argument parsing with one-line errors, controller names).
//!
//! Run them from the workspace root as `cargo run --release --example NAME -- ...`.

use std::process::ExitCode;

// The examples' allocator. The networks' ops allocate outputs and saved activations of
// 0.1–2 MB per call; glibc serves blocks above its mmap threshold with a fresh mapping each
// time, so every call pays page faults, where mimalloc keeps and reuses them
// (docs/PERFORMANCE.md). A choice of the binaries, not of the libraries they call.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The variables that size candle's elementwise pool and its matrix-product threads.
pub const CANDLE_THREAD_VARS: [&str; 2] = ["CANDLE_NUM_THREADS", "RAYON_NUM_THREADS"];

/// Call first in `main`. candle runs elementwise ops on large tensors on a pool of
/// `CANDLE_NUM_THREADS` threads and its matrix products on `RAYON_NUM_THREADS` threads
/// (both default to the cores); at our network sizes both cost more than they gain
/// (docs/PERFORMANCE.md), and candle reads them only from the environment. When either is
/// unset, this replaces the process with the same program and arguments and the unset ones
/// at 1 (the same process id, so a signal to it reaches the run; `cargo run` and `cargo
/// xtask` set both already, from `.cargo/config.toml`). An explicit value is respected.
/// Returns `None` to go on: nothing to do, or the program cannot be re-run (then it runs
/// as it is); on systems without `exec` it runs the child and returns its exit code.
pub fn single_threaded_candle() -> Option<ExitCode> {
    let unset: Vec<&str> = CANDLE_THREAD_VARS
        .iter()
        .copied()
        .filter(|v| std::env::var_os(v).is_none())
        .collect();
    if unset.is_empty() {
        return None;
    }
    let exe = std::env::current_exe().ok()?;
    let mut cmd = std::process::Command::new(exe);
    cmd.args(std::env::args_os().skip(1));
    for v in unset {
        cmd.env(v, "1");
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // `exec` returns only when it failed; then go on in this process
        let _failed = cmd.exec();
        None
    }
    #[cfg(not(unix))]
    {
        let status = cmd.status().ok()?;
        Some(ExitCode::from(
            u8::try_from(status.code().unwrap_or(1)).unwrap_or(1),
        ))
    }
}

use aerotrack_pid::{PidController, PidGains};
use std::sync::Arc;

use aerotrack_sim::{
    Controller, GroundTruthController, HoldController, Recognizer, Scenario, SensorMode, SimConfig,
    ValidConfig,
};

/// Parses the command line; on a bad option prints a one-line error and exits with code 2
/// (`--help` still prints the full help and exits 0).
pub fn parse_args<T: clap::Parser>() -> T {
    match T::try_parse() {
        Ok(args) => args,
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

/// Prints `error: {message}` on one line and returns exit code 2.
pub fn usage_error(message: impl std::fmt::Display) -> ExitCode {
    let text = message.to_string().replace('\n', " ");
    eprintln!("error: {text}");
    ExitCode::from(2)
}

/// The controllers every example knows by name.
pub const CONTROLLERS: &str = "pid, pid-literal, ground-truth, hold, ppo:DIR";

/// A controller by name for a world.
pub fn controller_by_name(name: &str, config: &SimConfig) -> Result<Box<dyn Controller>, String> {
    match name {
        "pid" => Ok(Box::new(PidController::new(PidGains::paper(), config))),
        "pid-literal" => Ok(Box::new(PidController::new(PidGains::literal(), config))),
        "hold" => Ok(Box::new(HoldController)),
        "ground-truth" => Ok(Box::new(GroundTruthController::new(config))),
        // a trained agent: the checkpoint directory written by `train_ppo`
        other if other.starts_with("ppo:") => {
            let dir = std::path::Path::new(&other["ppo:".len()..]);
            aerotrack_ppo::PpoController::load(dir)
                .map(|c| Box::new(c) as Box<dyn Controller>)
                .map_err(|e| format!("controller '{other}': {e}"))
        }
        other => Err(format!(
            "unknown controller '{other}'; expected one of {CONTROLLERS}"
        )),
    }
}

/// A controller factory by name, for runs that build one controller per episode: a `ppo:DIR`
/// checkpoint is loaded (and checked) once and cloned per call; the others are checked now
/// and built per call.
pub type Factory = Box<dyn Fn(&SimConfig) -> Result<Box<dyn Controller>, String> + Sync>;

/// See [`Factory`].
pub fn controller_factory(name: &str) -> Result<Factory, String> {
    if let Some(dir) = name.strip_prefix("ppo:") {
        let agent = aerotrack_ppo::PpoController::load(std::path::Path::new(dir))
            .map_err(|e| format!("controller '{name}': {e}"))?;
        return Ok(Box::new(move |_| {
            Ok(Box::new(agent.clone()) as Box<dyn Controller>)
        }));
    }
    controller_by_name(name, &SimConfig::default())?;
    let name = name.to_string();
    Ok(Box::new(move |c| controller_by_name(&name, c)))
}

/// A progress bar on stderr for `len` units of work (hidden when stderr is not a terminal).
pub fn progress_bar(len: u64, message: &str, unit: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    let template =
        format!("{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}})");
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar.set_message(message.to_string());
    bar
}

/// The world of a run: the defaults or a TOML file, the sensor (`default` or `ideal`) and a
/// built-in scenario on top; errors name what was wrong.
pub fn world(
    config: Option<&std::path::Path>,
    sensor: &str,
    scenario: &str,
) -> Result<ValidConfig, String> {
    let mut base = match config {
        None => SimConfig::default(),
        Some(path) => SimConfig::load(path)
            .map_err(|e| e.to_string())?
            .get()
            .clone(),
    };
    base.sensor.mode = match sensor {
        "default" => SensorMode::Detector,
        "ideal" => SensorMode::Ideal,
        other => {
            return Err(format!(
                "unknown sensor '{other}'; expected default or ideal"
            ));
        }
    };
    Scenario::builtin(scenario)
        .and_then(|s| s.apply(&base))
        .map_err(|e| e.to_string())
}

/// The reward's recognizer by name: `teacher` (`None`: the simulator's own) or `srm:DIR`, a
/// checkpoint written by `train_srm`.
pub fn recognizer_by_name(name: &str) -> Result<Option<Arc<dyn Recognizer>>, String> {
    match name {
        "teacher" => Ok(None),
        other => match other.strip_prefix("srm:") {
            Some(dir) => aerotrack_recognition::load_frozen(std::path::Path::new(dir))
                .map(|(srm, _)| Some(Arc::new(srm) as Arc<dyn Recognizer>))
                .map_err(|e| e.to_string()),
            None => Err(format!(
                "unknown recognizer '{other}'; expected teacher or srm:DIR"
            )),
        },
    }
}

//! The examples package: thin command-line front ends to the aerotrack crates (what they
//! share is `aerotrack-repro`), and the process set-up of these binaries: the global
//! allocator and candle's thread variables, which are choices of a program, not of the
//! libraries it calls.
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

//! The process set-up that the networks' sizes need, all in one place
//! (docs/PERFORMANCE.md has the measurements behind each item).
//!
//! - **Allocator.** The fused ops allocate outputs and saved activations of 0.1–2 MB per
//!   call. glibc serves blocks above its mmap threshold with a fresh mapping each time, so
//!   every call pays page faults; mimalloc keeps and reuses them. With the default
//!   `mimalloc` feature this crate installs mimalloc as the global allocator of every
//!   program that links it (examples, `cargo xtask`, tests, benches). Build with
//!   `--no-default-features` to keep the system allocator.
//! - **candle's elementwise pool.** candle runs elementwise ops on tensors of 64 Ki
//!   elements or more on a spinning pool of `CANDLE_NUM_THREADS` threads (default: the
//!   physical cores). At our sizes that costs more than it gains (17 % of a GRU train step
//!   went to the pool's barrier), and the two threads of an update (actor and critic)
//!   would queue on it. `.cargo/config.toml` sets `CANDLE_NUM_THREADS=1` for everything
//!   cargo runs; a binary started directly calls [`single_threaded_candle`] first.
//! - **Matrix products.** The ops call `gemm` on the calling thread
//!   ([`crate::ops::sgemm`]), never candle's rayon pool, so `RAYON_NUM_THREADS` does not
//!   matter to the networks.
//! - **Parallelism we do want.** An update steps the actor and the critic on two threads
//!   ([`crate::TrainConfig::threads`]); evaluation and `VecEnv` keep their own threads.
//!   None of it changes a result bit.

use std::process::ExitCode;

#[cfg(feature = "mimalloc")]
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The variable that sizes candle's elementwise pool.
pub const CANDLE_THREADS_VAR: &str = "CANDLE_NUM_THREADS";

/// Whether candle's elementwise pool is off (`CANDLE_NUM_THREADS=1`) in this process.
pub fn candle_is_single_threaded() -> bool {
    std::env::var(CANDLE_THREADS_VAR).is_ok_and(|v| v.trim() == "1")
}

/// Call first in `main`: when `CANDLE_NUM_THREADS` is unset, runs this program again with
/// it set to 1 and returns the child's exit code (the caller returns it); otherwise, or if
/// the program cannot be re-run, returns `None` and the caller goes on. A child process is
/// the sound way: changing the environment of a running process is not, once any thread
/// may read it. An explicit value, 1 or not, is respected.
pub fn single_threaded_candle() -> Option<ExitCode> {
    if std::env::var_os(CANDLE_THREADS_VAR).is_some() {
        return None;
    }
    let exe = std::env::current_exe().ok()?;
    let status = std::process::Command::new(exe)
        .args(std::env::args_os().skip(1))
        .env(CANDLE_THREADS_VAR, "1")
        .status()
        .ok()?;
    Some(ExitCode::from(
        u8::try_from(status.code().unwrap_or(1)).unwrap_or(1),
    ))
}

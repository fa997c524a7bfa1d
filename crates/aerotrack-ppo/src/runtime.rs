//! The process set-up that the networks' sizes need, all in one place
//! (docs/PERFORMANCE.md has the measurements behind each item).
//!
//! - **Allocator.** The fused ops allocate outputs and saved activations of 0.1–2 MB per
//!   call. glibc serves blocks above its mmap threshold with a fresh mapping each time, so
//!   every call pays page faults; mimalloc keeps and reuses them. With the default
//!   `mimalloc` feature this crate installs mimalloc as the global allocator of every
//!   program that links it (examples, `cargo xtask`, tests, benches). Build with
//!   `--no-default-features` to keep the system allocator.
//! - **candle's thread pools.** candle runs elementwise ops on tensors of 64 Ki elements
//!   or more on a spinning pool of `CANDLE_NUM_THREADS` threads, and its own matrix
//!   products on `RAYON_NUM_THREADS` threads (both default to the physical cores). At our
//!   sizes both cost more than they gain: 17 % of a GRU train step went to the
//!   elementwise pool's barrier, the two threads of an update (actor and critic) would
//!   queue on it, and the SRM's training (plain candle layers) is 2× slower on two matmul
//!   threads. `.cargo/config.toml` sets both variables to 1 for everything cargo runs; a
//!   binary started directly calls [`single_threaded_candle`] first. Our own parallel
//!   work never reads them: evaluation sizes its own pool, `VecEnv` and the update keep
//!   their own threads.
//! - **Matrix products of the networks.** The ops call `gemm` on the calling thread
//!   ([`crate::ops::sgemm`]), never a pool.
//! - **Parallelism we do want.** An update steps the actor and the critic on two threads
//!   ([`crate::TrainConfig::threads`]); evaluation and `VecEnv` keep their own threads.
//!   None of it changes a result bit.

use std::process::ExitCode;

#[cfg(feature = "mimalloc")]
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The variables that size candle's elementwise pool and its matrix-product threads.
pub const CANDLE_THREAD_VARS: [&str; 2] = ["CANDLE_NUM_THREADS", "RAYON_NUM_THREADS"];

/// Call first in `main`: when either variable of [`CANDLE_THREAD_VARS`] is unset, runs
/// this program again with the unset ones at 1 and returns the child's exit code (the
/// caller returns it); otherwise, or if the program cannot be re-run, returns `None` and
/// the caller goes on. A child process is the sound way: changing the environment of a
/// running process is not, once any thread may read it. An explicit value, 1 or not, is
/// respected.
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
    let status = cmd.status().ok()?;
    Some(ExitCode::from(
        u8::try_from(status.code().unwrap_or(1)).unwrap_or(1),
    ))
}

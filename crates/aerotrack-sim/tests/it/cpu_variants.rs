//! Same seed → the same bits on every x86-64 CPU: glibc's libm picks FMA/AVX2 or plain SSE2
//! code for exp, ln, sin, atan2, … at run time, and those differ in the last bit. The
//! simulator's math goes through the `libm` crate instead (docs/ARCHITECTURE.md). This test
//! runs short episodes in a child process twice, once as this CPU is and once with glibc
//! told the CPU has no AVX/FMA (`GLIBC_TUNABLES`), and compares a hash of every frame.

use std::process::Command;

use aerotrack_sim::{
    Controller, Env, GroundTruthController, QuantizedTruthController, STABILITY_SCENARIOS,
};

use crate::scenario;

/// The child's name, as `--exact` wants it (the binary's module path).
const CHILD: &str = "cpu_variants::episode_hash_child";
/// What glibc's run-time dispatch sees in the second run: a CPU without AVX, AVX2, FMA,
/// FMA4 or AVX-512, so its SSE2 variants run.
const NO_FMA: &str = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX,-FMA4,-AVX512F";
/// What stands before the hash in the child's output (the harness may print its "test …"
/// line before it on the same line).
const PREFIX: &str = "episode-hash:";

/// Steps of each episode.
const STEPS: u32 = 6000;

/// FNV-1a over bytes.
fn fnv(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= u64::from(b);
        *h = h.wrapping_mul(0x0100_0000_01b3);
    }
}

/// A hash of every frame (observation, reward, action and the whole `StepInfo`) of one
/// episode per stability scenario and the robustness one, for two reference controllers.
fn episodes_hash() -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    let names = STABILITY_SCENARIOS.iter().copied().chain(["robustness"]);
    for (k, name) in names.enumerate() {
        let cfg = scenario(name);
        let mut env = Env::new(&cfg);
        let mut gt = GroundTruthController::new(cfg.get());
        let mut quant = QuantizedTruthController::new(cfg.get());
        let controllers: [&mut dyn Controller; 2] = [&mut gt, &mut quant];
        for (j, c) in controllers.into_iter().enumerate() {
            for frame in env.episode(c, 1000 + 10 * k as u64 + j as u64, STEPS) {
                for x in frame.observation.0 {
                    fnv(&mut h, &x.to_bits().to_le_bytes());
                }
                fnv(
                    &mut h,
                    &frame.reward.unwrap_or(f64::NAN).to_bits().to_le_bytes(),
                );
                // Debug writes each f64 in its shortest round-trip form: one string per bit
                // pattern, and every field of the info without listing them here.
                fnv(
                    &mut h,
                    format!("{:?} {:?}", frame.action, frame.info).as_bytes(),
                );
            }
        }
    }
    h
}

/// The child: prints the hash. Run only by `same_bits_without_fma` (ignored otherwise).
#[test]
#[ignore = "child process of same_bits_without_fma"]
fn episode_hash_child() {
    println!("{PREFIX}{:016x}", episodes_hash());
}

/// Runs the child with `tunables` (or none) and returns the hash it printed.
fn child_hash(tunables: Option<&str>) -> String {
    let exe = std::env::current_exe().expect("the test binary's path");
    let mut cmd = Command::new(exe);
    cmd.args([
        "--exact",
        CHILD,
        "--ignored",
        "--nocapture",
        "--test-threads=1",
    ]);
    match tunables {
        Some(t) => cmd.env("GLIBC_TUNABLES", t),
        None => cmd.env_remove("GLIBC_TUNABLES"),
    };
    let out = cmd.output().expect("the test binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child failed ({:?}): {stdout}{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
        .lines()
        .find_map(|l| l.split_once(PREFIX).map(|(_, hash)| hash.trim()))
        .unwrap_or_else(|| panic!("no {PREFIX} line in the child's output: {stdout}"))
        .to_string()
}

#[test]
fn same_bits_without_fma() {
    if !(cfg!(target_os = "linux") && cfg!(target_arch = "x86_64") && cfg!(target_env = "gnu")) {
        println!("skipped: GLIBC_TUNABLES only switches glibc's x86-64 variants");
        return;
    }
    let native = child_hash(None);
    let sse2 = child_hash(Some(NO_FMA));
    assert_eq!(
        native, sse2,
        "episodes differ between this CPU's glibc variants and its SSE2 ones"
    );
    // The child is deterministic within one process as well.
    assert_eq!(native, format!("{:016x}", episodes_hash()));
}

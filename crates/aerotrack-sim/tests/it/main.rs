//! Integration tests of the simulator: calibration targets C1–C5 (docs/MODEL.md §1),
//! determinism, `VecEnv` equivalence, config validation and the step's contract.

mod calibration;
mod configs;
mod contract;
mod cpu_variants;
mod determinism;
mod validation;

use aerotrack_sim::{Controller, Env, Scenario, SimConfig, StepInfo, ValidConfig};

/// The validated config of a built-in scenario on the default world.
pub fn scenario(name: &str) -> ValidConfig {
    Scenario::builtin(name)
        .and_then(|s| s.apply(&SimConfig::default()))
        .expect("built-in scenarios are valid")
}

/// Runs one episode of `steps` steps and returns the reset frame's info and every step's.
pub fn run(env: &mut Env, c: &mut dyn Controller, seed: u64, steps: u32) -> Vec<StepInfo> {
    env.episode(c, seed, steps).map(|f| f.info).collect()
}

//! What the agent sees while it trains, when that is not the simulator's own sensor, and
//! where a training run's time goes.
//!
//! A [`Sight`] is told of each training episode's start and of each frame's truth and gives
//! the observation the policy acts on: a rendered camera and a detector behind it, for
//! example, so that Algorithm 1 can be timed in a rendered world (docs/MODEL.md §8). The
//! simulator still moves the vehicle and the camera and still gives the reward's p_t and
//! the episode's truncation; the policy's input changes, and so does every part of the
//! training reward that reads the observation (the paper's −m·p only when the vehicle is
//! reported found, ours' centring term) and with it the r_sum stop. Without a sight the
//! trainer's bits are the same as they always were.

use std::time::{Duration, Instant};

use aerotrack_sim::{Observation, SimConfig, StepInfo};
use serde::{Deserialize, Serialize};

/// The observation source of a training run's environments.
pub trait Sight: Send {
    /// Environment `slot` starts an episode of `seed` in the world `config` (the index
    /// `world` among the trainer's worlds, stable for the run); `info` is its reset frame.
    /// Returns the observation at the reset frame.
    ///
    /// # Errors
    /// One line, e.g. a renderer that cannot be built for the world.
    fn reset(
        &mut self,
        slot: usize,
        world: usize,
        config: &SimConfig,
        seed: u64,
        info: &StepInfo,
    ) -> Result<Observation, String>;

    /// Environment `slot`'s frame after a step, whose truth is `info`: the observation the
    /// policy acts on next.
    ///
    /// # Errors
    /// One line, e.g. a detector that failed on the frame.
    fn see(&mut self, slot: usize, info: &StepInfo) -> Result<Observation, String>;

    /// The sight's own time so far, split as it likes (e.g. render and detect), in seconds.
    fn seconds(&self) -> Vec<(&'static str, f64)>;
}

/// Where a training run's wall time went, in seconds (machine-dependent; never part of a
/// checkpoint's bits).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Environment steps taken (every active environment's, each counted once).
    pub env_steps: u64,
    /// The simulator's steps and resets.
    pub step: f64,
    /// Choosing the actions: the frozen policy's batched forward and the draws.
    pub act: f64,
    /// The update points: critic values, bootstraps and the PPO update.
    pub update: f64,
    /// Taking each step into the trajectories: the training reward, the r_sum rule, and at
    /// an episode's end its critic values (the deferred critic of one environment) and
    /// bootstrap.
    pub collect: f64,
    /// The sight's calls, when there is one (its own split is [`Sight::seconds`]).
    pub sight: f64,
    /// The whole of the segments.
    pub total: f64,
}

/// Adds the time since `since` to `field` (seconds).
pub(crate) fn lap(field: &mut f64, since: Instant) {
    *field += Duration::as_secs_f64(&since.elapsed());
}

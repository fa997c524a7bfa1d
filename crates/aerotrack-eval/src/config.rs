//! What a protocol run is: the world, the root seed, the sizes of the paper's protocols
//! (§4.2: 30 episodes per stability scenario, 50 robustness runs, 400 steps) and the number
//! of worker threads; and which protocols to run.

use aerotrack_sim::{SignalCut, SimConfig, ValidConfig, World};
use serde::{Deserialize, Serialize};

use crate::error::{Result, invalid};

/// The largest number of episodes per scenario or runs a config accepts. Chosen: far above
/// any protocol (the paper uses 30 and 50) but small enough that the records fit in memory.
pub const MAX_EPISODES: u32 = 100_000;

/// The settings of a protocol run.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalConfig {
    /// The world: its base config and the scenarios the protocols run.
    pub world: World,
    /// The root seed: episode e of scenario s runs with `Scenario::episode_seed(root, e)`,
    /// so every controller sees the same episodes.
    pub root_seed: u64,
    /// Episodes per stability scenario (the paper: 30).
    pub stability_episodes: u32,
    /// Runs of the robustness scenario (the paper: 50).
    pub robustness_runs: u32,
    /// Steps per episode after the reset frame (the paper: 400). Evaluation episodes always
    /// run all of them: the r_sum early stop belongs to training.
    pub steps: u32,
    /// Worker threads; `None` is one per core (always a pool of its own, whatever
    /// `RAYON_NUM_THREADS` says). Results do not depend on it.
    pub threads: Option<usize>,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self::paper()
    }
}

impl EvalConfig {
    /// The paper's protocols (§4.2) on the default world, root seed 0.
    pub fn paper() -> Self {
        Self {
            world: World::paper(),
            root_seed: 0,
            stability_episodes: 30,
            robustness_runs: 50,
            steps: 400,
            threads: None,
        }
    }

    /// Checks the sizes and the thread count (the world is checked when a scenario is
    /// applied to it).
    ///
    /// # Errors
    /// [`crate::EvalError::InvalidParameter`] naming the field and its range.
    pub fn validate(&self) -> Result<()> {
        let range = format!("in [1, {MAX_EPISODES}]");
        if !(1..=MAX_EPISODES).contains(&self.stability_episodes) {
            return Err(invalid(
                "stability_episodes",
                &range,
                self.stability_episodes,
            ));
        }
        if !(1..=MAX_EPISODES).contains(&self.robustness_runs) {
            return Err(invalid("robustness_runs", &range, self.robustness_runs));
        }
        if !(1..=100_000).contains(&self.steps) {
            return Err(invalid("steps", "in [1, 100000]", self.steps));
        }
        if let Some(t) = self.threads
            && !(1..=1024).contains(&t)
        {
            return Err(invalid("threads", "in [1, 1024]", t));
        }
        Ok(())
    }

    /// The world's base config with this run's episode length.
    pub(crate) fn base(&self) -> SimConfig {
        let mut base = self.world.base().clone();
        base.episode_steps = self.steps;
        base
    }

    /// Scenario `name` of the world with this run's episode length, validated.
    pub(crate) fn scenario(&self, name: &str) -> Result<ValidConfig> {
        Ok(self.world.scenario(name)?.apply(&self.base())?)
    }

    /// The frame at which the robustness protocol's signal comes back: the end of the
    /// world's robustness scenario's cut (the paper's world: 120), or the paper's when that
    /// scenario has none, so that a world with the cut moved is judged at its own return.
    pub fn return_frame(&self) -> u32 {
        self.world
            .scenario(aerotrack_sim::ROBUSTNESS_SCENARIO)
            .ok()
            .and_then(|s| s.signal_cut)
            .map_or(SignalCut::PAPER.end_step, |c| c.end_step)
    }
}

/// Which of the paper's protocols to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// CLE and lost frames over the 7 scenarios, comparison, Scott-Knott ranks (Fig. 4,
    /// Tables 1 and 2).
    Stability,
    /// The mean p̄ curve over the stability episodes.
    ImageQuality,
    /// Signal cut at frames 100..=119, Ro after frame 120 (Table 3, Fig. 5).
    Robustness,
    /// All three.
    All,
}

impl Protocol {
    /// The names `FromStr` accepts.
    pub const NAMES: &'static str = "stability, image-quality, robustness, all";

    /// Whether the stability episodes are run (the image-quality protocol uses them too).
    pub fn runs_stability_episodes(self) -> bool {
        !matches!(self, Protocol::Robustness)
    }

    /// Whether the stability tables and figures are produced.
    pub fn stability(self) -> bool {
        matches!(self, Protocol::Stability | Protocol::All)
    }

    /// Whether the image-quality table and curve are produced.
    pub fn image_quality(self) -> bool {
        matches!(self, Protocol::ImageQuality | Protocol::All)
    }

    /// Whether the robustness protocol runs.
    pub fn robustness(self) -> bool {
        matches!(self, Protocol::Robustness | Protocol::All)
    }

    /// Episodes one controller runs under `config` (for a progress bar).
    pub fn episodes(self, config: &EvalConfig) -> u64 {
        let mut n = 0;
        if self.runs_stability_episodes() {
            n += u64::from(config.stability_episodes)
                * aerotrack_sim::STABILITY_SCENARIOS.len() as u64;
        }
        if self.robustness() {
            n += u64::from(config.robustness_runs);
        }
        n
    }
}

impl std::str::FromStr for Protocol {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "stability" => Ok(Protocol::Stability),
            "image-quality" => Ok(Protocol::ImageQuality),
            "robustness" => Ok(Protocol::Robustness),
            "all" => Ok(Protocol::All),
            other => Err(format!(
                "unknown protocol '{other}'; expected one of {}",
                Protocol::NAMES
            )),
        }
    }
}

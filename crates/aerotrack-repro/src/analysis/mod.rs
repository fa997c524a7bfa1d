//! The analysis of a run: every statistic and each claim's verdict ([`claims`]), the agent's
//! own targets per seed ([`targets`]), and what a whole run produced for the pages
//! ([`Outcome`], one [`Family`] per recipe). Above the stages; below the pages.

pub mod claims;
pub mod targets;

use aerotrack_registry::error::Result;

use crate::plan::Plan;
use crate::stages::{PpoOutcome, Runs, Speed, SrmOutcome};
use claims::Analysis;
use targets::{SeedTargets, seed_targets};

/// Everything a run produced, for the pages.
pub struct Outcome<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// The SRM.
    pub srm: SrmOutcome,
    /// Every seed's agent, the first one first (its training is what the pages describe in
    /// full: [`Outcome::ppo`]).
    pub agents: Vec<PpoOutcome>,
    /// Every seed's records beside the baselines', the first seed's first
    /// ([`Outcome::runs`]).
    pub seed_runs: Vec<Runs>,
    /// The statistics over the seeds: every PPO figure the interquartile mean of the
    /// seeds' ([`Analysis::aggregate`]); the verdicts are judged on these.
    pub analysis: Analysis,
    /// Every seed's statistics and verdicts.
    pub per_seed: Vec<Analysis>,
    /// Every seed's targets ([`crate::targets`]).
    pub targets: Vec<SeedTargets>,
    /// The paper's training over the same seeds, evaluated on the same episodes, beside
    /// ours (whose agents are `agents`).
    pub paper: Family,
    /// The simulator's speed.
    pub speed: Speed,
}

/// One recipe's agents over the seeds, their records beside the baselines' (each agent
/// as `ppo`), and their statistics.
pub struct Family {
    /// The recipe's name.
    pub recipe: &'static str,
    /// Its agents, one per training seed.
    pub agents: Vec<PpoOutcome>,
    /// Per seed, the agent's records beside the baselines'.
    pub seed_runs: Vec<Runs>,
    /// Per seed, the statistics and verdicts.
    pub per_seed: Vec<Analysis>,
    /// The interquartile means over the seeds, with the verdicts judged on them.
    pub analysis: Analysis,
    /// Per seed, the agent's targets ([`crate::targets`]).
    pub targets: Vec<SeedTargets>,
}

impl Family {
    /// The statistics of `seed_runs`, per seed and aggregated.
    pub(crate) fn new(
        recipe: &'static str,
        agents: Vec<PpoOutcome>,
        seed_runs: Vec<Runs>,
    ) -> Result<Self> {
        let per_seed = seed_runs
            .iter()
            .map(Analysis::new)
            .collect::<Result<Vec<_>>>()?;
        let analysis = Analysis::aggregate(&per_seed)?;
        let targets = seed_runs
            .iter()
            .zip(&per_seed)
            .map(|(r, a)| seed_targets(r, a))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            recipe,
            agents,
            seed_runs,
            per_seed,
            analysis,
            targets,
        })
    }
}

impl Outcome<'_> {
    /// The first seed's agent.
    pub fn ppo(&self) -> &PpoOutcome {
        &self.agents[0]
    }

    /// The first seed's records beside the baselines' (the figures and CSV files).
    pub fn runs(&self) -> &Runs {
        &self.seed_runs[0]
    }
}

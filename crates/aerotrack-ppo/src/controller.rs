//! The trained policy as an [`aerotrack_sim::Controller`]: the frozen actor with its GRU
//! state, greedy by default or sampling from its own seeded stream.

use std::path::Path;

use aerotrack_predictive::PredictiveController;
use aerotrack_sim::{Action, Controller, Observation, SimConfig, StepInfo};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::config::Inputs;
use crate::error::Result;
use crate::inputs::{NO_ACTION, estimator, input_row, observe};
use crate::net::HEADS;
use crate::policy::{FrozenPolicy, PolicyScratch, choose};

/// A trained agent. It reads only the observation, never the ground truth.
///
/// It is not `Clone`: the one way to copy it, [`PpoController::for_world`], takes the world
/// whose episodes the copy will read, so a controller factory (which hands out a copy per
/// episode) cannot give an agent another world's filter constants by forgetting them.
#[derive(Debug)]
pub struct PpoController {
    name: String,
    policy: FrozenPolicy,
    ha: Vec<f32>,
    scratch: PolicyScratch,
    sampling: Option<(u64, Pcg64Mcg)>,
    obs_scale: [f32; 5],
    inputs: Inputs,
    memory: bool,
    last: [u8; HEADS],
    /// The filter of the inputs with the line of sight filtered (`Inputs::has_estimate`).
    filter: Option<PredictiveController>,
}

impl PpoController {
    /// The greedy controller of a frozen policy.
    pub fn new(policy: FrozenPolicy) -> Self {
        let h = policy.hidden();
        Self {
            name: "ppo".to_string(),
            policy,
            ha: vec![0.0; h],
            scratch: PolicyScratch::new(h),
            sampling: None,
            obs_scale: [1.0; 5],
            inputs: Inputs::Observation,
            memory: true,
            last: NO_ACTION,
            filter: None,
        }
    }

    /// The greedy controller of the checkpoint in `dir`.
    pub fn load(dir: &Path) -> Result<Self> {
        let (cfg, ac) = crate::checkpoint::load_networks(dir)?;
        Ok(Self::new(FrozenPolicy::from_nets(&ac)?).configured(&cfg))
    }

    /// The greedy controller of a trainer's current policy.
    pub fn from_trainer(trainer: &crate::Trainer) -> Self {
        Self::new(trainer.frozen().clone()).configured(trainer.config())
    }

    /// Reads its inputs as the run of `cfg` trained it to: the observation scale, the
    /// inputs and whether the state carries over between steps.
    pub fn configured(mut self, cfg: &crate::TrainConfig) -> Self {
        self.inputs = cfg.inputs;
        self.memory = cfg.memory;
        self.filter = estimator(cfg.inputs, &SimConfig::default());
        self.with_obs_scale(cfg.obs_scale)
    }

    /// Reads the episodes of `world` (the filter of the inputs with the filtered line of
    /// sight takes the camera's and the gimbal's constants from it; `SimConfig::default()`'s
    /// until this is called); nothing changes for the other inputs.
    pub fn in_world(mut self, world: &SimConfig) -> Self {
        self.filter = estimator(self.inputs, world);
        self
    }

    /// A copy of this agent (its weights, settings, sampling stream and state, until the
    /// next `reset`) that reads the episodes of `world` (as [`Self::in_world`]): what every
    /// controller factory hands out for an episode's config.
    pub fn for_world(&self, world: &SimConfig) -> Self {
        Self {
            name: self.name.clone(),
            policy: self.policy.clone(),
            ha: self.ha.clone(),
            scratch: self.scratch.clone(),
            sampling: self.sampling.clone(),
            obs_scale: self.obs_scale,
            inputs: self.inputs,
            memory: self.memory,
            last: self.last,
            filter: estimator(self.inputs, world),
        }
    }

    /// Scales the observation as in training (`TrainConfig::obs_scale`).
    pub fn with_obs_scale(mut self, scale: [f64; 5]) -> Self {
        self.obs_scale = scale.map(|v| v as f32);
        self
    }

    /// Samples actions instead of taking the most probable ones; each episode's draws
    /// derive from `seed` and the episode seed given to `reset`.
    pub fn sampling(mut self, seed: u64) -> Self {
        self.sampling = Some((seed, Pcg64Mcg::seed_from_u64(seed)));
        self.name = "ppo-sampling".to_string();
        self
    }

    /// Renames it (for tables).
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The action indices (see [`Action::from_indices`]) for one observation; advances the
    /// memory.
    pub fn policy_step(&mut self, obs: &Observation) -> [u8; HEADS] {
        if !self.memory {
            self.ha.fill(0.0);
        }
        let estimate = observe(self.filter.as_mut(), obs);
        let row = input_row(self.inputs, obs, &self.obs_scale, self.last, estimate);
        // the actor alone: a controller needs no value
        let log_probs =
            self.policy
                .act(&row[..self.inputs.width()], &mut self.ha, &mut self.scratch);
        let u = self
            .sampling
            .as_mut()
            .map(|(_, rng)| std::array::from_fn(|_| rng.random::<f64>()));
        let a = choose(&log_probs, u);
        if let Some(f) = self.filter.as_mut() {
            f.commit(&Action::from_indices(a));
        }
        self.last = a;
        a
    }
}

impl Controller for PpoController {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, seed: u64) {
        self.ha.fill(0.0);
        self.last = NO_ACTION;
        if let Some(f) = self.filter.as_mut() {
            f.reset(seed);
        }
        if let Some((root, rng)) = self.sampling.as_mut() {
            *rng = Pcg64Mcg::seed_from_u64(aerotrack_sim::seed::derive_seed(*root, seed));
        }
    }

    fn act(&mut self, observation: &Observation, _truth: &StepInfo) -> Action {
        Action::from_indices(self.policy_step(observation))
    }
}

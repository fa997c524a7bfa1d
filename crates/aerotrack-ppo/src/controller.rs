//! The trained policy as an [`aerotrack_sim::Controller`]: the frozen actor with its GRU
//! state, greedy by default or sampling from its own seeded stream.

use std::path::Path;

use aerotrack_sim::{Action, Controller, Observation, StepInfo};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::error::Result;
use crate::frozen::{FrozenPolicy, Scratch, choose, to_action};
use crate::net::{CHOICES, HEADS};

/// A trained agent. It reads only the observation, never the ground truth.
#[derive(Clone, Debug)]
pub struct PpoController {
    name: String,
    policy: FrozenPolicy,
    ha: Vec<f32>,
    scratch: Scratch,
    sampling: Option<(u64, Pcg64Mcg)>,
    mean: bool,
    obs_scale: [f32; 5],
}

impl PpoController {
    /// The greedy controller of a frozen policy.
    pub fn new(policy: FrozenPolicy) -> Self {
        let h = policy.hidden();
        Self {
            name: "ppo".to_string(),
            policy,
            ha: vec![0.0; h],
            scratch: Scratch::new(h),
            sampling: None,
            mean: false,
            obs_scale: [1.0; 5],
        }
    }

    /// The greedy controller of the checkpoint in `dir`.
    pub fn load(dir: &Path) -> Result<Self> {
        let (cfg, ac) = crate::checkpoint::load_networks(dir)?;
        Ok(Self::new(FrozenPolicy::from_nets(&ac)?).with_obs_scale(cfg.obs_scale))
    }

    /// The greedy controller of a trainer's current policy.
    pub fn from_trainer(trainer: &crate::Trainer) -> Self {
        Self::new(trainer.frozen().clone()).with_obs_scale(trainer.config().obs_scale)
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

    /// Takes each head's expected action Σ p_k·(k − 2), rounded to the nearest step, instead
    /// of the most probable one (a proportional response where the argmax has a dead band).
    pub fn mean_action(mut self) -> Self {
        self.mean = true;
        self.name = "ppo-mean".to_string();
        self
    }

    /// Renames it (for tables).
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The action indices and the step's output for one observation (advances the memory).
    pub fn policy_step(&mut self, obs: &Observation) -> [usize; HEADS] {
        // the actor alone: a controller needs no value
        let log_probs = self.policy.act(
            &crate::train::scaled(obs, &self.obs_scale),
            &mut self.ha,
            &mut self.scratch,
        );
        let u = self
            .sampling
            .as_mut()
            .map(|(_, rng)| std::array::from_fn(|_| rng.random::<f64>()));
        if self.mean && u.is_none() {
            return std::array::from_fn(|k| {
                let e: f32 = (0..CHOICES)
                    .map(|i| log_probs[k * CHOICES + i].exp() * i as f32)
                    .sum();
                (e.round() as usize).min(CHOICES - 1)
            });
        }
        choose(&log_probs, u)
    }
}

impl Controller for PpoController {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, seed: u64) {
        self.ha.fill(0.0);
        if let Some((root, rng)) = self.sampling.as_mut() {
            *rng = Pcg64Mcg::seed_from_u64(aerotrack_sim::seed::derive_seed(*root, seed));
        }
    }

    fn act(&mut self, observation: &Observation, _truth: &StepInfo) -> Action {
        let a = self.policy_step(observation);
        to_action(&a)
    }
}

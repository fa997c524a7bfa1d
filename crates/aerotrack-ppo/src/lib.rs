//! The paper's memory-enabled actor-critic and its improved PPO (§3.3, Algorithm 1): the
//! networks in candle, a candle-free frozen forward for rollouts and deployment, the
//! training loop (Algorithm 1 for one environment, a lock-step batched form for many),
//! checkpoints that resume bitwise, and the trained policy as an
//! [`aerotrack_sim::Controller`].
//!
//! The actor and critic share a body, FC(5→h) → FC(h→h) + Mish → GRU(h) + Mish, with
//! separate weights; the actor ends in four heads of five logits (pitch, yaw, roll, zoom
//! in −2..=2) taken as one `(B, 4, 5)` log-softmax, the critic in one value. Training draws
//! each episode's scenario from the seven stability scenarios and the robustness scenario,
//! stops an episode by the r_sum rule, and updates at every 50th step once 256 samples are
//! stored, on minibatches of sequences replayed from their stored initial hidden states.
//! `docs/MODEL.md` §6 lists every choice with its source.
//!
//! # Example
//!
//! ```
//! use aerotrack_ppo::{PpoController, RewardModel, TrainConfig, Trainer};
//! use aerotrack_sim::{Controller, Env, Scenario, SimConfig};
//!
//! // a tiny run: 2 episodes of 60 steps, small networks
//! let cfg = TrainConfig { episodes: 2, max_steps: 60, envs: 2, hidden: 8, minibatch: 32,
//!                         seq_len: 8, update_every: 20, ..TrainConfig::default() };
//! let mut trainer = Trainer::new(cfg, RewardModel::teacher(), &aerotrack_sim::World::paper())?;
//! trainer.train(&mut |_| {}, &mut |_| Ok(()))?;
//! assert_eq!(trainer.episodes_done(), 2);
//!
//! // the trained policy drives the simulator
//! let mut agent = PpoController::new(trainer.frozen().clone());
//! let cfg = Scenario::builtin("rectilinear")?.apply(&SimConfig::default())?;
//! let mut env = Env::new(&cfg);
//! let obs = env.reset(7);
//! agent.reset(7);
//! let action = agent.act(&obs, env.info());
//! env.step(&action);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # References
//!
//! - The paper, §3.3 (networks, reward, Algorithm 1, hyperparameters).
//! - Schulman et al. 2017, *Proximal Policy Optimization Algorithms* (clipped surrogate).
//! - Schulman et al. 2016, *High-Dimensional Continuous Control Using GAE*.
//! - Huang et al., CleanRL `ppo_atari_lstm.py` (recurrent minibatches replayed from stored
//!   initial states).
//! - Misra 2019, *Mish: A Self Regularized Non-Monotonic Activation Function*.
//! - Cho et al. 2014 and PyTorch `nn.GRU` (the GRU cell and its gate order r, z, n).

pub mod checkpoint;
pub mod config;
pub mod controller;
pub mod error;
pub mod inputs;
pub mod net;
pub mod plot;
pub mod policy;
pub mod ppo;
pub mod quick_eval;
pub mod run;
pub mod sight;
pub mod train;
pub mod update;

pub use config::TrainConfig;
pub use controller::PpoController;
pub use error::{PpoError, Result};
pub use net::ActorCritic;
pub use policy::FrozenPolicy;
pub use train::{EpisodeRecord, RewardModel, Trainer};
pub use update::UpdateStats;

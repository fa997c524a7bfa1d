//! The training recipes of the reproduction and of the ablations: `paper` (Algorithm 1 as
//! printed, one environment, `TrainConfig::paper`), `ours` (`TrainConfig::ours`, the agent
//! the reproduction judges), `paper-lockstep` (the paper's networks, inputs and reward in
//! the 16-environment lock-step form with its faster rates, `TrainConfig::default`), and
//! `ours` with one of its parts taken away or changed back (`docs/MODEL.md` §6,
//! "Ablations"): the paper's parts (memory, the SRM, the p term, the r_sum stop) and each
//! of ours (the reward, the previous action, the entropy bonus, the random cuts); then the
//! departures of issue 30 added to ours (the warm start, the long training cuts, the
//! filter's line of sight), [`DEMO_FILTER`] among them; then [`DEMO_FILTER`] with each of
//! its other parts undone or changed back; then the recipe its ablations leave,
//! [`RECOVERY`], and [`RECOVERY`] with each of its parts undone ([`RECOVERY_GROUP`]: the
//! ablations train these over the study's seeds).

use aerotrack_ppo::TrainConfig;
use aerotrack_ppo::config::{Inputs, TrainReward};

/// The paper's training: Algorithm 1 as printed.
pub const PAPER: &str = "paper";
/// The paper's networks, inputs and reward trained in lock-step (`TrainConfig::default`).
pub const PAPER_LOCKSTEP: &str = "paper-lockstep";
/// Ours.
pub const OURS: &str = "ours";
/// Ours with a warm start from `predictive`'s demonstrations (issue 30).
pub const DEMO: &str = "ours-demo";
/// The first recipe that recovered (issue 30): the warm start on half of the episodes,
/// training cuts of up to 100 steps and a filter's line of sight among the inputs, with
/// ours' entropy bonus.
pub const DEMO_FILTER: &str = "ours-demo-filter";
/// [`DEMO_FILTER`] without the filter: the warm start on half of the episodes and the long
/// training cuts.
pub const DEMO_LONG: &str = "ours-demo-long";
/// The recipe chosen for recovery (issue 30), the study's third: [`DEMO_FILTER`] without the
/// two parts its ablations showed to do nothing measurable — ours' cuts of up to 40 steps
/// instead of the long ones, the default entropy bonus instead of ours' smaller one — so the
/// warm start on half of the episodes and the filter's line of sight beside ours' inputs.
pub const RECOVERY: &str = "recovery";
/// The recipes the ablations train over the study's seeds: [`RECOVERY`], each of its
/// ablations, and [`DEMO_FILTER`] (it with the long cuts and ours' bonus back; its agents
/// are the study's before [`RECOVERY`]).
pub const RECOVERY_GROUP: [&str; 5] = [
    DEMO_FILTER,
    RECOVERY,
    "recovery-no-demo",
    "recovery-no-prev-action",
    "recovery-no-filter",
];

/// One way of training the agent.
#[derive(Clone, Copy, Debug)]
pub struct Recipe {
    /// Its name in tables and checkpoint directories.
    pub name: &'static str,
    /// What it is, in a few words (the ablation table's second column).
    pub what: &'static str,
    /// Whether the reward's p_t is the teacher's p̄ instead of the trained SRM's.
    pub teacher_p: bool,
    /// The warm start's share of the training episodes, as its denominator (8: an eighth,
    /// rounded down to whole segments; 0: no warm start).
    pub demo_share: u64,
    make: fn() -> TrainConfig,
}

fn ours_without_memory() -> TrainConfig {
    TrainConfig {
        memory: false,
        seq_len: 1,
        ..TrainConfig::ours()
    }
}

fn ours_without_p() -> TrainConfig {
    TrainConfig {
        p_term: false,
        ..TrainConfig::ours()
    }
}

fn ours_without_rsum_stop() -> TrainConfig {
    TrainConfig {
        // the lowest value the config accepts: r_sum never gets there in 400 steps
        rsum_stop: -1e9,
        ..TrainConfig::ours()
    }
}

fn ours_with_paper_reward() -> TrainConfig {
    TrainConfig {
        reward: TrainReward::Paper,
        ..TrainConfig::ours()
    }
}

fn ours_without_previous_action() -> TrainConfig {
    TrainConfig {
        inputs: aerotrack_ppo::config::Inputs::Observation,
        ..TrainConfig::ours()
    }
}

fn ours_with_default_entropy() -> TrainConfig {
    TrainConfig {
        entropy_coef: TrainConfig::default().entropy_coef,
        ..TrainConfig::ours()
    }
}

fn ours_with_fixed_cut() -> TrainConfig {
    TrainConfig {
        random_cuts: false,
        ..TrainConfig::ours()
    }
}

fn ours_with_long_cuts() -> TrainConfig {
    TrainConfig {
        long_cuts: true,
        ..TrainConfig::ours()
    }
}

fn ours_with_long_cuts_and_filter() -> TrainConfig {
    TrainConfig {
        inputs: Inputs::ObservationActionEstimate,
        ..ours_with_long_cuts()
    }
}

fn demo_filter_without_previous_action() -> TrainConfig {
    TrainConfig {
        inputs: Inputs::ObservationEstimate,
        ..ours_with_long_cuts_and_filter()
    }
}

fn demo_filter_with_default_entropy() -> TrainConfig {
    TrainConfig {
        entropy_coef: TrainConfig::default().entropy_coef,
        ..ours_with_long_cuts_and_filter()
    }
}

fn demo_filter_with_short_cuts() -> TrainConfig {
    TrainConfig {
        long_cuts: false,
        ..ours_with_long_cuts_and_filter()
    }
}

/// [`RECOVERY`]'s config (its warm start is the recipe's `demo_share`): ours' inputs and the
/// filter's four values, ours' reward and cuts, the default entropy bonus.
fn recovery() -> TrainConfig {
    TrainConfig {
        inputs: Inputs::ObservationActionEstimate,
        entropy_coef: TrainConfig::default().entropy_coef,
        ..TrainConfig::ours()
    }
}

fn recovery_without_previous_action() -> TrainConfig {
    TrainConfig {
        inputs: Inputs::ObservationEstimate,
        ..recovery()
    }
}

fn recovery_without_filter() -> TrainConfig {
    TrainConfig {
        inputs: TrainConfig::ours().inputs,
        ..recovery()
    }
}

/// Every recipe: the two of the reproduction, the lock-step form of the paper's, the
/// ablations of ours, the departures of issue 30 as they were added, the ablations of
/// [`DEMO_FILTER`], then the recipe they leave and its ablations.
pub const RECIPES: [Recipe; 23] = [
    Recipe {
        name: OURS,
        what: "ours: the previous action as input, the centring term in degrees, entropy bonus 0.001, random cuts",
        teacher_p: false,
        demo_share: 0,
        make: TrainConfig::ours,
    },
    Recipe {
        name: PAPER,
        what: "Algorithm 1 as printed: one environment, lr 1e-4 / 2e-4, two updates every 50 steps, the paper's inputs and reward",
        teacher_p: false,
        demo_share: 0,
        make: TrainConfig::paper,
    },
    Recipe {
        name: PAPER_LOCKSTEP,
        what: "the paper's inputs and reward, 16 environments in lock-step (5x the rates, 4 updates a point, annealing, entropy bonus 0.003, scaled inputs)",
        teacher_p: false,
        demo_share: 0,
        make: TrainConfig::default,
    },
    Recipe {
        name: "no-memory",
        what: "ours, the GRU's state zeroed at every step (a gated dense block of the same width)",
        teacher_p: false,
        demo_share: 0,
        make: ours_without_memory,
    },
    Recipe {
        name: "teacher-p",
        what: "ours, the reward's p from the teacher p̄ instead of the SRM",
        teacher_p: true,
        demo_share: 0,
        make: TrainConfig::ours,
    },
    Recipe {
        name: "no-p",
        what: "ours, no recognition term m·p in the reward",
        teacher_p: false,
        demo_share: 0,
        make: ours_without_p,
    },
    Recipe {
        name: "no-rsum-stop",
        what: "ours, without Algorithm 1's r_sum early stop",
        teacher_p: false,
        demo_share: 0,
        make: ours_without_rsum_stop,
    },
    Recipe {
        name: "paper-reward",
        what: "ours with the paper's reward (centring in pixels)",
        teacher_p: false,
        demo_share: 0,
        make: ours_with_paper_reward,
    },
    Recipe {
        name: "no-prev-action",
        what: "ours without the previous action among the inputs",
        teacher_p: false,
        demo_share: 0,
        make: ours_without_previous_action,
    },
    Recipe {
        name: "entropy-0.003",
        what: "ours with the default entropy bonus 0.003",
        teacher_p: false,
        demo_share: 0,
        make: ours_with_default_entropy,
    },
    Recipe {
        name: "fixed-cut",
        what: "ours with the robustness scenario's own cut [100, 120) in training",
        teacher_p: false,
        demo_share: 0,
        make: ours_with_fixed_cut,
    },
    Recipe {
        name: DEMO,
        what: "ours with a warm start: the first eighth of the episodes acted by predictive, the actor cloning it (a departure)",
        teacher_p: false,
        demo_share: 8,
        make: TrainConfig::ours,
    },
    Recipe {
        name: "ours-demo-half",
        what: "ours-demo with the first half of the episodes acted by predictive",
        teacher_p: false,
        demo_share: 2,
        make: TrainConfig::ours,
    },
    Recipe {
        name: DEMO_LONG,
        what: "ours-demo-half with training cuts of up to 100 steps instead of 40 (a departure)",
        teacher_p: false,
        demo_share: 2,
        make: ours_with_long_cuts,
    },
    Recipe {
        name: DEMO_FILTER,
        what: "ours-demo-long with a filter's line of sight among the inputs (a departure)",
        teacher_p: false,
        demo_share: 2,
        make: ours_with_long_cuts_and_filter,
    },
    Recipe {
        name: "filter-no-demo",
        what: "ours-demo-filter without the warm start",
        teacher_p: false,
        demo_share: 0,
        make: ours_with_long_cuts_and_filter,
    },
    Recipe {
        name: "filter-short-cuts",
        what: "ours-demo-filter with ours' training cuts of up to 40 steps",
        teacher_p: false,
        demo_share: 2,
        make: demo_filter_with_short_cuts,
    },
    Recipe {
        name: "filter-no-prev-action",
        what: "ours-demo-filter without the previous action among the inputs (the observation, then the filter's values)",
        teacher_p: false,
        demo_share: 2,
        make: demo_filter_without_previous_action,
    },
    Recipe {
        name: "filter-entropy-0.003",
        what: "ours-demo-filter with the default entropy bonus 0.003",
        teacher_p: false,
        demo_share: 2,
        make: demo_filter_with_default_entropy,
    },
    Recipe {
        name: RECOVERY,
        what: "the recovering agent: ours-demo-filter with ours' cuts of up to 40 steps and the default entropy bonus 0.003 (the parts its ablations left); the warm start and the filter are its departures",
        teacher_p: false,
        demo_share: 2,
        make: recovery,
    },
    Recipe {
        name: "recovery-no-demo",
        what: "recovery without the warm start",
        teacher_p: false,
        demo_share: 0,
        make: recovery,
    },
    Recipe {
        name: "recovery-no-prev-action",
        what: "recovery without the previous action among the inputs (the observation, then the filter's values)",
        teacher_p: false,
        demo_share: 2,
        make: recovery_without_previous_action,
    },
    Recipe {
        name: "recovery-no-filter",
        what: "recovery without the filter's values among the inputs (ours' inputs: ours-demo-half with the default bonus)",
        teacher_p: false,
        demo_share: 2,
        make: recovery_without_filter,
    },
];

/// The recipe named `name`.
pub fn recipe(name: &str) -> Option<Recipe> {
    RECIPES.iter().copied().find(|r| r.name == name)
}

impl Recipe {
    /// The recipe's config at the sizes of `base` (its seed, episodes and segment length:
    /// the plan's), everything else the recipe's own.
    pub fn config(&self, base: &TrainConfig) -> TrainConfig {
        let made = (self.make)();
        let demo_episodes = match self.demo_share {
            0 => 0,
            d => {
                let share = base.episodes / d;
                share - share % base.checkpoint_every.max(1)
            }
        };
        TrainConfig {
            seed: base.seed,
            episodes: base.episodes,
            checkpoint_every: base.checkpoint_every,
            demo_episodes,
            ..made
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_is_algorithm_1_as_printed() {
        // the values of the paper's §3.3 and Algorithm 1, at the reproduction's sizes
        let c = recipe(PAPER).unwrap().config(&TrainConfig::default());
        assert_eq!((c.envs, c.episodes, c.max_steps), (1, 8_000, 400));
        assert_eq!((c.lr_actor, c.lr_critic), (1e-4, 2e-4));
        assert_eq!(
            (c.update_every, c.updates_per_point, c.minibatch),
            (50, 2, 256)
        );
        assert_eq!((c.gamma, c.gae_lambda, c.clip), (0.99, 0.95, 0.2));
        assert_eq!(
            (c.rsum_pos_cap, c.rsum_neg_cap, c.rsum_stop),
            (0.02, 0.01, -2.0)
        );
        assert_eq!(
            (c.entropy_coef, c.anneal_lr, c.obs_scale),
            (0.0, false, [1.0; 5])
        );
        assert_eq!(
            (c.inputs, c.reward),
            (Inputs::Observation, TrainReward::Paper)
        );
        assert_ne!(c, recipe(PAPER_LOCKSTEP).unwrap().config(&c));
    }

    #[test]
    fn each_ablation_differs_from_ours_in_its_one_part() {
        let base = TrainConfig {
            seed: 9,
            episodes: 300,
            checkpoint_every: 100,
            ..TrainConfig::default()
        };
        let ours = recipe(OURS).unwrap().config(&base);
        let paper = recipe(PAPER).unwrap().config(&base);
        assert_eq!(
            paper,
            TrainConfig {
                seed: 9,
                episodes: 300,
                checkpoint_every: 100,
                ..TrainConfig::paper()
            }
        );
        assert_eq!((paper.envs, paper.updates_per_point), (1, 2));
        assert_eq!(recipe(PAPER_LOCKSTEP).unwrap().config(&base), base);
        assert_eq!(
            (ours.seed, ours.episodes, ours.checkpoint_every),
            (9, 300, 100)
        );
        for r in RECIPES {
            let c = r.config(&base);
            c.validate().unwrap();
            let changed = match r.name {
                "no-memory" => TrainConfig {
                    memory: true,
                    seq_len: ours.seq_len,
                    ..c.clone()
                },
                "no-p" => TrainConfig {
                    p_term: true,
                    ..c.clone()
                },
                "no-rsum-stop" => TrainConfig {
                    rsum_stop: ours.rsum_stop,
                    ..c.clone()
                },
                "paper-reward" => TrainConfig {
                    reward: ours.reward,
                    ..c.clone()
                },
                "no-prev-action" => TrainConfig {
                    inputs: ours.inputs,
                    ..c.clone()
                },
                "entropy-0.003" => TrainConfig {
                    entropy_coef: ours.entropy_coef,
                    ..c.clone()
                },
                "fixed-cut" => TrainConfig {
                    random_cuts: ours.random_cuts,
                    ..c.clone()
                },
                // the departures of issue 30 added to ours, each undone
                DEMO_LONG => TrainConfig {
                    long_cuts: ours.long_cuts,
                    demo_episodes: 0,
                    ..c.clone()
                },
                DEMO_FILTER => TrainConfig {
                    inputs: ours.inputs,
                    long_cuts: ours.long_cuts,
                    demo_episodes: 0,
                    ..c.clone()
                },
                RECOVERY => TrainConfig {
                    inputs: ours.inputs,
                    entropy_coef: ours.entropy_coef,
                    demo_episodes: 0,
                    ..c.clone()
                },
                "teacher-p" => {
                    // the same config; the reward model differs
                    assert!(r.teacher_p);
                    assert_eq!(c, ours);
                    continue;
                }
                _ => continue,
            };
            assert_ne!(c, ours, "{}", r.name);
            assert_eq!(changed, ours, "{}", r.name);
        }
        assert_eq!(RECIPES.iter().filter(|r| r.teacher_p).count(), 1);
    }

    #[test]
    fn each_ablation_of_the_first_recovering_recipe_differs_from_it_in_its_one_part() {
        let base = TrainConfig {
            seed: 4,
            episodes: 400,
            checkpoint_every: 100,
            ..TrainConfig::default()
        };
        let rec = recipe(DEMO_FILTER).unwrap().config(&base);
        assert_eq!(
            (rec.inputs, rec.long_cuts, rec.demo_episodes),
            (Inputs::ObservationActionEstimate, true, 200)
        );
        let mut seen = 0;
        for r in RECIPES.iter().filter(|r| r.name.starts_with("filter-")) {
            let c = r.config(&base);
            c.validate().unwrap();
            let changed = match r.name {
                "filter-no-demo" => TrainConfig {
                    demo_episodes: rec.demo_episodes,
                    ..c.clone()
                },
                "filter-short-cuts" => TrainConfig {
                    long_cuts: rec.long_cuts,
                    ..c.clone()
                },
                "filter-no-prev-action" => {
                    assert!(!c.inputs.has_action() && c.inputs.has_estimate());
                    TrainConfig {
                        inputs: rec.inputs,
                        ..c.clone()
                    }
                }
                "filter-entropy-0.003" => {
                    assert_eq!(c.entropy_coef, TrainConfig::default().entropy_coef);
                    TrainConfig {
                        entropy_coef: rec.entropy_coef,
                        ..c.clone()
                    }
                }
                other => panic!("an ablation of the recovering recipe without a check: {other}"),
            };
            assert_ne!(c, rec, "{}", r.name);
            assert_eq!(changed, rec, "{}", r.name);
            seen += 1;
        }
        // and without the filter it is ours-demo-long
        let long = recipe(DEMO_LONG).unwrap().config(&base);
        assert_eq!(
            TrainConfig {
                inputs: rec.inputs,
                ..long.clone()
            },
            rec
        );
        assert_ne!(long, rec);
        assert_eq!(seen, 4);
    }

    #[test]
    fn recovery_is_demo_filter_less_two_parts_and_each_ablation_changes_one() {
        let base = TrainConfig {
            seed: 5,
            episodes: 400,
            checkpoint_every: 100,
            ..TrainConfig::default()
        };
        let rec = recipe(RECOVERY).unwrap().config(&base);
        let filter = recipe(DEMO_FILTER).unwrap().config(&base);
        assert_eq!(
            (
                rec.inputs,
                rec.long_cuts,
                rec.demo_episodes,
                rec.entropy_coef
            ),
            (
                Inputs::ObservationActionEstimate,
                false,
                200,
                TrainConfig::default().entropy_coef
            )
        );
        // ours-demo-filter is it with the long cuts and ours' bonus back, nothing else
        assert_eq!(
            TrainConfig {
                long_cuts: true,
                entropy_coef: TrainConfig::ours().entropy_coef,
                ..rec.clone()
            },
            filter
        );
        let mut seen = 0;
        for r in RECIPES.iter().filter(|r| r.name.starts_with("recovery-")) {
            let c = r.config(&base);
            c.validate().unwrap();
            let changed = match r.name {
                "recovery-no-demo" => TrainConfig {
                    demo_episodes: rec.demo_episodes,
                    ..c.clone()
                },
                "recovery-no-prev-action" => {
                    assert!(!c.inputs.has_action() && c.inputs.has_estimate());
                    TrainConfig {
                        inputs: rec.inputs,
                        ..c.clone()
                    }
                }
                "recovery-no-filter" => {
                    assert!(c.inputs.has_action() && !c.inputs.has_estimate());
                    TrainConfig {
                        inputs: rec.inputs,
                        ..c.clone()
                    }
                }
                other => panic!("an ablation of the recovering recipe without a check: {other}"),
            };
            assert_ne!(c, rec, "{}", r.name);
            assert_eq!(changed, rec, "{}", r.name);
            seen += 1;
        }
        assert_eq!(seen, 3);
        // the group the ablations train over the study's seeds: every name a recipe, once
        for name in RECOVERY_GROUP {
            assert!(recipe(name).is_some(), "{name}");
            assert_eq!(RECOVERY_GROUP.iter().filter(|n| **n == name).count(), 1);
        }
        assert!(
            RECIPES
                .iter()
                .filter(|r| r.name.starts_with("recovery"))
                .all(|r| RECOVERY_GROUP.contains(&r.name))
        );
    }
}

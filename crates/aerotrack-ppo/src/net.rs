//! The paper's memory-enabled actor and critic (§3.3, Fig. 3) in candle:
//! FC(5→h) → FC(h→h) + Mish → GRU(h) + Mish → head. The actor's head is four parallel
//! groups of five logits, one `(B, 4, 5)` log-softmax; the critic's head is one value.
//!
//! Weights come from our own seeded RNG with PyTorch's default bounds (candle's CPU RNG
//! cannot be seeded) and live in a [`VarMap`] under PyTorch's names, so a checkpoint reads
//! like a `state_dict`.

use candle_core::{D, Device, Tensor, Var};
use candle_nn::VarMap;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use aerotrack_kernels::frozen::{FrozenNet, NetShape};
use aerotrack_kernels::ops;
use aerotrack_sim::{Action, Observation};

use crate::error::Result;

/// Observation size ([`Observation::DIM`]: the paper's s_t has five entries), the paper's
/// input width.
pub const OBS_DIM: usize = Observation::DIM;
/// Action heads ([`Action::AXES`]): pitch, yaw, roll, zoom.
pub const HEADS: usize = Action::AXES;
/// Choices per head ([`Action::LEVELS`]): −2..=2.
pub const CHOICES: usize = Action::LEVELS;

/// The parameter names and shapes of one network of width `hidden` with a head of `out`
/// (20 for the actor, 1 for the critic), in the fixed order that initialisation,
/// checkpoints and frozen copies follow ([`NetShape::parameter_specs`]).
pub fn parameter_specs(hidden: usize, out: usize) -> Vec<(&'static str, Vec<usize>)> {
    parameter_specs_for(OBS_DIM, hidden, out)
}

/// [`parameter_specs`] for an input of `input` values (see [`crate::config::Inputs`]).
pub fn parameter_specs_for(
    input: usize,
    hidden: usize,
    out: usize,
) -> Vec<(&'static str, Vec<usize>)> {
    NetShape { input, hidden, out }.parameter_specs()
}

/// Mish in plain candle operations (the reference for [`aerotrack_kernels::ops::mish`]),
/// x·tanh(softplus(x)), with softplus(x) = max(x, 0) + ln(1 + e^−|x|): exact for every
/// finite input and free of overflow (candle's `mish` computes ln(1 + eˣ), which is ∞ for
/// x ≳ 89 and then gives NaN gradients).
pub fn mish(x: &Tensor) -> Result<Tensor> {
    let softplus = (x.relu()? + (x.abs()?.neg()?.exp()? + 1.0)?.log()?)?;
    Ok((x * softplus.tanh()?)?)
}

/// Which network: the actor (policy logits) or the critic (state value).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// 4 × 5 logits.
    Actor,
    /// One value.
    Critic,
}

impl Role {
    /// The head's width.
    pub fn out(self) -> usize {
        match self {
            Role::Actor => HEADS * CHOICES,
            Role::Critic => 1,
        }
    }

    /// The network's widths at input width `input` and hidden width `hidden`.
    pub fn shape(self, input: usize, hidden: usize) -> NetShape {
        NetShape {
            input,
            hidden,
            out: self.out(),
        }
    }
}

/// One network (actor or critic): its variables in a [`VarMap`] and handles to them.
pub struct Net {
    role: Role,
    input: usize,
    hidden: usize,
    varmap: VarMap,
    vars: Vec<Var>,
}

impl std::fmt::Debug for Net {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Net")
            .field("role", &self.role)
            .field("input", &self.input)
            .field("hidden", &self.hidden)
            .finish_non_exhaustive()
    }
}

impl Net {
    /// A freshly initialised network: every weight and bias uniform in ±1/√fan_in (PyTorch's
    /// `nn.Linear` and `nn.GRU` defaults; for the GRU fan_in is h), drawn from `seed`.
    /// `input` is the input width (the paper's is [`OBS_DIM`]).
    pub fn init(role: Role, input: usize, hidden: usize, seed: u64) -> Result<Self> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let mut values = Vec::new();
        for (name, shape) in parameter_specs_for(input, hidden, role.out()) {
            let fan_in = if name.starts_with("gru") {
                hidden
            } else if name.ends_with("bias") {
                // the bias of a Linear uses its weight's fan_in
                match name {
                    "fc1.bias" => input,
                    _ => hidden,
                }
            } else {
                shape[1]
            };
            let bound = 1.0 / (fan_in as f32).sqrt();
            let n: usize = shape.iter().product();
            let v: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..bound)).collect();
            values.push(v);
        }
        Self::from_values(role, input, hidden, values)
    }

    /// A network from flat row-major values in [`parameter_specs_for`] order.
    pub fn from_values(
        role: Role,
        input: usize,
        hidden: usize,
        values: Vec<Vec<f32>>,
    ) -> Result<Self> {
        let specs = parameter_specs_for(input, hidden, role.out());
        if values.len() != specs.len() {
            return Err(crate::error::invalid(
                "weights",
                format!("{} tensors", specs.len()),
                values.len(),
            ));
        }
        let varmap = VarMap::new();
        let mut vars = Vec::with_capacity(specs.len());
        {
            let mut data = varmap
                .data()
                .lock()
                .map_err(|_| crate::error::PpoError::Other("poisoned VarMap lock".into()))?;
            for ((name, shape), v) in specs.iter().zip(values) {
                let n: usize = shape.iter().product();
                if v.len() != n {
                    return Err(crate::error::invalid(
                        (*name).to_string(),
                        format!("{n} values (shape {shape:?})"),
                        v.len(),
                    ));
                }
                let t = Tensor::from_vec(v, shape.as_slice(), &Device::Cpu)?;
                let var = Var::from_tensor(&t)?;
                data.insert((*name).to_string(), var.clone());
                vars.push(var);
            }
        }
        Ok(Self {
            role,
            input,
            hidden,
            varmap,
            vars,
        })
    }

    /// Actor or critic.
    pub fn role(&self) -> Role {
        self.role
    }

    /// The hidden width h.
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// The input width.
    pub fn input(&self) -> usize {
        self.input
    }

    /// The variables in [`parameter_specs`] order.
    pub fn vars(&self) -> &[Var] {
        &self.vars
    }

    /// The variable map (names as in [`parameter_specs`]).
    pub fn varmap(&self) -> &VarMap {
        &self.varmap
    }

    /// A frozen copy of the current weights (the candle-free forward).
    pub fn frozen(&self) -> Result<FrozenNet> {
        Ok(FrozenNet::from_values(
            self.role.shape(self.input, self.hidden),
            &self.values()?,
        )?)
    }

    /// The weights as flat row-major vectors in [`parameter_specs`] order.
    pub fn values(&self) -> Result<Vec<Vec<f32>>> {
        self.vars
            .iter()
            .map(|v| Ok(v.as_tensor().flatten_all()?.to_vec1::<f32>()?))
            .collect()
    }

    /// Overwrites the weights (same order and sizes as [`Net::values`]).
    pub fn set_values(&self, values: &[Vec<f32>]) -> Result<()> {
        if values.len() != self.vars.len() {
            return Err(crate::error::invalid(
                "weights",
                format!("{} tensors", self.vars.len()),
                values.len(),
            ));
        }
        for (var, v) in self.vars.iter().zip(values) {
            let shape = var.as_tensor().dims().to_vec();
            let t = Tensor::from_slice(v, shape.as_slice(), &Device::Cpu)?;
            var.set(&t)?;
        }
        Ok(())
    }

    /// The forward pass over `B` sequences of `L` steps: `obs` is `(B, L, input)`, `h0` is
    /// `(B, h)` (each sequence's stored initial hidden state). Returns the head's output
    /// `(B·L, out)` in sequence-major order (sample `b·L + t`) and the last hidden `(B, h)`.
    /// Built from the fused ops of [`aerotrack_kernels::ops`]: seven fused nodes for the
    /// whole sequence, every activation kept as rows `(B·L, ·)` so that the backward pass
    /// meets no reshape (each would be one more zero-filled gradient buffer and add).
    pub fn forward_seq(&self, obs: &Tensor, h0: &Tensor) -> Result<(Tensor, Tensor)> {
        let (b, l, _) = obs.dims3()?;
        let h = self.hidden;
        let w = |i: usize| self.vars[i].as_tensor();
        let x = obs.reshape((b * l, self.input))?;
        let a1 = ops::linear(&x, w(0), w(1))?;
        let a2 = ops::mish(&ops::linear(&a1, w(2), w(3))?)?;
        let hs = ops::gru_rows(&a2, h0, l, (w(4), w(6), w(5), w(7)))?;
        // off the loss's path: no gradient flows through it
        let last = hs.reshape((b, l, h))?.narrow(1, l - 1, 1)?.squeeze(1)?;
        let out = ops::linear(&ops::mish(&hs)?, w(8), w(9))?;
        Ok((out, last))
    }

    /// [`Net::forward_seq`] composed of plain candle operations (one GRU step at a time),
    /// the reference the fused ops are tested against.
    pub fn forward_seq_plain(&self, obs: &Tensor, h0: &Tensor) -> Result<(Tensor, Tensor)> {
        let (b, l, _) = obs.dims3()?;
        let h = self.hidden;
        let w = |i: usize| self.vars[i].as_tensor();
        let x = obs.reshape((b * l, self.input))?;
        let a1 = x.matmul(&w(0).t()?)?.broadcast_add(w(1))?;
        let a2 = mish(&a1.matmul(&w(2).t()?)?.broadcast_add(w(3))?)?;
        let gi = a2
            .matmul(&w(4).t()?)?
            .broadcast_add(w(6))?
            .reshape((b, l, 3 * h))?;
        let whh_t = w(5).t()?;
        let mut state = h0.clone();
        let mut outs = Vec::with_capacity(l);
        for t in 0..l {
            let git = gi.narrow(1, t, 1)?.squeeze(1)?;
            let ght = state.matmul(&whh_t)?.broadcast_add(w(7))?;
            let rz =
                candle_nn::ops::sigmoid(&(git.narrow(1, 0, 2 * h)? + ght.narrow(1, 0, 2 * h)?)?)?;
            let r = rz.narrow(1, 0, h)?;
            let z = rz.narrow(1, h, h)?;
            let n = (git.narrow(1, 2 * h, h)? + (r * ght.narrow(1, 2 * h, h)?)?)?.tanh()?;
            // h' = (1 − z)·n + z·h = n + z·(h − n)
            state = (&n + (z * (&state - &n)?)?)?;
            outs.push(state.clone());
        }
        let hs = Tensor::stack(&outs, 1)?.reshape((b * l, h))?;
        let out = mish(&hs)?.matmul(&w(8).t()?)?.broadcast_add(w(9))?;
        Ok((out, state))
    }
}

/// The actor's log-probabilities `(N, 4, 5)` from its head output `(N, 20)`.
pub fn log_probs(logits: &Tensor) -> Result<Tensor> {
    let n = logits.dim(0)?;
    Ok(candle_nn::ops::log_softmax(
        &logits.reshape((n, HEADS, CHOICES))?,
        D::Minus1,
    )?)
}

/// The actor and critic together.
#[derive(Debug)]
pub struct ActorCritic {
    /// The policy network.
    pub actor: Net,
    /// The value network (same body, separate weights).
    pub critic: Net,
}

impl ActorCritic {
    /// Both networks with the paper's input ([`OBS_DIM`]) initialised from `seed` (two
    /// derived sub-streams).
    pub fn init(hidden: usize, seed: u64) -> Result<Self> {
        Self::init_with(OBS_DIM, hidden, seed)
    }

    /// Both networks for an input of `input` values.
    pub fn init_with(input: usize, hidden: usize, seed: u64) -> Result<Self> {
        Ok(Self {
            actor: Net::init(
                Role::Actor,
                input,
                hidden,
                aerotrack_sim::seed::derive_seed(seed, 1),
            )?,
            critic: Net::init(
                Role::Critic,
                input,
                hidden,
                aerotrack_sim::seed::derive_seed(seed, 2),
            )?,
        })
    }

    /// The input width.
    pub fn input(&self) -> usize {
        self.actor.input()
    }

    /// The hidden width.
    pub fn hidden(&self) -> usize {
        self.actor.hidden()
    }
}

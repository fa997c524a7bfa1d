//! The state recognition network of paper §3.2 (Fig. 2) in candle: a state encoder on the
//! normalised [Δd, ζ, θ, z], an object encoder on f, and a predictor on their joined
//! 48-vector ending in a two-way softmax whose class 1 is the recognition probability p.
//!
//! The paper's figure gives the encoders' output widths (32 and 16) but not the hidden ones;
//! ours are 32 throughout the state encoder and 32, 16 in the predictor (4→32→32→32,
//! 1→16, 48→32→16→2, 4,434 parameters), small enough that the frozen forward takes well under
//! a microsecond. Weights are drawn from our own seeded stream with PyTorch's `nn.Linear`
//! bounds (U(±1/√fan_in) for weights and biases), because candle's CPU RNG cannot be seeded.

use aerotrack_kernels::ops;
use aerotrack_sim::geometry::Num;
use candle_core::{DType, Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use aerotrack_sim::SrmInput;

use crate::error::{Result, invalid};

/// Inputs of the state encoder: [Δd, ζ, θ, z].
pub const STATE_FEATURES: usize = 4;
/// Widths of the state encoder's three layers (paper: output 32; hidden widths chosen).
pub const STATE_WIDTHS: [usize; 3] = [32, 32, 32];
/// Width of the object encoder's one layer (paper: 16).
pub const OBJECT_WIDTH: usize = 16;
/// Widths of the predictor's three layers (paper: output 2 through softmax; hidden chosen).
pub const PREDICTOR_WIDTHS: [usize; 3] = [32, 16, 2];
/// Width of the joined encoder outputs the predictor reads.
pub const JOINED: usize = STATE_WIDTHS[2] + OBJECT_WIDTH;

/// One fully connected layer: its tensor-name prefix and its shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayerSpec {
    /// Prefix of its tensors, `{name}.weight` ([outputs, inputs]) and `{name}.bias`.
    pub name: &'static str,
    /// Fan-in.
    pub inputs: usize,
    /// Fan-out.
    pub outputs: usize,
}

/// The seven layers in forward order (weights are PyTorch-style [outputs, inputs]).
pub const LAYERS: [LayerSpec; 7] = [
    spec("state.0", STATE_FEATURES, STATE_WIDTHS[0]),
    spec("state.1", STATE_WIDTHS[0], STATE_WIDTHS[1]),
    spec("state.2", STATE_WIDTHS[1], STATE_WIDTHS[2]),
    spec("object.0", 1, OBJECT_WIDTH),
    spec("predictor.0", JOINED, PREDICTOR_WIDTHS[0]),
    spec("predictor.1", PREDICTOR_WIDTHS[0], PREDICTOR_WIDTHS[1]),
    spec("predictor.2", PREDICTOR_WIDTHS[1], PREDICTOR_WIDTHS[2]),
];

const fn spec(name: &'static str, inputs: usize, outputs: usize) -> LayerSpec {
    LayerSpec {
        name,
        inputs,
        outputs,
    }
}

/// The name and shape of every parameter tensor, in [`LAYERS`] order (weight, then bias).
pub fn parameter_specs() -> Vec<(String, Vec<usize>)> {
    LAYERS
        .iter()
        .flat_map(|l| {
            [
                (format!("{}.weight", l.name), vec![l.outputs, l.inputs]),
                (format!("{}.bias", l.name), vec![l.outputs]),
            ]
        })
        .collect()
}

/// The widths, as recorded in a checkpoint's JSON (and checked on load).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Architecture {
    /// Inputs of the state encoder.
    pub state_features: usize,
    /// Widths of the state encoder's layers.
    pub state_encoder: Vec<usize>,
    /// Width of the object encoder.
    pub object_encoder: usize,
    /// Widths of the predictor's layers.
    pub predictor: Vec<usize>,
}

impl Architecture {
    /// The architecture this build implements.
    pub fn current() -> Self {
        Self {
            state_features: STATE_FEATURES,
            state_encoder: STATE_WIDTHS.to_vec(),
            object_encoder: OBJECT_WIDTH,
            predictor: PREDICTOR_WIDTHS.to_vec(),
        }
    }
}

/// The per-feature affine map x ↦ (x − mean)/std of [Δd, ζ, θ, z], fitted on the training
/// split and stored with the weights. f is fed as is (it is 0 or 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalization {
    /// Means of [Δd, ζ, θ, z].
    pub mean: [f64; 4],
    /// Standard deviations of [Δd, ζ, θ, z] (each > 0).
    pub std: [f64; 4],
}

impl Normalization {
    /// The identity map.
    pub fn identity() -> Self {
        Self {
            mean: [0.0; 4],
            std: [1.0; 4],
        }
    }

    /// Mean and (population) standard deviation of each feature; a constant feature gets
    /// std 1 so the map stays finite.
    pub fn fit<'a>(inputs: impl IntoIterator<Item = &'a SrmInput>) -> Result<Self> {
        let mut n = 0usize;
        let mut sum = [0.0f64; 4];
        let mut sq = [0.0f64; 4];
        for x in inputs {
            let v = state_features(x);
            for k in 0..4 {
                sum[k] += v[k];
                sq[k] += v[k] * v[k];
            }
            n += 1;
        }
        if n == 0 {
            return Err(invalid("normalization", "at least one sample", 0));
        }
        let nf = n as f64;
        let mut out = Self::identity();
        for k in 0..4 {
            let m = sum[k] / nf;
            let var = (sq[k] / nf - m * m).max(0.0);
            out.mean[k] = m;
            out.std[k] = if var.sqrt() > 1e-9 { var.sqrt() } else { 1.0 };
        }
        out.validate()?;
        Ok(out)
    }

    /// Checks that every mean is finite and every std finite and positive.
    pub fn validate(&self) -> Result<()> {
        for k in 0..4 {
            if !self.mean[k].is_finite() {
                return Err(invalid("normalization.mean", "finite", Num(self.mean[k])));
            }
            if !(self.std[k].is_finite() && self.std[k] > 0.0) {
                return Err(invalid(
                    "normalization.std",
                    "finite and > 0",
                    Num(self.std[k]),
                ));
            }
        }
        Ok(())
    }

    /// The normalised state features of `input`, as the network reads them. The candle and
    /// the frozen forward both call this, so their inputs are bitwise equal.
    #[inline]
    pub fn apply(&self, input: &SrmInput) -> [f32; 4] {
        let v = state_features(input);
        std::array::from_fn(|k| ((v[k] - self.mean[k]) / self.std[k]) as f32)
    }
}

/// [Δd, ζ, θ, z] of an SRM input.
#[inline]
fn state_features(x: &SrmInput) -> [f64; 4] {
    [x.range_m, x.aspect_deg, x.tilt_deg, x.zoom]
}

/// The SRM in candle: trainable variables in [`parameter_specs`] order and the input map.
#[derive(Debug)]
pub struct Srm {
    vars: Vec<Var>,
    norm: Normalization,
}

impl Srm {
    /// A freshly initialised network: every weight and bias ~ U(−1/√fan_in, 1/√fan_in)
    /// (PyTorch's `nn.Linear` default), drawn layer by layer, weights row-major then biases,
    /// from a PCG stream seeded with `seed`.
    pub fn init(norm: Normalization, seed: u64) -> Result<Self> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let mut weights = Vec::with_capacity(2 * LAYERS.len());
        for l in LAYERS {
            let bound = 1.0 / (l.inputs as f64).sqrt();
            let mut draw = |n: usize| -> Vec<f32> {
                (0..n)
                    .map(|_| ((rng.random::<f64>() * 2.0 - 1.0) * bound) as f32)
                    .collect()
            };
            weights.push(draw(l.outputs * l.inputs));
            weights.push(draw(l.outputs));
        }
        Self::from_weights(norm, weights)
    }

    /// A network from its parameters in [`parameter_specs`] order, each row-major.
    pub fn from_weights(norm: Normalization, weights: Vec<Vec<f32>>) -> Result<Self> {
        norm.validate()?;
        let specs = parameter_specs();
        if weights.len() != specs.len() {
            return Err(invalid(
                "weights",
                &format!("{} tensors", specs.len()),
                weights.len(),
            ));
        }
        let mut vars = Vec::with_capacity(specs.len());
        for ((name, shape), w) in specs.iter().zip(weights) {
            let n: usize = shape.iter().product();
            if w.len() != n {
                return Err(invalid(name, &format!("{n} values {shape:?}"), w.len()));
            }
            if let Some(bad) = w.iter().find(|v| !v.is_finite()) {
                return Err(invalid(name, "finite values", Num(bad)));
            }
            let t = Tensor::from_vec(w, shape.as_slice(), &Device::Cpu)?;
            vars.push(Var::from_tensor(&t)?);
        }
        Ok(Self { vars, norm })
    }

    /// The input normalisation.
    pub fn normalization(&self) -> &Normalization {
        &self.norm
    }

    /// The trainable variables in [`parameter_specs`] order.
    pub fn vars(&self) -> &[Var] {
        &self.vars
    }

    /// Copies of the parameters in [`parameter_specs`] order, each row-major.
    pub fn weights(&self) -> Result<Vec<Vec<f32>>> {
        self.vars
            .iter()
            .map(|v| Ok(v.as_tensor().flatten_all()?.to_vec1::<f32>()?))
            .collect()
    }

    /// Overwrites the parameters (e.g. to restore a snapshot); shapes must match.
    pub fn set_weights(&self, weights: &[Vec<f32>]) -> Result<()> {
        if weights.len() != self.vars.len() {
            return Err(invalid(
                "weights",
                &format!("{} tensors", self.vars.len()),
                weights.len(),
            ));
        }
        for (v, w) in self.vars.iter().zip(weights) {
            let t = Tensor::from_slice(w, v.shape(), &Device::Cpu)?;
            v.set(&t)?;
        }
        Ok(())
    }

    /// A 64-bit FNV-1a hash of every parameter's name, shape and f32 bits, as 16 hex digits:
    /// identifies the weights in the checkpoint's JSON (not a cryptographic digest).
    pub fn weights_hash(&self) -> Result<String> {
        Ok(weights_hash(&self.weights()?))
    }

    /// Input tensors for `inputs`: the normalised state features (B, 4) and f (B, 1).
    pub fn input_tensors(&self, inputs: &[SrmInput]) -> Result<(Tensor, Tensor)> {
        let mut state = Vec::with_capacity(inputs.len() * STATE_FEATURES);
        let mut flag = Vec::with_capacity(inputs.len());
        for x in inputs {
            state.extend_from_slice(&self.norm.apply(x));
            flag.push(x.flag as f32);
        }
        let b = inputs.len();
        Ok((
            Tensor::from_vec(state, (b, STATE_FEATURES), &Device::Cpu)?,
            Tensor::from_vec(flag, (b, 1), &Device::Cpu)?,
        ))
    }

    /// p for a batch: `state` (B, 4) normalised, `flag` (B, 1); returns (B,). Every layer
    /// is the kernels' fused linear op (each output one fixed-order fused multiply-add
    /// chain), and the two-way softmax's class 1 is σ(l₁ − l₀) with the kernels' own
    /// exponential: the same bits on every machine.
    pub fn forward(&self, state: &Tensor, flag: &Tensor) -> Result<Tensor> {
        let layer = |i: usize, x: &Tensor| -> Result<Tensor> {
            Ok(ops::linear(
                x,
                self.vars[2 * i].as_tensor(),
                self.vars[2 * i + 1].as_tensor(),
            )?)
        };
        let mut h = state.clone();
        for i in 0..3 {
            h = layer(i, &h)?.relu()?;
        }
        let o = layer(3, flag)?.relu()?;
        let mut x = Tensor::cat(&[&h, &o], 1)?;
        x = layer(4, &x)?.relu()?;
        x = layer(5, &x)?.relu()?;
        let logits = layer(6, &x)?;
        // softmax over two classes, class 1: e^l₁/(e^l₀ + e^l₁) = σ(l₁ − l₀)
        let d = (logits.narrow(1, 1, 1)? - logits.narrow(1, 0, 1)?)?;
        Ok(ops::sigmoid_op(&d)?.squeeze(1)?)
    }

    /// p for each input, through candle, in chunks of 256 rows (the kernels run on the
    /// calling thread, so the result does not depend on the thread count).
    pub fn predict(&self, inputs: &[SrmInput]) -> Result<Vec<f32>> {
        let mut out = Vec::with_capacity(inputs.len());
        for chunk in inputs.chunks(256) {
            let (s, f) = self.input_tensors(chunk)?;
            let p = self.forward(&s, &f)?.detach();
            out.extend(p.to_dtype(DType::F32)?.to_vec1::<f32>()?);
        }
        Ok(out)
    }
}

/// The hash of [`Srm::weights_hash`] for parameters in [`parameter_specs`] order.
pub fn weights_hash(weights: &[Vec<f32>]) -> String {
    const PRIME: u64 = 0x0000_0100_0000_01B3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(PRIME);
        }
    };
    for ((name, shape), w) in parameter_specs().iter().zip(weights) {
        eat(name.as_bytes());
        for d in shape {
            eat(&(*d as u64).to_le_bytes());
        }
        for v in w {
            eat(&v.to_bits().to_le_bytes());
        }
    }
    format!("{h:016x}")
}

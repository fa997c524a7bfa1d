//! The frozen SRM: the trained network's forward pass in plain Rust on fixed-size `f32`
//! arrays, for the simulator's hot path (docs/MODEL.md §5; the target is ≤ 1 µs a sample, §0).
//!
//! No candle, no allocation per call, every loop bound a compile-time constant so the
//! compiler unrolls and vectorises them. Weights are stored transposed (`[inputs][outputs]`),
//! so each layer is a sequence of `y += x_i · row_i` over contiguous rows. Because f is 0 or
//! 1, the object encoder and its share of the predictor's first layer are folded into one
//! bias vector per value of f at build time; any other f takes the general path.

use aerotrack_sim::{RecognitionQuery, Recognizer, SrmInput};

use crate::error::{Result, invalid};
use crate::model::{
    JOINED, LAYERS, Normalization, OBJECT_WIDTH, PREDICTOR_WIDTHS, STATE_FEATURES, STATE_WIDTHS,
    Srm, parameter_specs,
};

const S0: usize = STATE_WIDTHS[0];
const S1: usize = STATE_WIDTHS[1];
const S2: usize = STATE_WIDTHS[2];
const P0: usize = PREDICTOR_WIDTHS[0];
const P1: usize = PREDICTOR_WIDTHS[1];
const P2: usize = PREDICTOR_WIDTHS[2];

/// A dense layer with transposed weights: `wt[i][o]` is the weight from input i to output o.
#[derive(Clone, Debug, PartialEq)]
struct Dense<const I: usize, const O: usize> {
    wt: [[f32; O]; I],
    b: [f32; O],
}

impl<const I: usize, const O: usize> Dense<I, O> {
    /// From a PyTorch-style row-major `[O][I]` weight restricted to input columns
    /// `col0..col0 + I` of a matrix with `cols` columns, and its bias.
    fn from_rows(w: &[f32], cols: usize, col0: usize, b: &[f32]) -> Self {
        let mut wt = [[0.0f32; O]; I];
        for (i, row) in wt.iter_mut().enumerate() {
            for (o, v) in row.iter_mut().enumerate() {
                *v = w[o * cols + col0 + i];
            }
        }
        let mut bias = [0.0f32; O];
        bias.copy_from_slice(&b[..O]);
        Self { wt, b: bias }
    }

    /// `acc + Wx` (no bias).
    #[inline(always)]
    fn accumulate(&self, x: &[f32; I], mut acc: [f32; O]) -> [f32; O] {
        for (xi, row) in x.iter().zip(&self.wt) {
            for (a, w) in acc.iter_mut().zip(row) {
                *a += xi * w;
            }
        }
        acc
    }

    /// ReLU(Wx + b).
    #[inline(always)]
    fn relu(&self, x: &[f32; I]) -> [f32; O] {
        relu(self.accumulate(x, self.b))
    }
}

#[inline(always)]
fn relu<const N: usize>(mut v: [f32; N]) -> [f32; N] {
    for x in &mut v {
        *x = x.max(0.0);
    }
    v
}

/// The trained SRM as plain arrays; implements [`Recognizer`] from the SRM input alone
/// (`query.truth` is never read).
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenSrm {
    norm: Normalization,
    s0: Dense<STATE_FEATURES, S0>,
    s1: Dense<S0, S1>,
    s2: Dense<S1, S2>,
    object: Dense<1, OBJECT_WIDTH>,
    /// The state-encoder columns of `predictor.0` (bias unused: see `p0_bias`).
    p0_state: Dense<S2, P0>,
    /// The object-encoder columns of `predictor.0`.
    p0_object: Dense<OBJECT_WIDTH, P0>,
    /// `predictor.0`'s bias plus its object-encoder term for f = 0 and f = 1.
    p0_bias: [[f32; P0]; 2],
    p1: Dense<P0, P1>,
    p2: Dense<P1, P2>,
}

impl FrozenSrm {
    /// The frozen copy of a candle network.
    pub fn from_srm(srm: &Srm) -> Result<Self> {
        Self::from_weights(srm.normalization().clone(), &srm.weights()?)
    }

    /// From parameters in [`parameter_specs`] order (row-major, PyTorch-style shapes).
    pub fn from_weights(norm: Normalization, weights: &[Vec<f32>]) -> Result<Self> {
        norm.validate()?;
        let specs = parameter_specs();
        if weights.len() != specs.len() {
            return Err(invalid(
                "weights",
                &format!("{} tensors", specs.len()),
                weights.len(),
            ));
        }
        for ((name, shape), w) in specs.iter().zip(weights) {
            let n: usize = shape.iter().product();
            if w.len() != n {
                return Err(invalid(name, &format!("{n} values {shape:?}"), w.len()));
            }
        }
        let w = |k: usize| weights[2 * k].as_slice();
        let b = |k: usize| weights[2 * k + 1].as_slice();
        let cols = |k: usize| LAYERS[k].inputs;
        let object = Dense::from_rows(w(3), cols(3), 0, b(3));
        let p0_state = Dense::from_rows(w(4), JOINED, 0, b(4));
        let p0_object = Dense::<OBJECT_WIDTH, P0>::from_rows(w(4), JOINED, S2, b(4));
        let mut frozen = Self {
            norm,
            s0: Dense::from_rows(w(0), cols(0), 0, b(0)),
            s1: Dense::from_rows(w(1), cols(1), 0, b(1)),
            s2: Dense::from_rows(w(2), cols(2), 0, b(2)),
            object,
            p0_state,
            p0_object,
            p0_bias: [[0.0; P0]; 2],
            p1: Dense::from_rows(w(5), cols(5), 0, b(5)),
            p2: Dense::from_rows(w(6), cols(6), 0, b(6)),
        };
        frozen.p0_bias = [frozen.p0_bias_for(0.0), frozen.p0_bias_for(1.0)];
        Ok(frozen)
    }

    /// `predictor.0`'s bias plus the object encoder's contribution for flag `f`.
    #[inline]
    fn p0_bias_for(&self, f: f32) -> [f32; P0] {
        let o = self.object.relu(&[f]);
        self.p0_object.accumulate(&o, self.p0_state.b)
    }

    /// The input normalisation.
    pub fn normalization(&self) -> &Normalization {
        &self.norm
    }

    /// The recognition probability p ∈ [0, 1] of one SRM input. A non-finite input still
    /// gives a p in [0, 1], never NaN (ReLU's `max` maps NaN to 0), so a reward built on it
    /// stays finite.
    #[inline]
    pub fn predict(&self, input: &SrmInput) -> f64 {
        let x = self.norm.apply(input);
        let h = self.s2.relu(&self.s1.relu(&self.s0.relu(&x)));
        let f = input.flag as f32;
        let bias = if f == 0.0 {
            self.p0_bias[0]
        } else if f == 1.0 {
            self.p0_bias[1]
        } else {
            self.p0_bias_for(f)
        };
        let y0 = relu(self.p0_state.accumulate(&h, bias));
        let y1 = self.p1.relu(&y0);
        let logits = self.p2.accumulate(&y1, self.p2.b);
        // softmax over two classes, class 1: 1 / (1 + exp(l0 − l1)).
        let d = f64::from(logits[0]) - f64::from(logits[1]);
        #[allow(clippy::disallowed_methods)] // TODO(issue 15): libm::exp (CPU-independent bits)
        let p = 1.0 / (1.0 + d.exp());
        if p.is_nan() { 0.0 } else { p }
    }
}

impl Recognizer for FrozenSrm {
    fn probability(&self, query: &RecognitionQuery) -> f64 {
        self.predict(&query.srm)
    }

    fn probability_batch(&self, queries: &[RecognitionQuery], out: &mut [f64]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = self.predict(&q.srm);
        }
    }
}

//! A detector's score made a probability: Platt scaling (Platt 1999), p = σ(a·logit(s) + b)
//! with a and b fitted by maximum likelihood on held-out detections (each a true or a false
//! positive), and the expected calibration error that judges it on other frames.
//!
//! The fit is Newton's method on the two parameters from (1, 0), the identity, with a step
//! halved until the log-likelihood does not fall, in a fixed order; the same inputs give the
//! same bits.

use crate::math::{sigmoid, softplus};

/// The smallest and largest score the logit is taken of (so a score of 0 or 1 stays finite).
const EDGE: f64 = 1e-6;

fn logit(s: f64) -> f64 {
    let s = s.clamp(EDGE, 1.0 - EDGE);
    libm::log(s / (1.0 - s))
}

/// A fitted Platt scaling.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Platt {
    /// The logit's slope.
    pub a: f64,
    /// The offset.
    pub b: f64,
}

impl Platt {
    /// The identity (a = 1, b = 0): the score itself.
    pub const IDENTITY: Platt = Platt { a: 1.0, b: 0.0 };

    /// The calibrated probability of a score.
    pub fn apply(&self, s: f64) -> f64 {
        sigmoid(self.a * logit(s) + self.b)
    }

    /// The mean log-likelihood of `labels` given `scores` under this scaling.
    pub fn log_likelihood(&self, scores: &[f64], labels: &[bool]) -> f64 {
        let n = scores.len().max(1) as f64;
        scores
            .iter()
            .zip(labels)
            .map(|(&s, &y)| {
                let z = self.a * logit(s) + self.b;
                // log σ(z) = −softplus(−z), log(1 − σ(z)) = −softplus(z)
                if y { -softplus(-z) } else { -softplus(z) }
            })
            .sum::<f64>()
            / n
    }

    /// The maximum-likelihood scaling of `scores` with `labels` (true: a true positive);
    /// the identity when both classes are not present (nothing to fit).
    pub fn fit(scores: &[f64], labels: &[bool]) -> Platt {
        let has = |c: bool| labels.contains(&c);
        if scores.len() != labels.len() || !has(true) || !has(false) {
            return Platt::IDENTITY;
        }
        let x: Vec<f64> = scores.iter().map(|&s| logit(s)).collect();
        let mut p = Platt::IDENTITY;
        let mut ll = p.log_likelihood(scores, labels);
        for _ in 0..100 {
            // gradient and Hessian of the summed log-likelihood in (a, b)
            let (mut ga, mut gb, mut haa, mut hab, mut hbb) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (&xi, &y) in x.iter().zip(labels) {
                let q = sigmoid(p.a * xi + p.b);
                let r = f64::from(u8::from(y)) - q;
                let w = q * (1.0 - q);
                ga += r * xi;
                gb += r;
                haa += w * xi * xi;
                hab += w * xi;
                hbb += w;
            }
            // a small ridge keeps the step finite on separable data
            let (haa, hbb) = (haa + 1e-9, hbb + 1e-9);
            let det = haa * hbb - hab * hab;
            if det <= 0.0 {
                break;
            }
            let (da, db) = ((hbb * ga - hab * gb) / det, (haa * gb - hab * ga) / det);
            let mut t = 1.0;
            let mut moved = false;
            while t > 1e-8 {
                let next = Platt {
                    a: p.a + t * da,
                    b: p.b + t * db,
                };
                let l = next.log_likelihood(scores, labels);
                if l >= ll {
                    moved = (next.a - p.a).abs() + (next.b - p.b).abs() > 1e-12;
                    p = next;
                    ll = l;
                    break;
                }
                t /= 2.0;
            }
            if !moved {
                break;
            }
        }
        p
    }
}

/// The expected calibration error of `probs` against `labels` over `bins` equal-width bins
/// of the probability: Σ over bins of (count / n) · |mean label − mean probability|
/// (0 for no input).
pub fn expected_calibration_error(probs: &[f64], labels: &[bool], bins: usize) -> f64 {
    let bins = bins.max(1);
    let mut count = vec![0usize; bins];
    let mut sum_p = vec![0.0f64; bins];
    let mut sum_y = vec![0.0f64; bins];
    for (&p, &y) in probs.iter().zip(labels) {
        let k = ((p.clamp(0.0, 1.0) * bins as f64) as usize).min(bins - 1);
        count[k] += 1;
        sum_p[k] += p;
        sum_y[k] += f64::from(u8::from(y));
    }
    let n = probs.len().min(labels.len());
    if n == 0 {
        return 0.0;
    }
    (0..bins)
        .filter(|&k| count[k] > 0)
        .map(|k| (sum_y[k] - sum_p[k]).abs() / n as f64)
        .sum()
}

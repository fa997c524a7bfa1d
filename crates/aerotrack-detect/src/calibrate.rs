//! A detector's score made a probability: Platt scaling (Platt 1999), p = σ(a·logit(s) + b)
//! with a and b fitted by maximum likelihood on held-out detections (each a true or a false
//! positive); [`ZoomCalibration`], the same with the camera's zoom as a second input (the
//! detector's `detector_p`); and the expected calibration error that judges them on other
//! frames.
//!
//! Each fit is Newton's method from the identity, with a step halved until the
//! log-likelihood does not fall, in a fixed order; the same inputs give the same bits.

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

/// The zoom as the calibration reads it: log₂(zoom / 50) / 3, so that the paper's 50×
/// start is 0 and 400× is 1 (1× is −1.88).
fn zoom_feature(zoom: f64) -> f64 {
    libm::log2(zoom.max(1e-3) / 50.0) / 3.0
}

/// The zooms where [`ZoomCalibration`]'s offset may bend: 5×, 20× (where the detector's
/// training frames start), 30×, 50× (the paper's start), 100×, 200×.
pub const KNOTS: [f64; 6] = [5.0, 20.0, 30.0, 50.0, 100.0, 200.0];

/// A score-to-probability scaling that also reads the camera's zoom: p = σ(w · φ) with
/// φ = (1, x, u, x·u, (u − u₁)₊, …, (u − u₆)₊), x the score's logit, u the zoom's feature
/// (log₂(zoom / 50) / 3) and uₖ that of the k-th of [`KNOTS`]: a logistic regression whose
/// offset is a continuous piecewise-linear function of log zoom. Platt scaling is its
/// special case without u. The zoom matters because a score means different things at
/// different focal lengths: under 20× the vehicle is a few pixels and a box scoring 0.5 is
/// rarely it; above 50× it mostly is (docs/MODEL.md §8). The zoom is in the agent's
/// observation, so the probability stays truth-free; the hinges follow the sharp rise
/// between 20× and 30× where a polynomial in u cannot (measured: a cubic left the 20–45×
/// band 0.12 low), and the offset stays continuous, without the steps a zoom-band table
/// would put into the reward.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ZoomCalibration {
    /// The constant.
    pub bias: f64,
    /// The score's logit.
    pub score: f64,
    /// The zoom's feature u.
    pub zoom: f64,
    /// The logit times u.
    pub score_by_zoom: f64,
    /// The change of the offset's slope in u at each of [`KNOTS`].
    pub hinges: [f64; KNOTS.len()],
}

/// The number of features of [`ZoomCalibration`].
const FEATURES: usize = 4 + KNOTS.len();

/// The ridge on every weight of the fit's objective (per detection), so that a design
/// without spread in one feature (every frame at one zoom) still has one optimum.
const RIDGE: f64 = 1e-6;

impl ZoomCalibration {
    /// The identity: the score itself at every zoom.
    pub const IDENTITY: ZoomCalibration = ZoomCalibration {
        bias: 0.0,
        score: 1.0,
        zoom: 0.0,
        score_by_zoom: 0.0,
        hinges: [0.0; KNOTS.len()],
    };

    fn weights(&self) -> [f64; FEATURES] {
        let mut w = [0.0; FEATURES];
        w[..4].copy_from_slice(&[self.bias, self.score, self.zoom, self.score_by_zoom]);
        w[4..].copy_from_slice(&self.hinges);
        w
    }

    fn from_weights(w: [f64; FEATURES]) -> ZoomCalibration {
        let mut hinges = [0.0; KNOTS.len()];
        hinges.copy_from_slice(&w[4..]);
        ZoomCalibration {
            bias: w[0],
            score: w[1],
            zoom: w[2],
            score_by_zoom: w[3],
            hinges,
        }
    }

    fn features(s: f64, zoom: f64) -> [f64; FEATURES] {
        let (x, u) = (logit(s), zoom_feature(zoom));
        let mut f = [0.0; FEATURES];
        f[..4].copy_from_slice(&[1.0, x, u, x * u]);
        for (h, &k) in f[4..].iter_mut().zip(&KNOTS) {
            *h = (u - zoom_feature(k)).max(0.0);
        }
        f
    }

    /// The calibrated probability of a score at a zoom.
    pub fn apply(&self, s: f64, zoom: f64) -> f64 {
        sigmoid(dot(&self.weights(), &Self::features(s, zoom)))
    }

    /// The mean log-likelihood of `labels` given `scores` at `zooms` (hard labels).
    pub fn log_likelihood(&self, scores: &[f64], zooms: &[f64], labels: &[bool]) -> f64 {
        let targets: Vec<f64> = labels.iter().map(|&y| f64::from(u8::from(y))).collect();
        let x: Vec<[f64; FEATURES]> = scores
            .iter()
            .zip(zooms)
            .map(|(&s, &z)| Self::features(s, z))
            .collect();
        objective(&self.weights(), &x, &targets, 0.0)
    }

    /// The maximum-likelihood fit of `labels` (true: the detection is the vehicle) on
    /// `scores` at `zooms`, with Platt's targets: (N₊ + 1)/(N₊ + 2) for a positive and
    /// 1/(N₋ + 2) for a negative, which keeps the fit finite on separable data and gives
    /// a small probability, not 0, where no detection was right; a ridge of 1e-6. Newton's
    /// method from the identity, the step halved until the objective does not fall, in a
    /// fixed order: the same inputs give the same bits. The identity for no input or
    /// inputs of unequal lengths.
    pub fn fit(scores: &[f64], zooms: &[f64], labels: &[bool]) -> ZoomCalibration {
        if scores.is_empty() || scores.len() != labels.len() || zooms.len() != labels.len() {
            return ZoomCalibration::IDENTITY;
        }
        let positives = labels.iter().filter(|&&y| y).count() as f64;
        let negatives = labels.len() as f64 - positives;
        let (hi, lo) = (
            (positives + 1.0) / (positives + 2.0),
            1.0 / (negatives + 2.0),
        );
        let t: Vec<f64> = labels.iter().map(|&y| if y { hi } else { lo }).collect();
        let x: Vec<[f64; FEATURES]> = scores
            .iter()
            .zip(zooms)
            .map(|(&s, &z)| Self::features(s, z))
            .collect();
        Self::from_weights(newton(&x, &t))
    }
}

fn dot(a: &[f64; FEATURES], b: &[f64; FEATURES]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p * q).sum()
}

/// The mean log-likelihood of soft targets `t` under σ(w·x), less `ridge`·|w|²/2.
fn objective(w: &[f64; FEATURES], x: &[[f64; FEATURES]], t: &[f64], ridge: f64) -> f64 {
    let n = x.len().max(1) as f64;
    let ll = x
        .iter()
        .zip(t)
        .map(|(xi, &ti)| {
            let z = dot(w, xi);
            // t·log σ(z) + (1 − t)·log(1 − σ(z))
            -ti * softplus(-z) - (1.0 - ti) * softplus(z)
        })
        .sum::<f64>()
        / n;
    ll - 0.5 * ridge * dot(w, w)
}

/// Maximises [`objective`] with the ridge by Newton's method from the identity.
fn newton(x: &[[f64; FEATURES]], t: &[f64]) -> [f64; FEATURES] {
    let n = x.len() as f64;
    let mut w = ZoomCalibration::IDENTITY.weights();
    let mut best = objective(&w, x, t, RIDGE);
    for _ in 0..100 {
        let mut g = [0.0; FEATURES];
        let mut h = [[0.0; FEATURES]; FEATURES];
        for (xi, &ti) in x.iter().zip(t) {
            let q = sigmoid(dot(&w, xi));
            let (r, v) = (ti - q, q * (1.0 - q));
            for i in 0..FEATURES {
                g[i] += r * xi[i] / n;
                for j in 0..FEATURES {
                    h[i][j] += v * xi[i] * xi[j] / n;
                }
            }
        }
        for i in 0..FEATURES {
            g[i] -= RIDGE * w[i];
            h[i][i] += RIDGE;
        }
        let Some(d) = solve(h, g) else { break };
        let mut step = 1.0;
        let mut moved = false;
        while step > 1e-8 {
            let mut next = w;
            for i in 0..FEATURES {
                next[i] += step * d[i];
            }
            let value = objective(&next, x, t, RIDGE);
            if value >= best {
                moved = next.iter().zip(&w).map(|(a, b)| (a - b).abs()).sum::<f64>() > 1e-12;
                w = next;
                best = value;
                break;
            }
            step /= 2.0;
        }
        if !moved {
            break;
        }
    }
    w
}

/// Solves `a·d = b` by Gaussian elimination with partial pivoting (rows in order, the
/// first largest pivot); `None` for a singular matrix.
fn solve(mut a: [[f64; FEATURES]; FEATURES], mut b: [f64; FEATURES]) -> Option<[f64; FEATURES]> {
    for col in 0..FEATURES {
        let mut pivot = col;
        for row in col + 1..FEATURES {
            if a[row][col].abs() > a[pivot][col].abs() {
                pivot = row;
            }
        }
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (upper, lower) = a.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        let (b_upper, b_lower) = b.split_at_mut(col + 1);
        for (row, b_row) in lower.iter_mut().zip(b_lower) {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            *b_row -= f * b_upper[col];
        }
    }
    let mut d = [0.0; FEATURES];
    for col in (0..FEATURES).rev() {
        let rest: f64 = (col + 1..FEATURES).map(|k| a[col][k] * d[k]).sum();
        d[col] = (b[col] - rest) / a[col][col];
    }
    Some(d)
}

/// The zoom bands a calibration is judged in: under 5×, 5–20×, 20–45×, 45–55× (the paper's
/// 50× start), 55–100×, 100–200×, 200–400×.
pub const ZOOM_BANDS: [(f64, f64); 7] = [
    (0.0, 5.0),
    (5.0, 20.0),
    (20.0, 45.0),
    (45.0, 55.0),
    (55.0, 100.0),
    (100.0, 200.0),
    (200.0, f64::MAX),
];

/// How the held-out top boxes of one zoom band come out.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandRow {
    /// The band's lower and upper zoom.
    pub band: (f64, f64),
    /// Held-out frames in it with a box.
    pub frames: usize,
    /// The share of them whose top box is the vehicle.
    pub vehicle_share: f64,
    /// The mean raw score, the mean under one Platt scaling, the mean under the zoom
    /// calibration: each should be `vehicle_share`.
    pub mean: [f64; 3],
}

/// Both scalings fitted on one set of top boxes and judged on another.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CalibrationReport {
    /// One Platt scaling over every zoom.
    pub platt: Platt,
    /// The zoom calibration (the detector's).
    pub zoom: ZoomCalibration,
    /// Top boxes fitted on, held out.
    pub counts: (usize, usize),
    /// The held-out expected calibration error (10 bins) of the raw score, the Platt
    /// scaling and the zoom calibration.
    pub ece: [f64; 3],
    /// Held-out top boxes that are the vehicle, that are a confuser.
    pub vehicle_confuser: (usize, usize),
    /// By zoom band ([`ZOOM_BANDS`]; bands without a frame left out).
    pub bands: Vec<BandRow>,
}

/// Fits one Platt scaling and the zoom calibration on `fit` and judges both on `held`.
pub fn calibration_report(
    fit: &[crate::metrics::TopBox],
    held: &[crate::metrics::TopBox],
) -> CalibrationReport {
    let scores: Vec<f64> = fit.iter().map(|t| t.score).collect();
    let zooms: Vec<f64> = fit.iter().map(|t| t.zoom).collect();
    let labels: Vec<bool> = fit.iter().map(|t| t.vehicle).collect();
    let platt = Platt::fit(&scores, &labels);
    let zoom = ZoomCalibration::fit(&scores, &zooms, &labels);
    let probs =
        |t: &crate::metrics::TopBox| [t.score, platt.apply(t.score), zoom.apply(t.score, t.zoom)];
    let truth: Vec<bool> = held.iter().map(|t| t.vehicle).collect();
    let ece = std::array::from_fn(|k| {
        let p: Vec<f64> = held.iter().map(|t| probs(t)[k]).collect();
        expected_calibration_error(&p, &truth, 10)
    });
    let bands = ZOOM_BANDS
        .iter()
        .filter_map(|&band| {
            let inside: Vec<_> = held
                .iter()
                .filter(|t| t.zoom >= band.0 && t.zoom < band.1)
                .collect();
            let n = inside.len() as f64;
            (!inside.is_empty()).then(|| BandRow {
                band,
                frames: inside.len(),
                vehicle_share: inside.iter().filter(|t| t.vehicle).count() as f64 / n,
                mean: std::array::from_fn(|k| inside.iter().map(|t| probs(t)[k]).sum::<f64>() / n),
            })
        })
        .collect();
    CalibrationReport {
        platt,
        zoom,
        counts: (fit.len(), held.len()),
        ece,
        vehicle_confuser: (
            held.iter().filter(|t| t.vehicle).count(),
            held.iter().filter(|t| t.confuser).count(),
        ),
        bands,
    }
}

impl std::fmt::Display for CalibrationReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let z = &self.zoom;
        writeln!(
            f,
            "top box: Platt a {:.3} b {:.3}; zoom calibration bias {:.3} score {:.3} zoom {:.3} score·zoom {:.3} hinges at {KNOTS:?}x {:.3?}; fitted on {} frames with a box",
            self.platt.a,
            self.platt.b,
            z.bias,
            z.score,
            z.zoom,
            z.score_by_zoom,
            z.hinges,
            self.counts.0
        )?;
        writeln!(
            f,
            "held out: {} frames with a box, the top box the vehicle in {}, a confuser in {}; ECE raw {:.4}, Platt {:.4}, by zoom {:.4}",
            self.counts.1,
            self.vehicle_confuser.0,
            self.vehicle_confuser.1,
            self.ece[0],
            self.ece[1],
            self.ece[2]
        )?;
        for b in &self.bands {
            writeln!(
                f,
                "  zoom {:>3.0}-{:<4.0} {:4} frames: top box the vehicle {:.3}; mean p raw {:.3}, Platt {:.3}, by zoom {:.3}",
                b.band.0,
                b.band.1.min(400.0),
                b.frames,
                b.vehicle_share,
                b.mean[0],
                b.mean[1],
                b.mean[2]
            )?;
        }
        Ok(())
    }
}

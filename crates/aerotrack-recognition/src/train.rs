//! Supervised training of the SRM on teacher labels (paper §3.2): L1 loss
//! mean |p − p̄|, Adam (weight decay 0), gradient-norm clipping at 0.5,
//! lr_e = lr_0 / (1 + 0.02·e), 30 epochs, seeded shuffles.
//!
//! A NaN or infinite loss or gradient norm stops training with
//! [`SrmError::NonFinite`]; the network is put back to the weights it had at the end of the
//! last completed epoch, so the caller still holds a usable model.

use aerotrack_sim::geometry::Num;
use aerotrack_sim::seed::{derive_seed, name_hash};
use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::data::{SampleKind, SrmSample, shuffle};
use crate::error::{Result, SrmError, invalid};
use crate::model::{STATE_FEATURES, Srm};

/// Training settings. `Default` is the documented schedule of `docs/MODEL.md` §5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Passes over the training split (paper §3.2: converged after 30).
    pub epochs: usize,
    /// Minibatch size. Chosen: 128 (see the model notes for the sweep).
    pub batch_size: usize,
    /// lr_0 of lr_e = lr_0 / (1 + decay·e), e = 0 for the first epoch. Chosen: 3e-3.
    pub lr0: f64,
    /// The decay of the schedule (paper §3.2: 0.02).
    pub lr_decay: f64,
    /// Largest global L2 norm of the gradient; larger ones are scaled down to it (paper
    /// §3.2: 0.5).
    pub clip_norm: f64,
    /// Share of the episodes held out for validation (90/10 split).
    pub val_fraction: f64,
    /// Root seed of the weight initialisation and the minibatch shuffles.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            epochs: 30,
            batch_size: 128,
            lr0: 3e-3,
            lr_decay: 0.02,
            clip_norm: 0.5,
            val_fraction: 0.1,
            seed: 0,
        }
    }
}

impl TrainConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        if !(1..=100_000).contains(&self.epochs) {
            return Err(invalid("train.epochs", "in [1, 100000]", self.epochs));
        }
        if !(1..=1_000_000).contains(&self.batch_size) {
            return Err(invalid(
                "train.batch_size",
                "in [1, 1000000]",
                self.batch_size,
            ));
        }
        // Any finite positive lr_0 is accepted: a diverging run is stopped by the NaN check.
        if !(self.lr0.is_finite() && self.lr0 > 0.0) {
            return Err(invalid("train.lr0", "finite and > 0", Num(self.lr0)));
        }
        if !(self.lr_decay.is_finite() && self.lr_decay >= 0.0) {
            return Err(invalid(
                "train.lr_decay",
                "finite and >= 0",
                Num(self.lr_decay),
            ));
        }
        if !(self.clip_norm.is_finite() && self.clip_norm > 0.0) {
            return Err(invalid(
                "train.clip_norm",
                "finite and > 0",
                Num(self.clip_norm),
            ));
        }
        if !(self.val_fraction > 0.0 && self.val_fraction < 1.0) {
            return Err(invalid(
                "train.val_fraction",
                "in (0, 1)",
                Num(self.val_fraction),
            ));
        }
        Ok(())
    }

    /// The learning rate of epoch `e` (0-based).
    pub fn lr(&self, e: usize) -> f64 {
        self.lr0 / (1.0 + self.lr_decay * e as f64)
    }

    /// The seed of the weight initialisation (a sub-stream of [`TrainConfig::seed`]).
    pub fn init_seed(&self) -> u64 {
        derive_seed(self.seed, name_hash("aerotrack-recognition/init"))
    }

    fn shuffle_seed(&self) -> u64 {
        derive_seed(self.seed, name_hash("aerotrack-recognition/shuffle"))
    }
}

/// One row of the learning curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochLog {
    /// Epochs completed (0: before training).
    pub epoch: usize,
    /// The learning rate the epoch used (0 for epoch 0).
    pub lr: f64,
    /// Mean minibatch L1 loss during the epoch (NaN for epoch 0).
    pub train_loss: f64,
    /// MAE on the training split after the epoch.
    pub train_mae: f64,
    /// MAE on the validation split after the epoch.
    pub val_mae: f64,
    /// Share of the epoch's steps whose gradient was clipped.
    pub clipped: f64,
}

impl EpochLog {
    /// The header of the per-epoch table that [`EpochLog`]'s `Display` prints rows of.
    pub const TABLE_HEADER: &'static str = "epoch        lr train_loss train_mae   val_mae clipped";
}

impl std::fmt::Display for EpochLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:>5} {:>9.2e} {:>10.5} {:>9.5} {:>9.5} {:>7.3}",
            self.epoch, self.lr, self.train_loss, self.train_mae, self.val_mae, self.clipped
        )
    }
}

/// The learning curve as CSV with a header.
pub fn epochs_csv(log: &[EpochLog]) -> String {
    let mut s = String::from("epoch,lr,train_loss,train_mae,val_mae,clipped\n");
    for e in log {
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            e.epoch, e.lr, e.train_loss, e.train_mae, e.val_mae, e.clipped
        ));
    }
    s
}

/// Checks that every input is finite, f is 0 or 1 and every label is in [0, 1].
pub fn validate_samples(samples: &[SrmSample]) -> Result<()> {
    for (index, s) in samples.iter().enumerate() {
        let i = &s.input;
        let cols: [(&'static str, f64); 4] = [
            ("range_m", i.range_m),
            ("aspect_deg", i.aspect_deg),
            ("tilt_deg", i.tilt_deg),
            ("zoom", i.zoom),
        ];
        for (field, v) in cols {
            if !v.is_finite() {
                return Err(SrmError::InvalidSample {
                    index,
                    field,
                    expected: "finite",
                    got: v,
                });
            }
        }
        if i.flag != 0.0 && i.flag != 1.0 {
            return Err(SrmError::InvalidSample {
                index,
                field: "flag",
                expected: "0 or 1",
                got: i.flag,
            });
        }
        if !(0.0..=1.0).contains(&s.label) {
            return Err(SrmError::InvalidSample {
                index,
                field: "teacher_p",
                expected: "in [0, 1]",
                got: s.label,
            });
        }
    }
    Ok(())
}

/// Both splits non-empty and valid.
fn check_splits(train: &[SrmSample], val: &[SrmSample]) -> Result<()> {
    if train.is_empty() || val.is_empty() {
        return Err(invalid(
            "train",
            "non-empty training and validation splits",
            format!("{} and {} samples", train.len(), val.len()),
        ));
    }
    validate_samples(train)?;
    validate_samples(val)
}

/// Samples as flat arrays: normalised state features (n × 4), f, and labels.
struct Table {
    state: Vec<f32>,
    flag: Vec<f32>,
    label: Vec<f32>,
}

impl Table {
    fn new(srm: &Srm, samples: &[SrmSample]) -> Self {
        let norm = srm.normalization();
        let mut t = Table {
            state: Vec::with_capacity(samples.len() * STATE_FEATURES),
            flag: Vec::with_capacity(samples.len()),
            label: Vec::with_capacity(samples.len()),
        };
        for s in samples {
            t.state.extend_from_slice(&norm.apply(&s.input));
            t.flag.push(s.input.flag as f32);
            t.label.push(s.label as f32);
        }
        t
    }

    fn len(&self) -> usize {
        self.flag.len()
    }
}

/// Mean absolute error of predictions against the samples' labels.
pub fn mae(predictions: &[f32], samples: &[SrmSample]) -> f64 {
    if samples.is_empty() {
        return f64::NAN;
    }
    let sum: f64 = predictions
        .iter()
        .zip(samples)
        .map(|(p, s)| (f64::from(*p) - s.label).abs())
        .sum();
    sum / samples.len() as f64
}

/// MAE per [`SampleKind`] as (kind, count, MAE), for the kinds present.
pub fn mae_by_kind(predictions: &[f32], samples: &[SrmSample]) -> Vec<(SampleKind, usize, f64)> {
    SampleKind::ALL
        .iter()
        .filter_map(|&k| {
            let (n, sum) = predictions
                .iter()
                .zip(samples)
                .filter(|(_, s)| s.kind == k)
                .fold((0usize, 0.0f64), |(n, sum), (p, s)| {
                    (n + 1, sum + (f64::from(*p) - s.label).abs())
                });
            (n > 0).then(|| (k, n, sum / n as f64))
        })
        .collect()
}

/// The MAE on `val` of the best constant predictor for L1 on `train`: its median label.
pub fn constant_baseline_mae(train: &[SrmSample], val: &[SrmSample]) -> f64 {
    let mut labels: Vec<f64> = train.iter().map(|s| s.label).collect();
    if labels.is_empty() {
        return f64::NAN;
    }
    labels.sort_by(f64::total_cmp);
    let median = labels[labels.len() / 2] as f32;
    mae(&vec![median; val.len()], val)
}

/// Trains an [`Srm`] with Adam, one epoch at a time, keeping a learning curve.
pub struct Trainer {
    srm: Srm,
    config: TrainConfig,
    optimizer: AdamW,
    rng: Pcg64Mcg,
    log: Vec<EpochLog>,
    good: Vec<Vec<f32>>,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("config", &self.config)
            .field("epochs_done", &self.epochs_done())
            .finish_non_exhaustive()
    }
}

impl Trainer {
    /// A trainer for `srm` (Adam with β = (0.9, 0.999), ε = 1e-8 and weight decay 0).
    pub fn new(srm: Srm, config: TrainConfig) -> Result<Self> {
        config.validate()?;
        let params = ParamsAdamW {
            lr: config.lr(0),
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            // Adam, not AdamW: candle's default weight decay is 0.01, the paper's Adam has none
            // (docs/MODEL.md §5).
            weight_decay: 0.0,
        };
        let optimizer = AdamW::new(srm.vars().to_vec(), params)?;
        let good = srm.weights()?;
        let rng = Pcg64Mcg::seed_from_u64(config.shuffle_seed());
        Ok(Self {
            srm,
            config,
            optimizer,
            rng,
            log: Vec::new(),
            good,
        })
    }

    /// The network (after an error: the last good weights).
    pub fn srm(&self) -> &Srm {
        &self.srm
    }

    /// The network, consuming the trainer.
    pub fn into_srm(self) -> Srm {
        self.srm
    }

    /// The settings.
    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    /// The learning curve so far (row 0 is before training).
    pub fn log(&self) -> &[EpochLog] {
        &self.log
    }

    /// Epochs completed.
    pub fn epochs_done(&self) -> usize {
        self.log.last().map_or(0, |e| e.epoch)
    }

    /// Runs the remaining epochs of the schedule on `train`, evaluating on `val` after each
    /// (and once before the first); `on_epoch` sees each row as it is logged.
    ///
    /// Every product and sum runs on the calling thread in the kernels' fixed order, so the
    /// weights are bitwise the same at any thread count and SIMD level.
    pub fn fit(
        &mut self,
        train: &[SrmSample],
        val: &[SrmSample],
        mut on_epoch: impl FnMut(&EpochLog),
    ) -> Result<()> {
        check_splits(train, val)?;
        if self.log.is_empty() {
            let row = self.evaluate(0, 0.0, f64::NAN, 0.0, train, val)?;
            on_epoch(&row);
        }
        let table = Table::new(&self.srm, train);
        while self.epochs_done() < self.config.epochs {
            let row = self.epoch(&table, train, val)?;
            on_epoch(&row);
        }
        Ok(())
    }

    /// Runs one more epoch (whatever the schedule's length) and returns its row; for
    /// stepping through training and for benchmarks. Unlike [`Trainer::fit`] it logs no
    /// epoch-0 row.
    pub fn run_epoch(&mut self, train: &[SrmSample], val: &[SrmSample]) -> Result<EpochLog> {
        check_splits(train, val)?;
        let table = Table::new(&self.srm, train);
        self.epoch(&table, train, val)
    }

    /// One pass over the training split.
    fn epoch(&mut self, t: &Table, train: &[SrmSample], val: &[SrmSample]) -> Result<EpochLog> {
        let e = self.epochs_done();
        let lr = self.config.lr(e);
        self.optimizer.set_learning_rate(lr);
        let mut order: Vec<usize> = (0..t.len()).collect();
        shuffle(&mut order, &mut self.rng);
        let bs = self.config.batch_size;
        let (mut state, mut flag, mut label) = (
            Vec::with_capacity(bs * STATE_FEATURES),
            Vec::with_capacity(bs),
            Vec::with_capacity(bs),
        );
        let (mut loss_sum, mut clipped, mut steps) = (0.0f64, 0usize, 0usize);
        for (batch, idx) in order.chunks(bs).enumerate() {
            state.clear();
            flag.clear();
            label.clear();
            for &i in idx {
                state.extend_from_slice(&t.state[i * STATE_FEATURES..(i + 1) * STATE_FEATURES]);
                flag.push(t.flag[i]);
                label.push(t.label[i]);
            }
            let b = idx.len();
            let xs = Tensor::from_slice(&state, (b, STATE_FEATURES), &Device::Cpu)?;
            let fs = Tensor::from_slice(&flag, (b, 1), &Device::Cpu)?;
            let ys = Tensor::from_slice(&label, b, &Device::Cpu)?;
            let p = self.srm.forward(&xs, &fs)?;
            // the kernels' fixed-order mean (candle's sum picks an AVX2 kernel at run time)
            let loss = aerotrack_kernels::ops::mean_all(&(p - ys)?.abs()?)?;
            let value = f64::from(loss.to_scalar::<f32>()?);
            if !value.is_finite() {
                return Err(self.diverged("loss", value, e + 1, batch));
            }
            let mut grads = loss.backward()?;
            let mut sq = 0.0f64;
            for v in self.srm.vars() {
                if let Some(g) = grads.get(v.as_tensor()) {
                    let g2 = aerotrack_kernels::ops::sum_all(&g.sqr()?)?;
                    sq += f64::from(g2.to_scalar::<f32>()?);
                }
            }
            let norm = sq.sqrt();
            if !norm.is_finite() {
                return Err(self.diverged("gradient norm", norm, e + 1, batch));
            }
            if norm > self.config.clip_norm {
                let scale = self.config.clip_norm / norm;
                for v in self.srm.vars() {
                    if let Some(g) = grads.get(v.as_tensor()) {
                        let scaled = (g * scale)?;
                        grads.insert(v.as_tensor(), scaled);
                    }
                }
                clipped += 1;
            }
            self.optimizer.step(&grads)?;
            loss_sum += value * b as f64;
            steps += 1;
        }
        let train_loss = loss_sum / t.len() as f64;
        let row = self.evaluate(
            e + 1,
            lr,
            train_loss,
            clipped as f64 / steps.max(1) as f64,
            train,
            val,
        )?;
        if !(row.train_mae.is_finite() && row.val_mae.is_finite()) {
            self.log.pop();
            return Err(self.diverged("loss", row.val_mae, e + 1, steps));
        }
        self.good = self.srm.weights()?;
        Ok(row)
    }

    fn evaluate(
        &mut self,
        epoch: usize,
        lr: f64,
        train_loss: f64,
        clipped: f64,
        train: &[SrmSample],
        val: &[SrmSample],
    ) -> Result<EpochLog> {
        let row = EpochLog {
            epoch,
            lr,
            train_loss,
            train_mae: mae(&self.srm.predict(&inputs(train))?, train),
            val_mae: mae(&self.srm.predict(&inputs(val))?, val),
            clipped,
        };
        self.log.push(row);
        Ok(row)
    }

    /// Restores the last good weights and builds the error.
    fn diverged(&mut self, what: &'static str, value: f64, epoch: usize, batch: usize) -> SrmError {
        if let Err(e) = self.srm.set_weights(&self.good) {
            return e;
        }
        SrmError::NonFinite {
            what,
            value,
            epoch,
            batch,
            restored_epoch: self.epochs_done(),
        }
    }
}

/// The SRM inputs of samples.
pub fn inputs(samples: &[SrmSample]) -> Vec<aerotrack_sim::SrmInput> {
    samples.iter().map(|s| s.input).collect()
}

//! The whole SRM pipeline: generate the data, split it by episode, fit the input
//! normalisation on the training split, train, and write the checkpoint, the CSVs and the
//! figures into one directory ([`run`]); and the one place that decides whether a
//! directory's SRM is reused or trained ([`ensure`]), which `train_srm`, `cargo xtask
//! reproduce` and the agent's training all call. [`ensure`] holds the output folder's lock
//! for the whole run, and the pipeline writes its output into a fresh generation of the
//! folder and commits it as a whole ([`aerotrack_files::Staging`]): a kill at any
//! instant leaves the previous SRM or the new one, complete.

use std::path::PathBuf;
use std::time::Instant;

use aerotrack_files::Reuse;
use aerotrack_sim::World;
use serde::{Deserialize, Serialize};

use crate::checkpoint::{self, CheckpointMeta};
use crate::data::{DataConfig, Dataset, SampleKind, generate};
use crate::error::{Result, SrmError, write_atomic};
use crate::figures;
use crate::model::{Normalization, Srm};
use crate::train::{
    EpochLog, TrainConfig, Trainer, constant_baseline_mae, epochs_csv, inputs, mae, mae_by_kind,
};

/// The validation MAE the SRM must reach (issue: ≤ 0.03 against the teacher).
pub const TARGET_MAE: f64 = 0.03;

/// The file in a checkpoint directory that holds the world the data came from.
pub const WORLD_FILE: &str = "world.toml";

/// What to generate and how to train, in which world, and where to write.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PipelineConfig {
    /// The data set.
    pub data: DataConfig,
    /// The training run.
    pub train: TrainConfig,
    /// The world whose stability scenarios the data come from.
    pub world: World,
    /// Output directory.
    pub out: PathBuf,
}

impl PipelineConfig {
    /// The paper's design (§3.2: 24,000 samples, 30 epochs) in `world` with one root `seed`
    /// for the data, the initialisation and the shuffles.
    pub fn paper(seed: u64, world: &World, out: impl Into<PathBuf>) -> Self {
        Self::new(24_000, 30, seed, world, out)
    }

    /// The default design with `samples` samples, `epochs` epochs and one root `seed` for the
    /// data, the initialisation and the shuffles, in `world`.
    pub fn new(
        samples: usize,
        epochs: usize,
        seed: u64,
        world: &World,
        out: impl Into<PathBuf>,
    ) -> Self {
        Self {
            data: DataConfig {
                samples,
                seed,
                ..DataConfig::default()
            },
            train: TrainConfig {
                epochs,
                seed,
                ..TrainConfig::default()
            },
            world: world.clone(),
            out: out.into(),
        }
    }

    /// Whether a checkpoint's metadata is this config's, trained to the end by the code of
    /// fingerprint `code`.
    pub fn matches(&self, meta: &CheckpointMeta, code: &str) -> bool {
        meta.data == self.data
            && meta.train == self.train
            && meta.epochs_done == self.train.epochs
            && meta.world_hash == self.world.hash()
            && meta.code == code
    }

    /// Checks the data and training settings, and that the data holds at least two
    /// episodes (one for each side of the split).
    pub fn validate(&self) -> Result<()> {
        self.data.validate()?;
        self.train.validate()?;
        if self.data.episodes() < 2 {
            return Err(SrmError::Invalid {
                field: "data.samples".into(),
                expected: format!(
                    "more than data.samples_per_episode = {} (two episodes at least)",
                    self.data.samples_per_episode
                ),
                got: self.data.samples.to_string(),
            });
        }
        Ok(())
    }
}

/// What a pipeline run produced.
#[derive(Clone, Debug)]
pub struct PipelineReport {
    /// The learning curve (row 0 before training).
    pub log: Vec<EpochLog>,
    /// Samples in the training and validation splits.
    pub split_sizes: (usize, usize),
    /// Final validation MAE.
    pub val_mae: f64,
    /// Final training MAE.
    pub train_mae: f64,
    /// Validation MAE of the best constant (the training labels' median), for scale.
    pub constant_mae: f64,
    /// Validation MAE per sampling stratum: (kind, samples, MAE).
    pub val_by_kind: Vec<(SampleKind, usize, f64)>,
    /// The checkpoint's weights hash.
    pub weights_hash: String,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// Wall time of the data generation (s); printed, never written to a result file.
    pub data_seconds: f64,
    /// Wall time of the training (s); printed, never written to a result file.
    pub train_seconds: f64,
}

impl std::fmt::Display for PipelineReport {
    /// The run's summary: split, validation MAE by stratum, final MAE, times, files.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (n_train, n_val) = self.split_sizes;
        writeln!(
            f,
            "samples: {n_train} train, {n_val} validation (split by episode)"
        )?;
        writeln!(f, "validation MAE by kind:")?;
        for (kind, n, mae) in &self.val_by_kind {
            writeln!(f, "  {:<9} {n:>6} {mae:.5}", kind.as_str())?;
        }
        writeln!(
            f,
            "final validation MAE {:.5} (target <= {TARGET_MAE}; best constant {:.5}); \
             train MAE {:.5}",
            self.val_mae, self.constant_mae, self.train_mae
        )?;
        writeln!(
            f,
            "time: data {:.2} s, training {:.2} s; weights {}",
            self.data_seconds, self.train_seconds, self.weights_hash
        )?;
        for file in &self.files {
            writeln!(f, "wrote {}", file.display())?;
        }
        Ok(())
    }
}

/// What [`ensure`] found or did.
#[derive(Clone, Debug)]
pub struct Ensured {
    /// The checkpoint's metadata.
    pub meta: CheckpointMeta,
    /// The run's report when it trained; `None` when it reused the directory's SRM.
    pub trained: Option<PipelineReport>,
}

/// The one owner of "train or reuse" for an SRM: with [`Reuse::Matching`], a checkpoint in
/// `config.out` whose settings, world and code fingerprint `code` are this call's (and
/// whose weights load) is reused; an empty directory is trained into; a directory holding
/// another SRM is an error (nothing is overwritten). With [`Reuse::Fresh`] it trains
/// whatever the directory holds. `code` identifies the code that trains (e.g. a hash of
/// its sources): a checkpoint trained by other code is never reused.
///
/// # Errors
/// [`SrmError::OtherSrm`] for a directory holding another SRM, else as [`run`].
pub fn ensure(
    config: &PipelineConfig,
    code: &str,
    reuse: Reuse,
    on_epoch: impl FnMut(&EpochLog),
) -> Result<Ensured> {
    config.validate()?;
    let dir = config.out.as_path();
    let _lock = aerotrack_files::lock_dir(dir).map_err(|e| crate::error::io(dir, e))?;
    let (weights_path, meta_path) = checkpoint::paths(dir);
    let legacy =
        !aerotrack_files::is_committed(dir) && (meta_path.exists() || weights_path.exists());
    if reuse == Reuse::Matching && legacy {
        return Err(SrmError::OtherSrm {
            path: dir.display().to_string(),
            message: "an SRM of an older layout (files beside no CHECKPOINT pointer)".into(),
        });
    }
    if legacy {
        for p in [&weights_path, &meta_path] {
            if p.exists() {
                std::fs::remove_file(p).map_err(|e| crate::error::io(p, e))?;
            }
        }
    }
    if reuse == Reuse::Matching && aerotrack_files::is_committed(dir) {
        let found = checkpoint::load_meta(dir);
        if let Ok(meta) = &found
            && config.matches(meta, code)
            && checkpoint::load_frozen(dir).is_ok()
        {
            return Ok(Ensured {
                meta: meta.clone(),
                trained: None,
            });
        }
        let why = match found {
            Err(e) => format!("it cannot be read ({e})"),
            Ok(m) if m.world_hash != config.world.hash() => {
                format!(
                    "it was trained in world {}, not {}",
                    m.world_hash,
                    config.world.hash()
                )
            }
            Ok(m) if m.code != code => format!(
                "it was trained by other code ({}, this build is {code})",
                if m.code.is_empty() {
                    "unknown"
                } else {
                    &m.code
                }
            ),
            Ok(_) => "its settings differ or its weights do not load".to_string(),
        };
        return Err(SrmError::OtherSrm {
            path: dir.display().to_string(),
            message: why,
        });
    }
    let report = run_with_code(config, code, on_epoch)?;
    let meta = checkpoint::load_meta(dir)?;
    Ok(Ensured {
        meta,
        trained: Some(report),
    })
}

/// Runs the pipeline; `on_epoch` sees each learning-curve row as it is logged. The
/// checkpoint records no code fingerprint (see [`ensure`]). Everything goes into a fresh
/// generation of `config.out`, committed at the end as a whole; the caller holds the
/// folder's lock (as [`ensure`] does).
///
/// If training diverges, the last good weights are still written as the checkpoint and the
/// [`SrmError::NonFinite`] is returned.
pub fn run(config: &PipelineConfig, on_epoch: impl FnMut(&EpochLog)) -> Result<PipelineReport> {
    run_with_code(config, "", on_epoch)
}

fn run_with_code(
    config: &PipelineConfig,
    code: &str,
    on_epoch: impl FnMut(&EpochLog),
) -> Result<PipelineReport> {
    config.validate()?;
    let folder = config.out.as_path();
    let stage = aerotrack_files::Staging::new(folder).map_err(|e| crate::error::io(folder, e))?;
    let out = stage.path().to_path_buf();
    let out = out.as_path();
    let mut files = Vec::new();

    let t0 = Instant::now();
    let data = generate(&config.data, &config.world)?;
    let data_seconds = t0.elapsed().as_secs_f64();
    let csv = out.join("samples.csv");
    data.write_csv(&csv)?;
    files.push(csv);
    let labels = out.join("labels.svg");
    figures::label_histogram(&data.samples, config.data.seed, &labels)?;
    files.push(labels);

    let split = data.split(config.train.val_fraction)?;
    let (train, val) = (data.select(&split.train), data.select(&split.val));
    let norm = Normalization::fit(train.iter().map(|s| &s.input))?;
    let srm = Srm::init(norm, config.train.init_seed())?;
    let mut trainer = Trainer::new(srm, config.train.clone())?;
    let t1 = Instant::now();
    let fitted = trainer.fit(&train, &val, on_epoch);
    let train_seconds = t1.elapsed().as_secs_f64();
    let srm = trainer.srm();
    let log = trainer.log().to_vec();
    let meta = CheckpointMeta::new(
        srm,
        &config.data,
        &config.train,
        &log,
        config.world.hash(),
        code,
    )?;
    let world_file = out.join(WORLD_FILE);
    write_atomic(&world_file, config.world.to_toml().as_bytes())?;
    files.push(world_file);
    checkpoint::save(out, srm, &meta)?;
    let (w, m) = checkpoint::paths(out);
    files.extend([w, m]);
    let epochs = out.join("epochs.csv");
    write_atomic(&epochs, epochs_csv(&log).as_bytes())?;
    files.push(epochs);
    if let Err(e) = fitted {
        // the last good weights are the checkpoint
        stage.commit().map_err(|e| crate::error::io(folder, e))?;
        return Err(e);
    }

    let pred = srm.predict(&inputs(&val))?;
    let val_csv = out.join("validation.csv");
    write_atomic(
        &val_csv,
        validation_csv(&pred, &data, &split.val).as_bytes(),
    )?;
    files.push(val_csv);
    let calibration = out.join("calibration.svg");
    figures::calibration(&pred, &val, &calibration)?;
    files.push(calibration);
    let curve = out.join("learning_curve.svg");
    figures::learning_curve(&log, TARGET_MAE, &curve)?;
    files.push(curve);
    let live = stage.commit().map_err(|e| crate::error::io(folder, e))?;
    for f in &mut files {
        if let Ok(rel) = f.strip_prefix(out) {
            *f = live.join(rel);
        }
    }

    let last = log.last().copied().ok_or_else(|| SrmError::Invalid {
        field: "train.epochs".into(),
        expected: ">= 1".into(),
        got: "0".into(),
    })?;
    Ok(PipelineReport {
        split_sizes: (train.len(), val.len()),
        val_mae: mae(&pred, &val),
        train_mae: last.train_mae,
        constant_mae: constant_baseline_mae(&train, &val),
        val_by_kind: mae_by_kind(&pred, &val),
        weights_hash: meta.weights_hash,
        log,
        files,
        data_seconds,
        train_seconds,
    })
}

/// The validation predictions as CSV: the SRM input, the label, the prediction, provenance.
fn validation_csv(pred: &[f32], data: &Dataset, val: &[usize]) -> String {
    let mut s = String::from(
        "range_m,aspect_deg,tilt_deg,zoom,flag,teacher_p,srm_p,kind,episode,visible_fraction,motion_blur_px\n",
    );
    for (p, &i) in pred.iter().zip(val) {
        let x = &data.samples[i];
        let q = &x.input;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            q.range_m,
            q.aspect_deg,
            q.tilt_deg,
            q.zoom,
            q.flag,
            x.label,
            p,
            x.kind.as_str(),
            x.episode,
            x.visible_fraction,
            x.motion_blur_px
        ));
    }
    s
}

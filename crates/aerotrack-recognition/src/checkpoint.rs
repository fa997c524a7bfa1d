//! SRM checkpoints: `DIR/srm.safetensors` (the 14 parameter tensors, f32, PyTorch-style
//! names and shapes) beside `DIR/srm.json` (architecture, input normalisation, the data and
//! training settings with their seeds, the final MAE, and a hash of the weights).
//!
//! Both files are written atomically (temporary file, then rename; the JSON last, so a
//! directory with a JSON always has its weights); [`crate::pipeline::ensure`] writes them
//! with the rest of its output into a fresh generation of its folder and commits it as a
//! whole ([`aerotrack_files::Staging`]), so the loaders read a directory through
//! [`aerotrack_files::resolve`] (a committed folder's files, the normalisation block
//! of `srm.json` included, are checked against its manifest). Loading checks the JSON's format and
//! architecture, every tensor's presence, dtype, shape and finiteness, rejects unknown
//! tensors, and compares the weights' hash with the JSON's, so a truncated, corrupt,
//! mismatched or mixed-up checkpoint is an error, never a panic.

use std::path::{Path, PathBuf};

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};

use crate::data::DataConfig;
use crate::error::{Result, SrmError, io, write_atomic};
use crate::frozen::FrozenSrm;
use crate::model::{Architecture, Normalization, Srm, parameter_specs, weights_hash};
use crate::train::{EpochLog, TrainConfig};

/// The weights' file name inside a checkpoint directory.
pub const WEIGHTS_FILE: &str = "srm.safetensors";
/// The metadata's file name inside a checkpoint directory.
pub const META_FILE: &str = "srm.json";
/// The format tag in `srm.json`.
pub const FORMAT: &str = "aerotrack-srm/2";

/// The contents of `srm.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointMeta {
    /// Always [`FORMAT`].
    pub format: String,
    /// The layer widths.
    pub architecture: Architecture,
    /// The input map fitted on the training split.
    pub normalization: Normalization,
    /// The data set's settings (its seed and size included).
    pub data: DataConfig,
    /// The training settings (the init and shuffle seed included).
    pub train: TrainConfig,
    /// Epochs the weights were trained for.
    pub epochs_done: usize,
    /// Training-split MAE of these weights (`None` if not evaluated).
    pub train_mae: Option<f64>,
    /// Validation-split MAE of these weights (`None` if not evaluated).
    pub val_mae: Option<f64>,
    /// [`Srm::weights_hash`] of the weights in `srm.safetensors`.
    pub weights_hash: String,
    /// [`aerotrack_sim::World::hash`] of the world the data came from (its file is
    /// `world.toml` beside this one).
    pub world_hash: String,
    /// The fingerprint of the code that trained it, as the caller of
    /// [`crate::pipeline::ensure`] gave it (empty when unknown): a checkpoint is reused
    /// only by the same code.
    pub code: String,
}

impl CheckpointMeta {
    /// The metadata of `srm` trained with `data` and `train` in the world of `world_hash` by
    /// the code of fingerprint `code`, whose learning curve is `log` (its last row gives the
    /// epoch count and the MAE).
    pub fn new(
        srm: &Srm,
        data: &DataConfig,
        train: &TrainConfig,
        log: &[EpochLog],
        world_hash: &str,
        code: &str,
    ) -> Result<Self> {
        let last = log.last();
        let finite = |v: f64| v.is_finite().then_some(v);
        Ok(Self {
            format: FORMAT.to_string(),
            architecture: Architecture::current(),
            normalization: srm.normalization().clone(),
            data: data.clone(),
            train: train.clone(),
            epochs_done: last.map_or(0, |e| e.epoch),
            train_mae: last.and_then(|e| finite(e.train_mae)),
            val_mae: last.and_then(|e| finite(e.val_mae)),
            weights_hash: srm.weights_hash()?,
            world_hash: world_hash.to_string(),
            code: code.to_string(),
        })
    }
}

fn err(path: &Path, message: impl Into<String>) -> SrmError {
    SrmError::Checkpoint {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// The two file paths of a checkpoint directory.
pub fn paths(dir: &Path) -> (PathBuf, PathBuf) {
    (dir.join(WEIGHTS_FILE), dir.join(META_FILE))
}

/// Writes `srm` and `meta` into `dir` (created if missing). `meta.weights_hash` must be the
/// hash of `srm`'s weights (as [`CheckpointMeta::new`] makes it).
pub fn save(dir: &Path, srm: &Srm, meta: &CheckpointMeta) -> Result<()> {
    let (wpath, mpath) = paths(dir);
    let weights = srm.weights()?;
    let hash = weights_hash(&weights);
    if hash != meta.weights_hash {
        return Err(err(
            &mpath,
            format!(
                "weights_hash {} does not match the weights being saved ({hash})",
                meta.weights_hash
            ),
        ));
    }
    let specs = parameter_specs();
    let bytes: Vec<Vec<u8>> = weights
        .iter()
        .map(|w| w.iter().flat_map(|v| v.to_le_bytes()).collect())
        .collect();
    let mut views = Vec::with_capacity(specs.len());
    for ((name, shape), b) in specs.iter().zip(&bytes) {
        let view = TensorView::new(Dtype::F32, shape.clone(), b)
            .map_err(|e| err(&wpath, format!("tensor '{name}': {e}")))?;
        views.push((name.clone(), view));
    }
    let buffer = safetensors::serialize(views, None)
        .map_err(|e| err(&wpath, format!("cannot serialise: {e}")))?;
    write_atomic(&wpath, &buffer)?;
    let json = serde_json::to_string_pretty(meta)
        .map_err(|e| err(&mpath, format!("cannot serialise: {e}")))?;
    write_atomic(&mpath, format!("{json}\n").as_bytes())
}

fn locate(dir: &Path) -> Result<aerotrack_files::Resolved> {
    aerotrack_files::resolve(dir).map_err(|e| err(dir, e.to_string()))
}

fn read(r: &aerotrack_files::Resolved, name: &str) -> Result<Vec<u8>> {
    r.read(name).map_err(|e| {
        if e.kind() == std::io::ErrorKind::InvalidData {
            err(&r.dir.join(name), e.to_string())
        } else {
            io(&r.dir.join(name), e)
        }
    })
}

/// Whether `dir` holds an SRM checkpoint (plain or committed); says nothing of whether it
/// loads.
pub fn exists(dir: &Path) -> bool {
    aerotrack_files::resolve(dir).is_ok_and(|r| r.has(META_FILE))
}

/// Reads and checks `dir/srm.json`.
pub fn load_meta(dir: &Path) -> Result<CheckpointMeta> {
    meta_of(&locate(dir)?)
}

fn meta_of(r: &aerotrack_files::Resolved) -> Result<CheckpointMeta> {
    let mpath = r.dir.join(META_FILE);
    let text = String::from_utf8(read(r, META_FILE)?).map_err(|_| err(&mpath, "not UTF-8"))?;
    let meta: CheckpointMeta = serde_json::from_str(&text)
        .map_err(|e| err(&mpath, format!("not a valid SRM metadata file: {e}")))?;
    if meta.format != FORMAT {
        return Err(err(
            &mpath,
            format!(
                "format '{}' is not supported; expected '{FORMAT}'",
                meta.format
            ),
        ));
    }
    if meta.architecture != Architecture::current() {
        return Err(err(
            &mpath,
            format!(
                "architecture {:?} does not match this build's {:?}",
                meta.architecture,
                Architecture::current()
            ),
        ));
    }
    meta.normalization
        .validate()
        .map_err(|e| err(&mpath, e.to_string()))?;
    Ok(meta)
}

/// Reads and checks the weights of `dir` against its metadata; returns them in
/// [`parameter_specs`] order.
fn load_weights(r: &aerotrack_files::Resolved, meta: &CheckpointMeta) -> Result<Vec<Vec<f32>>> {
    let wpath = r.dir.join(WEIGHTS_FILE);
    let bytes = read(r, WEIGHTS_FILE)?;
    let st = SafeTensors::deserialize(&bytes).map_err(|e| {
        err(
            &wpath,
            format!("not a valid safetensors file (truncated or corrupt?): {e}"),
        )
    })?;
    let specs = parameter_specs();
    let mut names: Vec<String> = st.names().into_iter().map(str::to_string).collect();
    names.sort();
    if let Some(extra) = names.iter().find(|n| !specs.iter().any(|(s, _)| s == *n)) {
        return Err(err(&wpath, format!("unexpected tensor '{extra}'")));
    }
    let mut weights = Vec::with_capacity(specs.len());
    for (name, shape) in &specs {
        let view = st
            .tensor(name)
            .map_err(|_| err(&wpath, format!("missing tensor '{name}'")))?;
        if view.dtype() != Dtype::F32 {
            return Err(err(
                &wpath,
                format!("tensor '{name}' has dtype {:?}, expected F32", view.dtype()),
            ));
        }
        if view.shape() != shape.as_slice() {
            return Err(err(
                &wpath,
                format!(
                    "tensor '{name}' has shape {:?}, expected {shape:?}",
                    view.shape()
                ),
            ));
        }
        let values: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
            return Err(err(&wpath, format!("tensor '{name}' holds {bad}")));
        }
        weights.push(values);
    }
    let hash = weights_hash(&weights);
    if hash != meta.weights_hash {
        return Err(err(
            &wpath,
            format!(
                "weights hash {hash} does not match {META_FILE}'s {} (files from different runs?)",
                meta.weights_hash
            ),
        ));
    }
    Ok(weights)
}

/// Loads a checkpoint as a trainable candle network.
pub fn load(dir: &Path) -> Result<(Srm, CheckpointMeta)> {
    let r = locate(dir)?;
    let meta = meta_of(&r)?;
    let weights = load_weights(&r, &meta)?;
    let srm = Srm::from_weights(meta.normalization.clone(), weights)?;
    Ok((srm, meta))
}

/// Loads a checkpoint as the frozen, candle-free network for the simulator.
pub fn load_frozen(dir: &Path) -> Result<(FrozenSrm, CheckpointMeta)> {
    let r = locate(dir)?;
    let meta = meta_of(&r)?;
    let weights = load_weights(&r, &meta)?;
    let frozen = FrozenSrm::from_weights(meta.normalization.clone(), &weights)?;
    Ok((frozen, meta))
}

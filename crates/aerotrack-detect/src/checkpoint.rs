//! Detector checkpoints: `DIR/detector.safetensors` (every variable of the network, f32,
//! named `backbone.{i}.weight` / `.bias`, `heat.*`, `size.*`) and `DIR/detector.json` (the
//! training settings, the calibration, the parameter count and an FNV-1a hash of the
//! weights' bits). The directory is a committed folder ([`aerotrack_files::Staging`], under
//! its lock): both files become live together, so a run killed while saving leaves the
//! previous checkpoint whole, and a file edited afterwards fails the folder's manifest.
//! Loading ([`aerotrack_files::resolve`], which also reads a plain directory of the two
//! files) checks every name, shape and the weights' hash, so a file from another network or
//! an edited one is an error naming what is wrong, never a silently different detector.

use std::collections::HashMap;
use std::path::Path;

use aerotrack_files::{Fnv64, Resolved, Staging, lock_dir, resolve, write_atomic};
use candle_core::{Device, Tensor};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};

use crate::calibrate::ZoomCalibration;
use crate::error::{DetectError, Result};
use crate::net::Net;
use crate::train::{Detector, TrainSettings};

/// The weights' file in a checkpoint directory.
pub const WEIGHTS_FILE: &str = "detector.safetensors";
/// The description's file in a checkpoint directory.
pub const META_FILE: &str = "detector.json";

/// What `detector.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// How the network was trained.
    pub settings: TrainSettings,
    /// The top box's score and the zoom → probability scaling.
    pub calibration: ZoomCalibration,
    /// Trainable parameters.
    pub parameters: usize,
    /// FNV-1a over every weight's bits in [`Net::vars`] order, hexadecimal.
    pub weights_hash: String,
}

fn err(path: &Path, what: impl std::fmt::Display) -> DetectError {
    DetectError::Checkpoint(format!("{}: {what}", path.display()))
}

/// The names of the network's variables, in [`Net::vars`] order.
fn names(net: &Net) -> Vec<String> {
    let mut out = Vec::new();
    for i in 0..net.backbone.len() {
        out.push(format!("backbone.{i}.weight"));
        out.push(format!("backbone.{i}.bias"));
    }
    for head in ["heat", "size"] {
        out.push(format!("{head}.weight"));
        out.push(format!("{head}.bias"));
    }
    out
}

/// FNV-1a over the bits of every weight of `net`, in [`Net::vars`] order.
///
/// # Errors
/// Candle's.
pub fn weights_hash(net: &Net) -> Result<String> {
    let mut h = Fnv64::new();
    for v in net.vars() {
        for x in v.flatten_all()?.to_vec1::<f32>()? {
            h.write(&x.to_le_bytes());
        }
    }
    Ok(h.hex())
}

/// Writes `det` into `dir` (created if missing) as a new committed generation, holding the
/// folder's lock.
///
/// # Errors
/// Another run holds the folder; the files cannot be written; candle's.
pub fn save(det: &Detector, dir: &Path) -> Result<()> {
    let _lock = lock_dir(dir).map_err(|e| err(dir, e))?;
    let vars = det.net.vars();
    let mut data = Vec::with_capacity(vars.len());
    for v in &vars {
        let values = v.flatten_all()?.to_vec1::<f32>()?;
        let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        data.push((v.dims().to_vec(), bytes));
    }
    let mut views = Vec::with_capacity(vars.len());
    for (name, (shape, bytes)) in names(&det.net).into_iter().zip(&data) {
        let view = TensorView::new(Dtype::F32, shape.clone(), bytes)
            .map_err(|e| err(dir, format!("tensor {name}: {e}")))?;
        views.push((name, view));
    }
    let buffer = safetensors::serialize(views, None).map_err(|e| err(dir, e))?;
    let meta = Meta {
        settings: det.settings.clone(),
        calibration: det.calibration,
        parameters: det.net.parameters(),
        weights_hash: weights_hash(&det.net)?,
    };
    let json = serde_json::to_string_pretty(&meta).map_err(|e| err(dir, e))?;
    let stage = Staging::new(dir).map_err(|e| err(dir, e))?;
    for (name, bytes) in [(WEIGHTS_FILE, &buffer[..]), (META_FILE, json.as_bytes())] {
        let path = stage.path().join(name);
        write_atomic(&path, bytes).map_err(|e| err(&path, e))?;
    }
    stage.commit().map_err(|e| err(dir, e))?;
    Ok(())
}

/// The checked bytes of the file `name` of a resolved checkpoint (the file layer's error
/// names the file).
fn read(r: &Resolved, name: &str) -> Result<Vec<u8>> {
    r.read(name)
        .map_err(|e| DetectError::Checkpoint(e.to_string()))
}

/// Reads the detector in `dir`.
///
/// # Errors
/// A missing or unreadable file, bad JSON, a tensor missing, extra, of another shape or
/// type, or weights whose hash is not the recorded one: each names the file and what.
pub fn load(dir: &Path) -> Result<Detector> {
    let r = resolve(dir).map_err(|e| err(dir, e))?;
    let meta_path = r.dir.join(META_FILE);
    let text = String::from_utf8(read(&r, META_FILE)?).map_err(|e| err(&meta_path, e))?;
    let meta: Meta = serde_json::from_str(&text).map_err(|e| err(&meta_path, e))?;
    let path = r.dir.join(WEIGHTS_FILE);
    let bytes = read(&r, WEIGHTS_FILE)?;
    let st = SafeTensors::deserialize(&bytes)
        .map_err(|e| err(&path, format!("not a valid safetensors file: {e}")))?;
    let net = Net::new(|| 0.0)?;
    let want = names(&net);
    let stored: HashMap<String, TensorView<'_>> = st.tensors().into_iter().collect();
    if let Some(extra) = stored.keys().find(|k| !want.contains(k)) {
        return Err(err(&path, format!("unexpected tensor {extra}")));
    }
    for (name, var) in want.iter().zip(net.vars()) {
        let view = stored
            .get(name)
            .ok_or_else(|| err(&path, format!("missing tensor {name}")))?;
        if view.dtype() != Dtype::F32 || view.shape() != var.dims() {
            return Err(err(
                &path,
                format!(
                    "tensor {name} is {:?} {:?}, expected F32 {:?}",
                    view.dtype(),
                    view.shape(),
                    var.dims()
                ),
            ));
        }
        let values: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        var.set(&Tensor::from_vec(values, var.dims(), &Device::Cpu)?)?;
    }
    let hash = weights_hash(&net)?;
    if hash != meta.weights_hash {
        return Err(err(
            &path,
            format!(
                "weights hash {hash}, but {META_FILE} records {}",
                meta.weights_hash
            ),
        ));
    }
    Ok(Detector {
        net,
        settings: meta.settings,
        calibration: meta.calibration,
    })
}

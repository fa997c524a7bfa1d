//! Checkpoints: a round trip keeps every bit, and each way a checkpoint can be broken —
//! truncated, wrong shape, missing or unexpected tensor, wrong dtype, non-finite values,
//! bad or mismatched JSON, files from different runs, missing files — is a clear error.

use std::path::Path;

use aerotrack_recognition::checkpoint::{META_FILE, WEIGHTS_FILE, load_meta};
use aerotrack_recognition::model::parameter_specs;
use aerotrack_recognition::{
    CheckpointMeta, DataConfig, FrozenSrm, Normalization, Srm, SrmError, load, load_frozen, save,
};
use safetensors::tensor::{Dtype, TensorView};

use crate::{Scratch, scratch, tiny_train};

fn model(seed: u64) -> (Srm, CheckpointMeta) {
    let norm = Normalization {
        mean: [450.0, 1.5, -45.0, 150.0],
        std: [80.0, 104.0, 9.0, 115.0],
    };
    let srm = Srm::init(norm, seed).unwrap();
    let meta = CheckpointMeta::new(
        &srm,
        &DataConfig::default(),
        &tiny_train(seed),
        &[],
        aerotrack_sim::World::paper().hash(),
        "",
    )
    .unwrap();
    (srm, meta)
}

/// A saved checkpoint in a fresh directory.
fn saved(name: &str) -> (Scratch, Srm) {
    let dir = scratch(name);
    let (srm, meta) = model(1);
    save(&dir, &srm, &meta).unwrap();
    (dir, srm)
}

/// Writes a safetensors file of (name, shape, dtype, bytes).
fn write_tensors(path: &Path, tensors: &[(String, Vec<usize>, Dtype, Vec<u8>)]) {
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .map(|(n, s, d, b)| (n.clone(), TensorView::new(*d, s.clone(), b).unwrap()))
        .collect();
    std::fs::write(path, safetensors::serialize(views, None).unwrap()).unwrap();
}

/// The parameters of `srm` as safetensors entries, for editing.
fn entries(srm: &Srm) -> Vec<(String, Vec<usize>, Dtype, Vec<u8>)> {
    parameter_specs()
        .into_iter()
        .zip(srm.weights().unwrap())
        .map(|((n, s), w)| {
            let b = w.iter().flat_map(|v| v.to_le_bytes()).collect();
            (n, s, Dtype::F32, b)
        })
        .collect()
}

/// Asserts that both loaders fail with a checkpoint error whose message contains `needle`.
fn check_err(dir: &Path, needle: &str) {
    let a = load(dir).map(|_| ());
    let b = load_frozen(dir).map(|_| ());
    for r in [a, b] {
        match r {
            Err(SrmError::Checkpoint { message, .. }) => {
                assert!(message.contains(needle), "'{message}' lacks '{needle}'")
            }
            other => panic!("expected a checkpoint error with '{needle}', got {other:?}"),
        }
    }
}

#[test]
fn round_trip_keeps_every_bit() {
    let (dir, srm) = saved("round-trip");
    let (back, meta) = load(&dir).unwrap();
    assert_eq!(srm.weights().unwrap(), back.weights().unwrap());
    assert_eq!(back.normalization(), srm.normalization());
    assert_eq!(meta.weights_hash, srm.weights_hash().unwrap());
    assert_eq!(meta, load_meta(&dir).unwrap());
    let (frozen, _) = load_frozen(&dir).unwrap();
    assert_eq!(frozen, FrozenSrm::from_srm(&srm).unwrap());
    // Atomic writes leave no temporary files behind.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, [META_FILE, WEIGHTS_FILE]);
    // Saving the same weights again gives the same bytes.
    let first = std::fs::read(dir.join(WEIGHTS_FILE)).unwrap();
    save(&dir, &back, &meta).unwrap();
    assert_eq!(first, std::fs::read(dir.join(WEIGHTS_FILE)).unwrap());
}

#[test]
fn a_truncated_weights_file_is_an_error() {
    let (dir, _) = saved("truncated");
    let path = dir.join(WEIGHTS_FILE);
    let bytes = std::fs::read(&path).unwrap();
    for keep in [0, 7, 100, bytes.len() / 2, bytes.len() - 1] {
        std::fs::write(&path, &bytes[..keep]).unwrap();
        check_err(&dir, "not a valid safetensors file");
    }
}

#[test]
fn garbage_is_an_error() {
    let (dir, _) = saved("garbage");
    std::fs::write(dir.join(WEIGHTS_FILE), vec![0xffu8; 4096]).unwrap();
    check_err(&dir, "not a valid safetensors file");
}

#[test]
fn a_wrong_shape_is_an_error() {
    let (dir, srm) = saved("shape");
    let mut t = entries(&srm);
    t[0].1 = vec![16, 8]; // same element count, other shape
    write_tensors(&dir.join(WEIGHTS_FILE), &t);
    check_err(
        &dir,
        "tensor 'state.0.weight' has shape [16, 8], expected [32, 4]",
    );
}

#[test]
fn a_missing_tensor_is_an_error() {
    let (dir, srm) = saved("missing");
    let mut t = entries(&srm);
    t.retain(|e| e.0 != "predictor.2.bias");
    write_tensors(&dir.join(WEIGHTS_FILE), &t);
    check_err(&dir, "missing tensor 'predictor.2.bias'");
}

#[test]
fn an_unexpected_tensor_is_an_error() {
    let (dir, srm) = saved("extra");
    let mut t = entries(&srm);
    t.push(("head.weight".into(), vec![2], Dtype::F32, vec![0; 8]));
    write_tensors(&dir.join(WEIGHTS_FILE), &t);
    check_err(&dir, "unexpected tensor 'head.weight'");
}

#[test]
fn a_wrong_dtype_is_an_error() {
    let (dir, srm) = saved("dtype");
    let mut t = entries(&srm);
    let w: Vec<u8> = (0..32).flat_map(|i| f64::from(i).to_le_bytes()).collect();
    t[1] = ("state.0.bias".into(), vec![32], Dtype::F64, w);
    write_tensors(&dir.join(WEIGHTS_FILE), &t);
    check_err(&dir, "tensor 'state.0.bias' has dtype F64, expected F32");
}

#[test]
fn non_finite_weights_are_an_error() {
    let (dir, srm) = saved("nan");
    let mut t = entries(&srm);
    t[13].3[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    write_tensors(&dir.join(WEIGHTS_FILE), &t);
    check_err(&dir, "tensor 'predictor.2.bias' holds NaN");
}

#[test]
fn weights_from_another_run_are_an_error() {
    let (dir, _) = saved("mixed");
    let (other, meta) = model(2);
    let elsewhere = scratch("mixed-other");
    save(&elsewhere, &other, &meta).unwrap();
    std::fs::copy(elsewhere.join(WEIGHTS_FILE), dir.join(WEIGHTS_FILE)).unwrap();
    check_err(&dir, "does not match");
}

#[test]
fn bad_json_is_an_error() {
    let (dir, _) = saved("json");
    let path = dir.join(META_FILE);
    let good = std::fs::read_to_string(&path).unwrap();
    let cases: [(String, &str); 5] = [
        ("{not json".into(), "not a valid SRM metadata file"),
        (String::new(), "not a valid SRM metadata file"),
        (
            good.replace("\"format\"", "\"formt\""),
            "not a valid SRM metadata file",
        ),
        (
            good.replace("aerotrack-srm/2", "aerotrack-srm/9"),
            "format 'aerotrack-srm/9' is not supported",
        ),
        (
            good.replacen("\"object_encoder\": 16", "\"object_encoder\": 8", 1),
            "does not match this build",
        ),
    ];
    for (text, needle) in cases {
        std::fs::write(&path, text).unwrap();
        check_err(&dir, needle);
    }
    let bad_std = good.replacen("\"std\": [", "\"std\": [0.0, ", 1);
    let bad_std = bad_std.replacen(",\n      104.0", "", 1);
    std::fs::write(&path, &bad_std).unwrap();
    assert!(load(&dir).is_err(), "{bad_std}");
}

#[test]
fn missing_files_are_io_errors() {
    let dir = scratch("empty");
    assert!(matches!(load(&dir), Err(SrmError::Io { .. })));
    let (full, _) = saved("no-weights");
    std::fs::remove_file(full.join(WEIGHTS_FILE)).unwrap();
    match load_frozen(&full) {
        Err(SrmError::Io { path, .. }) => assert!(path.ends_with(WEIGHTS_FILE)),
        other => panic!("expected Io, got {other:?}"),
    }
}

#[test]
fn save_refuses_metadata_of_other_weights() {
    let dir = scratch("refuse");
    let (a, _) = model(1);
    let (_, meta_b) = model(2);
    assert!(matches!(
        save(&dir, &a, &meta_b),
        Err(SrmError::Checkpoint { .. })
    ));
}

//! What the xtask's end-to-end tests share: running the built `cargo xtask` binary and
//! reading its output. Each test crate includes this module and uses a part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The date every run of [`xtask`] writes in its records, and the `SOURCE_DATE_EPOCH` that
/// gives it (2027-01-01 00:00 UTC).
pub const PINNED_DATE: &str = "2027-01-01";
const PINNED_EPOCH: &str = "1798761600";

/// `cargo xtask ARGS…` (the binary this package builds), its output captured, the records'
/// date pinned to [`PINNED_DATE`]: the tests that compare two runs' bytes would otherwise
/// see them differ in the date alone when the runs fall on either side of midnight.
pub fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .env("SOURCE_DATE_EPOCH", PINNED_EPOCH)
        .output()
        .expect("runs xtask")
}

/// Bytes of an output stream as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).to_string()
}

/// A fresh folder `name` under the tests' temporary directory, and its `checkpoints` and
/// `results` folders (not yet made).
pub fn fresh(name: &str) -> (PathBuf, PathBuf) {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&tmp);
    (tmp.join("checkpoints"), tmp.join("results"))
}

/// The standard output of a run that must have succeeded (both streams shown if not).
pub fn succeeded(o: &Output) -> String {
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", text(&o.stderr));
    stdout
}

/// The committed results folder, `docs/results`.
pub fn committed_results() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../docs/results")
        .to_string_lossy()
        .into_owned()
}

/// Each of `cases` (the options after `prefix`, and a word the error must name) exits 2
/// with an error naming it.
pub fn usage_errors(prefix: &[&str], cases: &[(Vec<&str>, &str)]) {
    for (args, names) in cases {
        let mut all = prefix.to_vec();
        all.extend(args);
        let o = xtask(&all);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {err}");
        assert!(err.contains(names), "{all:?}: {err}");
    }
}

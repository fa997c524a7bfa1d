//! What the xtask's end-to-end tests share: running the built `cargo xtask` binary and
//! reading its output.

use std::process::{Command, Output};

/// `cargo xtask ARGS…` (the binary this package builds), its output captured.
pub fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("runs xtask")
}

/// Bytes of an output stream as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).to_string()
}

//! Writing results: the output directory, and files written atomically (a temporary file in
//! the same directory, then a rename), so a reader never sees half a file and an
//! interrupted run leaves the previous file in place (docs/MODEL.md §0, reliability).

use std::path::Path;

use crate::error::{EvalError, Result, io};

/// Creates `dir` (and its parents) if needed and checks it is a directory.
///
/// # Errors
/// [`EvalError::OutputDir`] naming the path: it is a file, or it cannot be created.
pub fn prepare_output_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(EvalError::OutputDir {
            path: dir.to_path_buf(),
            reason: "exists and is not a directory".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| EvalError::OutputDir {
        path: dir.to_path_buf(),
        reason: format!("cannot be created: {e}"),
    })
}

/// Writes `contents` to `path` atomically ([`aerotrack_sim::files::write_atomic`]).
///
/// # Errors
/// [`EvalError::Io`] naming the file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    aerotrack_sim::files::write_atomic(path, contents).map_err(|e| io(path, e))
}

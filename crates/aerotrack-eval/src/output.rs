//! Writing results: the output directory, replaced as a whole ([`begin_output`]: the new
//! files are written beside it and switched in at once, so two runs never leave a mix and
//! a kill leaves the previous set or the new one), and files written atomically (a
//! temporary file in the same directory, then a rename), so a reader never sees half a
//! file (docs/MODEL.md §0, reliability).

use std::path::Path;

use aerotrack_files::{Layout, Replace};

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

/// Writes `contents` to `path` atomically ([`aerotrack_files::write_atomic`]).
///
/// # Errors
/// [`EvalError::Io`] naming the file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    aerotrack_files::write_atomic(path, contents).map_err(|e| io(path, e))
}

/// Locks the output directory `dir` (created if missing) and starts its new content
/// ([`aerotrack_files::Replace`] with `layout`): write into
/// [`Replace::path`], then [`Replace::commit`]. Everything is checked before any work.
///
/// # Errors
/// [`EvalError::OutputDir`] naming the path: it is a file, cannot be created, or holds
/// files the layout does not know; [`EvalError::Io`] when another run is writing into it.
pub fn begin_output(dir: &Path, layout: Layout<'_>) -> Result<Replace> {
    prepare_output_dir(dir)?;
    Replace::begin(dir, layout).map_err(|e| {
        if e.kind() == std::io::ErrorKind::WouldBlock {
            io(dir, e)
        } else {
            EvalError::OutputDir {
                path: dir.to_path_buf(),
                reason: e.to_string(),
            }
        }
    })
}

//! The one atomic write: a temporary file beside the target, synced, renamed over it, and
//! the directory synced.

use std::io::Write as _;
use std::path::Path;

use crate::hook as fault;

/// Writes `bytes` to `path` atomically: into a temporary file in the same directory whose
/// name is unique to this process and call, synced to disk, renamed over `path`, and the
/// directory synced so that the rename itself is durable. A reader never sees half a file,
/// a crash leaves the previous file in place, and on failure the temporary file is removed.
/// Parent directories are created.
///
/// # Errors
/// The I/O error of the step that failed (the caller names the file).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static CALLS: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)?;
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".{}.{}-{call}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fault::step()?;
        std::fs::rename(&tmp, path)?;
        sync_dir(dir)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Syncs a directory's entries (after a rename into it); a no-op where directories
/// cannot be opened as files.
pub(crate) fn sync_dir(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        std::fs::File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

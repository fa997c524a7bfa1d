//! The lock of an output folder: one run at a time writes into it.

use std::path::Path;

use crate::LOCK;

/// An exclusive advisory lock on an output folder (`DIR/.lock`, `flock` on Unix), held for
/// the life of the value and released by the operating system when the process dies, so a
/// killed run never leaves a stale lock.
#[derive(Debug)]
pub struct DirLock {
    pub(crate) file: std::fs::File,
    dir: std::path::PathBuf,
}

impl DirLock {
    /// The locked folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
}

/// Takes the lock of the output folder `dir` (created if missing), without waiting: a
/// folder that another process (or another part of this one) holds is an error of kind
/// [`std::io::ErrorKind::WouldBlock`] at once. Creating the folder and its lock file also
/// proves it writable before any work starts.
///
/// # Errors
/// The folder cannot be created or written (the I/O error), or another run holds it
/// (`WouldBlock`, with a message saying so).
pub fn lock_dir(dir: &Path) -> std::io::Result<DirLock> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join(LOCK);
    // A result folder switched as a whole ([`Replace`]) gets a new lock file: a lock taken
    // on the file of the content just replaced locks nothing, so it is taken again on the
    // file now in place (the run that switched holds that one).
    for _ in 0..100 {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)?;
        match file.try_lock() {
            Ok(()) if same_file(&file, &path)? => {
                return Ok(DirLock {
                    file,
                    dir: dir.to_path_buf(),
                });
            }
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::WouldBlock,
                    "another run is writing into this folder (it holds its .lock); wait for \
                     it or choose another folder",
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(e),
        }
    }
    Err(std::io::Error::other(format!(
        "{}: the lock file keeps being replaced",
        path.display()
    )))
}

/// Whether the open `file` is the file at `path` now (always, where that cannot be told).
pub(crate) fn same_file(file: &std::fs::File, path: &Path) -> std::io::Result<bool> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        let open = file.metadata()?;
        match std::fs::metadata(path) {
            Ok(now) => Ok(open.dev() == now.dev() && open.ino() == now.ino()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
            Err(e) => Err(e),
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, path);
        Ok(true)
    }
}

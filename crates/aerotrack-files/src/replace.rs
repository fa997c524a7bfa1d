//! Plain result folders replaced as a whole: staged beside the folder and swapped in by one
//! atomic exchange (`renameat2(RENAME_EXCHANGE)` on Linux), two renames where that is
//! missing.

use std::path::Path;

use crate::atomic::sync_dir;
use crate::hook as fault;
use crate::{DirLock, LOCK, invalid_data, lock_dir};

/// Which entries of a plain result folder ([`Replace`]) a tool writes, and which entries
/// of other tools it leaves as they are.
#[derive(Clone, Copy, Debug)]
pub struct Layout<'a> {
    /// The entries (files or folders, by name) the tool writes: each commit replaces all
    /// of them, so one that a run did not write is gone after it (never mixed with a
    /// previous run's).
    pub owned: &'a [&'a str],
    /// Entries of other tools that may share the folder: carried into the new content
    /// unchanged.
    pub kept: &'a [&'a str],
}

/// A plain result folder whose content changes only as a whole, for folders that people
/// and scripts read by plain paths (`evaluate --out DIR`, `docs/results`): readers open
/// `DIR/NAME` as always, with no pointer to follow.
///
/// [`Replace::begin`] locks `DIR` ([`lock_dir`]), checks that it holds nothing but the
/// [`Layout`]'s entries, and creates a staging folder beside it, `.NAME.new-PID-N` in the
/// same parent (so on the same file system), holding a copy of the kept entries. The tool
/// writes its new content into [`Replace::path`]; [`Replace::commit`] syncs it and swaps
/// it with `DIR` in one atomic `renameat2(RENAME_EXCHANGE)` (Linux), then removes the
/// previous content, now at the staging path. At every instant `DIR` holds the previous
/// content or the new one, whole; a kill leaves at most a stale sibling, which the next
/// run into `DIR` removes.
///
/// Where the exchange is not available (another system, or a file system without it),
/// the commit falls back to two renames, `DIR` to `.NAME.old-PID-N` and the staging folder
/// to `DIR`: for the instant between them `DIR` is missing, and a kill there leaves the
/// previous content complete in `.NAME.old-…`, which the next [`Replace::begin`] on `DIR`
/// puts back.
#[derive(Debug)]
pub struct Replace {
    target: std::path::PathBuf,
    parent: std::path::PathBuf,
    name: String,
    stage: std::path::PathBuf,
    allowed: Vec<String>,
    lock: DirLock,
    stage_lock: Option<std::fs::File>,
    done: bool,
}

/// Whether `name` is a file of ours that is no content: the lock, or the temporary file
/// of an interrupted write or probe (`.*.tmp`).
fn transient(name: &str) -> bool {
    name == LOCK || (name.starts_with('.') && name.ends_with(".tmp"))
}

fn sibling_prefixes(name: &str) -> [String; 2] {
    [format!(".{name}.new-"), format!(".{name}.old-")]
}

/// After a kill between the two renames of the fallback: `dir` is missing and its previous
/// content lies beside it in `.NAME.old-…`; renames it back.
fn recover(dir: &Path) -> std::io::Result<()> {
    if std::fs::symlink_metadata(dir).is_ok() {
        return Ok(());
    }
    let (Some(parent), Some(name)) = (dir.parent(), dir.file_name()) else {
        return Ok(());
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let old = format!(".{}.old-", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(parent) else {
        return Ok(());
    };
    for entry in entries {
        let entry = entry?;
        if entry.file_name().to_string_lossy().starts_with(&old) && entry.file_type()?.is_dir() {
            return match std::fs::rename(entry.path(), dir) {
                Ok(()) => sync_dir(parent),
                // another run put it back first
                Err(_) if std::fs::symlink_metadata(dir).is_ok() => Ok(()),
                Err(e) => Err(e),
            };
        }
    }
    Ok(())
}

/// Whether `dir` holds any entry but ours ([`transient`]).
fn has_content(dir: &Path) -> std::io::Result<bool> {
    for entry in std::fs::read_dir(dir)? {
        if !transient(&entry?.file_name().to_string_lossy()) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Copies the file or folder `from` to `to` (files by content).
fn copy_tree(from: &Path, to: &Path) -> std::io::Result<()> {
    if std::fs::symlink_metadata(from)?.is_dir() {
        std::fs::create_dir(to)?;
        for entry in std::fs::read_dir(from)? {
            let entry = entry?;
            copy_tree(&entry.path(), &to.join(entry.file_name()))?;
        }
    } else {
        std::fs::copy(from, to)?;
    }
    Ok(())
}

/// Syncs every file and folder under `dir`, and `dir`.
fn sync_tree(dir: &Path) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let kind = entry.file_type()?;
        if kind.is_dir() {
            sync_tree(&entry.path())?;
        } else if kind.is_file() {
            std::fs::File::open(entry.path())?.sync_all()?;
        }
    }
    sync_dir(dir)
}

/// Swaps the folders `a` and `b` atomically; `false` where this system or file system
/// cannot.
#[cfg(any(target_os = "linux", target_os = "android"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    use rustix::io::Errno;
    if !fault::exchange_allowed() {
        return Ok(false);
    }
    match renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE) {
        Ok(()) => Ok(true),
        // the kernel or the file system lacks the flag
        Err(Errno::INVAL | Errno::NOSYS | Errno::OPNOTSUPP) => Ok(false),
        Err(e) => Err(e.into()),
    }
}

#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<bool> {
    Ok(false)
}

impl Replace {
    /// Locks the result folder `dir` (created if missing) and starts its new content: a
    /// staging folder beside it with a copy of `layout`'s kept entries. What killed runs
    /// left beside it is removed first (or, for the fallback's previous content with `dir`
    /// missing or empty, put back). Everything a commit needs is created here, so a folder
    /// that cannot be used is found before any work.
    ///
    /// # Errors
    /// `WouldBlock` when another run holds `dir` ([`lock_dir`]); `InvalidInput` when `dir`
    /// holds an entry outside `layout` (the message names it; nothing is changed) or has
    /// no parent folder; else the I/O error of the step that failed.
    pub fn begin(dir: &Path, layout: Layout<'_>) -> std::io::Result<Self> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static CALLS: AtomicU64 = AtomicU64::new(0);
        recover(dir)?;
        let lock = lock_dir(dir)?;
        let target = std::fs::canonicalize(dir)?;
        let (Some(parent), Some(name)) = (target.parent(), target.file_name()) else {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "a result folder needs a parent folder to stage its new content in",
            ));
        };
        let (parent, name) = (parent.to_path_buf(), name.to_string_lossy().into_owned());
        let allowed: Vec<String> = layout
            .owned
            .iter()
            .chain(layout.kept)
            .map(|s| s.to_string())
            .collect();
        // the lock is held: a sibling left beside the folder is a killed run's
        let prefixes = sibling_prefixes(&name);
        for entry in std::fs::read_dir(&parent)? {
            let entry = entry?;
            let n = entry.file_name().to_string_lossy().into_owned();
            if !entry.file_type()?.is_dir() {
                continue;
            }
            if n.starts_with(&prefixes[1]) && !has_content(&target)? {
                // the fallback's previous content, and the folder was made anew (empty)
                // before it came back: it comes back now
                for inner in std::fs::read_dir(entry.path())? {
                    let inner = inner?;
                    let m = inner.file_name();
                    if !transient(&m.to_string_lossy()) {
                        std::fs::rename(inner.path(), target.join(&m))?;
                    }
                }
                sync_dir(&target)?;
            }
            if prefixes.iter().any(|p| n.starts_with(p.as_str())) {
                std::fs::remove_dir_all(entry.path())?;
            }
        }
        let mut kept = Vec::new();
        let mut foreign = Vec::new();
        for entry in std::fs::read_dir(&target)? {
            let n = entry?.file_name().to_string_lossy().into_owned();
            if transient(&n) || layout.owned.contains(&n.as_str()) {
                continue;
            }
            if layout.kept.contains(&n.as_str()) {
                kept.push(n);
            } else {
                foreign.push(n);
            }
        }
        if !foreign.is_empty() {
            foreign.sort();
            let more = foreign.len().saturating_sub(3);
            let mut list = foreign
                .iter()
                .take(3)
                .map(|n| format!("'{n}'"))
                .collect::<Vec<_>>()
                .join(", ");
            if more > 0 {
                list += &format!(" and {more} more");
            }
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "holds {list}, which this tool does not write there; choose an empty \
                     folder or one this tool wrote (nothing was changed)"
                ),
            ));
        }
        let call = CALLS.fetch_add(1, Ordering::Relaxed);
        let stage = parent.join(format!("{}{}-{call}", prefixes[0], std::process::id()));
        std::fs::create_dir(&stage)?;
        let mut this = Self {
            target,
            parent,
            name,
            stage,
            allowed,
            lock,
            stage_lock: None,
            done: false,
        };
        for n in &kept {
            copy_tree(&this.target.join(n), &this.stage.join(n))?;
        }
        // the new content's own lock, held from now on: after the switch it is the folder's
        let file = std::fs::File::create(this.stage.join(LOCK))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::WouldBlock,
                    "the staging folder's lock is held by another run",
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(e),
        }
        this.stage_lock = Some(file);
        Ok(this)
    }

    /// The folder to write the new content into.
    pub fn path(&self) -> &Path {
        &self.stage
    }

    /// The result folder (with symbolic links resolved).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Makes the new content live as a whole (see [`Replace`]) and removes the previous.
    ///
    /// # Errors
    /// `InvalidData` for an entry written outside the layout (a bug of the tool; nothing
    /// is changed), else the I/O error of the step that failed: before the switch the
    /// previous content stays, after it the new one.
    pub fn commit(mut self) -> std::io::Result<()> {
        for entry in std::fs::read_dir(&self.stage)? {
            let n = entry?.file_name().to_string_lossy().into_owned();
            if !transient(&n) && !self.allowed.contains(&n) {
                return Err(invalid_data(format!(
                    "{}: '{n}' is not in the folder's layout",
                    self.target.display()
                )));
            }
        }
        sync_tree(&self.stage)?;
        fault::step()?;
        if exchange(&self.stage, &self.target)? {
            sync_dir(&self.parent)?;
            self.hand_over_lock();
            fault::step()?;
            // the previous content, now at the staging path
            std::fs::remove_dir_all(&self.stage)?;
        } else {
            use std::sync::atomic::{AtomicU64, Ordering};
            static CALLS: AtomicU64 = AtomicU64::new(0);
            let old = self.parent.join(format!(
                "{}{}-{}",
                sibling_prefixes(&self.name)[1],
                std::process::id(),
                CALLS.fetch_add(1, Ordering::Relaxed)
            ));
            std::fs::rename(&self.target, &old)?;
            fault::step()?;
            if let Err(e) = std::fs::rename(&self.stage, &self.target) {
                let _ = std::fs::rename(&old, &self.target);
                return Err(e);
            }
            sync_dir(&self.parent)?;
            self.hand_over_lock();
            fault::step()?;
            std::fs::remove_dir_all(&old)?;
        }
        self.done = true;
        Ok(())
    }

    /// After the switch: the folder's lock file is the new content's, which this run holds.
    fn hand_over_lock(&mut self) {
        if let Some(file) = self.stage_lock.take() {
            let previous = std::mem::replace(&mut self.lock.file, file);
            drop(previous);
        }
    }
}

impl Drop for Replace {
    fn drop(&mut self) {
        // a simulated kill leaves the disk as it is, as a real one would
        if !self.done && !fault::tripped() {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

//! Files every crate of aerotrack writes the same way: the one atomic write, and the one
//! content hash (FNV-1a 64) that names worlds, checkpoints and runs.

use std::io::Write as _;
use std::path::Path;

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
fn sync_dir(dir: &Path) -> std::io::Result<()> {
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

/// FNV-1a 64: a small, stable hash that identifies content (weights, configs, worlds); not
/// a cryptographic digest.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv64 {
    /// The empty hash (FNV-1a's offset basis).
    pub const fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    /// Adds `bytes`.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01B3);
        }
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }

    /// The hash so far as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// FNV-1a 64 of `bytes` as 16 hex digits.
pub fn fnv_hex(bytes: &[u8]) -> String {
    let mut h = Fnv64::new();
    h.write(bytes);
    h.hex()
}

/// The largest config or world file the tools read (1 MiB; ours are a few KiB): a larger
/// one is refused before it is parsed, so a huge file costs neither memory nor a huge
/// error message.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// Reads a config or world file of at most [`MAX_CONFIG_BYTES`] as UTF-8.
///
/// # Errors
/// The read's I/O error, or `InvalidData` for a file that is too large or not UTF-8 (the
/// message says which).
pub fn read_config(path: &Path) -> std::io::Result<String> {
    use std::io::Read as _;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_CONFIG_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_CONFIG_BYTES {
        return Err(invalid_data(format!(
            "larger than {MAX_CONFIG_BYTES} bytes, the most a config file may be"
        )));
    }
    String::from_utf8(bytes).map_err(|e| invalid_data(format!("not UTF-8 ({e})")))
}

/// What a tool does with an output directory that already holds a result.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Reuse {
    /// Reuse (or resume) a result of the same settings and code; refuse one of others.
    #[default]
    Matching,
    /// Compute afresh and replace whatever is there.
    Fresh,
}

/// The pointer file of a committed folder (see [`Staging`]): it names the live generation
/// and holds the hash of every file in it.
pub const POINTER: &str = "CHECKPOINT";

/// The lock file of an output folder (see [`lock_dir`]).
pub const LOCK: &str = ".lock";

const POINTER_TAG: &str = "aerotrack-commit 1";
const GENERATION_PREFIX: &str = "gen-";
const STAGING_PREFIX: &str = ".stage-";

fn invalid_data(message: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, message)
}

/// An exclusive advisory lock on an output folder (`DIR/.lock`, `flock` on Unix), held for
/// the life of the value and released by the operating system when the process dies, so a
/// killed run never leaves a stale lock.
#[derive(Debug)]
pub struct DirLock {
    file: std::fs::File,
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
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join(LOCK))?;
    match file.try_lock() {
        Ok(()) => Ok(DirLock {
            file,
            dir: dir.to_path_buf(),
        }),
        Err(std::fs::TryLockError::WouldBlock) => Err(std::io::Error::new(
            std::io::ErrorKind::WouldBlock,
            "another run is writing into this folder (it holds its .lock); wait for it or \
             choose another folder",
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

/// A folder whose content changes only as a whole: the live content is the generation
/// directory `DIR/gen-NNNNNN` that the pointer file `DIR/CHECKPOINT` names, with the hash
/// of each of its files. A new content is written into a fresh staging directory
/// ([`Staging::new`], [`Staging::path`]), synced, renamed to the next generation and made
/// live by rewriting the pointer atomically ([`Staging::commit`]); so at every instant
/// the folder holds the old or the new content, complete, and a kill at any instant loses
/// at most the content being written. Read it through [`resolve`].
///
/// The caller holds the folder's lock ([`lock_dir`]): the commit removes the staging and
/// generation directories that are not live.
#[derive(Debug)]
pub struct Staging {
    dir: std::path::PathBuf,
    path: std::path::PathBuf,
    done: bool,
}

impl Staging {
    /// A fresh, empty staging directory in `dir` (created if missing).
    ///
    /// # Errors
    /// The I/O error of creating it.
    pub fn new(dir: &Path) -> std::io::Result<Self> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static CALLS: AtomicU64 = AtomicU64::new(0);
        std::fs::create_dir_all(dir)?;
        let call = CALLS.fetch_add(1, Ordering::Relaxed);
        let path = dir.join(format!("{STAGING_PREFIX}{}-{call}", std::process::id()));
        if path.exists() {
            std::fs::remove_dir_all(&path)?;
        }
        std::fs::create_dir(&path)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            path,
            done: false,
        })
    }

    /// The staging directory to write the new content into.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Makes the staged content live: syncs every file and directory under it, hashes the
    /// files, renames it to the next generation, writes the pointer atomically, and removes
    /// the generations and staging directories that are no longer live. Returns the new
    /// generation's directory.
    ///
    /// # Errors
    /// The I/O error of the step that failed; the previous content stays live.
    pub fn commit(mut self) -> std::io::Result<std::path::PathBuf> {
        let mut files = Vec::new();
        hash_tree(&self.path, "", &mut files)?;
        fault::step()?;
        let previous = read_pointer(&self.dir)?;
        let seq = previous.as_ref().map_or(0, |p| p.seq + 1);
        let generation = format!("{GENERATION_PREFIX}{seq:06}");
        let target = self.dir.join(&generation);
        if target.exists() {
            // a generation renamed in place by a run killed before its pointer: not live
            std::fs::remove_dir_all(&target)?;
        }
        std::fs::rename(&self.path, &target)?;
        self.done = true;
        sync_dir(&self.dir)?;
        fault::step()?;
        let mut text = format!("{POINTER_TAG}\ngeneration {generation}\n");
        for (name, hash) in &files {
            text.push_str(&format!("{hash} {name}\n"));
        }
        write_atomic(&self.dir.join(POINTER), text.as_bytes())?;
        fault::step()?;
        remove_stale(&self.dir, &generation)?;
        Ok(target)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Syncs and hashes every file under `dir` (names relative to the staging root, `/`
/// separated, sorted), and syncs every directory.
fn hash_tree(dir: &Path, prefix: &str, out: &mut Vec<(String, String)>) -> std::io::Result<()> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)?.collect::<std::io::Result<_>>()?;
    entries.sort_by_key(|e| e.file_name());
    for entry in entries {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            // a temporary file of an interrupted write: not content
            continue;
        }
        let rel = format!("{prefix}{name}");
        let kind = entry.file_type()?;
        if kind.is_dir() {
            hash_tree(&entry.path(), &format!("{rel}/"), out)?;
        } else if kind.is_file() {
            let bytes = std::fs::read(entry.path())?;
            std::fs::File::open(entry.path())?.sync_all()?;
            out.push((rel, fnv_hex(&bytes)));
        }
    }
    sync_dir(dir)
}

/// Removes the generations other than `live` and every staging directory of `dir`.
fn remove_stale(dir: &Path, live: &str) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let stale = (name.starts_with(GENERATION_PREFIX) && name != live)
            || name.starts_with(STAGING_PREFIX);
        if stale && entry.file_type()?.is_dir() {
            std::fs::remove_dir_all(entry.path())?;
        }
    }
    Ok(())
}

#[derive(Debug)]
struct Pointer {
    seq: u64,
    generation: String,
    files: std::collections::BTreeMap<String, String>,
}

/// Reads `dir/CHECKPOINT`; `None` when there is none.
fn read_pointer(dir: &Path) -> std::io::Result<Option<Pointer>> {
    let path = dir.join(POINTER);
    let text = match std::fs::read(&path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    let bad = |what: &str| invalid_data(format!("{}: {what}", path.display()));
    let text = String::from_utf8(text).map_err(|_| bad("not UTF-8"))?;
    let mut lines = text.lines();
    if lines.next() != Some(POINTER_TAG) {
        return Err(bad(&format!("does not start with '{POINTER_TAG}'")));
    }
    let generation = lines
        .next()
        .and_then(|l| l.strip_prefix("generation "))
        .ok_or_else(|| bad("no generation line"))?
        .to_string();
    let seq = generation
        .strip_prefix(GENERATION_PREFIX)
        .filter(|s| s.len() == 6 || s.len() > 6 && !s.starts_with('0'))
        .and_then(|s| s.parse::<u64>().ok())
        .ok_or_else(|| bad(&format!("generation '{generation}' is not gen-NNNNNN")))?;
    let mut files = std::collections::BTreeMap::new();
    for line in lines {
        let (hash, name) = line
            .split_once(' ')
            .filter(|(h, n)| {
                h.len() == 16 && h.bytes().all(|b| b.is_ascii_hexdigit()) && !n.is_empty()
            })
            .ok_or_else(|| bad(&format!("line '{line}' is not 'HASH NAME'")))?;
        let safe = name
            .split('/')
            .all(|c| !c.is_empty() && c != "." && c != ".." && !c.contains('\\'));
        if !safe {
            return Err(bad(&format!("file name '{name}' leaves the generation")));
        }
        if files.insert(name.to_string(), hash.to_string()).is_some() {
            return Err(bad(&format!("file '{name}' is listed twice")));
        }
    }
    Ok(Some(Pointer {
        seq,
        generation,
        files,
    }))
}

/// A folder to read, as [`resolve`] found it: a plain directory, or the live generation of
/// a committed folder (then with the hash of every file in it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resolved {
    /// The directory whose files are the content.
    pub dir: std::path::PathBuf,
    /// The hash of every file under `dir` by its relative name (`/` separated), when `dir`
    /// is (inside) the live generation of a committed folder; `None` for a plain directory.
    pub hashes: Option<std::collections::BTreeMap<String, String>>,
}

impl Resolved {
    /// Whether it is (inside) a committed folder.
    pub fn is_committed(&self) -> bool {
        self.hashes.is_some()
    }

    /// The bytes of the file `name` (relative, `/` separated), checked against the
    /// manifest's hash in a committed folder.
    ///
    /// # Errors
    /// The read's I/O error (naming the file), or `InvalidData` for a file the manifest
    /// does not list or whose hash differs from it (edited, corrupt or torn).
    pub fn read(&self, name: &str) -> std::io::Result<Vec<u8>> {
        let path = self.dir.join(name);
        let bytes = std::fs::read(&path)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        if let Some(hashes) = &self.hashes {
            let Some(want) = hashes.get(name) else {
                return Err(invalid_data(format!(
                    "{}: not in the folder's {POINTER} manifest",
                    path.display()
                )));
            };
            let got = fnv_hex(&bytes);
            if &got != want {
                return Err(invalid_data(format!(
                    "{}: hash {got} differs from the {POINTER} manifest's {want} (edited, \
                     corrupt or torn)",
                    path.display()
                )));
            }
        }
        Ok(bytes)
    }

    /// Every file the manifest lists, by name, with its checked bytes (none for a plain
    /// directory): the whole live content, as the fault tests compare it.
    ///
    /// # Errors
    /// As [`Resolved::read`] for the first file that fails.
    pub fn read_all(&self) -> std::io::Result<std::collections::BTreeMap<String, Vec<u8>>> {
        let mut all = std::collections::BTreeMap::new();
        for name in self.hashes.iter().flat_map(|h| h.keys()) {
            all.insert(name.clone(), self.read(name)?);
        }
        Ok(all)
    }

    /// Checks every file the manifest lists (a no-op for a plain directory).
    ///
    /// # Errors
    /// As [`Resolved::read`] for the first file that fails.
    pub fn verify_all(&self) -> std::io::Result<()> {
        if let Some(hashes) = &self.hashes {
            for name in hashes.keys() {
                self.read(name)?;
            }
        }
        Ok(())
    }

    /// Whether the file `name` is part of the content.
    pub fn has(&self, name: &str) -> bool {
        match &self.hashes {
            Some(h) => h.contains_key(name),
            None => self.dir.join(name).is_file(),
        }
    }
}

/// Where the content of `path` lies: a folder with a pointer file ([`POINTER`]) reads as
/// its live generation; a path that does not exist reads through the nearest committed
/// folder above it (so `RUN/best` is `RUN/gen-NNNNNN/best`); any other path is a plain
/// directory.
///
/// # Errors
/// A pointer file that cannot be read or parsed, or that names a missing generation.
pub fn resolve(path: &Path) -> std::io::Result<Resolved> {
    if let Some(p) = read_pointer(path)? {
        let dir = path.join(&p.generation);
        if !dir.is_dir() {
            return Err(invalid_data(format!(
                "{}: names {}, which is missing",
                path.join(POINTER).display(),
                p.generation
            )));
        }
        return Ok(Resolved {
            dir,
            hashes: Some(p.files),
        });
    }
    if !path.exists()
        && let (Some(parent), Some(name)) = (path.parent(), path.file_name())
        && !parent.as_os_str().is_empty()
    {
        let up = resolve(parent)?;
        if let Some(hashes) = up.hashes {
            let prefix = format!("{}/", name.to_string_lossy());
            let inner = hashes
                .into_iter()
                .filter_map(|(k, v)| k.strip_prefix(&prefix).map(|k| (k.to_string(), v)))
                .collect();
            return Ok(Resolved {
                dir: up.dir.join(name),
                hashes: Some(inner),
            });
        }
    }
    Ok(Resolved {
        dir: path.to_path_buf(),
        hashes: None,
    })
}

/// Whether `dir` is a committed folder (it has a pointer file).
pub fn is_committed(dir: &Path) -> bool {
    dir.join(POINTER).is_file()
}

/// Fault injection for the crash tests: a thread can ask that its next commits fail at a
/// chosen step, leaving the disk as a kill at that instant would (nothing is cleaned up).
#[doc(hidden)]
pub mod fault {
    use std::cell::Cell;

    thread_local! {
        static LEFT: Cell<Option<u64>> = const { Cell::new(None) };
    }

    /// After `steps` more steps of commits on this thread, the next step fails (and every
    /// one after it, until [`disarm`]); `None` disarms.
    pub fn arm(steps: Option<u64>) {
        LEFT.with(|l| l.set(steps));
    }

    /// Stops injecting faults on this thread.
    pub fn disarm() {
        arm(None);
    }

    /// Counts a step; fails when the armed count is used up.
    pub(crate) fn step() -> std::io::Result<()> {
        LEFT.with(|l| match l.get() {
            Some(0) => Err(std::io::Error::other("injected fault (simulated kill)")),
            Some(n) => {
                l.set(Some(n - 1));
                Ok(())
            }
            None => Ok(()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("aerotrack-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn commit(dir: &Path, files: &[(&str, &str)]) -> std::io::Result<std::path::PathBuf> {
        let stage = Staging::new(dir)?;
        for (name, text) in files {
            write_atomic(&stage.path().join(name), text.as_bytes())?;
        }
        stage.commit()
    }

    #[test]
    fn a_committed_folder_reads_as_its_live_generation_and_keeps_no_other() {
        let dir = tmp("commit");
        assert!(!resolve(&dir).unwrap().is_committed());
        commit(&dir, &[("a.txt", "one"), ("best/b.txt", "two")]).unwrap();
        let r = resolve(&dir).unwrap();
        assert_eq!(r.read("a.txt").unwrap(), b"one");
        assert_eq!(r.read("best/b.txt").unwrap(), b"two");
        // a path inside the folder reads through its pointer
        let inner = resolve(&dir.join("best")).unwrap();
        assert_eq!(inner.read("b.txt").unwrap(), b"two");
        assert!(inner.has("b.txt") && !inner.has("a.txt"));
        let second = commit(&dir, &[("a.txt", "three")]).unwrap();
        let r = resolve(&dir).unwrap();
        assert_eq!(r.dir, second);
        assert_eq!(r.read("a.txt").unwrap(), b"three");
        assert!(!r.has("best/b.txt"));
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 2, "the pointer and one generation: {names:?}");
        // an edited file is refused, naming the manifest
        std::fs::write(second.join("a.txt"), "edited").unwrap();
        let e = r.read("a.txt").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("manifest"), "{e}");
        assert!(r.verify_all().is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_fault_at_any_commit_step_leaves_the_old_content_or_the_new() {
        let dir = tmp("fault");
        commit(&dir, &[("a.txt", "old")]).unwrap();
        for step in 0.. {
            fault::arm(Some(step));
            let r = commit(&dir, &[("a.txt", "new"), ("b.txt", "new")]);
            fault::disarm();
            let live = resolve(&dir).unwrap();
            live.verify_all().unwrap();
            let a = live.read("a.txt").unwrap();
            match r {
                Ok(_) => {
                    assert_eq!(a, b"new");
                    break;
                }
                Err(_) => assert!(
                    a == b"old" && !live.has("b.txt") || a == b"new" && live.has("b.txt"),
                    "step {step}"
                ),
            }
            // back to the old content for the next step
            commit(&dir, &[("a.txt", "old")]).unwrap();
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_bad_pointer_is_an_error_not_a_plain_folder() {
        let dir = tmp("pointer");
        std::fs::create_dir_all(&dir).unwrap();
        for text in [
            "garbage",
            "aerotrack-commit 1\ngeneration gen-000001\n",
            "aerotrack-commit 1\ngeneration nope\n",
            "aerotrack-commit 1\ngeneration gen-000000\n0123456789abcdef ../x\n",
        ] {
            std::fs::create_dir_all(dir.join("gen-000000")).unwrap();
            std::fs::write(dir.join(POINTER), text).unwrap();
            let e = resolve(&dir).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidData, "{text}: {e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_locked_folder_refuses_a_second_lock_until_released() {
        let dir = tmp("lock");
        let first = lock_dir(&dir).unwrap();
        let e = lock_dir(&dir).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock);
        assert!(e.to_string().contains("another run"), "{e}");
        drop(first);
        let again = lock_dir(&dir).unwrap();
        assert_eq!(again.dir(), dir.as_path());
        drop(again);
        // an unwritable place is an error at once
        std::fs::write(dir.join("file"), "x").unwrap();
        assert!(lock_dir(&dir.join("file")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_config_file_over_the_limit_is_refused_before_parsing() {
        let dir = tmp("config");
        std::fs::create_dir_all(&dir).unwrap();
        let big = dir.join("big.toml");
        let file = std::fs::File::create(&big).unwrap();
        file.set_len(MAX_CONFIG_BYTES + 1).unwrap();
        let e = read_config(&big).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("larger than"), "{e}");
        std::fs::write(&big, "a = 1\n").unwrap();
        assert_eq!(read_config(&big).unwrap(), "a = 1\n");
        std::fs::write(&big, [0xff, 0xfe]).unwrap();
        assert!(read_config(&big).unwrap_err().to_string().contains("UTF-8"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

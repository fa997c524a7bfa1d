//! Files every crate of aerotrack writes the same way: the one atomic write, the one
//! content hash (FNV-1a 64) that names worlds, checkpoints and runs, the lock of an output
//! folder, and the two ways a folder changes only as a whole: a committed folder read
//! through its pointer ([`Staging`], [`resolve`]: checkpoints) and a plain result folder
//! switched with its new content in one atomic exchange ([`Replace`]: tables, figures).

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
fn same_file(file: &std::fs::File, path: &Path) -> std::io::Result<bool> {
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

/// Fault injection for the crash tests: a thread can ask that its next commits fail at a
/// chosen step, leaving the disk as a kill at that instant would (nothing is cleaned up).
#[doc(hidden)]
pub mod fault {
    use std::cell::Cell;

    thread_local! {
        static LEFT: Cell<Option<u64>> = const { Cell::new(None) };
        static NO_EXCHANGE: Cell<bool> = const { Cell::new(false) };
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

    /// Whether an armed count has been used up on this thread (the simulated kill
    /// happened: nothing is cleaned up after it).
    pub fn tripped() -> bool {
        LEFT.with(|l| l.get() == Some(0))
    }

    /// Turns the atomic exchange of [`super::Replace`] off (`false`) or on on this thread,
    /// to test the fallback's two renames where the exchange works.
    pub fn allow_exchange(on: bool) {
        NO_EXCHANGE.with(|x| x.set(!on));
    }

    #[cfg_attr(not(any(target_os = "linux", target_os = "android")), allow(dead_code))]
    pub(crate) fn exchange_allowed() -> bool {
        !NO_EXCHANGE.with(Cell::get)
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

    /// Every non-hidden entry under `dir` with its bytes (folders as `name/`).
    fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
        let mut all = std::collections::BTreeMap::new();
        let Ok(entries) = std::fs::read_dir(dir) else {
            return all;
        };
        for entry in entries {
            let entry = entry.unwrap();
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                continue;
            }
            if entry.file_type().unwrap().is_dir() {
                for (k, v) in snapshot(&entry.path()) {
                    all.insert(format!("{name}/{k}"), v);
                }
            } else {
                all.insert(name, std::fs::read(entry.path()).unwrap());
            }
        }
        all
    }

    /// The names beside `dir` that start with `.NAME.`: a replace's stale siblings.
    fn siblings(dir: &Path) -> Vec<String> {
        let prefix = format!(".{}.", dir.file_name().unwrap().to_string_lossy());
        std::fs::read_dir(dir.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(&prefix))
            .collect()
    }

    const LAYOUT: Layout<'static> = Layout {
        owned: &["a.txt", "b.txt", "figs"],
        kept: &["other.md", "theirs"],
    };

    fn replace(dir: &Path, files: &[(&str, &str)]) -> std::io::Result<()> {
        let r = Replace::begin(dir, LAYOUT)?;
        for (name, text) in files {
            write_atomic(&r.path().join(name), text.as_bytes())?;
        }
        r.commit()
    }

    #[test]
    fn a_replaced_folder_holds_its_new_content_whole_beside_the_kept_entries() {
        let root = tmp("replace");
        let dir = root.join("out");
        std::fs::create_dir_all(dir.join("theirs")).unwrap();
        std::fs::write(dir.join("theirs/t.csv"), "kept").unwrap();
        std::fs::write(dir.join("other.md"), "kept too").unwrap();
        replace(&dir, &[("a.txt", "one"), ("figs/f.svg", "<svg/>")]).unwrap();
        let first = snapshot(&dir);
        assert_eq!(
            first.keys().collect::<Vec<_>>(),
            ["a.txt", "figs/f.svg", "other.md", "theirs/t.csv"]
        );
        assert_eq!(first["theirs/t.csv"], b"kept");
        // a second run that writes other entries leaves none of the first run's
        replace(&dir, &[("b.txt", "two")]).unwrap();
        let second = snapshot(&dir);
        assert_eq!(
            second.keys().collect::<Vec<_>>(),
            ["b.txt", "other.md", "theirs/t.csv"]
        );
        assert!(siblings(&dir).is_empty(), "{:?}", siblings(&dir));
        // the lock is the folder's, and free after the run
        let during = Replace::begin(&dir, LAYOUT).unwrap();
        let e = lock_dir(&dir).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock);
        let e = Replace::begin(&dir, LAYOUT).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock);
        drop(during);
        assert!(
            siblings(&dir).is_empty(),
            "a dropped replace leaves nothing"
        );
        drop(lock_dir(&dir).unwrap());
        // an entry the layout does not know is refused, and nothing changes
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        let e = replace(&dir, &[("a.txt", "three")]).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("'notes.txt'"), "{e}");
        assert_eq!(std::fs::read(dir.join("notes.txt")).unwrap(), b"mine");
        std::fs::remove_file(dir.join("notes.txt")).unwrap();
        assert_eq!(snapshot(&dir), second);
        // a tool writing outside its layout is caught at the commit, nothing changes
        let e = replace(&dir, &[("stray.txt", "x")]).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert_eq!(snapshot(&dir), second);
        assert!(siblings(&dir).is_empty());
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_fault_at_any_replace_step_leaves_the_old_content_or_the_new() {
        // the exchange; the fallback's two renames, the next run finding the folder missing
        // or (a run that started between the renames) made anew and empty
        for (exchange, remade) in [(true, false), (false, false), (false, true)] {
            let root = tmp(&format!("replace-fault-{exchange}-{remade}"));
            let dir = root.join("out");
            let old: &[(&str, &str)] = &[("a.txt", "old"), ("figs/f.svg", "old")];
            let new: &[(&str, &str)] = &[("b.txt", "new"), ("figs/g.svg", "new")];
            std::fs::create_dir_all(dir.join("theirs")).unwrap();
            std::fs::write(dir.join("theirs/t.csv"), "kept").unwrap();
            replace(&dir, new).unwrap();
            let want_new = snapshot(&dir);
            replace(&dir, old).unwrap();
            let want_old = snapshot(&dir);
            fault::allow_exchange(exchange);
            let mut seen_new = false;
            for step in 0.. {
                fault::arm(Some(step));
                let r = replace(&dir, new);
                fault::disarm();
                if exchange || r.is_ok() {
                    // what a reader finds right after the kill, with no recovery
                    let now = snapshot(&dir);
                    assert!(now == want_old || now == want_new, "step {step}: {now:?}");
                }
                if remade && !dir.exists() {
                    drop(lock_dir(&dir).unwrap());
                }
                // the next run cleans up (and, after the fallback's first rename, restores)
                drop(Replace::begin(&dir, LAYOUT).unwrap());
                assert!(
                    siblings(&dir).is_empty(),
                    "step {step}: {:?}",
                    siblings(&dir)
                );
                let now = snapshot(&dir);
                assert!(now == want_old || now == want_new, "step {step}: {now:?}");
                seen_new |= now == want_new && r.is_err();
                if r.is_ok() {
                    assert_eq!(now, want_new);
                    assert!(step >= 4, "only {step} fault points");
                    break;
                }
                replace(&dir, old).unwrap();
            }
            fault::allow_exchange(true);
            assert!(seen_new, "a kill after the switch keeps the new content");
            let _ = std::fs::remove_dir_all(&root);
        }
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

//! Folders that change only as a whole through a pointer file: staged generations
//! ([`Staging`]) and their readers ([`resolve`]).

use std::path::Path;

use crate::atomic::sync_dir;
use crate::hook as fault;
use crate::{POINTER, fnv_hex, invalid_data, write_atomic};

const POINTER_TAG: &str = "aerotrack-commit 1";
const GENERATION_PREFIX: &str = "gen-";
const STAGING_PREFIX: &str = ".stage-";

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

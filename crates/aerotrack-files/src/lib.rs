//! The file layer of aerotrack: files every crate writes the same way.
//!
//! - the one atomic write ([`write_atomic`]: temporary file, sync, rename, directory sync);
//! - the one content hash, FNV-1a 64 ([`Fnv64`], [`fnv_hex`]), which names worlds,
//!   checkpoints, runs and the seeds the simulator derives;
//! - a bounded read of config and world files ([`read_config`]);
//! - the lock of an output folder ([`lock_dir`]: one run at a time writes into it);
//! - folders that change only as a whole: a committed folder read through its pointer file
//!   ([`Staging`], [`resolve`]: checkpoints), and, with the `replace` feature (on by default),
//!   a plain result folder switched with its new content in one atomic exchange
//!   ([`Replace`]: tables, figures).
//!
//! It depends on no other aerotrack crate. The simulator uses it without default features
//! (hash and config read only), so a user of the simulator alone does not build the
//! exchange or its `rustix` dependency. The crash tests' switches (`fault`) are compiled in
//! only with the `fault` feature, which only dev-dependencies turn on.
//!
//! # Example
//! ```
//! use aerotrack_files::{Staging, fnv_hex, lock_dir, resolve, write_atomic};
//!
//! let dir = std::env::temp_dir().join(format!("aerotrack-files-doc-{}", std::process::id()));
//! let _lock = lock_dir(&dir)?;
//! let stage = Staging::new(&dir)?;
//! write_atomic(&stage.path().join("weights.bin"), b"0123")?;
//! stage.commit()?;
//! let live = resolve(&dir)?;
//! assert_eq!(live.read("weights.bin")?, b"0123");
//! assert_eq!(fnv_hex(b""), "cbf29ce484222325");
//! # drop(_lock);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), std::io::Error>(())
//! ```

mod atomic;
mod hash;
mod hook;
mod lock;
mod read;
#[cfg(feature = "replace")]
mod replace;
mod staging;
#[cfg(test)]
mod tests;

/// Fault injection for the crash tests (the `fault` feature): a thread can ask that its next
/// commits fail at a chosen step, leaving the disk as a kill at that instant would (nothing
/// is cleaned up after it).
#[cfg(any(test, feature = "fault"))]
pub mod fault {
    pub use crate::hook::{allow_exchange, arm, disarm, tripped};
}

pub use atomic::write_atomic;
pub use hash::{Fnv64, fnv_hex};
pub use lock::{DirLock, lock_dir};
pub use read::{MAX_CONFIG_BYTES, read_config};
#[cfg(feature = "replace")]
pub use replace::{Layout, Replace};
pub use staging::{Resolved, Staging, is_committed, resolve};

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

fn invalid_data(message: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, message)
}

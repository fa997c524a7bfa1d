//! Reading a config or world file, bounded in size.

use std::path::Path;

use crate::invalid_data;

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

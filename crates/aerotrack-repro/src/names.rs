//! Every page, folder and file name the reproduction's tools write into the results folder,
//! in one place (the tools' pages, the folders they own, and the README's results block),
//! so that the output layer, `--check` and the pages agree on them without importing each
//! other.

/// The page `--check` skips.
pub const RUN_PAGE: &str = "RUN.md";
/// The results page.
pub const PAGE: &str = "REPRODUCTION.md";
/// The README's results block starts with this line …
pub const README_BEGIN: &str = "<!-- results: written by `cargo xtask reproduce`, do not edit -->";
/// … and ends with this one.
pub const README_END: &str = "<!-- end of results -->";

/// Where the map's files go under the results directory.
pub const SWEEP_DIR: &str = "sweep";
/// The map's page (in the results directory).
pub const SWEEP_PAGE: &str = "SWEEP.md";
/// The map's machine-readable summary (under [`SWEEP_DIR`]).
pub const SUMMARY: &str = "summary.csv";

/// The ablations' page.
pub const ABLATIONS_PAGE: &str = "ABLATIONS.md";

/// The ablations' folder of figures and CSV files.
pub const ABLATIONS_DIR: &str = "ablations";

/// The README's results block, if it has one.
pub fn readme_block_of(text: &str) -> Option<&str> {
    let start = text.find(README_BEGIN)?;
    let end = text[start..].find(README_END)? + start + README_END.len();
    Some(&text[start..end])
}

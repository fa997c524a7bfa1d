//! The results folder that `cargo xtask reproduce`, `sweep`, `ablations` and `study` share
//! (`docs/results` by default): which tool writes which entry, and the start of a tool's
//! new content there ([`begin`]). Each tool replaces its own entries as a whole
//! ([`aerotrack_files::Replace`]: staged beside the folder, switched in with one atomic
//! exchange) and carries the other tools' entries over unchanged, so readers keep the plain
//! paths (`docs/results/REPRODUCTION.md`) and never see a mix of two runs.

use std::path::Path;

use aerotrack_files::{Layout, Replace};

use aerotrack_registry::error::{Result, ToolError, io};

/// A tool that writes into the results folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    /// `cargo xtask reproduce`.
    Reproduce,
    /// `cargo xtask sweep`.
    Sweep,
    /// `cargo xtask ablations`.
    Ablations,
    /// `cargo xtask study`.
    Study,
    /// `cargo xtask rendered`.
    Rendered,
    /// `cargo xtask budget`.
    Budget,
}

/// Every tool, in one list.
pub const TOOLS: [Tool; 6] = [
    Tool::Reproduce,
    Tool::Sweep,
    Tool::Ablations,
    Tool::Study,
    Tool::Rendered,
    Tool::Budget,
];

/// What `cargo xtask reproduce` writes: the pages, figures and CSV of
/// [`crate::pages::report::write_results`] and the run record.
pub const REPRODUCE_ENTRIES: [&str; 16] = [
    "fig4_cle_px.svg",
    "fig4_cle_deg.svg",
    "ground_track.svg",
    "image_quality.svg",
    "fig5_ro.svg",
    "ppo_learning_curve.svg",
    "ppo_episodes.csv",
    crate::names::LEARNING_CURVES,
    "srm_learning_curve.svg",
    "srm_epochs.csv",
    "cle_samples.csv",
    "stability_episodes.csv",
    "image_quality.csv",
    "robustness_runs.csv",
    crate::names::PAGE,
    crate::names::RUN_PAGE,
];

/// What `cargo xtask sweep` writes.
pub const SWEEP_ENTRIES: [&str; 2] = [crate::names::SWEEP_PAGE, crate::names::SWEEP_DIR];

/// What `cargo xtask ablations` writes.
pub const ABLATION_ENTRIES: [&str; 2] = [crate::names::ABLATIONS_PAGE, crate::names::ABLATIONS_DIR];

/// What `cargo xtask study` writes.
pub const STUDY_ENTRIES: [&str; 2] = [crate::names::STUDY_PAGE, crate::names::STUDY_DIR];

/// What `cargo xtask rendered` writes.
pub const RENDERED_ENTRIES: [&str; 2] = [crate::names::RENDERED_PAGE, crate::names::RENDERED_DIR];

/// What `cargo xtask budget` writes.
pub const BUDGET_ENTRIES: [&str; 2] = [crate::names::BUDGET_PAGE, crate::names::BUDGET_DIR];

impl Tool {
    /// The entries this tool writes.
    pub fn entries(self) -> &'static [&'static str] {
        match self {
            Tool::Reproduce => &REPRODUCE_ENTRIES,
            Tool::Sweep => &SWEEP_ENTRIES,
            Tool::Ablations => &ABLATION_ENTRIES,
            Tool::Study => &STUDY_ENTRIES,
            Tool::Rendered => &RENDERED_ENTRIES,
            Tool::Budget => &BUDGET_ENTRIES,
        }
    }
}

/// Locks the results folder `dir` (the value of `option`) for `tool`'s run and starts its
/// new content: write into [`Replace::path`], then [`Replace::commit`]. Call before any work.
///
/// # Errors
/// [`ToolError::Usage`] naming the option when the folder cannot be used (it holds an
/// entry no tool writes there, or it cannot be created); [`ToolError::Io`] when another
/// run is writing into it.
pub fn begin(dir: &Path, option: &str, tool: Tool) -> Result<Replace> {
    let kept: Vec<&str> = TOOLS
        .into_iter()
        .filter(|t| *t != tool)
        .flat_map(|t| t.entries().iter().copied())
        .collect();
    let layout = Layout {
        owned: tool.entries(),
        kept: &kept,
    };
    Replace::begin(dir, layout).map_err(|e| {
        if e.kind() == std::io::ErrorKind::WouldBlock {
            io(dir, e)
        } else {
            ToolError::Usage(format!("{option} {}: {e}", dir.display()))
        }
    })
}

/// Makes `folder`'s new content live.
///
/// # Errors
/// [`ToolError::Io`] naming `dir`; the folder keeps its previous content.
pub fn commit(folder: Replace, dir: &Path) -> Result<()> {
    folder.commit().map_err(|e| io(dir, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tools_write_disjoint_entries_of_the_committed_folder() {
        let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results");
        let mut all: Vec<&str> = TOOLS
            .into_iter()
            .flat_map(|t| t.entries().iter().copied())
            .collect();
        let n = all.len();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), n, "no entry has two writers");
        // every entry of the committed folder has a writer, and every writer's entry is
        // there, but the study's, the rendered world's and the budget curve's until their
        // (hours-long) runs are committed
        let mut found: Vec<String> = std::fs::read_dir(&committed)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with('.'))
            .collect();
        found.sort_unstable();
        let expected: Vec<&str> = all
            .into_iter()
            .filter(|e| {
                found.iter().any(|f| f == e)
                    || !(STUDY_ENTRIES.contains(e)
                        || RENDERED_ENTRIES.contains(e)
                        || BUDGET_ENTRIES.contains(e))
            })
            .collect();
        assert_eq!(found, expected);
    }
}

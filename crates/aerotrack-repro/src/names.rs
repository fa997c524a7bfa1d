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
/// Every agent's learning curve, in windows of training episodes.
pub const LEARNING_CURVES: &str = "ppo_learning_curves.csv";

/// The map's page (in the results directory).
pub const SWEEP_PAGE: &str = "SWEEP.md";
/// The map's machine-readable summary (under [`SWEEP_DIR`]).
pub const SUMMARY: &str = "summary.csv";

/// The ablations' page.
pub const ABLATIONS_PAGE: &str = "ABLATIONS.md";

/// The many-seed study's page.
pub const STUDY_PAGE: &str = "STUDY.md";
/// The study's folder (its CSV).
pub const STUDY_DIR: &str = "study";
/// The study's CSV, one row per agent (under [`STUDY_DIR`]).
pub const STUDY_CSV: &str = "study/study.csv";
/// The study's CSV of what each agent does around the cut, the study's, the confirmation's
/// fresh agents and every agent on the held-out cuts (under [`STUDY_DIR`]).
pub const STUDY_CUTS_CSV: &str = "study/cuts.csv";

/// The pages the reproduction quotes or sits beside but does not regenerate, each with the
/// file beside it that holds its numbers and the `cargo xtask` command that writes both:
/// `--check` judges their provenance instead.
pub const QUOTED: [(&str, &str, &str); 4] = [
    (SWEEP_PAGE, "sweep/summary.csv", "sweep"),
    (ABLATIONS_PAGE, "ablations/ablations.csv", "ablations"),
    (STUDY_PAGE, STUDY_CSV, "study"),
    (BUDGET_PAGE, BUDGET_CSV, "budget"),
];

/// The training-budget curve's page (`cargo xtask budget`).
pub const BUDGET_PAGE: &str = "BUDGET.md";
/// Its folder of figures and CSV files.
pub const BUDGET_DIR: &str = "budget";
/// Its CSV, one row per agent (under [`BUDGET_DIR`]).
pub const BUDGET_CSV: &str = "budget/budget.csv";

/// The rendered world's page (`cargo xtask rendered`).
pub const RENDERED_PAGE: &str = "RENDERED.md";
/// The rendered world's folder of CSV files.
pub const RENDERED_DIR: &str = "rendered";

/// The ablations' folder of figures and CSV files.
pub const ABLATIONS_DIR: &str = "ablations";

/// The README's results block, if it has one.
pub fn readme_block_of(text: &str) -> Option<&str> {
    let start = text.find(README_BEGIN)?;
    let end = text[start..].find(README_END)? + start + README_END.len();
    Some(&text[start..end])
}

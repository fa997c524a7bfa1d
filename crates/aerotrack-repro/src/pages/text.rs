//! Text helpers of the pages: Markdown tables, optional numbers, interval estimates and their
//! text.

use std::fmt::Write as _;

/// A table with left-aligned, unpadded cells (for text; numbers use eval's padded tables).
pub(crate) fn text_table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        headers.join(" | "),
        "---|".repeat(headers.len())
    );
    for r in rows {
        let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    s
}

pub(crate) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{v:.digits$}"))
}

/// An IQM with its interval, `0.1234 [0.1100, 0.1300]`.
pub(crate) fn interval_text(i: Option<aerotrack_stats::Interval>, digits: usize) -> String {
    i.map_or("—".into(), |i| {
        format!(
            "{:.digits$} [{:.digits$}, {:.digits$}]",
            i.estimate, i.lo, i.hi
        )
    })
}

/// The seed of every bootstrap interval of the pages (the IQMs' through [`bootstrap`], the
/// pooled out-of-view figure's in `recovery::pooled_interval`): one statistic of one set of
/// scores prints one interval wherever it is printed.
pub(crate) const INTERVAL_SEED: u64 = 27;

/// The bootstrap options of every IQM interval of the pages: 95 %, percentile,
/// [`aerotrack_stats::agents::BOOTSTRAP_REPLICATES`] replicates, the agents (seeds)
/// resampled jointly over the scenarios, [`INTERVAL_SEED`].
pub(crate) fn bootstrap() -> aerotrack_stats::agents::BootstrapOptions {
    aerotrack_stats::agents::BootstrapOptions {
        seed: INTERVAL_SEED,
        ..Default::default()
    }
}

/// The IQM over every cell of `scores` (scenarios × seeds, the same seeds in every
/// scenario) and its 95 % interval, the seeds resampled jointly (`None` when a scenario
/// lacks a seed's score or there are none).
pub(crate) fn interval(scores: &[Vec<f64>]) -> Option<aerotrack_stats::Interval> {
    use aerotrack_stats::agents::{Aggregate, ScoreMatrix, aggregate_interval};
    let m = ScoreMatrix::from_scenarios("scores", scores).ok()?;
    aggregate_interval(&m, Aggregate::Iqm, &bootstrap()).ok()
}

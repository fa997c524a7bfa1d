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

/// The IQM and 95 % stratified-bootstrap interval of `scores` (tasks × seeds).
pub(crate) fn interval(scores: &[Vec<f64>], salt: u64) -> Option<aerotrack_stats::Interval> {
    aerotrack_stats::stratified_bootstrap_iqm(scores, crate::plan::BOOTSTRAP_REPS, salt).ok()
}

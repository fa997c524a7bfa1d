//! The claims map's verdicts as data: one [`Verdict`] per claim and cell of the map, their
//! CSV (`sweep/summary.csv`), read back by the reproduction's page, and the sentences that
//! page prints from them.

use std::fmt::Write as _;

use aerotrack_registry::error::{Result, ToolError};

use crate::analysis::claims::{Level, range_text};
use crate::names::SUMMARY;

/// The claims of the map: key, title, what `value` and `other` are.
pub const CLAIMS: [(&str, &str, &str); 9] = [
    (
        "fig4_deg",
        "Fig. 4 in degrees: PID's CLE ≥ 1.5× PPO's in every scenario",
        "smallest PID/PPO CLE ratio (°) over the scenarios; other: PPO's mean CLE °",
    ),
    (
        "table3_outfov",
        "Table 3: PPO's vehicle mostly out of view when the signal returns",
        "PPO's outFoV share %; other: pid's outFoV share %",
    ),
    (
        "ro_vs_pid",
        "PPO more robust than pid (lower Ro)",
        "PPO's Ro %; other: pid's Ro %",
    ),
    (
        "ro_vs_pid-reset",
        "PPO more robust than pid-reset (lower Ro)",
        "PPO's Ro %; other: pid-reset's Ro %",
    ),
    (
        "ro_vs_pid-corner",
        "PPO more robust than pid-corner (lower Ro)",
        "PPO's Ro %; other: pid-corner's Ro %",
    ),
    (
        "ro_vs_predictive",
        "PPO more robust than predictive (lower Ro)",
        "PPO's Ro %; other: predictive's Ro %",
    ),
    (
        "iq_ppo",
        "Image quality: PPO's p̄ ≥ 0.9 by frame 60 and held",
        "PPO's mean p̄ over the last 100 frames; other: first frame at 0.9 (401 = never)",
    ),
    (
        "iq_pid",
        "Image quality: PID's p̄ ends at ≈ 0.124",
        "PID's mean p̄ over the last 100 frames; other: its p̄ at the start",
    ),
    (
        "predictive_vs_ppo",
        "Addition: the predictive baseline tracks more precisely than PPO (mean CLE °)",
        "predictive/PPO mean CLE ratio (°), the largest over the scenarios; other: PPO's mean CLE °",
    ),
];

/// One line of the map's summary: a claim's verdict in one cell (and cut length).
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// The claim's key (`fig4_deg`, `table3_outfov`, `ro_vs_pid`, …).
    pub claim: String,
    /// The cell's K.
    pub k: f64,
    /// The cell's UAV mode.
    pub mode: String,
    /// The cut length, `None` for a claim that does not depend on it.
    pub cut: Option<u32>,
    /// The verdict.
    pub level: Level,
    /// The number it rests on.
    pub value: f64,
    /// The figure beside it (for the "why": the agent's or the rival's number).
    pub other: f64,
}

/// The value of fact `key` over the map (its range).
fn fact(verdicts: &[Verdict], key: &str, of: fn(&Verdict) -> f64) -> Option<(f64, f64)> {
    range(verdicts.iter().filter(|v| v.claim == key).map(of))
}

/// A fact's values by world kind (follow, hover): `a–b (follow), c–d (hover)`.
fn fact_by_mode(verdicts: &[Verdict], key: &str, digits: usize) -> String {
    ["follow", "hover"]
        .iter()
        .filter_map(|m| {
            let r = range(
                verdicts
                    .iter()
                    .filter(|v| v.claim == key && v.mode == *m)
                    .map(|v| v.value),
            )?;
            Some(format!("{} ({m})", range_text(Some(r), digits)))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

pub(crate) fn level_key(l: Level) -> &'static str {
    match l {
        Level::Reproduced => "holds",
        Level::Partly => "partly",
        Level::NotReproduced => "fails",
    }
}

fn parse_level(s: &str) -> Option<Level> {
    match s {
        "holds" => Some(Level::Reproduced),
        "partly" => Some(Level::Partly),
        "fails" => Some(Level::NotReproduced),
        _ => None,
    }
}

/// The summary as CSV: `claim,k,uav,cut,verdict,value,other`.
pub fn summary_csv(verdicts: &[Verdict]) -> String {
    let mut s = String::from("claim,k,uav,cut,verdict,value,other\n");
    for v in verdicts {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.6},{:.6}",
            v.claim,
            v.k,
            v.mode,
            v.cut.map_or(String::new(), |c| c.to_string()),
            level_key(v.level),
            v.value,
            v.other
        );
    }
    s
}

/// Reads a summary written by [`summary_csv`].
///
/// # Errors
/// A line that is not one of the summary's, naming the line.
pub fn parse_summary(text: &str) -> Result<Vec<Verdict>> {
    let mut out = Vec::new();
    // the provenance record (a `#` line) and the header are not rows
    let rows = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.starts_with('#'))
        .skip(1);
    for (i, line) in rows {
        let bad = || ToolError::Inconsistent(format!("{SUMMARY} line {}: {line}", i + 1));
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 7 {
            return Err(bad());
        }
        out.push(Verdict {
            claim: f[0].to_string(),
            k: f[1].parse().map_err(|_| bad())?,
            mode: f[2].to_string(),
            cut: if f[3].is_empty() {
                None
            } else {
                Some(f[3].parse().map_err(|_| bad())?)
            },
            level: parse_level(f[4]).ok_or_else(bad)?,
            value: f[5].parse().map_err(|_| bad())?,
            other: f[6].parse().map_err(|_| bad())?,
        });
    }
    Ok(out)
}

pub(crate) fn cell_name(v: &Verdict) -> String {
    format!("K {}, {}", v.k, v.mode)
}

/// The smallest and largest finite value.
fn range(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    crate::analysis::claims::range(v.map(|x| Some(x).filter(|x| x.is_finite())))
}

/// For each claim, plain sentences on where in the map it holds, where it fails, and the
/// numbers behind it (used by `SWEEP.md` and by the reproduction's page).
pub fn sentences(verdicts: &[Verdict]) -> String {
    let mut s = String::new();
    for (key, title, _) in CLAIMS {
        let rows: Vec<&Verdict> = verdicts.iter().filter(|v| v.claim == key).collect();
        if rows.is_empty() {
            continue;
        }
        s += &where_it_holds(title, &rows);
        s += &why(verdicts, key, &Judged(rows));
        s += "\n";
    }
    s
}

/// The first sentences on claim `title`: in how many of its cells `rows` it holds, partly
/// holds and fails, and in which worlds it holds and fails.
fn where_it_holds(title: &str, rows: &[&Verdict]) -> String {
    let mut s = String::new();
    let n = rows.len();
    let count = |l: Level| rows.iter().filter(|v| v.level == l).count();
    let (h, p, f) = (
        count(Level::Reproduced),
        count(Level::Partly),
        count(Level::NotReproduced),
    );
    let unit = if rows[0].cut.is_some() {
        "cells (world × cut length)"
    } else {
        "worlds"
    };
    let _ = write!(
        s,
        "- **{title}.** Holds in {h} of {n} {unit}, partly in {p}, fails in {f}."
    );
    // Where it holds and where it fails, by world.
    let mut worlds: Vec<String> = rows.iter().map(|v| cell_name(v)).collect();
    worlds.dedup();
    let by = |l: Level| -> Vec<String> {
        worlds
            .iter()
            .filter_map(|w| {
                let cuts: Vec<String> = rows
                    .iter()
                    .filter(|v| &cell_name(v) == w && v.level == l)
                    .map(|v| v.cut.map_or(String::new(), |c| c.to_string()))
                    .collect();
                if cuts.is_empty() {
                    None
                } else if cuts[0].is_empty() {
                    Some(w.clone())
                } else {
                    Some(format!("{w} (cuts {})", cuts.join(", ")))
                }
            })
            .collect()
    };
    let holds = by(Level::Reproduced);
    let fails = by(Level::NotReproduced);
    if !holds.is_empty() && holds.len() < worlds.len() || (!holds.is_empty() && f > 0) {
        let _ = write!(s, " It holds in {}.", holds.join("; "));
    }
    if !fails.is_empty() && h + p > 0 {
        let _ = write!(s, " It fails in {}.", fails.join("; "));
    }
    s
}

/// The cells of one claim.
struct Judged<'a>(Vec<&'a Verdict>);

impl Judged<'_> {
    /// The range of the values of the cells with verdict `l`.
    fn value(&self, l: Level) -> Option<(f64, f64)> {
        range(self.0.iter().filter(|v| v.level == l).map(|v| v.value))
    }

    /// The range of the figures beside the values of the cells with verdict `l`.
    fn other(&self, l: Level) -> Option<(f64, f64)> {
        range(self.0.iter().filter(|v| v.level == l).map(|v| v.other))
    }

    /// The range of `f` over every cell.
    fn all(&self, f: &dyn Fn(&Verdict) -> f64) -> Option<(f64, f64)> {
        range(self.0.iter().map(|v| f(v)))
    }
}

/// "where it fails … ; where it holds …" with `f`'s text per verdict, leaving out a side
/// with no cells.
fn sides(f: &dyn Fn(Level) -> Option<String>) -> String {
    let parts: Vec<String> = [
        (Level::NotReproduced, "where it fails"),
        (Level::Partly, "where it partly holds"),
        (Level::Reproduced, "where it holds"),
    ]
    .iter()
    .filter_map(|(l, w)| f(*l).map(|t| format!("{t} {w}")))
    .collect();
    parts.join("; ")
}

/// The "Why:" sentence on claim `key` from its cells `rows` (and the facts among
/// `verdicts`).
fn why(verdicts: &[Verdict], key: &str, rows: &Judged) -> String {
    match key {
        "fig4_deg" => fig4_why(verdicts, rows),
        "table3_outfov" => outfov_why(verdicts, rows),
        k if k.starts_with("ro_vs_") => ro_why(k, rows),
        "iq_ppo" => format!(
            " Why: PPO's p̄ over the last 100 frames is {}.",
            sides(&|l| rows.value(l).map(|r| range_text(Some(r), 3)))
        ),
        "iq_pid" => format!(
            " Why: PID's p̄ at the end is {} (at the start {}); PID holds 50×, so its p̄ moves only with the range.",
            range_text(rows.all(&|v| v.value), 3),
            range_text(rows.all(&|v| v.other), 3)
        ),
        "predictive_vs_ppo" => format!(
            " Why: the largest predictive/PPO CLE ratio over the scenarios is {}; PPO's mean CLE is {}°.",
            sides(&|l| rows.value(l).map(|r| range_text(Some(r), 2))),
            range_text(rows.all(&|v| v.other), 3)
        ),
        _ => String::new(),
    }
}

/// Fig. 4 in degrees: the ratios, PPO's CLE, and the floors PID and quantized-truth reach.
fn fig4_why(verdicts: &[Verdict], rows: &Judged) -> String {
    format!(
        " Why: the smallest PID/PPO CLE ratio in degrees is {}; PPO's mean CLE is {}°, while PID at 50× with continuous commands reaches {}° and the true aim rounded to the agent's five action levels (quantized-truth, the floor of any controller that acts as the agent does) {}°: PID sits near that floor and the agent {}× above it.",
        sides(&|l| rows.value(l).map(|r| range_text(Some(r), 2))),
        range_text(rows.all(&|v| v.other), 3),
        range_text(fact(verdicts, "fact_cle_pid", |v| v.value), 3),
        range_text(fact(verdicts, "fact_cle_quantized", |v| v.value), 3),
        range_text(
            range(
                verdicts
                    .iter()
                    .filter(|v| v.claim == "fact_cle_quantized")
                    .map(|v| v.other / v.value)
            ),
            1
        )
    )
}

/// Table 3's outFoV share: PPO's and pid's, and what a camera that holds does.
fn outfov_why(verdicts: &[Verdict], rows: &Judged) -> String {
    format!(
        " Why: PPO's outFoV share (%) is {}; pid's is {} % over the map. A camera that tracks at 400× and holds through the paper's 20-step cut (ground-truth-hold) is out of view at the return in {} % of runs, PPO in {} %: where PPO is mostly in view it did not hold but turned or zoomed out during the cut, and a 50× view (pid) is wide enough to keep the vehicle through all but long cuts.",
        sides(&|l| rows.value(l).map(|r| range_text(Some(r), 0))),
        range_text(rows.all(&|v| v.other), 0),
        fact_by_mode(verdicts, "fact_hold_outfov", 0),
        range_text(fact(verdicts, "fact_hold_outfov", |v| v.other), 0)
    )
}

/// PPO's Ro against rival `k` (`ro_vs_RIVAL`), and why it holds or fails.
fn ro_why(k: &str, rows: &Judged) -> String {
    format!(
        " Why: PPO's Ro against the rival's (%) is {}.{}",
        sides(&|l| rows.value(l).map(|r| {
            format!(
                "{} against {}",
                range_text(Some(r), 1),
                range_text(rows.other(l), 1)
            )
        })),
        if k == "ro_vs_pid-corner" {
            " A PID that reads the lost state as the image's corner drives the camera away in every run, so any agent that does not is more robust."
        } else {
            " Where it holds, the cut is long and the rival loses the vehicle too; where it fails, the rival's Ro is lower (often 0: it keeps the vehicle in view or finds it again) while the agent, in some runs, does not find it again after the cut."
        }
    )
}

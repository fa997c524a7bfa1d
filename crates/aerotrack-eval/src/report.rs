//! The whole evaluation in one call: run the chosen protocols for one or two controllers,
//! compute every table, write the CSV, Markdown and SVG files, and return the Markdown.
//!
//! Files written into the output directory (the protocols that ran decide which):
//! `world.toml`; `stability.csv`, `stability_episodes.csv`, `stability.md`,
//! `fig4_cle_px.svg`, `fig4_cle_deg.svg`, `ground_track.svg`; `image_quality.csv`,
//! `image_quality.md`, `image_quality.svg`; `robustness.csv`, `robustness_runs.csv`,
//! `robustness.md`, `fig5_ro.svg` ([`FILES`]). The directory is replaced as a whole
//! ([`crate::output::begin_output`]): after a run it holds exactly that run's files, and a
//! kill at any instant leaves the previous run's set or the new one, complete.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use aerotrack_sim::{DISTURBANCE_SCENARIOS, MOTION_SCENARIOS};

use crate::compare::{compare, scott_knott_ranks};
use crate::config::{EvalConfig, Protocol};
use crate::csv::{episodes_csv, image_quality_csv, robustness_runs_csv, steps_csv};
use crate::error::{EvalError, Result, invalid, io};
use crate::metrics::{
    IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET, controller_of, image_quality, robustness,
    summarize_all,
};
use crate::output::{begin_output, write_atomic};
use crate::plot::{cle_boxes, ground_track, image_quality_curves, ro_violins};
use crate::record::{CleUnit, EpisodeRecord};
use crate::run::{ControllerFactory, Progress, run_robustness, run_stability};
use crate::table::{
    image_quality_markdown, ranks_markdown, robustness_markdown, stability_markdown,
};

/// The scenario whose first episode the ground-track figure shows. Chosen: the S-curve,
/// whose path shows the camera following a turning vehicle.
pub const GROUND_TRACK_SCENARIO: &str = "s-curve";

/// Frames between two footprints in the ground-track figure. Chosen: 40 frames (4 s) gives
/// ten footprints over a 400-frame episode, few enough to tell apart.
pub const GROUND_TRACK_EVERY: u32 = 40;

/// Every file [`evaluate`] can write into its output directory, which it owns: a run
/// replaces them all, so the files of another protocol's earlier run do not stay beside
/// this run's. Any other entry in the directory is refused before the run (nothing is
/// deleted that evaluate did not write).
pub const FILES: [&str; 14] = [
    "world.toml",
    "stability.csv",
    "stability_episodes.csv",
    "stability.md",
    "fig4_cle_px.svg",
    "fig4_cle_deg.svg",
    "ground_track.svg",
    "image_quality.csv",
    "image_quality.md",
    "image_quality.svg",
    "robustness.csv",
    "robustness_runs.csv",
    "robustness.md",
    "fig5_ro.svg",
];

/// The layout of [`evaluate`]'s output directory ([`aerotrack_files::Layout`]).
pub const LAYOUT: aerotrack_files::Layout<'static> = aerotrack_files::Layout {
    owned: &FILES,
    kept: &[],
};

/// What [`evaluate`] produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Every table, as Markdown (what the files `*.md` hold, concatenated).
    pub markdown: String,
    /// The files written, in order (in the output directory, after the run).
    pub files: Vec<PathBuf>,
    /// The stability records per controller (empty for the robustness protocol alone).
    pub stability: Vec<Vec<EpisodeRecord>>,
    /// The robustness records per controller (empty unless the robustness protocol ran).
    pub robustness: Vec<Vec<EpisodeRecord>>,
}

/// Writes into the staging directory; remembers the names.
struct Writer<'a> {
    dir: &'a Path,
    names: Vec<&'static str>,
}

impl Writer<'_> {
    fn path(&mut self, name: &'static str) -> PathBuf {
        self.names.push(name);
        self.dir.join(name)
    }
    fn text(&mut self, name: &'static str, text: &str) -> Result<()> {
        let p = self.path(name);
        write_atomic(&p, text.as_bytes())
    }
}

/// Runs `protocol` for each controller (the first is the main one; a second is compared
/// with it), writes every output into `out_dir` and returns the tables. The directory is
/// locked for the run and replaced as a whole at its end: it then holds this run's files
/// ([`FILES`], those of the protocols that ran) and no other run's.
///
/// `progress` is called once per finished episode; [`Protocol::episodes`] times the number
/// of controllers is the total.
///
/// # Errors
/// An invalid config, no controller or more than two, two controllers with the same name,
/// an output directory that cannot be used or holds files evaluate does not write, or that
/// another run is writing into (all checked before anything runs), a failing factory, or a
/// file that cannot be written (the directory then keeps its previous files).
pub fn evaluate(
    config: &EvalConfig,
    protocol: Protocol,
    controllers: &[&ControllerFactory],
    out_dir: &Path,
    progress: &Progress,
) -> Result<Evaluation> {
    config.validate()?;
    if !(1..=2).contains(&controllers.len()) {
        return Err(invalid("controllers", "one or two", controllers.len()));
    }
    // locked, checked and staged before anything runs
    let folder = begin_output(out_dir, LAYOUT)?;
    let mut w = Writer {
        dir: folder.path(),
        names: Vec::new(),
    };
    // Name the controllers first: two with the same name would overwrite each other.
    let mut names: Vec<String> = Vec::new();
    for f in controllers {
        let c = f(&config.base()).map_err(|message| EvalError::Controller {
            context: "controller".into(),
            message,
        })?;
        if names.iter().any(|n| n == c.name()) {
            return Err(invalid(
                "controllers",
                "two different controllers",
                format!("'{}' twice", c.name()),
            ));
        }
        names.push(c.name().to_string());
    }
    let mut stability = Vec::new();
    let mut robust = Vec::new();
    for f in controllers {
        if protocol.runs_stability_episodes() {
            stability.push(run_stability(config, *f, progress)?);
        }
        if protocol.robustness() {
            robust.push(run_robustness(config, *f, progress)?);
        }
    }
    let mut md = format!(
        "# Evaluation: {}\n\nroot seed {}, {} episodes per stability scenario, {} robustness runs, \
         {} steps per episode; world {} (`world.toml`).\n",
        names.join(" vs "),
        config.root_seed,
        config.stability_episodes,
        config.robustness_runs,
        config.steps,
        config.world.hash()
    );
    w.text("world.toml", &config.world.to_toml())?;
    if protocol.runs_stability_episodes() {
        let all: Vec<EpisodeRecord> = stability.iter().flatten().cloned().collect();
        w.text("stability.csv", &steps_csv(&all, config.root_seed))?;
    }
    if protocol.stability() {
        let mut s = String::new();
        for records in &stability {
            let name = controller_of(records)?;
            let _ = write!(
                s,
                "\n## Stability: {name}\n\n{}",
                stability_markdown(&summarize_all(records)?)
            );
            for (title, scenarios) in [
                ("Table 1: ranks of the motions", &MOTION_SCENARIOS[..]),
                (
                    "Table 2: ranks of the disturbance modes",
                    &DISTURBANCE_SCENARIOS[..],
                ),
            ] {
                let _ = write!(s, "\n### {title} (Scott-Knott ESD on {name}'s CLE)\n\n");
                match (
                    scott_knott_ranks(records, scenarios, CleUnit::Px),
                    scott_knott_ranks(records, scenarios, CleUnit::Deg),
                ) {
                    (Ok(px), Ok(deg)) => s += &ranks_markdown(&px, &deg),
                    (Err(e), _) | (_, Err(e)) => {
                        let _ = writeln!(s, "not ranked: {e}");
                    }
                }
            }
        }
        if let [a, b] = &stability[..] {
            let _ = write!(
                s,
                "\n## Comparison on the stability episodes\n\n{}",
                compare(a, b)?.to_markdown()
            );
        }
        let all: Vec<EpisodeRecord> = stability.iter().flatten().cloned().collect();
        w.text("stability_episodes.csv", &episodes_csv(&all))?;
        w.text("stability.md", s.trim_start())?;
        md += &s;
        let sets: Vec<&[EpisodeRecord]> = stability.iter().map(Vec::as_slice).collect();
        let p = w.path("fig4_cle_px.svg");
        cle_boxes(&p, &sets, CleUnit::Px)?;
        let p = w.path("fig4_cle_deg.svg");
        cle_boxes(&p, &sets, CleUnit::Deg)?;
        let track: Vec<&EpisodeRecord> = stability
            .iter()
            .filter_map(|r| {
                r.iter()
                    .find(|e| e.scenario == GROUND_TRACK_SCENARIO)
                    .or(r.first())
            })
            .collect();
        let p = w.path("ground_track.svg");
        ground_track(&p, &track, &config.world.base().camera, GROUND_TRACK_EVERY)?;
    }
    if protocol.image_quality() {
        let results = stability
            .iter()
            .map(|r| image_quality(r, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET))
            .collect::<Result<Vec<_>>>()?;
        let s = format!(
            "\n## Image quality (mean p̄ over the stability episodes)\n\n{}",
            image_quality_markdown(&results)
        );
        w.text("image_quality.csv", &image_quality_csv(&results))?;
        w.text("image_quality.md", s.trim_start())?;
        md += &s;
        let p = w.path("image_quality.svg");
        image_quality_curves(&p, &results)?;
    }
    if protocol.robustness() {
        let results = robust
            .iter()
            .map(|r| robustness(r, config.return_frame()))
            .collect::<Result<Vec<_>>>()?;
        let s = format!(
            "\n## Robustness (Table 3)\n\n{}",
            robustness_markdown(&results)
        );
        let all: Vec<EpisodeRecord> = robust.iter().flatten().cloned().collect();
        w.text("robustness.csv", &steps_csv(&all, config.root_seed))?;
        w.text("robustness_runs.csv", &robustness_runs_csv(&results))?;
        w.text("robustness.md", s.trim_start())?;
        md += &s;
        let p = w.path("fig5_ro.svg");
        ro_violins(&p, &results)?;
    }
    let names = w.names;
    folder.commit().map_err(|e| io(out_dir, e))?;
    Ok(Evaluation {
        markdown: md,
        files: names.iter().map(|n| out_dir.join(n)).collect(),
        stability,
        robustness: robust,
    })
}

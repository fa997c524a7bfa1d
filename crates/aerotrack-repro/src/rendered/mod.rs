//! `cargo xtask rendered`: the paper's other half, the pipeline from pixels (issue 29). A
//! detector is trained on the rendered world's frames (labels from the truth buffer only),
//! judged on held-out frames by size and zoom band beside the classical floor, and
//! calibrated with the zoom ([`detector`]); its `detector_p` is put beside the teacher's p̄ on
//! the SRM's own states, and with every state rendered the SRM is trained on it as the paper
//! trains it on YOLOv4's ([`versus`]), and the part of its label noise the scene makes is
//! measured by reading the same states in other scenes ([`scenes`]); the page `docs/results/RENDERED.md` and its CSVs say
//! what came out ([`page`]).
//!
//! The detector and the rendered states are cached under the checkpoints' folder by the
//! rendered code fingerprint ([`crate::provenance::rendered_code_hash`]) and the settings, so a rerun renders only what
//! is missing (the states' CSV resumes where a killed run stopped). The page is written
//! through [`crate::output::folder`] as the other tools' pages are.

pub mod agents;
pub mod detector;
pub mod findings;
pub mod page;
pub mod scenes;
pub mod speed;
pub mod versus;
pub mod world;

use std::path::{Path, PathBuf};
use std::time::Instant;

use aerotrack_registry::error::{Result, ToolError};
use serde::{Deserialize, Serialize};

/// The options of `cargo xtask rendered`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RenderedArgs {
    /// Toy sizes (frames at 128 × 96, a few training steps, a few hundred states), written
    /// under target/, never docs/results: the plumbing, in a minute or two.
    #[arg(long)]
    pub quick: bool,
    /// The rendered world's protocols at the paper's full size (30 episodes per stability
    /// scenario, 50 robustness runs; hours of rendering) instead of the default reduced one.
    #[arg(long)]
    pub full_world: bool,
    /// Results directory (default docs/results; target/aerotrack/rendered-quick with
    /// --quick).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Compare instead of write: the committed page's and CSVs' provenance against the code
    /// that stands and, when the caches of a complete run are here, the page and CSVs
    /// regenerated from them (into the checkpoints' folder); exit 1 on a difference.
    #[arg(long)]
    pub check: bool,
    /// Checkpoint reuse (`--fresh` renders and trains again) and where caches are kept.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// The sizes of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderedSettings {
    /// `default`, `full-world` or `quick`.
    pub kind: String,
    /// Frame width in pixels (the height is three quarters of it).
    pub width: u32,
    /// Training frames (root seed 0, zooms 20–400×).
    pub train_frames: usize,
    /// Training steps of 16 crops.
    pub steps: usize,
    /// Hard negatives mined every this many steps (0: never).
    pub mine_every: usize,
    /// Calibration frames (root seed 2) and held-out frames (root seed 1), each; zooms
    /// 1–400×.
    pub judge_frames: usize,
    /// Every this many of the SRM's 24,000 states is rendered (1: all, which the SRM on
    /// `detector_p` needs).
    pub every: usize,
    /// Of those, every this many again with another noise seed (the label-noise floor).
    pub noise_every: usize,
    /// Rendering threads.
    pub threads: usize,
    /// The rendered world's protocols: episodes per stability scenario.
    pub world_episodes: u32,
    /// Robustness runs.
    pub world_runs: u32,
    /// Steps after the reset frame (the paper: 400).
    pub world_steps: u32,
    /// Training episodes of each timed run of Algorithm 1 (item 6).
    pub speed_episodes: u64,
}

impl RenderedSettings {
    /// The full run: the detector of MODEL.md §8's trials (4,000 frames at 512 × 384,
    /// 16,000 steps, mining every 2,000), 1,500 frames each to calibrate and to judge, every
    /// state rendered, every fifth again with noise seed 1; the rendered world's protocols
    /// at 10 episodes per stability scenario and 20 robustness runs.
    pub fn full() -> Self {
        Self {
            kind: "default".into(),
            width: 512,
            train_frames: 4000,
            steps: 16_000,
            mine_every: 2000,
            judge_frames: 1500,
            every: 1,
            noise_every: 5,
            threads: 2,
            world_episodes: 10,
            world_runs: 20,
            world_steps: 400,
            speed_episodes: 10,
        }
    }

    /// [`Self::full`] with the rendered world's protocols at the paper's size.
    pub fn full_world() -> Self {
        Self {
            kind: "full-world".into(),
            world_episodes: 30,
            world_runs: 50,
            ..Self::full()
        }
    }

    /// Toy sizes for CI: every number on the page is the plumbing's, not a finding.
    pub fn quick() -> Self {
        Self {
            kind: "quick".into(),
            width: 128,
            train_frames: 24,
            steps: 6,
            mine_every: 3,
            judge_frames: 24,
            every: 400,
            noise_every: 5,
            threads: 2,
            world_episodes: 2,
            world_runs: 2,
            // the robustness protocol needs the signal's return (frame 120) and a few after
            world_steps: 130,
            speed_episodes: 1,
        }
    }

    /// The key the caches are filed under: the caches' fingerprint and these settings.
    pub fn key(&self) -> String {
        let mut h = aerotrack_files::Fnv64::new();
        h.write(crate::provenance::rendered_cache_hash().as_bytes());
        h.write(format!("{self:?}").as_bytes());
        h.hex()
    }
}

/// The marker a complete run leaves in its cache (what `--check` regenerates from).
const COMPLETE: &str = "complete";

/// Runs `cargo xtask rendered` from the workspace `root`.
///
/// # Errors
/// A results folder that cannot be used (a usage error naming `--out`); rendering,
/// training or writing failures; with `--check`, a difference.
pub fn rendered(args: &RenderedArgs, root: &Path) -> Result<()> {
    let settings = match (args.quick, args.full_world) {
        (true, true) => {
            return Err(ToolError::Usage(
                "--full-world and --quick exclude each other".into(),
            ));
        }
        (true, false) => RenderedSettings::quick(),
        (false, true) => RenderedSettings::full_world(),
        (false, false) => RenderedSettings::full(),
    };
    let out = match (&args.out, args.quick) {
        (Some(o), _) => o.clone(),
        (None, true) => root.join("target/aerotrack/rendered-quick"),
        (None, false) => root.join("docs/results"),
    };
    let checkpoints = args
        .run
        .checkpoints
        .clone()
        .unwrap_or_else(|| root.join("target/aerotrack"));
    let cache = checkpoints.join(format!("rendered-{}", settings.key()));
    if args.check {
        return check(args, &settings, &out, &checkpoints, &cache, root);
    }
    write(args, &settings, &out, &cache, root)
}

/// Every stage, then the page into `out`; marks the cache complete.
fn write(
    args: &RenderedArgs,
    settings: &RenderedSettings,
    out: &Path,
    cache: &Path,
    root: &Path,
) -> Result<()> {
    let start = Instant::now();
    let folder = crate::output::folder::begin(out, "--out", crate::output::folder::Tool::Rendered)?;
    std::fs::create_dir_all(cache).map_err(|e| aerotrack_registry::error::io(cache, e))?;
    aerotrack_cli::cli::say(format_args!(
        "cargo xtask rendered: the detector and the SRM's states ({}, frames at {} px), cache {} → {}",
        settings.kind,
        settings.width,
        cache.display(),
        out.display()
    ));
    let world = aerotrack_sim::World::paper();
    let judged = detector::ensure(settings, &world, cache, args.run.fresh)?;
    let states = versus::states(settings, &world, cache, &judged.detector)?;
    let srm = versus::srm_on_detector(settings, &world, &states, cache)?;
    let scenes = match &srm {
        Some(srm) => Some(scenes::floor(
            settings,
            &world,
            cache,
            &judged.detector,
            &states,
            srm,
        )?),
        None => None,
    };
    let rewards = match &srm {
        Some(srm) => Some(agents::rewards(
            agents::plan(settings, root, &args.run)?,
            srm,
        )?),
        None => None,
    };
    let worlds = match &rewards {
        Some(r) => Some(world::worlds(settings, r, &judged.detector, cache)?),
        None => None,
    };
    let speed = match &rewards {
        Some(r) => Some(speed::measure(
            settings,
            &world,
            &r.teacher.0.dir,
            &judged.detector,
            cache,
            args.run.fresh,
        )?),
        None => None,
    };
    let cost = start.elapsed().as_secs_f64();
    page::write(
        folder.path(),
        &page::Inputs {
            settings,
            world: &world,
            judged: &judged,
            states: &states,
            srm: srm.as_ref(),
            scenes: scenes.as_ref(),
            rewards: rewards.as_ref(),
            worlds: worlds.as_ref(),
            speed: speed.as_ref(),
            root,
            seconds: cost,
        },
    )?;
    crate::output::folder::commit(folder, out)?;
    aerotrack_registry::error::write_atomic(&cache.join(COMPLETE), settings.key().as_bytes())?;
    aerotrack_cli::cli::say(format_args!(
        "rendered: {} → {} in {cost:.0} s",
        crate::names::RENDERED_PAGE,
        out.display()
    ));
    Ok(())
}

/// The provenance problems of the rendered page and its CSVs in the results folder `out`:
/// each that claims to be of the code that stands ([`crate::provenance::rendered_code_hash`], in `world`) and is not,
/// named with both fingerprints; nothing when the page is not there (the CSVs of a page
/// labelled as older are not judged).
///
/// # Errors
/// A file that cannot be read.
pub fn judge_committed(out: &Path, world: &str) -> Result<Vec<String>> {
    use crate::names::{RENDERED_DIR, RENDERED_PAGE};
    use crate::provenance::{OLDER, Record, judge_against};
    let read =
        |p: &Path| std::fs::read_to_string(p).map_err(|e| aerotrack_registry::error::io(p, e));
    let page = out.join(RENDERED_PAGE);
    if !page.is_file() {
        return Ok(Vec::new());
    }
    let text = read(&page)?;
    let current = crate::provenance::rendered_code_hash();
    let mut problems: Vec<String> = judge_against(RENDERED_PAGE, &text, world, &current)
        .into_iter()
        .collect();
    if Record::parse(&text).is_some_and(|p| p.status == OLDER) {
        return Ok(problems);
    }
    for name in csv_names(&out.join(RENDERED_DIR))? {
        let path = out.join(RENDERED_DIR).join(&name);
        let label = format!("{RENDERED_DIR}/{name}");
        problems.extend(judge_against(&label, &read(&path)?, world, &current));
    }
    Ok(problems)
}

/// The CSV files of a folder, sorted (none when it does not exist).
fn csv_names(dir: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(names);
    };
    for e in entries {
        let e = e.map_err(|err| aerotrack_registry::error::io(dir, err))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.ends_with(".csv") {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// `--check`: the committed page's and CSVs' provenance ([`judge_committed`]); when the
/// caches of a complete run with these settings are here, the page (but its cost section)
/// and every CSV regenerated from them into the checkpoints' `rendered-check` and compared
/// with the committed ones, the provenance's date masked.
fn check(
    args: &RenderedArgs,
    settings: &RenderedSettings,
    out: &Path,
    checkpoints: &Path,
    cache: &Path,
    root: &Path,
) -> Result<()> {
    use crate::names::{RENDERED_DIR, RENDERED_PAGE};
    use crate::provenance::mask_date;
    let world = aerotrack_sim::World::paper();
    let mut problems = Vec::new();
    if !out.join(RENDERED_PAGE).is_file() {
        problems.push(format!(
            "  {RENDERED_PAGE}: not in {}; run `cargo xtask rendered`",
            out.display()
        ));
    }
    problems.extend(judge_committed(out, world.hash())?);
    let mut compared = 0;
    if problems.is_empty() && cache.join(COMPLETE).is_file() {
        let fresh = checkpoints.join("rendered-check");
        write(args, settings, &fresh, cache, root)?;
        let read = |p: &Path| {
            std::fs::read_to_string(p)
                .map(|t| mask_date(&t))
                .map_err(|e| aerotrack_registry::error::io(p, e))
        };
        let page = |t: String| t.split("## Cost").next().unwrap_or_default().to_string();
        let mut pairs = vec![(
            RENDERED_PAGE.to_string(),
            page(read(&out.join(RENDERED_PAGE))?),
            page(read(&fresh.join(RENDERED_PAGE))?),
        )];
        let mut names = csv_names(&out.join(RENDERED_DIR))?;
        names.extend(csv_names(&fresh.join(RENDERED_DIR))?);
        names.sort();
        names.dedup();
        for name in names {
            let (a, b) = (
                out.join(RENDERED_DIR).join(&name),
                fresh.join(RENDERED_DIR).join(&name),
            );
            let label = format!("{RENDERED_DIR}/{name}");
            match (a.is_file(), b.is_file()) {
                (true, true) => pairs.push((label, read(&a)?, read(&b)?)),
                (false, _) => problems.push(format!("  {label}: new, not committed")),
                (true, false) => problems.push(format!("  {label}: no longer written")),
            }
        }
        for (name, old, new) in pairs {
            compared += 1;
            if old != new {
                let (k, n, shown) = crate::output::check::line_diff(&old, &new);
                let mut p = format!("  {name}: {k} of {n} lines differ");
                for s in shown {
                    p.push('\n');
                    p.push_str(&s);
                }
                problems.push(p);
            }
        }
    } else if problems.is_empty() {
        aerotrack_cli::cli::say(format_args!(
            "check: the caches of a complete run with these settings are not in {} (the \
             detector, the states and the rendered episodes cost an hour or more to make \
             again): the provenance only",
            cache.display()
        ));
    }
    if problems.is_empty() {
        aerotrack_cli::cli::say(format_args!(
            "check: ok ({compared} files regenerated from the caches and compared; the \
             provenance of {} is of the code that stands)",
            out.join(RENDERED_PAGE).display()
        ));
        return Ok(());
    }
    for p in &problems {
        aerotrack_cli::cli::say(format_args!("{p}"));
    }
    Err(ToolError::Inconsistent(format!(
        "check: FAILED, {} differences; rerun `cargo xtask rendered` and commit the results",
        problems.len()
    )))
}

/// A failure of the detector's crate as the tools' error.
pub(crate) fn detect_error(e: aerotrack_detect::DetectError) -> ToolError {
    ToolError::Inconsistent(format!("detector: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::names::{RENDERED_DIR, RENDERED_PAGE};
    use crate::provenance::{OLDER, Record};

    fn folder(name: &str, page_code: &str, csv_code: &str, status: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("aerotrack-judge-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join(RENDERED_DIR)).unwrap();
        let record = |code: &str| {
            let mut r = Record::now("rendered", "default", "w", "none".into());
            r.code = code.into();
            r.status = status.into();
            r
        };
        let page = format!("# page\n\n{}\ntext\n", record(page_code).header());
        std::fs::write(dir.join(RENDERED_PAGE), page).unwrap();
        let csv = format!("{}\na,b\n1,2\n", record(csv_code).csv_line());
        std::fs::write(dir.join(RENDERED_DIR).join("x.csv"), csv).unwrap();
        dir
    }

    #[test]
    fn the_rendered_page_and_its_csvs_are_judged_against_the_rendered_fingerprint() {
        let current = crate::provenance::rendered_code_hash();
        let ok = folder("ok", &current, &current, "current");
        assert!(judge_committed(&ok, "w").unwrap().is_empty());
        // the engine-free fingerprint alone is not the rendered page's
        let csv = folder("csv", &current, aerotrack_registry::RESULTS_HASH, "current");
        let problems = judge_committed(&csv, "w").unwrap();
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert!(
            problems[0].contains("rendered/x.csv")
                && problems[0].contains(aerotrack_registry::RESULTS_HASH)
                && problems[0].contains(&current),
            "{problems:?}"
        );
        // another world is a difference too
        assert_eq!(judge_committed(&ok, "v").unwrap().len(), 2);
        // a page labelled as older speaks for its CSVs
        let older = folder("older", "0123456789abcdef", "0123456789abcdef", OLDER);
        assert!(judge_committed(&older, "w").unwrap().is_empty());
        // no page, nothing to judge
        let none =
            std::env::temp_dir().join(format!("aerotrack-judge-none-{}", std::process::id()));
        assert!(judge_committed(&none, "w").unwrap().is_empty());
        for d in [ok, csv, older] {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}

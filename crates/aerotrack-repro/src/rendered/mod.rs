//! `cargo xtask rendered`: the paper's other half, the pipeline from pixels (issue 29). A
//! detector is trained on the rendered world's frames (labels from the truth buffer only),
//! judged on held-out frames by size and zoom band beside the classical floor, and
//! calibrated with the zoom ([`detector`]); its `detector_p` is put beside the teacher's p̄ on
//! the SRM's own states, and with every state rendered the SRM is trained on it as the paper
//! trains it on YOLOv4's ([`versus`]); the page `docs/results/RENDERED.md` and its CSVs say
//! what came out ([`page`]).
//!
//! The detector and the rendered states are cached under the checkpoints' folder by the
//! rendered code fingerprint ([`code_hash`]) and the settings, so a rerun renders only what
//! is missing (the states' CSV resumes where a killed run stopped). The page is written
//! through [`crate::output::folder`] as the other tools' pages are.

pub mod detector;
pub mod page;
pub mod versus;

use std::path::{Path, PathBuf};
use std::time::Instant;

use aerotrack_registry::error::{Result, ToolError};
use serde::{Deserialize, Serialize};

/// The fingerprint `build.rs` computes of the render and detector code and of this
/// command's stages: what decides a cached detector or a cached reading.
pub const RENDER_HASH: &str = env!("AEROTRACK_RENDER_HASH");

/// [`RENDER_HASH`] with the rest of this module (the page's text).
pub const PAGE_HASH: &str = env!("AEROTRACK_RENDERED_PAGE_HASH");

/// The results fingerprint of the engine-free code combined with `part`.
fn combined(part: &str) -> String {
    let mut h = aerotrack_files::Fnv64::new();
    h.write(aerotrack_registry::RESULTS_HASH.as_bytes());
    h.write(part.as_bytes());
    h.hex()
}

/// The fingerprint the caches are filed under: the engine-free results fingerprint with
/// [`RENDER_HASH`].
pub fn cache_hash() -> String {
    combined(RENDER_HASH)
}

/// The fingerprint the page records: the engine-free results fingerprint with
/// [`PAGE_HASH`].
pub fn code_hash() -> String {
    combined(PAGE_HASH)
}

/// The options of `cargo xtask rendered`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RenderedArgs {
    /// Toy sizes (frames at 128 × 96, a few training steps, a few hundred states), written
    /// under target/, never docs/results: the plumbing, in a minute or two.
    #[arg(long)]
    pub quick: bool,
    /// Results directory (default docs/results; target/aerotrack/rendered-quick with
    /// --quick).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Checkpoint reuse (`--fresh` renders and trains again) and where caches are kept.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// The sizes of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderedSettings {
    /// `default` or `quick`.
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
}

impl RenderedSettings {
    /// The full run: the detector of MODEL.md §8's trials (4,000 frames at 512 × 384,
    /// 16,000 steps, mining every 2,000), 1,500 frames each to calibrate and to judge, every
    /// state rendered, every fifth again with noise seed 1.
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
        }
    }

    /// The key the caches are filed under: the caches' fingerprint and these settings.
    pub fn key(&self) -> String {
        let mut h = aerotrack_files::Fnv64::new();
        h.write(cache_hash().as_bytes());
        h.write(format!("{self:?}").as_bytes());
        h.hex()
    }
}

/// Runs `cargo xtask rendered` from the workspace `root`.
///
/// # Errors
/// A results folder that cannot be used (a usage error naming `--out`); rendering,
/// training or writing failures.
pub fn rendered(args: &RenderedArgs, root: &Path) -> Result<()> {
    let start = Instant::now();
    let settings = if args.quick {
        RenderedSettings::quick()
    } else {
        RenderedSettings::full()
    };
    let out = match (&args.out, args.quick) {
        (Some(o), _) => o.clone(),
        (None, true) => root.join("target/aerotrack/rendered-quick"),
        (None, false) => root.join("docs/results"),
    };
    let folder =
        crate::output::folder::begin(&out, "--out", crate::output::folder::Tool::Rendered)?;
    let checkpoints = args
        .run
        .checkpoints
        .clone()
        .unwrap_or_else(|| root.join("target/aerotrack"));
    let cache = checkpoints.join(format!("rendered-{}", settings.key()));
    std::fs::create_dir_all(&cache).map_err(|e| aerotrack_registry::error::io(&cache, e))?;
    aerotrack_cli::cli::say(format_args!(
        "cargo xtask rendered: the detector and the SRM's states ({}, frames at {} px), cache {} → {}",
        settings.kind,
        settings.width,
        cache.display(),
        out.display()
    ));
    let world = aerotrack_sim::World::paper();
    let judged = detector::ensure(&settings, &world, &cache, args.run.fresh)?;
    let states = versus::states(&settings, &world, &cache, &judged.detector)?;
    let srm = versus::srm_on_detector(&settings, &world, &states)?;
    let cost = start.elapsed().as_secs_f64();
    page::write(
        folder.path(),
        &page::Inputs {
            settings: &settings,
            world: &world,
            judged: &judged,
            states: &states,
            srm: srm.as_ref(),
            seconds: cost,
        },
    )?;
    crate::output::folder::commit(folder, &out)?;
    aerotrack_cli::cli::say(format_args!(
        "rendered: {} → {} in {cost:.0} s",
        crate::names::RENDERED_PAGE,
        out.display()
    ));
    Ok(())
}

/// A failure of the detector's crate as the tools' error.
pub(crate) fn detect_error(e: aerotrack_detect::DetectError) -> ToolError {
    ToolError::Inconsistent(format!("detector: {e}"))
}

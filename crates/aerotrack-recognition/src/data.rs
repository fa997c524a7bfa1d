//! The SRM's training data: camera states sampled around a tracked vehicle in the
//! simulator, each labelled with the teacher p̄ (the stand-in for YOLOv4, docs/MODEL.md §1).
//!
//! # Sampling design
//!
//! Episodes cycle through the seven stability scenarios (episode e runs scenario e mod 7,
//! with that scenario's own episode seeds). In each, the [`GroundTruthController`] tracks the
//! vehicle towards a zoom target that is re-drawn every 20–120 steps, so the camera zooms in
//! and out and slews as it would in use (motion blur and, in the vibration scenario, jitter
//! are in the labels). Every few steps (a gap drawn in 1..=2·stride−1) the episode takes a
//! *snapshot*:
//!
//! - one [`SampleKind::Tracking`] sample: the state the tracker is in, with the detector's
//!   report (one frame of latency) as f;
//! - [`DataConfig::probes_per_snapshot`] *probes*: the camera is teleported with
//!   [`Env::set_camera`] to a new zoom and aim around the vehicle, the frame re-rendered, and
//!   the state recorded — centred, in view off-centre, at the edge (partly visible) or
//!   pointing away (lost, f = 0) — then put back so tracking continues.
//!
//! Zooms (targets and probes) are drawn from a three-part mixture: log-uniform over
//! [z_min, z_max] ([`DataConfig::log_zoom_share`]), uniform over the *transition band*
//! [`DataConfig::band_zoom`] = [25, 200] where p̄ climbs from ≈ 0.05 to ≈ 0.95 at the
//! simulator's ranges ([`DataConfig::band_zoom_share`]), and uniform over [z_min, z_max]
//! for the rest. The log part covers the wide views where p̄ ≈ 0, the band fills the middle
//! of the label range, the uniform part the long-focus views where p̄ ≈ 1.
//! f is always the detector's report (`Observation::found`), which is what the reward sees
//! at run time, so the SRM learns p̄ given what the agent is told.

use aerotrack_sim::geometry::Num;
use aerotrack_sim::probe::{self, ProbeKind};
use aerotrack_sim::seed::{derive_seed, name_hash};
use aerotrack_sim::{
    Controller, Env, GroundTruthController, STABILITY_SCENARIOS, Scenario, SimConfig, SrmInput,
    StepInfo, ValidConfig, World,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::error::{Result, invalid};

/// How a sample was drawn (the stratum of the sampling design).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SampleKind {
    /// The tracker's own state after a step (slew blur and detector latency included).
    Tracking,
    /// A probe aimed exactly at the vehicle.
    Centred,
    /// A probe with the vehicle inside the central 80 % of the image on both axes.
    InView,
    /// A probe with the vehicle 40–60 % of the field of view off-centre on one axis: partly
    /// visible, or just outside.
    Edge,
    /// A probe pointing 0.6–3 fields of view away: the vehicle is out of view.
    Lost,
}

impl SampleKind {
    /// Every kind, in the CSV's order.
    pub const ALL: [SampleKind; 5] = [
        SampleKind::Tracking,
        SampleKind::Centred,
        SampleKind::InView,
        SampleKind::Edge,
        SampleKind::Lost,
    ];

    /// The name used in CSV files and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            SampleKind::Tracking => "tracking",
            SampleKind::Centred => "centred",
            SampleKind::InView => "in-view",
            SampleKind::Edge => "edge",
            SampleKind::Lost => "lost",
        }
    }
}

/// One labelled sample: the SRM input [Δd, ζ, θ, z, f], the teacher p̄, and provenance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SrmSample {
    /// [Δd, ζ, θ, z, f]; f is the detector's report.
    pub input: SrmInput,
    /// The teacher p̄ of the same frame (the label).
    pub label: f64,
    /// The stratum it was drawn from.
    pub kind: SampleKind,
    /// Index into [`STABILITY_SCENARIOS`].
    pub scenario: u8,
    /// The episode's index in the data set (0-based; the split is by episode).
    pub episode: u32,
    /// The simulator step of the snapshot.
    pub step: u32,
    /// Share of the vehicle's projected area inside the image (not an SRM input).
    pub visible_fraction: f64,
    /// Motion blur of the frame in pixels (not an SRM input).
    pub motion_blur_px: f64,
}

/// The sampling design's settings. `Default` is the design documented in the module docs
/// and `docs/MODEL.md` §5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    /// Samples in total (paper §3.2: 24,000).
    pub samples: usize,
    /// Root seed: episode seeds and the sampling streams derive from it.
    pub seed: u64,
    /// Samples taken from one episode before the next starts. Chosen: 120 (40 snapshots
    /// of 3), so 24,000 samples come from 200 episodes, ≈ 29 per scenario.
    pub samples_per_episode: usize,
    /// Probes per snapshot, beside the tracking sample. Chosen: 2.
    pub probes_per_snapshot: usize,
    /// Mean number of steps between snapshots. Chosen: 10 (a 400-step episode per 120 samples).
    pub snapshot_stride: u32,
    /// Share of zooms drawn log-uniformly over [z_min, z_max]. Chosen: 0.3.
    pub log_zoom_share: f64,
    /// Share of zooms drawn uniformly over [`DataConfig::band_zoom`]. Chosen: 0.4, which
    /// puts about half the labels strictly between 0.05 and 0.95.
    pub band_zoom_share: f64,
    /// The transition band of zoom, where p̄ rises from ≈ 0.05 to ≈ 0.95. Chosen: [25, 200]
    /// (measured: the 10 % and 90 % quantiles of a centred p̄ at 25× and 200× are 0.02 and 0.99).
    pub band_zoom: [f64; 2],
    /// Probe shares of the centred, in-view, edge and lost strata (normalised to sum 1).
    /// Chosen: 0.3, 0.35, 0.1, 0.25.
    pub probe_shares: [f64; 4],
}

impl Default for DataConfig {
    fn default() -> Self {
        Self {
            samples: 24_000,
            seed: 0,
            samples_per_episode: 120,
            probes_per_snapshot: 2,
            snapshot_stride: 10,
            log_zoom_share: 0.3,
            band_zoom_share: 0.4,
            band_zoom: [25.0, 200.0],
            probe_shares: [0.3, 0.35, 0.1, 0.25],
        }
    }
}

impl DataConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        if !(10..=10_000_000).contains(&self.samples) {
            return Err(invalid("data.samples", "in [10, 10000000]", self.samples));
        }
        if !(1..=100_000).contains(&self.samples_per_episode) {
            return Err(invalid(
                "data.samples_per_episode",
                "in [1, 100000]",
                self.samples_per_episode,
            ));
        }
        if self.probes_per_snapshot > 1000 {
            return Err(invalid(
                "data.probes_per_snapshot",
                "in [0, 1000]",
                self.probes_per_snapshot,
            ));
        }
        if !(1..=10_000).contains(&self.snapshot_stride) {
            return Err(invalid(
                "data.snapshot_stride",
                "in [1, 10000]",
                self.snapshot_stride,
            ));
        }
        for (field, v) in [
            ("data.log_zoom_share", self.log_zoom_share),
            ("data.band_zoom_share", self.band_zoom_share),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(invalid(field, "in [0, 1]", Num(v)));
            }
        }
        if self.log_zoom_share + self.band_zoom_share > 1.0 {
            return Err(invalid(
                "data.log_zoom_share + data.band_zoom_share",
                "<= 1",
                Num(self.log_zoom_share + self.band_zoom_share),
            ));
        }
        let [lo, hi] = self.band_zoom;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
            return Err(invalid(
                "data.band_zoom",
                "[lo, hi] with 0 < lo < hi (clamped to the camera's zoom range)",
                format!("[{}, {}]", Num(lo), Num(hi)),
            ));
        }
        let total: f64 = self.probe_shares.iter().sum();
        if self.probe_shares.iter().any(|s| !s.is_finite() || *s < 0.0)
            || total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            return Err(invalid(
                "data.probe_shares",
                "four finite shares >= 0 with a positive sum",
                format!(
                    "[{}]",
                    self.probe_shares.map(|s| Num(s).to_string()).join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// Episodes needed for [`DataConfig::samples`].
    pub fn episodes(&self) -> usize {
        self.samples.div_ceil(self.samples_per_episode)
    }
}

/// A generated data set and the design that drew it.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    /// The settings it was generated with.
    pub config: DataConfig,
    /// The samples, episode by episode.
    pub samples: Vec<SrmSample>,
}

/// Indices of the training and validation samples of a [`Dataset`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Split {
    /// Training sample indices, in data-set order.
    pub train: Vec<usize>,
    /// Validation sample indices, in data-set order.
    pub val: Vec<usize>,
}

/// The sub-stream of an episode seed that drives the sampling design.
fn sampling_stream() -> u64 {
    name_hash("aerotrack-recognition/sampling")
}

/// The stream of the root seed that shuffles episodes into the split.
fn split_stream() -> u64 {
    name_hash("aerotrack-recognition/split")
}

/// A zoom from the design's mixture over [lo, hi]: log-uniform, the transition band, or
/// uniform (module docs).
fn draw_zoom(rng: &mut Pcg64Mcg, lo: f64, hi: f64, design: &DataConfig) -> f64 {
    let u = rng.random::<f64>();
    let t = rng.random::<f64>();
    if u < design.log_zoom_share {
        libm::exp(libm::log(lo) + t * (libm::log(hi) - libm::log(lo)))
    } else if u < design.log_zoom_share + design.band_zoom_share {
        let [b0, b1] = design.band_zoom;
        let (b0, b1) = (b0.clamp(lo, hi), b1.clamp(lo, hi));
        b0 + t * (b1 - b0)
    } else {
        lo + t * (hi - lo)
    }
}

impl From<ProbeKind> for SampleKind {
    fn from(k: ProbeKind) -> Self {
        match k {
            ProbeKind::Centred => SampleKind::Centred,
            ProbeKind::InView => SampleKind::InView,
            ProbeKind::Edge => SampleKind::Edge,
            ProbeKind::Away => SampleKind::Lost,
        }
    }
}

fn sample_of(info: &StepInfo, kind: SampleKind, scenario: u8, episode: u32) -> SrmSample {
    SrmSample {
        input: info.srm,
        label: info.teacher_p,
        kind,
        scenario,
        episode,
        step: info.step,
        visible_fraction: info.view.visible_fraction,
        motion_blur_px: info.view.motion_blur_px,
    }
}

/// What [`generate_visiting`] shows its visitor of each sample as the sample is drawn:
/// enough to render the very state in another world (`aerotrack-render`).
#[derive(Clone, Copy, Debug)]
pub struct Visit<'a> {
    /// The sample, as it enters the data set.
    pub sample: &'a SrmSample,
    /// The simulator's state it was read from (for a probe, with the camera at the probe's
    /// zoom and aim).
    pub info: &'a StepInfo,
    /// The state of the step before, whose camera gives a tracking sample's slew blur;
    /// `None` for a probe, which the simulator renders as if the camera had been there all
    /// along ([`Env::set_camera`]).
    pub previous: Option<&'a StepInfo>,
    /// The episode's seed (a rendered world's scene).
    pub seed: u64,
    /// The scenario's name.
    pub scenario: &'static str,
}

/// Generates the data set of `config` in `world`'s seven stability scenarios
/// (deterministic in both).
pub fn generate(config: &DataConfig, world: &World) -> Result<Dataset> {
    generate_visiting(config, world, &mut |_| {})
}

/// [`generate`], showing `visit` every sample with the state it came from, in the data
/// set's order. The samples are bitwise those of [`generate`].
pub fn generate_visiting(
    config: &DataConfig,
    world: &World,
    visit: &mut dyn FnMut(&Visit<'_>),
) -> Result<Dataset> {
    config.validate()?;
    let mut worlds: Vec<(Scenario, ValidConfig)> = Vec::with_capacity(STABILITY_SCENARIOS.len());
    for name in STABILITY_SCENARIOS {
        worlds.push((world.scenario(name)?.clone(), world.config(name)?));
    }
    let mut envs: Vec<Env> = worlds.iter().map(|(_, c)| Env::new(c)).collect();
    let mut samples = Vec::with_capacity(config.samples);
    for episode in 0..config.episodes() {
        let quota = (config.samples - samples.len()).min(config.samples_per_episode);
        let w = episode % worlds.len();
        let (scenario, cfg) = &worlds[w];
        let seed = scenario.episode_seed(config.seed, (episode / worlds.len()) as u64);
        let from = samples.len();
        let mut seen = |info: &StepInfo, previous: Option<&StepInfo>, out: &[SrmSample]| {
            if let Some(sample) = out.last() {
                visit(&Visit {
                    sample,
                    info,
                    previous,
                    seed,
                    scenario: STABILITY_SCENARIOS[w],
                });
            }
        };
        run_episode(
            &mut envs[w],
            (cfg.get(), seed),
            config,
            quota,
            (w as u8, episode as u32),
            &mut samples,
            &mut seen,
        );
        debug_assert!(samples.len() == from + quota);
    }
    Ok(Dataset {
        config: config.clone(),
        samples,
    })
}

/// The visitor of [`run_episode`]: each sample's state, the step before (a tracking
/// sample's) and the samples so far, the new one last.
type Seen<'a> = dyn FnMut(&StepInfo, Option<&StepInfo>, &[SrmSample]) + 'a;

/// Runs one tracking episode of `cfg` from `seed` and appends `quota` samples from it,
/// labelled with its (scenario, episode) indices, showing each to `seen`.
fn run_episode(
    env: &mut Env,
    (cfg, seed): (&SimConfig, u64),
    design: &DataConfig,
    quota: usize,
    (scenario, episode): (u8, u32),
    out: &mut Vec<SrmSample>,
    seen: &mut Seen<'_>,
) {
    let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(seed, sampling_stream()));
    let (z_lo, z_hi) = (cfg.camera.zoom_min(), cfg.camera.zoom_max());
    let zoom = |rng: &mut Pcg64Mcg| draw_zoom(rng, z_lo, z_hi, design);
    let base = GroundTruthController::new(cfg);
    let mut controller = base.clone().with_target_zoom(zoom(&mut rng));
    let mut next_target = rng.random_range(20..=120u32);
    let gap_max = (2 * design.snapshot_stride).saturating_sub(1).max(1);
    let mut next_snapshot = rng.random_range(1..=gap_max);
    let mut obs = env.reset(seed);
    let mut taken = 0usize;
    let mut step = 0u32;
    while taken < quota {
        step += 1;
        if step == next_target {
            controller = base.clone().with_target_zoom(zoom(&mut rng));
            next_target += rng.random_range(20..=120u32);
        }
        let action = controller.act(&obs, env.info());
        let before = *env.info();
        obs = env.step(&action).observation;
        if step != next_snapshot {
            continue;
        }
        next_snapshot += rng.random_range(1..=gap_max);
        let info = *env.info();
        out.push(sample_of(&info, SampleKind::Tracking, scenario, episode));
        seen(&info, Some(&before), out);
        taken += 1;
        for _ in 0..design.probes_per_snapshot {
            if taken == quota {
                break;
            }
            let kind = probe::draw_kind(&mut rng, &design.probe_shares);
            let z = zoom(&mut rng);
            let offset = probe::draw_offset(&mut rng, kind);
            env.set_camera(probe::probe_camera(&cfg.camera, &info, offset, z));
            out.push(sample_of(env.info(), kind.into(), scenario, episode));
            seen(env.info(), None, out);
            taken += 1;
        }
        obs = env.set_camera(info.commanded);
    }
}

impl Dataset {
    /// Splits by episode: `val_fraction` of the episodes (at least one, and at least one
    /// left for training), chosen by a shuffle seeded from the data seed, are validation.
    /// Samples of one episode are correlated, so a split by sample would leak.
    pub fn split(&self, val_fraction: f64) -> Result<Split> {
        if !(val_fraction > 0.0 && val_fraction < 1.0) {
            return Err(invalid(
                "train.val_fraction",
                "in (0, 1)",
                Num(val_fraction),
            ));
        }
        let episodes = self
            .samples
            .iter()
            .map(|s| s.episode as usize + 1)
            .max()
            .unwrap_or(0);
        if episodes < 2 {
            return Err(invalid(
                "data.samples",
                "enough for two episodes (samples > samples_per_episode)",
                self.samples.len(),
            ));
        }
        let n_val = ((episodes as f64 * val_fraction).round() as usize).clamp(1, episodes - 1);
        let mut order: Vec<usize> = (0..episodes).collect();
        let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(self.config.seed, split_stream()));
        shuffle(&mut order, &mut rng);
        let mut is_val = vec![false; episodes];
        for &e in &order[..n_val] {
            is_val[e] = true;
        }
        let (mut train, mut val) = (Vec::new(), Vec::new());
        for (i, s) in self.samples.iter().enumerate() {
            if is_val[s.episode as usize] {
                val.push(i);
            } else {
                train.push(i);
            }
        }
        Ok(Split { train, val })
    }

    /// The samples at `indices`.
    pub fn select(&self, indices: &[usize]) -> Vec<SrmSample> {
        indices.iter().map(|&i| self.samples[i]).collect()
    }

    /// The data set as CSV with a header: the five SRM inputs, the label, and provenance.
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.samples.len() * 120);
        s.push_str(CSV_HEADER);
        s.push('\n');
        for x in &self.samples {
            let i = &x.input;
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                i.range_m,
                i.aspect_deg,
                i.tilt_deg,
                i.zoom,
                i.flag,
                x.label,
                x.kind.as_str(),
                STABILITY_SCENARIOS[x.scenario as usize],
                x.episode,
                x.step,
                x.visible_fraction,
                x.motion_blur_px,
            ));
        }
        s
    }

    /// Writes [`Dataset::to_csv`] to `path` atomically.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<()> {
        crate::error::write_atomic(path, self.to_csv().as_bytes())
    }
}

/// The header of the samples CSV.
pub const CSV_HEADER: &str = "range_m,aspect_deg,tilt_deg,zoom,flag,teacher_p,kind,scenario,\
                              episode,step,visible_fraction,motion_blur_px";

/// Fisher–Yates on our own seeded stream (the algorithm written out, so the order is
/// documented here rather than by a rand version).
pub(crate) fn shuffle<T>(v: &mut [T], rng: &mut Pcg64Mcg) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

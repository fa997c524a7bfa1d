//! The detector's frames: camera states drawn around a tracked vehicle in the simulator,
//! rendered, and labelled from the renderer's truth buffer (the visible mask's box, the
//! visible fraction), never from the teacher's p̄.
//!
//! # Sampling design
//!
//! Episodes cycle through the seven stability scenarios (episode e runs scenario e mod 7 with
//! that scenario's episode seeds of this data set's root seed, so the training, validation
//! and test sets, drawn from three root seeds, share no episode). The ground-truth tracker
//! follows the vehicle towards a zoom target re-drawn every 20–120 steps; every few steps
//! (a gap drawn in 1..=2·stride−1) a *shot* is taken: the camera is put at a zoom drawn
//! log-uniformly over the design's range (20–400×) and at an aim of one of four kinds, the frame
//! rendered, and the camera put back:
//!
//! - [`ProbeKind::Centred`]: the vehicle at the image centre;
//! - [`ProbeKind::InView`]: the vehicle inside the central 80 % of the image;
//! - [`ProbeKind::Edge`]: 40–60 % of the field of view off-centre on one axis, partly visible
//!   or just outside;
//! - [`ProbeKind::Away`]: 0.6–3 fields of view away, the vehicle out of view: the frames
//!   where everything the detector reports is a false positive, confusers included.
//!
//! A shot is rendered as if the camera had been there all along (no slew blur), with the
//! scene of the episode's seed, so trees, rocks and the vehicle-sized confusers (wrecks,
//! car-sized rocks) are wherever the scene puts them; each frame lists the confusers' boxes
//! from the id buffer, for the hard-negative crops and for counting how often a detection
//! locks onto one.

use aerotrack_render::{
    Frame, FrameState, ID_OBJECT0, ObjectKind, RenderSettings, Renderer, Scene,
};
use aerotrack_sim::probe;
use aerotrack_sim::seed::{derive_seed, name_hash};
use aerotrack_sim::{Controller, Env, GroundTruthController, STABILITY_SCENARIOS, World};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::boxes::BBox;
use crate::error::Result;

pub use aerotrack_sim::probe::ProbeKind;

/// The sampling design's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct DataSettings {
    /// Frames in all.
    pub frames: usize,
    /// Root seed of the episodes and the design's draws.
    pub seed: u64,
    /// Frames from one episode before the next starts.
    pub frames_per_episode: usize,
    /// Mean number of steps between two shots.
    pub stride: u32,
    /// Shares of the centred, in-view, edge and away shots (normalised to sum 1).
    pub shares: [f64; 4],
    /// The zoom range the shots are drawn from, log-uniformly (clamped to the camera's).
    pub zoom: [f64; 2],
}

impl Default for DataSettings {
    /// 2,000 frames, 40 an episode, a shot every 10 steps on average, shares 0.2, 0.4,
    /// 0.15, 0.25 (a quarter of the frames without the vehicle), zooms 20–400× (at 21× the vehicle is
    /// about 4 pixels across at 256 × 192, the `shots` example's frames; below that there is
    /// little for a detector to find).
    fn default() -> Self {
        Self {
            frames: 2_000,
            seed: 0,
            frames_per_episode: 40,
            stride: 10,
            shares: [0.2, 0.4, 0.15, 0.25],
            zoom: [20.0, 400.0],
        }
    }
}

/// One rendered, labelled frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSample {
    /// 8-bit sRGB, row-major, 3 bytes a pixel.
    pub rgb: Vec<u8>,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// The visible mask's box (pixels from the top-left corner); `None` when no pixel sees
    /// the vehicle.
    pub truth: Option<BBox>,
    /// The share of the vehicle that is visible (in the image and not hidden).
    pub visible_fraction: f64,
    /// The projected hull area of the whole vehicle, px² at this resolution.
    pub hull_area_px: f64,
    /// The hull area the vehicle would have with the camera aimed at it at the same zoom,
    /// px² at this resolution: the shot's magnification, defined whether or not the vehicle
    /// is in view (the unclipped projection of a vehicle far off the axis is stretched, and
    /// meaningless behind the camera).
    pub centred_area_px: f64,
    /// The camera's zoom.
    pub zoom: f64,
    /// How the shot was aimed.
    pub kind: ProbeKind,
    /// Episode index in the data set.
    pub episode: u32,
    /// Simulator step of the shot.
    pub step: u32,
    /// The boxes of the vehicle-sized confusers in view (pixels from the top-left corner).
    pub confusers: Vec<BBox>,
}

/// The design's own stream of an episode seed.
fn stream() -> u64 {
    name_hash("aerotrack-detect/shots")
}

/// A centre-relative box of the truth as a box from the top-left corner.
fn from_centre(b: [[f64; 2]; 2], width: u32, height: u32) -> BBox {
    let (ox, oy) = (f64::from(width) / 2.0, f64::from(height) / 2.0);
    BBox {
        x0: b[0][0] + ox,
        y0: b[0][1] + oy,
        x1: b[1][0] + ox,
        y1: b[1][1] + oy,
    }
}

/// The visible mask's box of a rendered frame (pixels from the top-left corner); `None`
/// when no pixel sees the vehicle.
pub fn truth_box(frame: &Frame) -> Option<BBox> {
    let t = &frame.truth;
    t.bbox_px
        .filter(|_| t.vehicle_pixels > 0)
        .map(|b| from_centre(b, frame.width, frame.height))
}

/// The pixel boxes of the vehicle-sized confusers (wrecks and car-sized rocks) of a frame,
/// from its id buffer, in id order.
pub fn confuser_boxes(frame: &Frame) -> Vec<BBox> {
    let w = frame.width as usize;
    let mut boxes: Vec<Option<BBox>> = vec![None; frame.objects.len()];
    for (i, &id) in frame.ids.iter().enumerate() {
        if id < ID_OBJECT0 {
            continue;
        }
        let k = (id - ID_OBJECT0) as usize;
        let Some(o) = frame.objects.get(k) else {
            continue;
        };
        if !matches!(o.kind, ObjectKind::Wreck | ObjectKind::CarRock) {
            continue;
        }
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        let b = boxes[k].get_or_insert(BBox {
            x0: x,
            y0: y,
            x1: x + 1.0,
            y1: y + 1.0,
        });
        b.x0 = b.x0.min(x);
        b.y0 = b.y0.min(y);
        b.x1 = b.x1.max(x + 1.0);
        b.y1 = b.y1.max(y + 1.0);
    }
    boxes.into_iter().flatten().collect()
}

/// What a frame's sample records of its shot beside the frame itself.
#[derive(Clone, Copy, Debug)]
struct Shot {
    zoom: f64,
    centred_area_px: f64,
    kind: ProbeKind,
    episode: u32,
    step: u32,
}

/// The sample of a rendered frame.
fn sample_of(frame: &Frame, shot: Shot) -> FrameSample {
    let t = &frame.truth;
    FrameSample {
        rgb: frame.rgb.clone(),
        width: frame.width,
        height: frame.height,
        truth: truth_box(frame),
        visible_fraction: t.visible_fraction,
        hull_area_px: t.hull_area_px,
        centred_area_px: shot.centred_area_px,
        zoom: shot.zoom,
        kind: shot.kind,
        episode: shot.episode,
        step: shot.step,
        confusers: confuser_boxes(frame),
    }
}

/// The render settings of the detector's frames in `world`: `width` × ¾ of it on `threads`,
/// the camera and vehicle of the rectilinear scenario (every stability scenario shares
/// them; [`generate`] renders each episode in its own scenario's scene).
///
/// # Errors
/// A world without the rectilinear scenario.
pub fn frame_settings(world: &World, width: u32, threads: usize) -> Result<RenderSettings> {
    let cfg = world.config("rectilinear")?;
    Ok(RenderSettings {
        width,
        height: width * 3 / 4,
        threads,
        ..RenderSettings::for_config(cfg.get())
    })
}

/// Renders the data set of `settings` in `world`'s stability scenarios with `render`
/// (deterministic in all three; the renderer's threads do not change a bit).
///
/// # Errors
/// Render settings that do not validate; a world without the stability scenarios.
pub fn generate(
    settings: &DataSettings,
    world: &World,
    render: &RenderSettings,
) -> Result<Vec<FrameSample>> {
    let mut out = Vec::with_capacity(settings.frames);
    let mut episode = 0usize;
    while out.len() < settings.frames {
        let name = STABILITY_SCENARIOS[episode % STABILITY_SCENARIOS.len()];
        let scenario = world.scenario(name)?;
        let cfg = world.config(name)?;
        let seed =
            scenario.episode_seed(settings.seed, (episode / STABILITY_SCENARIOS.len()) as u64);
        let quota = (settings.frames - out.len()).min(settings.frames_per_episode.max(1));
        let scene = Scene::new(seed, render)?;
        let sim = cfg.get();
        let mut renderer = Renderer::new(&sim.camera, &sim.target, render)?;
        let mut env = Env::new(&cfg);
        shots(
            &mut env,
            (&scene, &mut renderer),
            settings,
            seed,
            quota,
            episode as u32,
            &mut out,
        );
        episode += 1;
    }
    Ok(out)
}

/// Runs one tracking episode and appends `quota` shots of it to `out`.
fn shots(
    env: &mut Env,
    (scene, renderer): (&Scene, &mut Renderer),
    settings: &DataSettings,
    seed: u64,
    quota: usize,
    episode: u32,
    out: &mut Vec<FrameSample>,
) {
    let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(seed, stream()));
    let cfg = env.config().clone();
    let clamp = |z: f64| z.clamp(cfg.camera.zoom_min(), cfg.camera.zoom_max());
    let (lo, hi) = (clamp(settings.zoom[0]), clamp(settings.zoom[1]));
    let zoom = |rng: &mut Pcg64Mcg| {
        libm::exp(libm::log(lo) + rng.random::<f64>() * (libm::log(hi) - libm::log(lo)))
    };
    let base = GroundTruthController::new(&cfg);
    let mut tracker = base.clone().with_target_zoom(zoom(&mut rng));
    let mut next_target = rng.random_range(20..=120u32);
    let gap = (2 * settings.stride).saturating_sub(1).max(1);
    let mut next_shot = rng.random_range(1..=gap);
    let mut obs = env.reset(seed);
    let (mut taken, mut step) = (0usize, 0u32);
    while taken < quota {
        step += 1;
        if step == next_target {
            tracker = base.clone().with_target_zoom(zoom(&mut rng));
            next_target += rng.random_range(20..=120u32);
        }
        let action = tracker.act(&obs, env.info());
        obs = env.step(&action).observation;
        if step != next_shot {
            continue;
        }
        next_shot += rng.random_range(1..=gap);
        let info = *env.info();
        let kind = probe::draw_kind(&mut rng, &settings.shares);
        let z = zoom(&mut rng);
        let offset = probe::draw_offset(&mut rng, kind);
        // The magnification: the same zoom aimed at the vehicle, on a copy (the sensor's
        // noise stream of the episode stays as it is).
        let centred_full = {
            let mut aimed = env.clone();
            aimed.set_camera(probe::probe_camera(&cfg.camera, &info, (0.0, 0.0), z));
            aimed.info().view.full_area_px
        };
        env.set_camera(probe::probe_camera(&cfg.camera, &info, offset, z));
        let state = FrameState::from_step(env.info(), None);
        let frame = renderer.render(scene, &state);
        let scale = f64::from(frame.width) / f64::from(cfg.camera.width());
        let shot = Shot {
            zoom: env.info().camera.zoom,
            centred_area_px: centred_full * scale * scale,
            kind,
            episode,
            step,
        };
        out.push(sample_of(&frame, shot));
        taken += 1;
        obs = env.set_camera(info.commanded);
    }
}

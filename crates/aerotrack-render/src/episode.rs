//! A whole episode rendered to a folder: PNG frames (every n-th), their id buffers and
//! per-frame truth JSON, an animated GIF and APNG with a small overlay (frame, zoom, p̄,
//! CLE, "signal cut"), and an HTML page that plays the frames beside a top-down map and the
//! CLE, p̄ and zoom curves. The episode is the simulator's own (`Env::episode`): the
//! renderer only looks at it.

use std::path::{Path, PathBuf};

use aerotrack_sim::{Controller, Env, StepInfo};
use serde::Serialize;

use crate::error::{RenderError, Result};
use crate::font::draw_text;
use crate::frame::{FrameState, Truth};
use crate::render::Renderer;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::write::{Animation, downscale, png_ids, png_rgb, write_file};

/// What to write besides the frames' data.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordOptions {
    /// The episode seed (it draws the scene too).
    pub seed: u64,
    /// Steps after the reset frame.
    pub steps: u32,
    /// Write every n-th frame as PNG, with its ids and truth (1: all).
    pub every: u32,
    /// Put every n-th frame into the GIF and APNG.
    pub gif_every: u32,
    /// The animations' frames are the rendered ones shrunk by this factor (box filter).
    pub gif_shrink: u32,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            seed: 0,
            steps: 400,
            every: 10,
            gif_every: 4,
            gif_shrink: 2,
        }
    }
}

/// What [`record`] wrote.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Recorded {
    /// Frames rendered (the reset frame and every step).
    pub frames: u32,
    /// PNG frames written.
    pub pngs: u32,
    /// The GIF's size, bytes.
    pub gif_bytes: usize,
    /// The APNG's size, bytes.
    pub apng_bytes: usize,
    /// The page.
    pub html: PathBuf,
}

impl std::fmt::Display for Recorded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} frames rendered, {} written as PNG; GIF {} kB, APNG {} kB; page {}",
            self.frames,
            self.pngs,
            self.gif_bytes / 1000,
            self.apng_bytes / 1000,
            self.html.display()
        )
    }
}

/// One frame's line of the page's data and of `truth/NNNN.json`.
#[derive(Clone, Debug, Serialize)]
struct FrameLine {
    step: u32,
    zoom: f64,
    teacher_p: f64,
    cle_deg: Option<f64>,
    signal_cut: bool,
    detected: bool,
    vehicle: [f64; 2],
    uav: [f64; 2],
    footprint: Option<[[f64; 2]; 4]>,
    png: Option<String>,
    truth: Truth,
}

fn mkdir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| RenderError::Io {
        path: dir.display().to_string(),
        source,
    })
}

/// The overlay line of a frame.
fn overlay(info: &StepInfo) -> String {
    let cle = info
        .cle_deg()
        .map_or("-".to_string(), |c| format!("{c:.2}"));
    format!(
        "F{:03} Z{:.0}X P{:.2} CLE{}D",
        info.step, info.camera.zoom, info.teacher_p, cle
    )
}

/// Runs `controller` through the episode `options.seed` of `env` for `options.steps` steps, renders every
/// frame with `settings` and writes them to `out` (created if missing):
/// `frames/NNNN.png`, `ids/NNNN.png` (16-bit ids), `truth/NNNN.json` for every
/// `options.every`-th frame, `episode.gif`, `episode.apng`, `episode.json` (every frame's
/// line) and `index.html`.
pub fn record(
    env: &mut Env,
    controller: &mut dyn Controller,
    settings: &RenderSettings,
    options: &RecordOptions,
    out: &Path,
) -> Result<Recorded> {
    check_options(options)?;
    let (seed, steps) = (options.seed, options.steps);
    let cfg = env.config().clone();
    let scene = Scene::new(seed, settings)?;
    let mut renderer = Renderer::new(&cfg.camera, &cfg.target, settings)?;
    for sub in ["frames", "ids", "truth"] {
        mkdir(&out.join(sub))?;
    }
    let (w, h) = (settings.width, settings.height);
    let shrink = options.gif_shrink.min(w / 16).min(h / 16).max(1);
    let mut anim = Animation::new(
        w / shrink,
        h / shrink,
        10 * options.gif_every.min(60) as u16,
    );
    let mut lines = Vec::new();
    let mut prev: Option<StepInfo> = None;
    let mut frame = crate::frame::Frame::default();
    let mut pngs = 0;
    for f in env.episode(controller, seed, steps) {
        let info = f.info;
        let state = FrameState::from_step(&info, prev.as_ref());
        renderer.render_into(&scene, &state, &mut frame);
        let name = format!("{:04}", info.step);
        let wrote = info.step % options.every == 0;
        let view = aerotrack_geometry::CameraView::new(&cfg.camera, state.position, &state.pose);
        let line = frame_line(
            &info,
            &view,
            &frame,
            wrote.then(|| format!("frames/{name}.png")),
        );
        if wrote {
            write_frame(out, &name, &frame, &line)?;
            pngs += 1;
        }
        if info.step % options.gif_every == 0 {
            anim.push(animation_frame(&frame, shrink, &info));
        }
        lines.push(line);
        prev = Some(info);
    }
    let (gif_bytes, apng_bytes, html) = write_episode(out, &anim, &lines, w, h)?;
    Ok(Recorded {
        frames: lines.len() as u32,
        pngs,
        gif_bytes,
        apng_bytes,
        html,
    })
}

/// Checks the options' frame intervals and shrink factor (each 1 to 1000).
fn check_options(options: &RecordOptions) -> Result<()> {
    for (field, v) in [
        ("every", options.every),
        ("gif_every", options.gif_every),
        ("gif_shrink", options.gif_shrink),
    ] {
        crate::error::check(field, f64::from(v), 1.0, 1000.0)?;
    }
    Ok(())
}

/// The page's line of a rendered frame seen through `view`, naming its PNG if one is written.
fn frame_line(
    info: &StepInfo,
    view: &aerotrack_geometry::CameraView,
    frame: &crate::frame::Frame,
    png: Option<String>,
) -> FrameLine {
    FrameLine {
        step: info.step,
        zoom: info.camera.zoom,
        teacher_p: info.teacher_p,
        cle_deg: info.cle_deg(),
        signal_cut: info.signal_cut,
        detected: info.detected,
        vehicle: info.vehicle_position.truncate().to_array(),
        uav: info.uav_position.truncate().to_array(),
        footprint: view
            .footprint(0.0)
            .map(|q| q.map(|p| p.truncate().to_array())),
        png,
        truth: frame.truth.clone(),
    }
}

/// Writes a frame's `frames/NAME.png`, `ids/NAME.png` and `truth/NAME.json` under `out`.
fn write_frame(
    out: &Path,
    name: &str,
    frame: &crate::frame::Frame,
    line: &FrameLine,
) -> Result<()> {
    let (w, h) = (frame.width, frame.height);
    write_file(
        &out.join(format!("frames/{name}.png")),
        &png_rgb(w, h, &frame.rgb)?,
    )?;
    write_file(
        &out.join(format!("ids/{name}.png")),
        &png_ids(w, h, &frame.ids)?,
    )?;
    let json = serde_json::to_vec_pretty(line).map_err(|e| RenderError::Encode {
        what: "the truth JSON",
        message: e.to_string(),
    })?;
    write_file(&out.join(format!("truth/{name}.json")), &json)
}

/// A frame shrunk by `shrink` for the animations, with the overlay (and "SIGNAL CUT") drawn.
fn animation_frame(frame: &crate::frame::Frame, shrink: u32, info: &StepInfo) -> Vec<u8> {
    let (sw, _, mut small) = downscale(frame.width, frame.height, &frame.rgb, shrink);
    let s = if sw >= 320 { 2 } else { 1 };
    draw_text(
        &mut small,
        sw as usize,
        2,
        2,
        s,
        &overlay(info),
        [255, 255, 255],
    );
    if info.signal_cut {
        draw_text(
            &mut small,
            sw as usize,
            2,
            2 + 8 * s,
            s,
            "SIGNAL CUT",
            [255, 80, 60],
        );
    }
    small
}

/// Writes the episode's `episode.gif`, `episode.apng`, `episode.json` and `index.html`
/// under `out`; their GIF and APNG sizes, bytes, and the page's path.
fn write_episode(
    out: &Path,
    anim: &Animation,
    lines: &[FrameLine],
    w: u32,
    h: u32,
) -> Result<(usize, usize, PathBuf)> {
    let gif = anim.gif()?;
    let apng = anim.apng()?;
    write_file(&out.join("episode.gif"), &gif)?;
    write_file(&out.join("episode.apng"), &apng)?;
    let data = serde_json::to_string(lines).map_err(|e| RenderError::Encode {
        what: "the episode JSON",
        message: e.to_string(),
    })?;
    write_file(&out.join("episode.json"), data.as_bytes())?;
    let html = out.join("index.html");
    write_file(&html, page(&data, w, h).as_bytes())?;
    Ok((gif.len(), apng.len(), html))
}

/// The HTML page: the frames played (the nearest written frame at or before the cursor)
/// beside a top-down map (vehicle and UAV paths, the camera's footprint) and the CLE, p̄
/// and zoom curves with a cursor; a slider and play/pause. The data is inlined, so the page
/// works from the file system with no server.
fn page(data: &str, w: u32, h: u32) -> String {
    const TEMPLATE: &str = include_str!("page.html");
    TEMPLATE
        .replace("__DATA__", data)
        .replace("__W__", &w.to_string())
        .replace("__H__", &h.to_string())
}

//! Renders the bench's episode frames (a ground-truth episode of the `random` scenario,
//! every 8th step, `benches/render.rs`) and prints an FNV-1a 64 hash of all their RGB bytes:
//! the program `docs/RENDER.md` counts instructions on (cachegrind, the difference between
//! two frame counts) and the check that a change kept every frame's bytes.
//!
//! `cargo run --release -p aerotrack-render --example frames -- FRAMES [WIDTH HEIGHT [THREADS]]`
//! (defaults 512 × 384, one thread). `AEROTRACK_SIMD=baseline` runs the baseline build.

use std::process::ExitCode;

use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene};
use aerotrack_sim::{Env, GroundTruthController, Scenario, SimConfig};

fn arg<T: std::str::FromStr>(
    args: &[String],
    k: usize,
    name: &str,
    default: T,
) -> Result<T, String> {
    match args.get(k) {
        None => Ok(default),
        Some(s) => s
            .parse()
            .map_err(|_| format!("{name}: expected a positive whole number, got '{s}'")),
    }
}

fn run(args: &[String]) -> Result<(), String> {
    let usage = "usage: frames FRAMES [WIDTH HEIGHT [THREADS]]";
    let n: usize = arg(args, 1, "FRAMES", 0)?;
    if n == 0 || args.len() > 5 {
        return Err(usage.to_string());
    }
    let width = arg(args, 2, "WIDTH", 512)?;
    let height = arg(args, 3, "HEIGHT", 384)?;
    let threads = arg(args, 4, "THREADS", 1)?;
    let cfg = Scenario::builtin("random")
        .and_then(|s| s.apply(&SimConfig::default()))
        .map_err(|e| e.to_string())?;
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    let infos: Vec<_> = env.episode(&mut gt, 3, 400).map(|f| f.info).collect();
    let states: Vec<FrameState> = (1..infos.len())
        .step_by(8)
        .map(|k| FrameState::from_step(&infos[k], Some(&infos[k - 1])))
        .collect();
    let cfg = SimConfig::default();
    let settings = RenderSettings {
        width,
        height,
        threads,
        ..RenderSettings::for_config(&cfg)
    };
    let scene = Scene::new(3, &settings).map_err(|e| e.to_string())?;
    let mut renderer =
        Renderer::new(&cfg.camera, &cfg.target, &settings).map_err(|e| e.to_string())?;
    let mut frame = Default::default();
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    let start = std::time::Instant::now();
    for k in 0..n {
        renderer.render_into(&scene, &states[k % states.len()], &mut frame);
        for &b in &frame.rgb {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    let ms = start.elapsed().as_secs_f64() * 1e3 / n as f64;
    eprintln!(
        "{n} frames at {width} x {height}, {threads} thread(s), the {} build: {ms:.2} ms a frame of wall time",
        renderer.simd().name()
    );
    println!("{hash:016x}");
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("frames: {e}");
            ExitCode::from(2)
        }
    }
}

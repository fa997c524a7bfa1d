//! `render`: runs one episode of the simulator and draws what the camera sees
//! (`aerotrack-render`): PNG frames, their id buffers and truth JSON, a GIF and APNG with
//! an overlay, and an HTML page that plays the episode beside a map and its curves.
//!
//! `cargo run --release --example render -- [--world FILE.toml] [--scenario robustness]
//! [--seed 0] [--steps 400] [--controller ground-truth] [--threads 2] [--width 512] [--height 384]
//! [--every 10] [--gif-every 4] [--no-noise] --out DIR`

use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, failure, parse_args, say, usage_error, writable_dir};
use aerotrack_registry as registry;
use aerotrack_render::RenderSettings;
use aerotrack_render::episode::{RecordOptions, record};
use aerotrack_sim::Env;
use clap::Parser;

#[derive(Parser)]
#[command(about = "One episode rendered: frames, ids, truth, GIF/APNG and an HTML page")]
struct Args {
    /// The world, seed, length and controller of the episode.
    #[command(flatten)]
    episode: aerotrack_cli::options::EpisodeOptions,
    /// A scenario of the world (rectilinear, s-curve, random, normal, speed, direction,
    /// vibration, robustness, or one the world file adds).
    #[arg(long, default_value = "robustness")]
    scenario: String,
    /// Rendering threads (the frames' bytes do not depend on it).
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Frame width and height, pixels (the paper's camera is 1024 × 768).
    #[arg(long, default_value_t = 512)]
    width: u32,
    #[arg(long, default_value_t = 384)]
    height: u32,
    /// Write every n-th frame as PNG with its ids and truth.
    #[arg(long, default_value_t = 10)]
    every: u32,
    /// Put every n-th frame into the GIF and APNG.
    #[arg(long, default_value_t = 4)]
    gif_every: u32,
    /// The noise-free picture mode (no sensor noise).
    #[arg(long)]
    no_noise: bool,
    /// The output folder.
    #[arg(long)]
    out: std::path::PathBuf,
}

fn main() -> ExitCode {
    let a: Args = parse_args();
    let built = registry::world(a.episode.world.as_deref(), "default").and_then(|world| {
        let config = world.config(&a.scenario)?;
        let factory = registry::controller_factory(&a.episode.controller, &world, false)?;
        writable_dir(&a.out, "--out")?;
        Ok((config, factory))
    });
    let (config, factory) = match built {
        Ok(b) => b,
        Err(e) => return exit_with(&e),
    };
    let settings = RenderSettings {
        width: a.width,
        height: a.height,
        threads: a.threads,
        noise: !a.no_noise,
        ..RenderSettings::for_config(config.get())
    };
    if let Err(e) = settings.validate() {
        return usage_error(e);
    }
    let (seed, steps, every, gif_every) = (a.episode.seed, a.episode.steps, a.every, a.gif_every);
    let options = RecordOptions {
        seed,
        steps,
        every,
        gif_every,
        ..Default::default()
    };
    let mut controller = match factory(config.get()) {
        Ok(c) => c,
        Err(e) => return failure(e),
    };
    let mut env = Env::new(&config);
    match record(&mut env, controller.as_mut(), &settings, &options, &a.out) {
        Ok(r) => {
            say(r);
            ExitCode::SUCCESS
        }
        Err(e) => failure(e),
    }
}

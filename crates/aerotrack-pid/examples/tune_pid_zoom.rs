//! `tune_pid_zoom`: the grid search that set `pid-zoom`'s values (`ZoomTuning::tuned`,
//! docs/MODEL.md §4b), on episodes of root seed 2000, which neither the reproduction (root 0)
//! nor the tests (42) nor `predictive`'s tuning (1000) use.
//!
//! `cargo run --release --example tune_pid_zoom [-- EPISODES]` (default 20 episodes per
//! stability scenario; always 50 robustness runs). The objective, lower is better, is
//! J = CLE + O + R in degrees: CLE the mean CLE (°) over frames 1–400 of every stability
//! episode, O the share of those frames with the vehicle out of view (1° per whole), R the
//! robustness runs' mean Ro (the share of frames 121–400 out of view, 1° per whole).
//!
//! Prints one Markdown row per grid point, then the best point and `tuned()`'s.

use std::process::ExitCode;

use aerotrack_pid::{LostReading, ZoomTuning, ZoomingPid};
use aerotrack_sim::{Env, ROBUSTNESS_SCENARIO, STABILITY_SCENARIOS, SimError, World};

const ROOT: u64 = 2000;
const RUNS: u64 = 50;
const LOST: [LostReading; 2] = [LostReading::Zero, LostReading::Reset];

/// (J, mean CLE °, stability out-of-view share, robustness Ro share, tail zoom).
type Score = (f64, f64, f64, f64, f64);

fn score(world: &World, t: ZoomTuning, episodes: u64) -> Result<Score, SimError> {
    let (mut cle, mut out, mut frames, mut zoom) = (0.0, 0.0, 0.0, 0.0);
    for name in STABILITY_SCENARIOS {
        let cfg = world.config(name)?;
        let scenario = world.scenario(name)?;
        let mut env = Env::new(&cfg);
        let mut c = ZoomingPid::with_tuning(cfg.get(), t).expect("a grid point is valid");
        for ep in 0..episodes {
            for f in env
                .episode(&mut c, scenario.episode_seed(ROOT, ep), 400)
                .skip(1)
            {
                cle += f.info.cle_deg().unwrap_or(90.0);
                out += f64::from(u8::from(!f.info.visible));
                frames += 1.0;
                if f.info.step > 300 {
                    zoom += f.info.camera.zoom;
                }
            }
        }
    }
    let cfg = world.config(ROBUSTNESS_SCENARIO)?;
    let scenario = world.scenario(ROBUSTNESS_SCENARIO)?;
    let mut env = Env::new(&cfg);
    let mut c = ZoomingPid::with_tuning(cfg.get(), t).expect("a grid point is valid");
    let mut ro = 0.0;
    for run in 0..RUNS {
        let seed = scenario.episode_seed(ROOT, run);
        let after = env.episode(&mut c, seed, 400).filter(|f| f.info.step > 120);
        ro += after.filter(|f| !f.info.visible).count() as f64 / 280.0;
    }
    let (cle, out, ro) = (cle / frames, out / frames, ro / RUNS as f64);
    Ok((cle + out + ro, cle, out, ro, zoom / (frames / 4.0)))
}

fn row(t: &ZoomTuning, s: &Score) -> String {
    format!(
        "| {} | {} | {} | {} | {} | {:?} | {:.4} | {:.4} | {:.2} | {:.2} | {:.1} |",
        t.gain_scale,
        t.centre,
        t.edge,
        t.in_levels,
        t.coast,
        t.lost,
        s.0,
        s.1,
        100.0 * s.2,
        100.0 * s.3,
        s.4
    )
}

fn main() -> ExitCode {
    let episodes = match std::env::args().nth(1).map(|a| a.parse::<u64>()) {
        None => 20,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("EPISODES: expected a whole number > 0");
            return ExitCode::from(2);
        }
    };
    match search(episodes) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

/// Scores every grid point and prints the table, the best point and `tuned()`'s.
fn search(episodes: u64) -> Result<(), SimError> {
    let world = World::paper();
    println!(
        "| gain_scale | centre | edge | in_levels | coast | lost | J | CLE ° | out of view % | Ro % | tail zoom |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut best: Option<(ZoomTuning, Score)> = None;
    for gain_scale in [0.5, 1.0, 1.5, 2.0] {
        for centre in [0.1, 0.2, 0.3, 0.5] {
            for edge in [0.4, 0.6, 0.8, 0.95] {
                for in_levels in [1, 2] {
                    for (coast, lost) in [0, 5].into_iter().flat_map(|c| LOST.map(|l| (c, l))) {
                        let t = ZoomTuning {
                            gain_scale,
                            centre,
                            edge,
                            in_levels,
                            coast,
                            lost,
                        };
                        if t.validate().is_err() {
                            continue;
                        }
                        let s = score(&world, t, episodes)?;
                        println!("{}", row(&t, &s));
                        if best.is_none_or(|(_, b)| s.0 < b.0) {
                            best = Some((t, s));
                        }
                    }
                }
            }
        }
    }
    let (t, s) = best.expect("a grid point");
    println!("\nbest (first of equals in grid order):\n{}", row(&t, &s));
    let tuned = ZoomTuning::tuned();
    println!(
        "tuned():\n{}",
        row(&tuned, &score(&world, tuned, episodes)?)
    );
    println!("tuned() is the best point: {}", tuned == t);
    Ok(())
}

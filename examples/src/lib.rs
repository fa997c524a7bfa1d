//! The examples package: thin command-line front ends to the aerotrack crates (what they
//! share is `aerotrack-repro`), and the process set-up of these binaries: the global
//! allocator and candle's thread variables, which are choices of a program, not of the
//! libraries it calls.
//!
//! Run them from the workspace root as `cargo run --release --example NAME -- ...`.

use std::process::ExitCode;

// The examples' allocator. The networks' ops allocate outputs and saved activations of
// 0.1–2 MB per call; glibc serves blocks above its mmap threshold with a fresh mapping each
// time, so every call pays page faults, where mimalloc keeps and reuses them
// (docs/PERFORMANCE.md). A choice of the binaries, not of the libraries they call.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The variables that size candle's elementwise pool and its matrix-product threads.
pub const CANDLE_THREAD_VARS: [&str; 2] = ["CANDLE_NUM_THREADS", "RAYON_NUM_THREADS"];

/// Call first in `main`. candle runs elementwise ops on large tensors on a pool of
/// `CANDLE_NUM_THREADS` threads and its matrix products on `RAYON_NUM_THREADS` threads
/// (both default to the cores); at our network sizes both cost more than they gain
/// (docs/PERFORMANCE.md), and candle reads them only from the environment. When either is
/// unset, this replaces the process with the same program and arguments and the unset ones
/// at 1 (the same process id, so a signal to it reaches the run; `cargo run` and `cargo
/// xtask` set both already, from `.cargo/config.toml`). An explicit value is respected.
/// Returns `None` to go on: nothing to do, or the program cannot be re-run (then it runs
/// as it is); on systems without `exec` it runs the child and returns its exit code.
pub fn single_threaded_candle() -> Option<ExitCode> {
    let unset: Vec<&str> = CANDLE_THREAD_VARS
        .iter()
        .copied()
        .filter(|v| std::env::var_os(v).is_none())
        .collect();
    if unset.is_empty() {
        return None;
    }
    let exe = std::env::current_exe().ok()?;
    let mut cmd = std::process::Command::new(exe);
    cmd.args(std::env::args_os().skip(1));
    for v in unset {
        cmd.env(v, "1");
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // `exec` returns only when it failed; then go on in this process
        let _failed = cmd.exec();
        None
    }
    #[cfg(not(unix))]
    {
        let status = cmd.status().ok()?;
        Some(ExitCode::from(
            u8::try_from(status.code().unwrap_or(1)).unwrap_or(1),
        ))
    }
}

/// The sensor option's form that puts the detector of the rendered world in place of the
/// simulator's sensor: `detector:DIR`, a detector checkpoint (`aerotrack_detect::checkpoint`).
pub const DETECTOR_SENSOR: &str = "detector:DIR";

/// The detector named by a sensor option of the form `detector:DIR` (`None` for any other
/// name: the simulator's own sensors, which the world applies).
///
/// # Errors
/// [`aerotrack_registry::ToolError::Usage`], naming the option, for a checkpoint that does
/// not load.
pub fn detector_of(
    sensor: &str,
    option: &str,
) -> Result<Option<std::sync::Arc<aerotrack_detect::train::Detector>>, aerotrack_registry::ToolError>
{
    let Some(dir) = sensor.strip_prefix("detector:") else {
        return Ok(None);
    };
    aerotrack_detect::checkpoint::load(std::path::Path::new(dir))
        .map(|d| Some(std::sync::Arc::new(d)))
        .map_err(|e| aerotrack_registry::ToolError::Usage(format!("{option} {sensor}: {e}")))
}

/// The simulator's sensor name to build the world with: `default` for `detector:DIR` (the
/// detector replaces the observation; the world's sensor still runs underneath), the name
/// itself otherwise.
pub fn world_sensor(sensor: &str) -> &str {
    if sensor.starts_with("detector:") {
        "default"
    } else {
        sensor
    }
}

/// One episode of `controller` in `env` for `trace`, seen through `detector` when there is
/// one: the frames, and with a detector each frame's reading (the last frame's too, on which
/// no controller acts).
///
/// # Errors
/// The sensor's (render settings, candle), as one line.
pub fn traced_episode(
    env: &mut aerotrack_sim::Env,
    mut controller: Box<dyn aerotrack_sim::Controller>,
    detector: Option<std::sync::Arc<aerotrack_detect::train::Detector>>,
    config: &aerotrack_sim::SimConfig,
    (seed, steps): (u64, u32),
) -> Result<
    (
        Vec<aerotrack_sim::Frame>,
        Vec<aerotrack_detect::sensor::Reading>,
    ),
    String,
> {
    use aerotrack_detect::sensor::{DetectorSensor, Seeing, SensorSettings, Sink};
    let Some(d) = detector else {
        let frames = env.episode(controller.as_mut(), seed, steps).collect();
        return Ok((frames, Vec::new()));
    };
    let sink = Sink::default();
    let sensor = DetectorSensor::new(d, config, SensorSettings::default())
        .map_err(|e| e.to_string())?
        .with_sink(sink.clone());
    let mut seeing = Seeing::new(controller, sensor);
    let frames: Vec<aerotrack_sim::Frame> = env.episode(&mut seeing, seed, steps).collect();
    if let Some(e) = seeing.failure() {
        return Err(e.to_string());
    }
    if let Some(last) = frames.last() {
        seeing
            .sensor_mut()
            .observe(&last.info)
            .map_err(|e| e.to_string())?;
    }
    let readings = sink
        .lock()
        .map_err(|_| "the detector's readings were lost".to_string())?
        .clone();
    Ok((frames, readings))
}

/// A `trace` line with the detector's reading: `obs` the observation the controller received,
/// `detector` the top box (pixels from the top-left corner), its score and `p` (`detector_p`)
/// and `sim_obs`, what the simulator's own sensor reported.
///
/// # Errors
/// serde_json's.
pub fn detector_trace_line(
    mut record: aerotrack_sim::TraceRecord,
    reading: &aerotrack_detect::sensor::Reading,
    sim_obs: [f64; 5],
) -> serde_json::Result<serde_json::Value> {
    record.obs = reading.observation.0;
    let mut v = serde_json::to_value(&record)?;
    v["detector"] = serde_json::json!({
        "p": reading.detector_p,
        "box": reading.top.map(|(d, _)| [d.bbox.x0, d.bbox.y0, d.bbox.x1, d.bbox.y1]),
        "score": reading.top.map(|(d, _)| d.score),
        "sim_obs": sim_obs,
    });
    Ok(v)
}

/// The controller factories of `names` for `world`, each behind the detector when `sensor`
/// is `detector:DIR` (`evaluate`'s `--sensor`).
///
/// # Errors
/// As [`aerotrack_registry::controller_factory`] and [`detector_of`].
pub fn factories_seeing(
    names: &[String],
    world: &aerotrack_sim::World,
    allow_other_world: bool,
    sensor: &str,
) -> Result<Vec<Box<aerotrack_eval::ControllerFactory<'static>>>, aerotrack_registry::ToolError> {
    let detector = detector_of(sensor, "--sensor")?;
    names
        .iter()
        .map(|n| {
            let f = aerotrack_registry::controller_factory(n, world, allow_other_world)?;
            Ok(match &detector {
                None => f,
                Some(d) => aerotrack_repro::rendered::world::seeing_factory(
                    f,
                    d.clone(),
                    Default::default(),
                ),
            })
        })
        .collect()
}

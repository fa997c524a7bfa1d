//! What the tools know by name, each spelled one way everywhere: the world (`--world FILE`,
//! `--sensor default|ideal`), the controllers (`--controller pid|pid-reset|pid-corner|
//! pid-literal|pid-discrete|pid-zoom|predictive|quantized-truth|ground-truth|ground-truth-hold|hold|ppo:DIR`) and the reward's recogniser (`--recognizer teacher|srm:DIR`). A trained
//! agent or SRM records the world it was trained in; using it in another world is refused
//! unless the caller allows it (`--allow-other-world`).

use std::path::Path;

use aerotrack_eval::ControllerFactory;
use aerotrack_pid::{DiscretePid, LostReading, PidController, PidGains, ZoomingPid};
use aerotrack_ppo::{PpoController, RewardModel};
use aerotrack_sim::{
    Controller, GroundTruthController, HoldController, QuantizedTruthController, SensorMode,
    SimConfig, World,
};

use crate::error::{Result, ToolError};

/// The controllers every tool knows by name.
pub const CONTROLLERS: &str = "pid, pid-reset, pid-corner, pid-literal, pid-discrete, pid-zoom, predictive, quantized-truth, ground-truth, ground-truth-hold, hold, ppo:DIR";

/// The recognisers every tool knows by name.
pub const RECOGNIZERS: &str = "teacher, srm:DIR";

/// The sensors every tool knows by name.
pub const SENSORS: &str = "default, ideal";

/// The world of a run: `path`'s world file (the paper's world when `None`) with the sensor
/// `sensor` (`default`, the detector, or `ideal`, the ground truth).
///
/// # Errors
/// [`ToolError::Usage`] naming `--world`, the file and the field, or an unknown sensor.
pub fn world(path: Option<&Path>, sensor: &str) -> Result<World> {
    let world = match path {
        None => World::paper(),
        Some(p) => World::load(p).map_err(|e| ToolError::Usage(format!("--world: {e}")))?,
    };
    let mode = match sensor {
        "default" => return Ok(world),
        "ideal" => SensorMode::Ideal,
        other => {
            return Err(ToolError::Usage(format!(
                "unknown sensor '{other}'; expected one of {SENSORS}"
            )));
        }
    };
    Ok(world.with_base(|b| b.sensor.mode = mode)?)
}

/// Checks that something trained in the world of hash `trained_in` is used in `world`.
///
/// # Errors
/// [`ToolError::Usage`] naming both worlds, unless `allow_other`.
pub fn check_world(what: &str, trained_in: &str, world: &World, allow_other: bool) -> Result<()> {
    if allow_other || trained_in == world.hash() {
        return Ok(());
    }
    Err(ToolError::Usage(format!(
        "{what} was trained in world {trained_in}, this run's world is {}; pass \
         --allow-other-world to use it anyway",
        world.hash()
    )))
}

/// A trained agent: the checkpoint in `dir`, checked against `world`.
///
/// # Errors
/// A checkpoint that does not load, or one of another world (unless `allow_other`).
pub fn load_agent(dir: &Path, world: &World, allow_other: bool) -> Result<PpoController> {
    let state = aerotrack_ppo::checkpoint::load_state(dir)?;
    check_world(
        &format!("the agent in {}", dir.display()),
        &state.world_hash,
        world,
        allow_other,
    )?;
    Ok(PpoController::load(dir)?)
}

/// A factory of the trained agent in `dir` (loaded and checked against `world` once, cloned
/// per episode), its controllers named `name`.
///
/// # Errors
/// As [`load_agent`].
pub fn agent_factory(
    dir: &Path,
    world: &World,
    allow_other_world: bool,
    name: &str,
) -> Result<Box<ControllerFactory<'static>>> {
    let agent = load_agent(dir, world, allow_other_world)?.with_name(name);
    Ok(Box::new(move |c: &SimConfig| {
        Ok(Box::new(agent.for_world(c)) as Box<dyn Controller>)
    }))
}

/// A controller factory by name for episodes of `world`: a `ppo:DIR` checkpoint is loaded
/// (and checked) once and cloned per call; the others are built per call.
///
/// # Errors
/// [`ToolError::Usage`] for an unknown name; a `ppo:DIR` that does not load or was trained
/// in another world (unless `allow_other_world`).
pub fn controller_factory(
    name: &str,
    world: &World,
    allow_other_world: bool,
) -> Result<Box<ControllerFactory<'static>>> {
    if let Some(dir) = name.strip_prefix("ppo:") {
        return agent_factory(Path::new(dir), world, allow_other_world, "ppo");
    }
    let build: fn(&SimConfig) -> Box<dyn Controller> = match name {
        "pid" => |c| Box::new(PidController::new(PidGains::paper(), c)),
        "pid-reset" => |c| {
            Box::new(PidController::new(PidGains::paper(), c).with_lost_reading(LostReading::Reset))
        },
        "pid-corner" => |c| {
            Box::new(
                PidController::new(PidGains::paper(), c).with_lost_reading(LostReading::Corner),
            )
        },
        "pid-literal" => |c| Box::new(PidController::new(PidGains::literal(), c)),
        "pid-discrete" => |c| {
            Box::new(DiscretePid::new(
                PidController::new(PidGains::paper(), c),
                c,
            ))
        },
        "pid-zoom" => |c| Box::new(ZoomingPid::new(c)),
        "quantized-truth" => |c| Box::new(QuantizedTruthController::new(c)),
        "predictive" => |c| Box::new(aerotrack_predictive::PredictiveController::new(c)),
        "hold" => |_| Box::new(HoldController),
        "ground-truth" => |c| Box::new(GroundTruthController::new(c)),
        "ground-truth-hold" => |c| Box::new(GroundTruthController::new(c).holding_when_lost()),
        other => {
            return Err(ToolError::Usage(format!(
                "unknown controller '{other}'; expected one of {CONTROLLERS}"
            )));
        }
    };
    Ok(Box::new(move |c: &SimConfig| Ok(build(c))))
}

/// The reward's recogniser by name: `teacher` (the simulator's own p̄) or `srm:DIR`, a state
/// recognition model checkpoint, checked against `world`.
///
/// # Errors
/// [`ToolError::Usage`] for an unknown name; an SRM that does not load or was trained in
/// another world (unless `allow_other_world`).
pub fn recognizer(name: &str, world: &World, allow_other_world: bool) -> Result<RewardModel> {
    if name == "teacher" {
        return Ok(RewardModel::teacher());
    }
    let Some(dir) = name.strip_prefix("srm:") else {
        return Err(ToolError::Usage(format!(
            "unknown recognizer '{name}'; expected one of {RECOGNIZERS}"
        )));
    };
    let model = RewardModel::srm(Path::new(dir))?;
    check_world(
        &format!("the SRM in {dir}"),
        model.world_hash().unwrap_or("unknown"),
        world,
        allow_other_world,
    )?;
    Ok(model)
}

/// The reward model of the paper's SRM (§3.2: 24,000 samples, 30 epochs, `seed`) for
/// `world`, in `dir`: reused when `dir` holds it, trained there first otherwise
/// ([`aerotrack_recognition::pipeline::ensure`]).
///
/// # Errors
/// As [`aerotrack_recognition::pipeline::ensure`] and [`RewardModel::srm`].
pub fn ensure_srm(
    dir: &Path,
    seed: u64,
    world: &World,
    reuse: aerotrack_files::Reuse,
) -> Result<RewardModel> {
    let config = aerotrack_recognition::PipelineConfig::paper(seed, world, dir);
    aerotrack_recognition::pipeline::ensure(&config, crate::CODE_HASH, reuse, |_| {})?;
    Ok(RewardModel::srm(dir)?)
}

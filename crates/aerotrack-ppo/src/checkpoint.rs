//! Checkpoints: a directory with `weights.safetensors` (actor and critic under PyTorch-style
//! names), `optimizer.safetensors` (both Adams' moments), `config.toml` (the full
//! [`TrainConfig`]), `world.toml` (the world it was trained in), `state.json` (counters, the
//! optimisers' step counts, the SRM, world and code identities, the file hashes and the
//! episode log), `episodes.csv` and `learning_curve.svg`. Every file is written atomically
//! ([`aerotrack_sim::files::write_atomic`]); `state.json` goes last and names the hashes of
//! the weight files, so a torn or corrupt checkpoint is detected on load.

use std::collections::HashMap;
use std::path::Path;

use aerotrack_sim::World;
use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use crate::config::TrainConfig;
use crate::error::{PpoError, Result, io, write_atomic};
use crate::net::{ActorCritic, Net, Role, parameter_specs_for};
use crate::train::{RewardModel, TrainState, Trainer};
use aerotrack_kernels::Adam;

/// The checkpoint format version.
pub const FORMAT: u32 = 2;

/// The weights file's name.
pub const WEIGHTS: &str = "weights.safetensors";
const OPTIMIZER: &str = "optimizer.safetensors";
const CONFIG: &str = "config.toml";
const STATE: &str = "state.json";
/// The world file's name.
pub const WORLD: &str = "world.toml";
/// The per-episode CSV's name.
pub const CSV: &str = "episodes.csv";
/// The learning curve's name.
pub const CURVE: &str = "learning_curve.svg";

/// What `state.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointState {
    /// [`FORMAT`].
    pub format: u32,
    /// The reward recogniser's identity (the SRM checkpoint hash, or `"teacher"`).
    pub srm_hash: String,
    /// [`World::hash`] of the world it was trained in (`world.toml`).
    pub world_hash: String,
    /// The fingerprint of the code that trained it ([`crate::Trainer::with_code`]; empty
    /// when unknown).
    pub code: String,
    /// FNV-1a 64 of `weights.safetensors`.
    pub weights_hash: String,
    /// FNV-1a 64 of `optimizer.safetensors`.
    pub optimizer_hash: String,
    /// Adam steps (actor, critic).
    pub adam_steps: (u64, u64),
    /// Counters and log.
    pub train: TrainState,
}

use aerotrack_sim::files::fnv_hex;

fn bad(path: &Path, message: impl Into<String>) -> PpoError {
    PpoError::Checkpoint {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// The safetensors bytes of `tensors`, serialised in memory (the bytes candle's own `save`
/// writes to a file: the same serialiser, tensors sorted by dtype and name), so the file
/// itself is written once, atomically.
fn tensors_bytes(tensors: &HashMap<String, Tensor>, dir: &Path, name: &str) -> Result<Vec<u8>> {
    safetensors::serialize(tensors, None)
        .map_err(|e| bad(&dir.join(name), format!("cannot serialise: {e}")))
}

fn net_tensors(prefix: &str, net: &Net, out: &mut HashMap<String, Tensor>) {
    let specs = parameter_specs_for(net.input(), net.hidden(), net.role().out());
    for ((name, _), var) in specs.iter().zip(net.vars()) {
        out.insert(format!("{prefix}.{name}"), var.as_tensor().clone());
    }
}

fn adam_tensors(
    prefix: &str,
    net: &Net,
    adam: &Adam,
    out: &mut HashMap<String, Tensor>,
) -> Result<()> {
    let specs = parameter_specs_for(net.input(), net.hidden(), net.role().out());
    for (k, (name, shape)) in specs.iter().enumerate() {
        out.insert(
            format!("{prefix}.m.{name}"),
            Tensor::from_slice(&adam.m[k], shape.as_slice(), &Device::Cpu)?,
        );
        out.insert(
            format!("{prefix}.v.{name}"),
            Tensor::from_slice(&adam.v[k], shape.as_slice(), &Device::Cpu)?,
        );
    }
    Ok(())
}

/// Saves the trainer's whole state to `dir` (created if needed).
pub fn save(trainer: &Trainer, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let ac = trainer.networks();
    let mut w = HashMap::new();
    net_tensors("actor", &ac.actor, &mut w);
    net_tensors("critic", &ac.critic, &mut w);
    let wbytes = tensors_bytes(&w, dir, WEIGHTS)?;
    let (aa, acr) = trainer.optimisers();
    let mut o = HashMap::new();
    adam_tensors("adam_actor", &ac.actor, aa, &mut o)?;
    adam_tensors("adam_critic", &ac.critic, acr, &mut o)?;
    let obytes = tensors_bytes(&o, dir, OPTIMIZER)?;
    write_atomic(&dir.join(WEIGHTS), &wbytes)?;
    write_atomic(&dir.join(OPTIMIZER), &obytes)?;
    write_atomic(&dir.join(CONFIG), trainer.config().to_toml()?.as_bytes())?;
    write_atomic(&dir.join(WORLD), trainer.world().to_toml().as_bytes())?;
    let mut csv = String::from(crate::train::EpisodeRecord::CSV_HEADER);
    csv.push('\n');
    for r in trainer.log() {
        csv.push_str(&r.csv_line());
        csv.push('\n');
    }
    write_atomic(&dir.join(CSV), csv.as_bytes())?;
    crate::plot::learning_curve(trainer.log(), &dir.join(CURVE))?;
    let state = CheckpointState {
        format: FORMAT,
        srm_hash: trainer.reward().hash().to_string(),
        world_hash: trainer.world().hash().to_string(),
        code: trainer.code().to_string(),
        weights_hash: fnv_hex(&wbytes),
        optimizer_hash: fnv_hex(&obytes),
        adam_steps: (aa.t, acr.t),
        train: trainer.state(),
    };
    let json = serde_json::to_vec(&state).map_err(|e| PpoError::Other(e.to_string()))?;
    write_atomic(&dir.join(STATE), &json)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| bad(path, format!("cannot read: {e}")))
}

fn load_tensors(path: &Path, expect_hash: Option<&str>) -> Result<HashMap<String, Tensor>> {
    let bytes = read(path)?;
    if let Some(h) = expect_hash {
        let got = fnv_hex(&bytes);
        if got != h {
            return Err(bad(
                path,
                format!("hash {got} differs from state.json's {h} (corrupt or torn write)"),
            ));
        }
    }
    candle_core::safetensors::load_buffer(&bytes, &Device::Cpu)
        .map_err(|e| bad(path, format!("not a safetensors file: {e}")))
}

fn take_values(
    path: &Path,
    map: &HashMap<String, Tensor>,
    prefix: &str,
    role: Role,
    input: usize,
    hidden: usize,
) -> Result<Vec<Vec<f32>>> {
    let mut values = Vec::new();
    for (name, shape) in parameter_specs_for(input, hidden, role.out()) {
        let key = format!("{prefix}.{name}");
        let t = map
            .get(&key)
            .ok_or_else(|| bad(path, format!("missing tensor {key}")))?;
        if t.dims() != shape.as_slice() {
            return Err(bad(
                path,
                format!("tensor {key} has shape {:?}, expected {shape:?}", t.dims()),
            ));
        }
        let v = t
            .to_dtype(candle_core::DType::F32)
            .and_then(|t| t.flatten_all())
            .and_then(|t| t.to_vec1::<f32>())
            .map_err(|e| bad(path, format!("tensor {key}: {e}")))?;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(bad(
                path,
                format!("tensor {key} holds NaN or infinite values"),
            ));
        }
        values.push(v);
    }
    Ok(values)
}

/// Reads `config.toml` of a checkpoint.
pub fn load_config(dir: &Path) -> Result<TrainConfig> {
    let path = dir.join(CONFIG);
    let text = String::from_utf8(read(&path)?).map_err(|_| bad(&path, "not UTF-8"))?;
    TrainConfig::from_toml_str(&text, &path.display().to_string())
        .map_err(|e| bad(&path, e.to_string()))
}

/// Reads a checkpoint's `world.toml`, checked against the hash in `state.json`.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a missing, unreadable or mismatched world.
pub fn load_world(dir: &Path) -> Result<World> {
    let st = load_state(dir)?;
    let path = dir.join(WORLD);
    let world = World::load(&path).map_err(|e| bad(&path, e.to_string()))?;
    if world.hash() != st.world_hash {
        return Err(bad(
            &path,
            format!(
                "world hash {} differs from state.json's {} (edited or torn)",
                world.hash(),
                st.world_hash
            ),
        ));
    }
    Ok(world)
}

/// Reads and checks a checkpoint's `state.json`: counters, the episode log, the hashes.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a missing or unreadable file or another format.
pub fn load_state(dir: &Path) -> Result<CheckpointState> {
    let path = dir.join(STATE);
    let st: CheckpointState = serde_json::from_slice(&read(&path)?)
        .map_err(|e| bad(&path, format!("cannot parse: {e}")))?;
    if st.format != FORMAT {
        return Err(bad(
            &path,
            format!("format {} is not the supported {FORMAT}", st.format),
        ));
    }
    Ok(st)
}

/// The networks of a checkpoint (config and weights, verified against `state.json` when
/// present).
pub fn load_networks(dir: &Path) -> Result<(TrainConfig, ActorCritic)> {
    let cfg = load_config(dir)?;
    let state = if dir.join(STATE).exists() {
        Some(load_state(dir)?)
    } else {
        None
    };
    let path = dir.join(WEIGHTS);
    let map = load_tensors(&path, state.as_ref().map(|s| s.weights_hash.as_str()))?;
    let input = cfg.inputs.width();
    let a = take_values(&path, &map, "actor", Role::Actor, input, cfg.hidden)?;
    let c = take_values(&path, &map, "critic", Role::Critic, input, cfg.hidden)?;
    let ac = ActorCritic {
        actor: Net::from_values(Role::Actor, input, cfg.hidden, a)?,
        critic: Net::from_values(Role::Critic, input, cfg.hidden, c)?,
    };
    Ok((cfg, ac))
}

/// Resumes a run from `dir` (in the world it was trained in, by its code fingerprint): the
/// reward model must be the one it was trained with.
pub fn resume(dir: &Path, reward: RewardModel) -> Result<Trainer> {
    let st = load_state(dir)?;
    if st.srm_hash != reward.hash() {
        return Err(bad(
            dir,
            format!(
                "trained with recogniser {}, resumed with {}",
                st.srm_hash,
                reward.hash()
            ),
        ));
    }
    let (cfg, ac) = load_networks(dir)?;
    let path = dir.join(OPTIMIZER);
    let map = load_tensors(&path, Some(&st.optimizer_hash))?;
    let mut adams = Vec::new();
    for (prefix, net, lr, t) in [
        ("adam_actor", &ac.actor, cfg.lr_actor, st.adam_steps.0),
        ("adam_critic", &ac.critic, cfg.lr_critic, st.adam_steps.1),
    ] {
        let mut adam = Adam::new(net.vars(), lr, cfg.adam_beta1, cfg.adam_beta2, cfg.adam_eps);
        adam.m = take_values(
            &path,
            &map,
            &format!("{prefix}.m"),
            net.role(),
            net.input(),
            cfg.hidden,
        )?;
        adam.v = take_values(
            &path,
            &map,
            &format!("{prefix}.v"),
            net.role(),
            net.input(),
            cfg.hidden,
        )?;
        adam.t = t;
        adams.push(adam);
    }
    let adam_critic = adams.pop().ok_or_else(|| bad(dir, "no optimiser"))?;
    let adam_actor = adams.pop().ok_or_else(|| bad(dir, "no optimiser"))?;
    let world = load_world(dir)?;
    Ok(
        Trainer::assemble(cfg, ac, adam_actor, adam_critic, reward, &world, st.train)?
            .with_code(st.code),
    )
}

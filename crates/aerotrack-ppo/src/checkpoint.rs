//! Checkpoints: a directory with `weights.safetensors` (actor and critic under PyTorch-style
//! names), `optimizer.safetensors` (both Adams' moments), `config.toml` (the full
//! [`TrainConfig`]), `world.toml` (the world it was trained in), `state.json` (counters, the
//! optimisers' step counts, the SRM, world and code identities, the hashes of the weight,
//! optimiser and config files, and the episode log), `episodes.csv` and
//! `learning_curve.svg`. [`save`] writes one into a fresh directory; a training run commits
//! it as a whole into its folder ([`aerotrack_files::Staging`], by
//! [`crate::run::train_and_select`]), so every loader here reads a directory through
//! [`aerotrack_files::resolve`]: a plain checkpoint directory, a run's folder (its live
//! generation, every file checked against the folder's manifest) or a path inside one
//! (`RUN/best`). `state.json` is required and checked field by field against the config
//! ([`validate_state`]), so a torn, corrupt, edited or inconsistent checkpoint is an error on
//! load, never a silently different run.

use std::collections::HashMap;
use std::path::Path;

use aerotrack_files::{Resolved, resolve};
use aerotrack_sim::World;
use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use crate::config::TrainConfig;
use crate::error::{PpoError, Result, io, write_atomic};
use crate::net::{ActorCritic, Net, Role, parameter_specs_for};
use crate::train::{RewardModel, TrainState, Trainer};
use aerotrack_kernels::Adam;

/// The checkpoint format version (3: `config_hash`, and `state.json` required).
pub const FORMAT: u32 = 3;

/// The weights file's name.
pub const WEIGHTS: &str = "weights.safetensors";
const OPTIMIZER: &str = "optimizer.safetensors";
/// The config file's name.
pub const CONFIG: &str = "config.toml";
/// The state file's name.
pub const STATE: &str = "state.json";
/// The optimiser file's name.
pub const OPTIMIZER_FILE: &str = OPTIMIZER;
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
    /// FNV-1a 64 of `config.toml`.
    pub config_hash: String,
    /// Adam steps (actor, critic).
    pub adam_steps: (u64, u64),
    /// Counters and log.
    pub train: TrainState,
}

use aerotrack_files::fnv_hex;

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

/// Saves the trainer's whole state to `dir` (created if needed) as a plain checkpoint
/// directory; a run's folder is committed through [`crate::run::train_and_select`].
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
    let config = trainer.config().to_toml()?;
    write_atomic(&dir.join(CONFIG), config.as_bytes())?;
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
        config_hash: fnv_hex(config.as_bytes()),
        adam_steps: (aa.t, acr.t),
        train: trainer.state(),
    };
    let json = serde_json::to_vec(&state).map_err(|e| PpoError::Other(e.to_string()))?;
    write_atomic(&dir.join(STATE), &json)
}

/// Where the checkpoint `dir` lies ([`resolve`]), its errors as checkpoint errors.
fn locate(dir: &Path) -> Result<Resolved> {
    resolve(dir).map_err(|e| bad(dir, e.to_string()))
}

fn read(r: &Resolved, name: &str) -> Result<Vec<u8>> {
    r.read(name)
        .map_err(|e| bad(&r.dir.join(name), format!("cannot read: {e}")))
}

fn load_tensors(r: &Resolved, name: &str, expect_hash: &str) -> Result<HashMap<String, Tensor>> {
    let path = r.dir.join(name);
    let bytes = read(r, name)?;
    let got = fnv_hex(&bytes);
    if got != expect_hash {
        return Err(bad(
            &path,
            format!("hash {got} differs from state.json's {expect_hash} (corrupt or torn write)"),
        ));
    }
    candle_core::safetensors::load_buffer(&bytes, &Device::Cpu)
        .map_err(|e| bad(&path, format!("not a safetensors file: {e}")))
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

/// Whether `dir` holds a checkpoint (a plain one, a run's folder or a path inside one)
/// with a state file; says nothing of whether it loads.
pub fn exists(dir: &Path) -> bool {
    resolve(dir).is_ok_and(|r| r.has(STATE))
}

/// Reads `config.toml` of a checkpoint, checked against the hash in `state.json`.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a missing, unreadable, edited or invalid config.
pub fn load_config(dir: &Path) -> Result<TrainConfig> {
    let r = locate(dir)?;
    let st = state_of(&r)?;
    config_of(&r, &st)
}

fn config_of(r: &Resolved, st: &CheckpointState) -> Result<TrainConfig> {
    let path = r.dir.join(CONFIG);
    let bytes = read(r, CONFIG)?;
    let got = fnv_hex(&bytes);
    if got != st.config_hash {
        return Err(bad(
            &path,
            format!(
                "hash {got} differs from state.json's {} (edited or torn)",
                st.config_hash
            ),
        ));
    }
    let text = String::from_utf8(bytes).map_err(|_| bad(&path, "not UTF-8"))?;
    let cfg = TrainConfig::from_toml_str(&text, &path.display().to_string())
        .map_err(|e| bad(&path, e.to_string()))?;
    validate_state(st, &cfg).map_err(|m| bad(&r.dir.join(STATE), m))?;
    Ok(cfg)
}

/// Reads a checkpoint's `world.toml`, checked against the hash in `state.json`.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a missing, unreadable or mismatched world.
pub fn load_world(dir: &Path) -> Result<World> {
    let r = locate(dir)?;
    let st = state_of(&r)?;
    world_of(&r, &st)
}

fn world_of(r: &Resolved, st: &CheckpointState) -> Result<World> {
    let path = r.dir.join(WORLD);
    let bytes = read(r, WORLD)?;
    let text = String::from_utf8(bytes).map_err(|_| bad(&path, "not UTF-8"))?;
    let world = World::from_toml_str(&text, &path.display().to_string())
        .map_err(|e| bad(&path, e.to_string()))?;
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

/// Reads a checkpoint's `state.json`, checked for its format and the form of its hashes;
/// [`load_config`] and the loaders below also check it against the config
/// ([`validate_state`]).
///
/// # Errors
/// [`PpoError::Checkpoint`] for a missing or unreadable file or another format.
pub fn load_state(dir: &Path) -> Result<CheckpointState> {
    let r = locate(dir)?;
    let st = state_of(&r)?;
    // the counters are checked against the config
    config_of(&r, &st)?;
    Ok(st)
}

fn state_of(r: &Resolved) -> Result<CheckpointState> {
    let path = r.dir.join(STATE);
    let st: CheckpointState = serde_json::from_slice(&read(r, STATE)?)
        .map_err(|e| bad(&path, format!("cannot parse: {e}")))?;
    if st.format != FORMAT {
        return Err(bad(
            &path,
            format!(
                "format {} is not the supported {FORMAT} (written by another version: train \
                 afresh)",
                st.format
            ),
        ));
    }
    for (field, h) in [
        ("weights_hash", &st.weights_hash),
        ("optimizer_hash", &st.optimizer_hash),
        ("config_hash", &st.config_hash),
        ("world_hash", &st.world_hash),
    ] {
        if h.len() != 16 || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad(
                &path,
                format!("{field} must be 16 hex digits, got '{h}'"),
            ));
        }
    }
    if st.srm_hash.is_empty() {
        return Err(bad(&path, "srm_hash must not be empty"));
    }
    Ok(st)
}

/// Checks the counters and the log of `st` against the run's config `cfg`: the episodes
/// done within the run and at a segment end, one log row per episode done, and update
/// counts the logged steps can have produced. Returns the first inconsistency, naming its
/// field.
///
/// # Errors
/// The message for the first field out of range.
pub fn validate_state(st: &CheckpointState, cfg: &TrainConfig) -> std::result::Result<(), String> {
    let t = &st.train;
    if t.episodes_done > cfg.episodes {
        return Err(format!(
            "train.episodes_done must be <= the config's episodes = {}, got {}",
            cfg.episodes, t.episodes_done
        ));
    }
    if !t.episodes_done.is_multiple_of(cfg.checkpoint_every) && t.episodes_done != cfg.episodes {
        return Err(format!(
            "train.episodes_done must be a segment end (a multiple of checkpoint_every = {} or \
             episodes = {}), got {}",
            cfg.checkpoint_every, cfg.episodes, t.episodes_done
        ));
    }
    if t.log.len() as u64 != t.episodes_done {
        return Err(format!(
            "train.log must hold one row per episode done ({}), holds {}",
            t.episodes_done,
            t.log.len()
        ));
    }
    let mut seen = vec![false; t.log.len()];
    let mut steps = 0u64;
    for (i, r) in t.log.iter().enumerate() {
        let fresh = usize::try_from(r.episode)
            .ok()
            .and_then(|e| seen.get_mut(e))
            .is_some_and(|s| !std::mem::replace(s, true));
        if !fresh {
            return Err(format!(
                "train.log[{i}].episode must be a distinct index below {}, got {}",
                t.episodes_done, r.episode
            ));
        }
        if r.steps > cfg.max_steps {
            return Err(format!(
                "train.log[{i}].steps must be <= max_steps = {}, got {}",
                cfg.max_steps, r.steps
            ));
        }
        if r.updates > t.updates {
            return Err(format!(
                "train.log[{i}].updates must be <= train.updates = {}, got {}",
                t.updates, r.updates
            ));
        }
        steps += u64::from(r.steps);
    }
    let max_points = steps / u64::from(cfg.update_every) + t.episodes_done;
    if t.update_points > max_points {
        return Err(format!(
            "train.update_points must be <= {max_points} (the logged steps' update points), got \
             {}",
            t.update_points
        ));
    }
    let max_updates = t
        .update_points
        .saturating_mul(cfg.updates_per_point as u64)
        .saturating_mul(steps.max(1));
    if t.updates > max_updates {
        return Err(format!(
            "train.updates must be <= {max_updates}, got {}",
            t.updates
        ));
    }
    if st.adam_steps.0 > t.updates || st.adam_steps.1 > t.updates {
        return Err(format!(
            "adam_steps must be <= train.updates = {}, got {:?}",
            t.updates, st.adam_steps
        ));
    }
    Ok(())
}

/// The networks of a checkpoint (config and weights, verified against `state.json`).
pub fn load_networks(dir: &Path) -> Result<(TrainConfig, ActorCritic)> {
    let r = locate(dir)?;
    let st = state_of(&r)?;
    networks_of(&r, &st)
}

fn networks_of(r: &Resolved, st: &CheckpointState) -> Result<(TrainConfig, ActorCritic)> {
    let cfg = config_of(r, st)?;
    let path = r.dir.join(WEIGHTS);
    let map = load_tensors(r, WEIGHTS, &st.weights_hash)?;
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
    let r = locate(dir)?;
    let st = state_of(&r)?;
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
    let (cfg, ac) = networks_of(&r, &st)?;
    let path = r.dir.join(OPTIMIZER);
    let map = load_tensors(&r, OPTIMIZER, &st.optimizer_hash)?;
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
    let world = world_of(&r, &st)?;
    Ok(
        Trainer::assemble(cfg, ac, adam_actor, adam_critic, reward, &world, st.train)?
            .with_code(st.code),
    )
}

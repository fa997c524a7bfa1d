//! A world: the base configuration (camera, gimbal, target, vehicle, UAV, vibration,
//! sensor, teacher, reward, start) and the scenarios applied on it, as one TOML file.
//!
//! A world file holds [`SimConfig`]'s fields at the top level (any left out keep their
//! defaults) and optional `[[scenario]]` tables ([`Scenario`]'s fields). A listed scenario
//! replaces the built-in of its name or adds a new one; the built-in scenarios not listed
//! stay. Every tool that runs the simulator takes such a file (`--world FILE.toml`) and
//! records [`World::hash`] in what it writes: the hash of the resolved world's canonical
//! TOML, so two files that say the same thing (in any order or formatting) share it.

use std::path::Path;

use crate::config::{SimConfig, ValidConfig};
use crate::error::{Result, SimError};
use crate::scenario::Scenario;
use aerotrack_files::fnv_hex;

/// The base configuration and the scenarios, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    base: SimConfig,
    scenarios: Vec<Scenario>,
    hash: String,
}

impl Default for World {
    fn default() -> Self {
        Self::paper()
    }
}

impl World {
    /// The default world: [`SimConfig::default`] and the built-in scenarios of the paper
    /// (§4.2), as `configs/world.toml` writes them.
    pub fn paper() -> World {
        let scenarios = Scenario::builtin_names()
            .into_iter()
            .map(|n| Scenario::builtin(n).expect("a built-in name"))
            .collect();
        Self::build(SimConfig::default(), scenarios).expect("the default world is valid")
    }

    /// `base` with the built-in scenarios.
    ///
    /// # Errors
    /// A base config or a scenario applied to it that does not validate.
    pub fn from_base(base: SimConfig) -> Result<World> {
        let scenarios = Scenario::builtin_names()
            .into_iter()
            .map(Scenario::builtin)
            .collect::<Result<Vec<_>>>()?;
        Self::build(base, scenarios)
    }

    fn build(base: SimConfig, scenarios: Vec<Scenario>) -> Result<World> {
        base.validate()?;
        for s in &scenarios {
            s.apply(&base)
                .map_err(|e| SimError::Model(format!("scenario '{}': {e}", s.name)))?;
        }
        let text = canonical_toml(&base, &scenarios)?;
        Ok(World {
            hash: fnv_hex(text.as_bytes()),
            base,
            scenarios,
        })
    }

    /// Parses a world file's text (`origin` names it in errors) and validates it.
    ///
    /// # Errors
    /// [`SimError::Parse`] for text that is not TOML or a field of the wrong type or name;
    /// [`SimError::Invalid`] (or `Model`) for a value out of range.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<World> {
        let parse = |message: String| SimError::Parse {
            path: origin.to_string(),
            message: message.replace('\n', " ").trim().to_string(),
        };
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse(e.to_string()))?;
        let listed: Vec<Scenario> = match table.remove("scenario") {
            None => Vec::new(),
            Some(v) => v
                .try_into()
                .map_err(|e: toml::de::Error| parse(format!("[[scenario]]: {e}")))?,
        };
        let base: SimConfig = table
            .try_into()
            .map_err(|e: toml::de::Error| parse(e.to_string()))?;
        let mut scenarios = Scenario::builtin_names()
            .into_iter()
            .map(Scenario::builtin)
            .collect::<Result<Vec<_>>>()?;
        let mut seen: Vec<&str> = Vec::new();
        for s in &listed {
            if seen.contains(&s.name.as_str()) {
                return Err(parse(format!("scenario '{}' is listed twice", s.name)));
            }
            seen.push(&s.name);
            match scenarios.iter_mut().find(|b| b.name == s.name) {
                Some(b) => *b = s.clone(),
                None => scenarios.push(s.clone()),
            }
        }
        Self::build(base, scenarios)
    }

    /// Reads and validates a world file.
    ///
    /// # Errors
    /// [`SimError::Io`] for a file that cannot be read, else as [`World::from_toml_str`].
    pub fn load(path: &Path) -> Result<World> {
        let text =
            aerotrack_files::read_config(path).map_err(|source| SimError::read(path, source))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The base configuration.
    pub fn base(&self) -> &SimConfig {
        &self.base
    }

    /// The scenarios, the built-in ones first in their order.
    pub fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    /// The scenario called `name`.
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`] listing this world's names.
    pub fn scenario(&self, name: &str) -> Result<&Scenario> {
        self.scenarios
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| SimError::UnknownScenario {
                name: name.to_string(),
                known: self.scenario_names().join(", "),
            })
    }

    /// The names of the scenarios.
    pub fn scenario_names(&self) -> Vec<&str> {
        self.scenarios.iter().map(|s| s.name.as_str()).collect()
    }

    /// The configuration of scenario `name`: the base with the scenario applied.
    ///
    /// # Errors
    /// As [`World::scenario`].
    pub fn config(&self, name: &str) -> Result<ValidConfig> {
        self.scenario(name)?.apply(&self.base)
    }

    /// The same scenarios on a base changed by `edit` (e.g. another sensor), validated.
    ///
    /// # Errors
    /// When the changed base (or a scenario on it) does not validate.
    pub fn with_base(&self, edit: impl FnOnce(&mut SimConfig)) -> Result<World> {
        let mut base = self.base.clone();
        edit(&mut base);
        Self::build(base, self.scenarios.clone())
    }

    /// The same world with scenario `name`'s signal cut replaced by `cut` (a cut held out of
    /// training, for a confirmation), validated; its hash is its own.
    ///
    /// # Errors
    /// As [`World::scenario`] for an unknown name; a cut that does not validate.
    pub fn with_signal_cut(&self, name: &str, cut: Option<crate::SignalCut>) -> Result<World> {
        self.scenario(name)?;
        let mut scenarios = self.scenarios.clone();
        for s in scenarios.iter_mut().filter(|s| s.name == name) {
            s.signal_cut = cut;
        }
        Self::build(self.base.clone(), scenarios)
    }

    /// The resolved world as TOML: every field of the base and every scenario, in a fixed
    /// order. [`World::from_toml_str`] reads it back to an equal world.
    pub fn to_toml(&self) -> String {
        canonical_toml(&self.base, &self.scenarios).expect("a validated world serialises")
    }

    /// FNV-1a 64 of [`World::to_toml`], 16 hex digits: the world's identity in checkpoints
    /// and results.
    pub fn hash(&self) -> &str {
        &self.hash
    }

    /// Whether this is the default world ([`World::paper`]).
    pub fn is_paper(&self) -> bool {
        self.hash == World::paper().hash
    }
}

fn canonical_toml(base: &SimConfig, scenarios: &[Scenario]) -> Result<String> {
    let ser = |e: toml::ser::Error| SimError::Model(format!("cannot write the world as TOML: {e}"));
    let mut table = toml::Table::try_from(base).map_err(ser)?;
    let list = scenarios
        .iter()
        .map(|s| toml::Table::try_from(s).map(toml::Value::Table))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(ser)?;
    table.insert("scenario".into(), toml::Value::Array(list));
    toml::to_string(&table).map_err(ser)
}

impl serde::Serialize for World {
    /// As the table [`World::to_toml`] writes (every field and every scenario).
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        let table: toml::Table = self.to_toml().parse().map_err(serde::ser::Error::custom)?;
        table.serialize(serializer)
    }
}

impl<'de> serde::Deserialize<'de> for World {
    /// From a world file's table, validated as [`World::from_toml_str`] does.
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        let table = toml::Table::deserialize(deserializer)?;
        let text = toml::to_string(&table).map_err(serde::de::Error::custom)?;
        World::from_toml_str(&text, "world").map_err(serde::de::Error::custom)
    }
}

//! The paper's scenarios (§4.2) as serde configs: three motions, four disturbance modes
//! and the robustness protocol, each applied on top of a base [`SimConfig`].
//!
//! The seven stability scenarios overlap (`normal` is rectilinear motion without
//! disturbance, like `rectilinear`); each draws its episodes from seeds derived from its own
//! name, so their samples differ (with shared seeds `normal` and `rectilinear` would give
//! identical numbers).

use aerotrack_dynamics::{Motion, VehicleDisturbance};
use serde::{Deserialize, Serialize};

use crate::config::{SignalCut, SimConfig, ValidConfig};
use crate::error::{Result, SimError};
use crate::seed::{derive_seed, name_hash};

/// The names of the seven stability scenarios, in the paper's order (Fig. 4).
pub const STABILITY_SCENARIOS: [&str; 7] = [
    "rectilinear",
    "s-curve",
    "random",
    "normal",
    "speed",
    "direction",
    "vibration",
];

/// The motions of Table 1.
pub const MOTION_SCENARIOS: [&str; 3] = ["rectilinear", "s-curve", "random"];

/// The disturbance modes of Table 2.
pub const DISTURBANCE_SCENARIOS: [&str; 4] = ["normal", "speed", "direction", "vibration"];

/// The robustness protocol's scenario.
pub const ROBUSTNESS_SCENARIO: &str = "robustness";

/// The gimbal vibration of the vibration scenario (σ = 0.1°, the paper's "slight"
/// vibration; docs/MODEL.md §3).
pub const VIBRATION_SIGMA_DEG: f64 = 0.1;

/// One scenario: what it changes in the base config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Its name (also the key of its seed stream).
    pub name: String,
    /// The vehicle's motion.
    pub motion: Motion,
    /// The vehicle disturbance.
    pub disturbance: VehicleDisturbance,
    /// Gimbal vibration σ in degrees (0 = none).
    pub vibration_sigma_deg: f64,
    /// The signal cut, if any.
    pub signal_cut: Option<SignalCut>,
}

impl Scenario {
    /// A built-in scenario by name: one of [`STABILITY_SCENARIOS`] or `robustness`.
    pub fn builtin(name: &str) -> Result<Scenario> {
        let base = |motion: Motion, disturbance: VehicleDisturbance| Scenario {
            name: name.to_string(),
            motion,
            disturbance,
            vibration_sigma_deg: 0.0,
            signal_cut: None,
        };
        let dflt = SimConfig::default().vehicle;
        let rect = Motion::Rectilinear;
        Ok(match name {
            "rectilinear" | "normal" => base(rect, VehicleDisturbance::None),
            "s-curve" => base(Motion::s_curve(), VehicleDisturbance::None),
            "random" => base(Motion::random(), VehicleDisturbance::None),
            "speed" => base(rect, VehicleDisturbance::speed()),
            "direction" => base(rect, VehicleDisturbance::direction()),
            "vibration" => Scenario {
                vibration_sigma_deg: VIBRATION_SIGMA_DEG,
                ..base(rect, VehicleDisturbance::None)
            },
            "robustness" => Scenario {
                signal_cut: Some(SignalCut::PAPER),
                ..base(Motion::random(), VehicleDisturbance::None)
            },
            "default" => base(dflt.motion, dflt.disturbance),
            _ => {
                return Err(SimError::UnknownScenario {
                    name: name.to_string(),
                    known: Self::builtin_names().join(", "),
                });
            }
        })
    }

    /// Every built-in name.
    pub fn builtin_names() -> Vec<&'static str> {
        let mut v = STABILITY_SCENARIOS.to_vec();
        v.push(ROBUSTNESS_SCENARIO);
        v
    }

    /// The base config with this scenario's motion, disturbance, vibration and signal cut,
    /// validated.
    pub fn apply(&self, base: &SimConfig) -> Result<ValidConfig> {
        let mut cfg = base.clone();
        cfg.vehicle.motion = self.motion;
        cfg.vehicle.disturbance = self.disturbance;
        cfg.vibration.sigma_deg = self.vibration_sigma_deg;
        cfg.signal_cut = self.signal_cut;
        cfg.validate()
    }

    /// The seed of episode `episode` of this scenario under `root`: derived from the name,
    /// so every controller sees the same episodes and scenarios never share them.
    pub fn episode_seed(&self, root: u64, episode: u64) -> u64 {
        derive_seed(derive_seed(root, name_hash(&self.name)), episode)
    }
}

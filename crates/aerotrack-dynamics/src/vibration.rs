//! Gimbal vibration: a correlated jitter of tilt and roll, two independent AR(1) processes.
//!
//! Each offset follows x ← a·x + σ·√(1 − a²)·N(0, 1) with a = exp(−dt/τ), so its stationary
//! standard deviation is σ and its lag-1 autocorrelation a; it starts from the stationary
//! distribution and is clamped to ±4σ, a physical bound no offset exceeds.

use crate::noise::normal_pair;
use glam::DVec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::check::Interval;
use crate::error::Result;

/// Offsets are clamped to this many σ (chosen: the clamp acts on 6·10⁻⁵ of the draws, so it
/// leaves the statistics alone and bounds the state).
pub const VIBRATION_CLAMP_SIGMAS: f64 = 4.0;

/// Gimbal vibration parameters (paper §4.2: "a slight vibration by setting random changes in
/// the pitch and roll angles").
///
/// `validate()` reports field paths relative to this struct (`sigma_deg`, `tau_s`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VibrationConfig {
    /// Stationary standard deviation of each offset (°), in [0, 5]; 0 turns vibration off.
    /// Default 0.1 (chosen: the paper's vibration is "slight"; 0.1° is ≈ 2 px at 50× and
    /// ≈ 18 px at 400×).
    pub sigma_deg: f64,
    /// Correlation time (s), in (0, 60]. Default 0.3 (chosen: a few steps at 10 Hz, so the
    /// jitter is visible frame to frame but not white).
    pub tau_s: f64,
}

impl Default for VibrationConfig {
    fn default() -> Self {
        Self {
            sigma_deg: 0.1,
            tau_s: 0.3,
        }
    }
}

impl VibrationConfig {
    /// Checks every field; error paths are relative to this struct.
    pub fn validate(&self) -> Result<()> {
        Interval::closed(0.0, 5.0).check("sigma_deg", self.sigma_deg, None)?;
        Interval::open_closed(0.0, 60.0).check("tau_s", self.tau_s, None)
    }
}

/// The tilt/roll jitter process at a fixed step dt. Cheap to clone; allocation-free.
///
/// Invariant: both offsets stay within ±4σ.
#[derive(Clone, Debug)]
pub struct Vibration {
    config: VibrationConfig,
    dt_s: f64,
    inv_dt: f64,
    a: f64,
    b: f64,
    bound: f64,
    /// (tilt, roll) offsets (°).
    offsets: DVec2,
    /// (tilt, roll) rates over the last step (°/s).
    rates: DVec2,
}

impl Vibration {
    /// A vibration process stepped every `dt` seconds (> 0, finite), its offsets drawn from
    /// the stationary distribution (tilt, then roll; no draw when σ = 0). Rates start at 0.
    /// `config` must be valid (checked in debug builds).
    pub fn new<R: Rng + ?Sized>(config: &VibrationConfig, dt: f64, rng: &mut R) -> Self {
        debug_assert!(config.validate().is_ok(), "{:?}", config.validate());
        debug_assert!(dt > 0.0 && dt.is_finite(), "dt = {dt}");
        let sigma = config.sigma_deg;
        let a = libm::exp(-dt / config.tau_s);
        let bound = VIBRATION_CLAMP_SIGMAS * sigma;
        let offsets = if sigma > 0.0 {
            DVec2::from_array(normal_pair(rng)) * sigma
        } else {
            DVec2::ZERO
        };
        Self {
            config: *config,
            dt_s: dt,
            inv_dt: 1.0 / dt,
            a,
            b: sigma * (1.0 - a * a).sqrt(),
            bound,
            offsets: offsets.clamp(DVec2::splat(-bound), DVec2::splat(bound)),
            rates: DVec2::ZERO,
        }
    }

    /// Advances one step of dt and returns the new (tilt, roll) offsets in degrees. Draws two
    /// normals (tilt, then roll), none when σ = 0.
    #[inline]
    pub fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) -> (f64, f64) {
        if self.config.sigma_deg > 0.0 {
            let noise = DVec2::from_array(normal_pair(rng));
            let next = (self.offsets * self.a + noise * self.b)
                .clamp(DVec2::splat(-self.bound), DVec2::splat(self.bound));
            self.rates = (next - self.offsets) * self.inv_dt;
            self.offsets = next;
        }
        (self.offsets.x, self.offsets.y)
    }

    /// The current (tilt, roll) offsets (°).
    #[inline]
    pub fn offsets_deg(&self) -> (f64, f64) {
        (self.offsets.x, self.offsets.y)
    }

    /// The (tilt, roll) rates (°/s): the finite difference over the last step, 0 before the
    /// first.
    #[inline]
    pub fn rates_deg_s(&self) -> (f64, f64) {
        (self.rates.x, self.rates.y)
    }

    /// The step dt (s) the process was built for.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The configuration.
    pub fn config(&self) -> &VibrationConfig {
        &self.config
    }
}

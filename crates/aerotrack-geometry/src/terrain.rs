//! The ground's height: one function of (x, y) for every crate that needs it (the renderer
//! draws it; the simulator may stand its vehicle on it), flat by default.
//!
//! The undulation is a fixed sum of three plane waves, band-limited by construction:
//! `h(x, y) = A/W · Σ wᵢ sin(kᵢ·(x, y) + φᵢ)` with `W = Σ wᵢ`, so `|h| ≤ A` and the slope
//! `|∇h| ≤ A/W · Σ wᵢ|kᵢ|` ([`Terrain::max_slope`]). Directions, phases, weights and
//! wavelength ratios are constants of the world (not drawn per episode), so the ground does
//! not move between episodes of one world. Every transcendental is the `libm` crate's.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Result, check_range};

/// Largest accepted amplitude, metres (chosen: "mildly undulating" desert; a renderer adds
/// its own, tighter bound on the slope).
pub const MAX_TERRAIN_AMPLITUDE_M: f64 = 100.0;
/// Accepted range of the longest wavelength, metres.
pub const TERRAIN_WAVELENGTH_RANGE_M: (f64, f64) = (10.0, 100_000.0);

/// The three components: (direction in degrees CCW from east, wavelength as a fraction of the
/// longest, weight, phase in radians). Chosen: incommensurate ratios and directions far apart,
/// so the sum has no visible period at the scale of a view.
const WAVES: [(f64, f64, f64, f64); 3] = [
    (17.0, 1.0, 1.0, 0.3),
    (113.0, 0.59, 0.55, 1.9),
    (241.0, 0.347, 0.3, 4.1),
];

/// The validated ground height function (see the module docs); `Terrain::flat()` is the
/// default, `h ≡ 0`.
///
/// Invariant (enforced by [`Terrain::new`] and deserialisation): amplitude finite in
/// `[0, 100]` m, wavelength finite in `[10, 100000]` m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TerrainSpec", into = "TerrainSpec")]
pub struct Terrain {
    amplitude_m: f64,
    wavelength_m: f64,
    // Derived: the wave vectors (rad/m), the per-wave amplitudes A·wᵢ/W and phases.
    k: [DVec2; 3],
    a: [f64; 3],
    phase: [f64; 3],
}

/// The plain, unvalidated form of [`Terrain`] for config files; unknown fields are an error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainSpec {
    /// Largest height above or below z = 0, metres (default 0: flat).
    pub amplitude_m: f64,
    /// The longest component's wavelength, metres (default 800).
    pub wavelength_m: f64,
}

impl Default for TerrainSpec {
    fn default() -> Self {
        Self {
            amplitude_m: 0.0,
            wavelength_m: 800.0,
        }
    }
}

impl TryFrom<TerrainSpec> for Terrain {
    type Error = crate::GeometryError;

    fn try_from(s: TerrainSpec) -> Result<Self> {
        Terrain::new(s.amplitude_m, s.wavelength_m)
    }
}

impl From<Terrain> for TerrainSpec {
    fn from(t: Terrain) -> Self {
        Self {
            amplitude_m: t.amplitude_m,
            wavelength_m: t.wavelength_m,
        }
    }
}

impl Default for Terrain {
    fn default() -> Self {
        Self::flat()
    }
}

impl Terrain {
    /// The flat ground z = 0 (the simulator's world).
    pub fn flat() -> Self {
        let s = TerrainSpec::default();
        Self::build(s.amplitude_m, s.wavelength_m)
    }

    /// Validates and builds the terrain; the error names the offending field
    /// (`amplitude_m`, `wavelength_m`).
    pub fn new(amplitude_m: f64, wavelength_m: f64) -> Result<Self> {
        check_range(
            "amplitude_m",
            amplitude_m,
            0.0,
            false,
            MAX_TERRAIN_AMPLITUDE_M,
            false,
            || format!("in [0, {MAX_TERRAIN_AMPLITUDE_M}] metres"),
        )?;
        let (lo, hi) = TERRAIN_WAVELENGTH_RANGE_M;
        check_range("wavelength_m", wavelength_m, lo, false, hi, false, || {
            format!("in [{lo}, {hi}] metres")
        })?;
        Ok(Self::build(amplitude_m, wavelength_m))
    }

    fn build(amplitude_m: f64, wavelength_m: f64) -> Self {
        let total: f64 = WAVES.iter().map(|w| w.2).sum();
        let mut k = [DVec2::ZERO; 3];
        let mut a = [0.0; 3];
        let mut phase = [0.0; 3];
        for (i, &(dir_deg, frac, weight, ph)) in WAVES.iter().enumerate() {
            let (s, c) = libm::sincos(dir_deg.to_radians());
            let n = 2.0 * std::f64::consts::PI / (wavelength_m * frac);
            k[i] = DVec2::new(c * n, s * n);
            a[i] = amplitude_m * weight / total;
            phase[i] = ph;
        }
        Self {
            amplitude_m,
            wavelength_m,
            k,
            a,
            phase,
        }
    }

    /// The amplitude, metres (0 for flat ground).
    #[inline]
    pub fn amplitude_m(&self) -> f64 {
        self.amplitude_m
    }

    /// The longest component's wavelength, metres.
    #[inline]
    pub fn wavelength_m(&self) -> f64 {
        self.wavelength_m
    }

    /// Whether the ground is the plane z = 0.
    #[inline]
    pub fn is_flat(&self) -> bool {
        self.amplitude_m == 0.0
    }

    /// An upper bound of the slope |∇h| anywhere: `Σ A·wᵢ/W·|kᵢ|`.
    pub fn max_slope(&self) -> f64 {
        self.a
            .iter()
            .zip(&self.k)
            .fold(0.0, |s, (a, k)| s + a * k.length())
    }

    /// The ground height at (x, y), metres; exactly 0 on flat ground.
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        if self.is_flat() {
            return 0.0;
        }
        let mut h = 0.0;
        for i in 0..3 {
            h += self.a[i] * libm::sin(self.k[i].x * x + self.k[i].y * y + self.phase[i]);
        }
        h
    }

    /// The height and its gradient (∂h/∂x, ∂h/∂y) at (x, y).
    #[inline]
    pub fn height_and_gradient(&self, x: f64, y: f64) -> (f64, DVec2) {
        if self.is_flat() {
            return (0.0, DVec2::ZERO);
        }
        let mut h = 0.0;
        let mut g = DVec2::ZERO;
        for i in 0..3 {
            let (s, c) = libm::sincos(self.k[i].x * x + self.k[i].y * y + self.phase[i]);
            h += self.a[i] * s;
            g += self.k[i] * (self.a[i] * c);
        }
        (h, g)
    }

    /// The unit upward normal at (x, y): `(−∂h/∂x, −∂h/∂y, 1)` normalised.
    #[inline]
    pub fn normal(&self, x: f64, y: f64) -> DVec3 {
        let (_, g) = self.height_and_gradient(x, y);
        DVec3::new(-g.x, -g.y, 1.0).normalize()
    }

    /// The point (x, y, h(x, y)) under `p`'s horizontal position.
    #[inline]
    pub fn ground_under(&self, p: DVec2) -> DVec3 {
        DVec3::new(p.x, p.y, self.height(p.x, p.y))
    }
}

//! What a user chooses about the rendered picture: resolution, threads, the scene's object
//! densities, the terrain, and the camera's physics (haze, blur, noise), with their checks.

use aerotrack_geometry::Terrain;
use aerotrack_sim::SimConfig;
use serde::{Deserialize, Serialize};

use crate::error::{RenderError, Result, check};

/// Smallest accepted image side, pixels.
pub const MIN_SIDE: u32 = 16;
/// Largest accepted image side, pixels (4× the paper's 1024 × 768 on each side).
pub const MAX_SIDE: u32 = 4096;
/// Largest accepted thread count.
pub const MAX_THREADS: usize = 256;
/// The steepest ground the renderer accepts, |∇h| (about 8.5°): its ray–terrain
/// intersection is a Newton iteration from the plane z = 0, which converges in its fixed
/// number of steps only for mild slopes (docs/MODEL.md, the rendered world).
pub const MAX_SLOPE: f64 = 0.15;
/// Object densities' upper bounds, per hectare: trees, bushes, rocks, confusers.
pub const MAX_DENSITY_PER_HA: [f64; 4] = [400.0, 2000.0, 1000.0, 50.0];

/// The render settings: none of them is part of the world's hash (the simulator never reads
/// them). Every field has a default ([`RenderSettings::default`]: 512 × 384, one thread,
/// the paper's camera physics).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    /// Image width, pixels; the field of view is the camera's, so the focal length in pixels
    /// scales with it (default 512, half the paper's 1024).
    pub width: u32,
    /// Image height, pixels (default 384).
    pub height: u32,
    /// Rendering threads (rows are split across them; the bits do not depend on it).
    pub threads: usize,
    /// Trees per hectare on average (clumped into groves by a low-frequency mask).
    pub tree_density_per_ha: f64,
    /// Bushes per hectare.
    pub bush_density_per_ha: f64,
    /// Rocks per hectare (0.3–1.5 m).
    pub rock_density_per_ha: f64,
    /// Vehicle-sized confusers per hectare: wrecks and car-sized rocks in vehicle colours.
    pub confuser_density_per_ha: f64,
    /// The ground (flat by default; the slope must stay within [`MAX_SLOPE`]).
    pub terrain: Terrain,
    /// Meteorological visibility V, km: contrast × exp(−3.912 R / V) (the teacher's).
    pub visibility_km: f64,
    /// Turbulence blur, µrad (1σ of a Gaussian; the teacher's).
    pub turbulence_urad: f64,
    /// Exposure time, s: the motion blur is the image motion during it (the teacher's).
    pub exposure_s: f64,
    /// Time between frames, s (the simulator's step), which turns the camera's turn between
    /// two frames into a rate.
    pub dt_s: f64,
    /// The lens's own blur, 1σ in pixels at this resolution (default 0.4).
    pub optics_sigma_px: f64,
    /// Sensor noise on (read noise and shot noise from the counter-based hash of episode
    /// seed, frame and pixel); off gives the noise-free picture mode.
    pub noise: bool,
    /// Read noise, 1σ in linear units (1 = a white surface in full sun).
    pub read_noise: f64,
    /// Shot noise: the variance added per unit of linear signal.
    pub shot_noise: f64,
    /// The noise's own seed, mixed into its hash beside the episode seed (default 0): the
    /// same scene and camera with another draw of the sensor noise, e.g. to measure how
    /// much a detector's output moves with the noise alone.
    pub noise_seed: u64,
    /// The ground's texture on; off gives a uniform sand albedo (used by the tests that
    /// measure contrast and edges).
    pub texture: bool,
    /// Objects farther than this from the camera are not drawn, metres.
    pub object_range_m: f64,
}

impl Default for RenderSettings {
    fn default() -> Self {
        let teacher = SimConfig::default().teacher;
        Self {
            width: 512,
            height: 384,
            threads: 1,
            tree_density_per_ha: 25.0,
            bush_density_per_ha: 120.0,
            rock_density_per_ha: 60.0,
            confuser_density_per_ha: 1.0,
            terrain: Terrain::flat(),
            visibility_km: teacher.visibility_km,
            turbulence_urad: teacher.turbulence_blur_urad,
            exposure_s: teacher.exposure_s,
            dt_s: SimConfig::default().dt_s,
            optics_sigma_px: 0.4,
            noise: true,
            read_noise: 0.004,
            shot_noise: 0.0004,
            noise_seed: 0,
            texture: true,
            object_range_m: 3000.0,
        }
    }
}

impl RenderSettings {
    /// The defaults with the camera physics of a simulator config (its teacher's visibility,
    /// turbulence and exposure, its step), so the picture obeys the laws the teacher scores.
    pub fn for_config(config: &SimConfig) -> Self {
        Self {
            visibility_km: config.teacher.visibility_km,
            turbulence_urad: config.teacher.turbulence_blur_urad,
            exposure_s: config.teacher.exposure_s,
            dt_s: config.dt_s,
            ..Self::default()
        }
    }

    /// Checks every field; the error names the first offending one and its range.
    pub fn validate(&self) -> Result<()> {
        let side = |field: &'static str, v: u32| {
            check(
                field,
                f64::from(v),
                f64::from(MIN_SIDE),
                f64::from(MAX_SIDE),
            )
        };
        side("width", self.width)?;
        side("height", self.height)?;
        check("threads", self.threads as f64, 1.0, MAX_THREADS as f64)?;
        let densities = [
            ("tree_density_per_ha", self.tree_density_per_ha),
            ("bush_density_per_ha", self.bush_density_per_ha),
            ("rock_density_per_ha", self.rock_density_per_ha),
            ("confuser_density_per_ha", self.confuser_density_per_ha),
        ];
        for ((field, v), hi) in densities.into_iter().zip(MAX_DENSITY_PER_HA) {
            check(field, v, 0.0, hi)?;
        }
        let slope = self.terrain.max_slope();
        if slope.is_nan() || slope > MAX_SLOPE {
            return Err(RenderError::OutOfRange {
                field: "terrain.amplitude_m",
                expected: format!(
                    "at most {:.3} m with terrain.wavelength_m = {} (the renderer's slope bound |∇h| ≤ {MAX_SLOPE}; this terrain's is {slope:.3})",
                    self.terrain.amplitude_m() * MAX_SLOPE / slope,
                    self.terrain.wavelength_m()
                ),
                got: self.terrain.amplitude_m(),
            });
        }
        check("visibility_km", self.visibility_km, 0.05, 1e6)?;
        check("turbulence_urad", self.turbulence_urad, 0.0, 1e4)?;
        check("exposure_s", self.exposure_s, 0.0, 1.0)?;
        check("dt_s", self.dt_s, 1e-4, 10.0)?;
        check("optics_sigma_px", self.optics_sigma_px, 0.0, 8.0)?;
        check("read_noise", self.read_noise, 0.0, 1.0)?;
        check("shot_noise", self.shot_noise, 0.0, 1.0)?;
        check("object_range_m", self.object_range_m, 0.0, 20_000.0)?;
        Ok(())
    }
}

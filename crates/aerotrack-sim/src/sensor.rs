//! The simulated detector (docs/MODEL.md §1, sensor): the paper's observations came from
//! YOLOv4 on rendered images, so ours come from a detector model with the same failure modes —
//! Gaussian jitter of the box, misses that grow as the target's resolvable cycles fall, and
//! one frame of latency.

use aerotrack_dynamics::noise::normal_pair;
use aerotrack_geometry::BoxProjection;
use glam::DVec2;
use rand::Rng;

use crate::config::{SensorConfig, SensorMode};

/// One detector report: the box centre relative to the image centre and its pixel area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Centre (px, relative to the image centre, y down).
    pub centre_px: DVec2,
    /// Area (px²).
    pub area_px: f64,
}

/// The detector and its latency slot.
#[derive(Clone, Debug)]
pub struct Sensor {
    config: SensorConfig,
    /// ln of the detector's N50, computed once (the teacher's frame needs it every step).
    ln_detect_n50: f64,
    half: DVec2,
    pending: Option<Detection>,
}

impl Sensor {
    /// A sensor for a (validated) config and an image half-extent.
    pub fn new(config: &SensorConfig, half_extent_px: DVec2) -> Self {
        Self {
            config: config.clone(),
            ln_detect_n50: libm::log(config.detect_n50),
            half: half_extent_px,
            pending: None,
        }
    }

    /// Whether this is the ideal sensor.
    pub fn is_ideal(&self) -> bool {
        self.config.mode == SensorMode::Ideal
    }

    /// Forgets the pending report (at reset).
    pub fn clear(&mut self) {
        self.pending = None;
    }

    /// The detector's N50 (cycles), for [`crate::Teacher::frame`].
    pub fn detect_n50(&self) -> f64 {
        self.config.detect_n50
    }

    /// ln of [`Sensor::detect_n50`], for [`crate::Teacher::frame_ln`].
    pub fn ln_detect_n50(&self) -> f64 {
        self.ln_detect_n50
    }

    /// The detector's report of one frame, before latency, given its detection probability
    /// `p_detect` (the TTPF at the detector's N50, scaled by the visible fraction). Four
    /// random numbers are drawn whatever the outcome.
    pub fn detect<R: Rng + ?Sized>(
        &self,
        projection: &BoxProjection,
        p_detect: f64,
        rng: &mut R,
    ) -> Option<Detection> {
        let u: f64 = rng.random();
        let [nx, ny] = normal_pair(rng);
        let [ns, _] = normal_pair(rng);
        let [lo, hi] = projection.bbox_px?;
        if u >= p_detect {
            return None;
        }
        let size = hi - lo;
        let j = self.config.jitter_fraction;
        let centre = (0.5 * (lo + hi) + DVec2::new(nx, ny) * size * j).clamp(-self.half, self.half);
        let scale = (1.0 + j * ns).max(0.0);
        Some(Detection {
            centre_px: centre,
            area_px: projection.area_px * scale * scale,
        })
    }

    /// Passes a frame's report through the latency: returns what the controller receives now.
    pub fn deliver(&mut self, now: Option<Detection>) -> Option<Detection> {
        if self.config.latency_frames == 0 {
            now
        } else {
            std::mem::replace(&mut self.pending, now)
        }
    }

    /// Primes the latency slot at reset, so the first step delivers the reset frame's report.
    pub fn prime(&mut self, now: Option<Detection>) {
        self.pending = now;
    }
}

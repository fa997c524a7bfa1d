//! The teacher recognition probability p̄: the simulator's stand-in for YOLOv4 run on
//! rendered images (docs/MODEL.md §1, teacher), and the label the state recognition model
//! learns.
//!
//! The Johnson/ACQUIRE target transfer probability function (TTPF)
//! P = (N/N50)^E / (1 + (N/N50)^E), E = e0 + e1·N/N50, of the resolvable cycles N across the
//! target's critical dimension √(pixel area). The cycles are degraded by the atmosphere
//! (Koschmieder contrast loss over the range, turbulence blur) and by motion blur from the
//! camera's slew and vibration during the exposure, and the probability is scaled by the
//! share of the target inside the image.

use crate::config::TeacherConfig;
use crate::types::{RecognitionQuery, Recognizer, ViewTruth};

/// The TTPF of the cycle ratio r = N/N50 with exponent E = e0 + e1·r; 0 for r ≤ 0.
///
/// Computed as 1/(1 + r^−E) for r ≥ 1 so it stays exact for large r.
#[inline]
pub fn ttpf(ratio: f64, e0: f64, e1: f64) -> f64 {
    if ratio <= 0.0 || ratio.is_nan() {
        return 0.0;
    }
    ttpf_ln(ratio, libm::log(ratio), e0, e1)
}

/// [`ttpf`] given ln r as well (r > 0), so that two transfer functions of the same cycles
/// share one logarithm: r^E = exp(E·ln r).
#[inline]
fn ttpf_ln(ratio: f64, ln_ratio: f64, e0: f64, e1: f64) -> f64 {
    let e = e0 + e1 * ratio;
    if ratio >= 1.0 {
        1.0 / (1.0 + libm::exp(-e * ln_ratio))
    } else {
        let t = libm::exp(e * ln_ratio);
        t / (1.0 + t)
    }
}

/// The teacher's p̄ and the detector's probability of reporting the vehicle for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameProbabilities {
    /// Resolvable cycles N after degradation.
    pub cycles: f64,
    /// The teacher p̄ (TTPF at N50, scaled by the visible fraction).
    pub teacher: f64,
    /// The detection probability (TTPF at the detector's N50, scaled likewise).
    pub detect: f64,
}

/// The teacher p̄ (and the detector's resolvable-cycle model, which shares it).
#[derive(Clone, Debug, PartialEq)]
pub struct Teacher {
    n50: f64,
    ln_n50: f64,
    e0: f64,
    e1: f64,
    extinction_per_m: f64,
    turbulence_rad: f64,
}

impl Teacher {
    /// The teacher of a (validated) teacher config.
    pub fn new(config: &TeacherConfig) -> Self {
        Self {
            n50: config.n50,
            ln_n50: libm::log(config.n50),
            e0: config.e0,
            e1: config.e1,
            // Koschmieder: visibility V is where contrast falls to 2 %, so σ = 3.912 / V.
            extinction_per_m: 3.912 / (config.visibility_km * 1000.0),
            turbulence_rad: config.turbulence_blur_urad * 1e-6,
        }
    }

    /// Resolvable cycles N across the critical dimension after degradation.
    ///
    /// N = √A / 2 (two pixels a cycle) for the unclipped area A, times the atmospheric
    /// contrast exp(−σ·R), divided by √(1 + b²) for a total blur of b pixels (turbulence and
    /// motion blur added in quadrature: a blur of one pixel doubles the resolution element's
    /// area).
    #[inline]
    pub fn cycles(&self, truth: &ViewTruth) -> f64 {
        if truth.full_area_px <= 0.0 {
            return 0.0;
        }
        let n_geo = 0.5 * truth.full_area_px.sqrt();
        let turb_px = self.turbulence_rad * truth.focal_px;
        let blur2 = turb_px * turb_px + truth.motion_blur_px * truth.motion_blur_px;
        let contrast = libm::exp(-self.extinction_per_m * truth.range_m);
        n_geo * contrast / (1.0 + blur2).sqrt()
    }

    /// p̄ of a view (the same value as [`Teacher::frame`]'s `teacher`, without the
    /// detector's half).
    #[inline]
    pub fn probability_of(&self, truth: &ViewTruth) -> f64 {
        let n = self.cycles(truth);
        if n <= 0.0 || truth.visible_fraction <= 0.0 {
            return 0.0;
        }
        self.scaled_ttpf(
            n,
            libm::log(n),
            truth.visible_fraction,
            self.n50,
            self.ln_n50,
        )
    }

    /// p̄ and the detection probability of a view for a detector whose N50 is
    /// `detect_n50`, sharing one logarithm of the cycles.
    #[inline]
    pub fn frame(&self, truth: &ViewTruth, detect_n50: f64) -> FrameProbabilities {
        self.frame_ln(truth, detect_n50, libm::log(detect_n50))
    }

    /// [`Teacher::frame`] given ln `detect_n50` as well (the simulator's detector keeps
    /// it, since its N50 does not change): the same values.
    #[inline]
    pub fn frame_ln(
        &self,
        truth: &ViewTruth,
        detect_n50: f64,
        ln_detect_n50: f64,
    ) -> FrameProbabilities {
        let n = self.cycles(truth);
        if n <= 0.0 || truth.visible_fraction <= 0.0 {
            return FrameProbabilities {
                cycles: n.max(0.0),
                teacher: 0.0,
                detect: 0.0,
            };
        }
        let ln_n = libm::log(n);
        let v = truth.visible_fraction;
        FrameProbabilities {
            cycles: n,
            teacher: self.scaled_ttpf(n, ln_n, v, self.n50, self.ln_n50),
            detect: self.scaled_ttpf(n, ln_n, v, detect_n50, ln_detect_n50),
        }
    }

    /// The TTPF of n cycles (ln n given) at `n50` (ln `n50` given), scaled by the visible
    /// fraction `v` and clamped to [0, 1].
    #[inline]
    fn scaled_ttpf(&self, n: f64, ln_n: f64, v: f64, n50: f64, ln_n50: f64) -> f64 {
        (ttpf_ln(n / n50, ln_n - ln_n50, self.e0, self.e1) * v).clamp(0.0, 1.0)
    }
}

impl Recognizer for Teacher {
    fn probability(&self, query: &RecognitionQuery) -> f64 {
        self.probability_of(&query.truth)
    }
}

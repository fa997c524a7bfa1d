//! The PTZ camera's intrinsics: image size and the zoom → focal-length law.
//!
//! The lens is a pinhole, `tan(hfov/2) = K / z` (our choice: the paper gives no lens law;
//! docs/MODEL.md §2): the focal length in pixels is `f_px = (width/2)·z/K`, pixels are
//! square, so the vertical field of view follows from the aspect ratio,
//! `tan(vfov/2) = (height/2)/f_px`.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::Num;
use crate::error::{Result, check_range};

/// Smallest accepted image side, pixels (chosen: below this nothing can be detected).
pub const MIN_SIDE_PX: u32 = 16;
/// Largest accepted image side, pixels (chosen: a 16k sensor is beyond any PTZ camera).
pub const MAX_SIDE_PX: u32 = 16384;
/// Largest accepted zoom factor (chosen: 25× the paper's 400×, a generous sanity bound).
pub const MAX_ZOOM: f64 = 10000.0;
/// Largest accepted lens constant `K` (chosen: `K = 1000` is a 179.9° hfov at zoom 1).
pub const MAX_K: f64 = 1000.0;

/// Validated camera intrinsics.
///
/// Invariants (enforced by [`Intrinsics::new`] and by deserialisation): all values finite,
/// `width`, `height` in `[16, 16384]`, `0 < zoom_min < zoom_max ≤ 10000`, `k` in `(0, 1000]`.
///
/// Deserialises from an [`IntrinsicsSpec`] (any subset of its fields; the rest take the
/// paper's values) and validates it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "IntrinsicsSpec", into = "IntrinsicsSpec")]
pub struct Intrinsics {
    width: u32,
    height: u32,
    zoom_min: f64,
    zoom_max: f64,
    k: f64,
    // Derived, cached: (width/2, height/2) and (width/2)/k.
    half_extent: DVec2,
    focal_per_zoom: f64,
}

/// The plain, unvalidated form of [`Intrinsics`] used in config files.
///
/// Every field defaults to [`Intrinsics::paper`] (docs/MODEL.md §2), so a TOML table may give
/// only the fields it changes; unknown fields are an error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntrinsicsSpec {
    /// Image width, pixels (paper: 1024).
    pub width: u32,
    /// Image height, pixels (paper: 768).
    pub height: u32,
    /// Smallest zoom factor (paper: 1).
    pub zoom_min: f64,
    /// Largest zoom factor (paper: 400).
    pub zoom_max: f64,
    /// Lens constant `K` in `tan(hfov/2) = K/z` (calibrated: 8, target C5 of docs/MODEL.md §1;
    /// the paper gives no field of view).
    pub k: f64,
}

impl Default for IntrinsicsSpec {
    fn default() -> Self {
        // The paper §3.3: 1024 × 768 px, zoom up to 400; zoom from 1 is chosen, K = 8
        // calibrated (docs/MODEL.md §1, C5).
        Self {
            width: 1024,
            height: 768,
            zoom_min: 1.0,
            zoom_max: 400.0,
            k: 8.0,
        }
    }
}

impl TryFrom<IntrinsicsSpec> for Intrinsics {
    type Error = crate::GeometryError;

    fn try_from(s: IntrinsicsSpec) -> Result<Self> {
        Intrinsics::new(s.width, s.height, s.zoom_min, s.zoom_max, s.k)
    }
}

impl From<Intrinsics> for IntrinsicsSpec {
    fn from(i: Intrinsics) -> Self {
        Self {
            width: i.width,
            height: i.height,
            zoom_min: i.zoom_min,
            zoom_max: i.zoom_max,
            k: i.k,
        }
    }
}

impl Default for Intrinsics {
    fn default() -> Self {
        Self::paper()
    }
}

impl Intrinsics {
    /// Validates and builds the intrinsics; the error names the first offending field.
    pub fn new(width: u32, height: u32, zoom_min: f64, zoom_max: f64, k: f64) -> Result<Self> {
        let side = || format!("in [{MIN_SIDE_PX}, {MAX_SIDE_PX}]");
        let (lo, hi) = (f64::from(MIN_SIDE_PX), f64::from(MAX_SIDE_PX));
        check_range("width", f64::from(width), lo, false, hi, false, side)?;
        check_range("height", f64::from(height), lo, false, hi, false, side)?;
        check_range("zoom_min", zoom_min, 0.0, true, MAX_ZOOM, true, || {
            format!("in (0, {})", Num(MAX_ZOOM))
        })?;
        check_range(
            "zoom_max",
            zoom_max,
            zoom_min,
            true,
            MAX_ZOOM,
            false,
            || format!("in (zoom_min = {}, {}]", Num(zoom_min), Num(MAX_ZOOM)),
        )?;
        check_range("k", k, 0.0, true, MAX_K, false, || {
            format!("in (0, {}]", Num(MAX_K))
        })?;
        let half_extent = DVec2::new(f64::from(width) / 2.0, f64::from(height) / 2.0);
        Ok(Self {
            width,
            height,
            zoom_min,
            zoom_max,
            k,
            half_extent,
            focal_per_zoom: half_extent.x / k,
        })
    }

    /// The paper's camera: 1024 × 768 px, zoom in [1, 400], K = 8 (calibrated, target C5):
    /// hfov 18.2° at 50×, 2.29° at 400×.
    pub fn paper() -> Self {
        let s = IntrinsicsSpec::default();
        // The defaults are in range by construction (a unit test checks it).
        Self::new(s.width, s.height, s.zoom_min, s.zoom_max, s.k)
            .expect("the paper's intrinsics are valid")
    }

    /// Image width, pixels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height, pixels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Smallest zoom factor.
    #[inline]
    pub fn zoom_min(&self) -> f64 {
        self.zoom_min
    }

    /// Largest zoom factor.
    #[inline]
    pub fn zoom_max(&self) -> f64 {
        self.zoom_max
    }

    /// Lens constant `K` in `tan(hfov/2) = K/z`.
    #[inline]
    pub fn k(&self) -> f64 {
        self.k
    }

    /// Focal length in pixels at `zoom`: `(width/2)·zoom/K`. Not clamped.
    #[inline]
    pub fn focal_px(&self, zoom: f64) -> f64 {
        self.focal_per_zoom * zoom
    }

    /// Horizontal field of view at `zoom`, radians: `2·atan(K/zoom)`.
    #[inline]
    pub fn hfov_rad(&self, zoom: f64) -> f64 {
        2.0 * libm::atan(self.k / zoom)
    }

    /// Vertical field of view at `zoom`, radians: `2·atan((height/2)/f_px)` (square pixels).
    #[inline]
    pub fn vfov_rad(&self, zoom: f64) -> f64 {
        2.0 * libm::atan(self.half_extent.y / self.focal_px(zoom))
    }

    /// `zoom` clamped to `[zoom_min, zoom_max]`; NaN maps to `zoom_min`.
    #[inline]
    pub fn clamp_zoom(&self, zoom: f64) -> f64 {
        if zoom.is_nan() {
            self.zoom_min
        } else {
            zoom.clamp(self.zoom_min, self.zoom_max)
        }
    }

    /// Half the image size, `(width/2, height/2)` pixels.
    #[inline]
    pub fn half_extent_px(&self) -> DVec2 {
        self.half_extent
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_are_valid() {
        let s = IntrinsicsSpec::default();
        let i = Intrinsics::new(s.width, s.height, s.zoom_min, s.zoom_max, s.k);
        assert_eq!(i, Ok(Intrinsics::paper()));
        assert_eq!(Intrinsics::default(), Intrinsics::paper());
    }

    #[test]
    fn focal_length_law() {
        let i = Intrinsics::paper();
        // f_px = 512·z/8.
        assert_eq!(i.focal_px(50.0), 3200.0);
        assert_eq!(i.focal_px(400.0), 25600.0);
        assert_eq!(i.half_extent_px(), DVec2::new(512.0, 384.0));
    }

    #[test]
    fn clamp_zoom_bounds_and_nan() {
        let i = Intrinsics::paper();
        assert_eq!(i.clamp_zoom(0.5), 1.0);
        assert_eq!(i.clamp_zoom(500.0), 400.0);
        assert_eq!(i.clamp_zoom(55.0), 55.0);
        assert_eq!(i.clamp_zoom(f64::NAN), 1.0);
    }
}

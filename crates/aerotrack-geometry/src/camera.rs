//! The PTZ pose, the posed pinhole camera ([`CameraView`]) and aiming helpers.
//!
//! Frames (see the crate docs): world ENU (x east, y north, z up); camera x right, y down,
//! z forward; pixels relative to the image centre, x right, y down.

use crate::trig::sin_cos_deg;
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::Intrinsics;

/// Points with a camera depth at or below this (metres) are behind the camera plane.
///
/// Chosen: 1 nm, far below any distance in the scene, so it only rejects points on or behind
/// the plane while keeping the division by the depth finite.
pub const MIN_DEPTH: f64 = 1e-9;

/// Pan, tilt, roll (degrees) and zoom of the gimbal-stabilised PTZ camera.
///
/// Pan is the azimuth of the optical axis, counter-clockwise from +x (east) toward +y
/// (north). Tilt is its elevation: 0 horizontal, −90 straight down. Roll rotates the camera
/// about its optical axis (see [`CameraView`] for the sign). No range is enforced here: the
/// simulator clamps the gimbal, and the maths works for any angle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PtzPose {
    /// Azimuth of the optical axis, degrees, counter-clockwise from east.
    pub pan_deg: f64,
    /// Elevation of the optical axis, degrees (0 horizontal, −90 straight down).
    pub tilt_deg: f64,
    /// Rotation about the optical axis, degrees.
    pub roll_deg: f64,
    /// Zoom factor (the focal length is proportional to it).
    pub zoom: f64,
}

/// A posed pinhole camera: position, orthonormal basis and focal length.
///
/// Basis, from the pose's pan ψ, tilt θ and roll φ:
/// - forward `f = (cosθ cosψ, cosθ sinψ, sinθ)`;
/// - `r0 = (sinψ, −cosψ, 0)`, `d0 = f × r0` (well defined at θ = ±90° because `r0` depends
///   on ψ only);
/// - right `r = cosφ·r0 + sinφ·d0`, down `d = −sinφ·r0 + cosφ·d0`, so `r × d = f`.
///
/// **Roll sign.** If `(x0, y0)` is a point's pixel at roll 0, its pixel at roll φ is
/// `(x, y) = (cosφ·x0 + sinφ·y0, −sinφ·x0 + cosφ·y0)`. In the image (y down) that turns the
/// picture by φ **counter-clockwise as seen on screen**: positive roll turns the camera
/// clockwise about its optical axis as seen from behind it, and the scene the other way.
#[derive(Clone, Copy, Debug)]
pub struct CameraView {
    position: DVec3,
    right: DVec3,
    down: DVec3,
    forward: DVec3,
    focal_px: f64,
    half_extent: DVec2,
}

impl CameraView {
    /// Poses a camera with `intrinsics` at `position` (world, metres).
    ///
    /// Uses `pose.zoom` as given: the caller clamps it with [`Intrinsics::clamp_zoom`].
    #[inline]
    pub fn new(intrinsics: &Intrinsics, position: DVec3, pose: &PtzPose) -> Self {
        let (sp, cp) = sin_cos_deg(pose.pan_deg);
        let (st, ct) = sin_cos_deg(pose.tilt_deg);
        let (sr, cr) = sin_cos_deg(pose.roll_deg);
        let forward = DVec3::new(ct * cp, ct * sp, st);
        let r0 = DVec3::new(sp, -cp, 0.0);
        // f × r0, written out.
        let d0 = DVec3::new(st * cp, st * sp, -ct);
        Self {
            position,
            right: cr * r0 + sr * d0,
            down: -sr * r0 + cr * d0,
            forward,
            focal_px: intrinsics.focal_px(pose.zoom),
            half_extent: intrinsics.half_extent_px(),
        }
    }

    /// Camera centre, world metres.
    #[inline]
    pub fn position(&self) -> DVec3 {
        self.position
    }

    /// Unit optical axis (camera +z) in the world frame.
    #[inline]
    pub fn forward(&self) -> DVec3 {
        self.forward
    }

    /// Unit image-right direction (camera +x) in the world frame.
    #[inline]
    pub fn right(&self) -> DVec3 {
        self.right
    }

    /// Unit image-down direction (camera +y) in the world frame.
    #[inline]
    pub fn down(&self) -> DVec3 {
        self.down
    }

    /// Focal length, pixels.
    #[inline]
    pub fn focal_px(&self) -> f64 {
        self.focal_px
    }

    /// Half the image size, `(width/2, height/2)` pixels.
    #[inline]
    pub fn half_extent_px(&self) -> DVec2 {
        self.half_extent
    }

    /// World point `p` in camera coordinates `(x right, y down, z forward)`, metres.
    #[inline]
    pub fn to_camera(&self, p: DVec3) -> DVec3 {
        self.direction_to_camera(p - self.position)
    }

    /// World direction (or displacement) `v` in camera coordinates: the rotation part of
    /// [`to_camera`](CameraView::to_camera).
    #[inline]
    pub fn direction_to_camera(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.right), v.dot(self.down), v.dot(self.forward))
    }

    /// Pixel of world point `p` (relative to the image centre, x right, y down), or `None`
    /// when its depth is at most [`MIN_DEPTH`] (on or behind the camera plane) or NaN.
    ///
    /// The pixel may lie outside the image; see [`CameraView::in_image`].
    #[inline]
    pub fn project(&self, p: DVec3) -> Option<DVec2> {
        self.project_camera(self.to_camera(p))
    }

    /// Pixel of a point given in camera coordinates (see [`CameraView::to_camera`]), or
    /// `None` when its depth `c.z` is at most [`MIN_DEPTH`] or NaN.
    #[inline]
    pub fn project_camera(&self, c: DVec3) -> Option<DVec2> {
        // Written so that a NaN depth is rejected too.
        if c.z > MIN_DEPTH {
            Some(DVec2::new(c.x, c.y) * (self.focal_px / c.z))
        } else {
            None
        }
    }

    /// Whether pixel `px` lies in the image: `|x| ≤ w/2` and `|y| ≤ h/2`.
    #[inline]
    pub fn in_image(&self, px: DVec2) -> bool {
        px.x.abs() <= self.half_extent.x && px.y.abs() <= self.half_extent.y
    }

    /// Unit world direction of the ray through pixel `px` (which need not be in the image).
    #[inline]
    pub fn pixel_ray(&self, px: DVec2) -> DVec3 {
        (self.forward * self.focal_px + self.right * px.x + self.down * px.y).normalize()
    }

    /// Where the ray through pixel `px` meets the horizontal plane `z = ground_z`, or `None`
    /// when it does not hit it in front of the camera (parallel, pointing away, or NaN).
    #[inline]
    pub fn ground_point(&self, px: DVec2, ground_z: f64) -> Option<DVec3> {
        let u = self.pixel_ray(px);
        let t = (ground_z - self.position.z) / u.z;
        // `t > 0` also rejects NaN; `is_finite` rejects a ray parallel to the plane.
        if t > 0.0 && t.is_finite() {
            Some(DVec3::new(
                self.position.x + t * u.x,
                self.position.y + t * u.y,
                ground_z,
            ))
        } else {
            None
        }
    }

    /// Ground points (`z = ground_z`) of the image corners in the order top-left, top-right,
    /// bottom-right, bottom-left; `None` if any corner's ray misses the ground.
    ///
    /// When all four hit, the whole image does (the pixels that see the ground form a
    /// half-plane of the image), so the quadrilateral is convex.
    #[inline]
    pub fn footprint(&self, ground_z: f64) -> Option<[DVec3; 4]> {
        let h = self.half_extent;
        Some([
            self.ground_point(DVec2::new(-h.x, -h.y), ground_z)?,
            self.ground_point(DVec2::new(h.x, -h.y), ground_z)?,
            self.ground_point(DVec2::new(h.x, h.y), ground_z)?,
            self.ground_point(DVec2::new(-h.x, h.y), ground_z)?,
        ])
    }

    /// Area of the [`footprint`](CameraView::footprint) on the ground, m² (shoelace).
    #[inline]
    pub fn footprint_area(&self, ground_z: f64) -> Option<f64> {
        let q = self.footprint(ground_z)?;
        Some(crate::polygon_area(&q.map(|p| p.truncate())))
    }

    /// Angle (radians, in `[0, π]`) between the optical axis and the ray to `p`.
    ///
    /// Computed as `atan2(|f × u|, f · u)`, accurate near 0 and π (unlike `acos`).
    /// A point at the camera centre gives 0.
    #[inline]
    pub fn off_axis_angle_rad(&self, p: DVec3) -> f64 {
        let u = p - self.position;
        libm::atan2(self.forward.cross(u).length(), self.forward.dot(u))
    }
}

/// The pan and tilt (degrees) that put `target` on the optical axis of a camera at
/// `position`: pan = `atan2(Δy, Δx)`, tilt = elevation `atan2(Δz, |Δxy|)`.
///
/// A target straight below (or above, or at the camera) has pan 0 by convention; pan is in
/// (−180, 180], tilt in [−90, 90]. Roll does not move the optical axis, so any roll works.
#[inline]
pub fn aim_at(position: DVec3, target: DVec3) -> (f64, f64) {
    let d = target - position;
    // sqrt rather than hypot: 3× faster, and metre-scale inputs cannot overflow.
    let horizontal = (d.x * d.x + d.y * d.y).sqrt();
    let pan = if horizontal > 0.0 {
        libm::atan2(d.y, d.x).to_degrees()
    } else {
        0.0
    };
    (wrap_deg(pan), libm::atan2(d.z, horizontal).to_degrees())
}

/// Wraps an angle in degrees into (−180, 180]. NaN stays NaN.
///
/// Angles already in range come back unchanged and one turn out is removed by one exact
/// subtraction (Sterbenz), so the per-step pan update needs no `fmod`.
#[inline]
pub fn wrap_deg(a: f64) -> f64 {
    if a > -180.0 && a <= 180.0 {
        a
    } else if a > 180.0 && a <= 540.0 {
        a - 360.0
    } else if a > -540.0 && a <= -180.0 {
        a + 360.0
    } else {
        let r = a.rem_euclid(360.0);
        if r > 180.0 { r - 360.0 } else { r }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_wrap(a: f64, expected: f64) {
        assert_eq!(wrap_deg(a), expected, "wrap_deg({a})");
    }

    #[test]
    fn wrap_deg_cases() {
        check_wrap(0.0, 0.0);
        check_wrap(180.0, 180.0);
        check_wrap(-180.0, 180.0);
        check_wrap(190.0, -170.0);
        check_wrap(-190.0, 170.0);
        check_wrap(540.0, 180.0);
        check_wrap(720.0, 0.0);
        // In range already: unchanged (rem_euclid would round it to 360 and then 0).
        check_wrap(-1e-20, -1e-20);
        check_wrap(-179.999, -179.999);
        check_wrap(-900.0, 180.0);
        assert!(wrap_deg(f64::NAN).is_nan());
    }

    #[test]
    fn basis_is_right_handed_and_orthonormal() {
        let i = Intrinsics::paper();
        for &(pan, tilt, roll) in &[(0.0, -90.0, 0.0), (33.0, -40.0, 12.0), (-170.0, 5.0, -30.0)] {
            let pose = PtzPose {
                pan_deg: pan,
                tilt_deg: tilt,
                roll_deg: roll,
                zoom: 50.0,
            };
            let v = CameraView::new(&i, DVec3::ZERO, &pose);
            assert!((v.right().cross(v.down()) - v.forward()).length() < 1e-12);
            for u in [v.right(), v.down(), v.forward()] {
                assert!((u.length() - 1.0).abs() < 1e-12);
            }
            assert!(v.right().dot(v.down()).abs() < 1e-12);
        }
    }
}

//! Frames, the PTZ camera model, projection and image boxes for aerotrack.
//!
//! This crate is the geometry under the UE-free simulator: a pinhole PTZ camera on a UAV,
//! posed by pan, tilt, roll and zoom ([`PtzPose`], [`CameraView`]), projecting world points
//! to pixels and pixels back to the ground, and the tracked vehicle as a box
//! ([`VehicleBox`]) whose image is the convex hull of its eight corners clipped to the image
//! ([`project_box`]); the polygon kernels it uses ([`convex_hull`], [`clip_polygon_to_rect`],
//! [`polygon_area`]) are public. It runs on the simulator's hot path: `f64` throughout, no allocation
//! in projection, hull or clipping, every error confined to the validated constructors.
//!
//! # Conventions
//!
//! - **World frame**: ENU metres, x east, y north, z up; the ground is the plane z = 0 (the
//!   functions take `ground_z` so that mild terrain can be a per-point height). [`Terrain`]
//!   is the one height function of the ground (flat by default) for every crate that needs it.
//! - **Camera frame**: x right, y down, z forward (the optical axis). **Pixels** are relative
//!   to the image centre, x right, y down; the image is `|x| ≤ w/2`, `|y| ≤ h/2`.
//! - **Pan ψ** (degrees): azimuth of the optical axis, counter-clockwise from +x (east)
//!   toward +y (north). **Tilt θ** (degrees): its elevation, 0 horizontal, −90 straight down
//!   (the gimbal's range is [−90, 0]; the maths works for any angle). **Roll φ** (degrees):
//!   rotation about the optical axis.
//! - **Basis**: forward `f = (cosθ cosψ, cosθ sinψ, sinθ)`, `r0 = (sinψ, −cosψ, 0)`,
//!   `d0 = f × r0`; right `r = cosφ·r0 + sinφ·d0`, down `d = −sinφ·r0 + cosφ·d0`, so
//!   `r × d = f` (right-handed). `r0` depends on ψ only, so straight down is well defined:
//!   at θ = −90° the top of the image points along the pan azimuth.
//! - **Roll sign**: a pixel `(x0, y0)` at roll 0 becomes
//!   `(cosφ·x0 + sinφ·y0, −sinφ·x0 + cosφ·y0)` at roll φ: positive roll turns the picture
//!   counter-clockwise as seen on screen (y down).
//! - **Pinhole**: `tan(hfov/2) = K/z`, so `f_px = (w/2)·z/K`; square pixels, so
//!   `tan(vfov/2) = (h/2)/f_px`. Paper defaults ([`Intrinsics::paper`]): 1024 × 768 px,
//!   z ∈ [1, 400], K = 8 (hfov 18.2° at 50×, 2.29° at 400×).
//! - **Projection** of a world point p from camera position c: `v = p − c`,
//!   `(xc, yc, zc) = (v·r, v·d, v·f)`; `None` if `zc ≤ 1e-9` ([`MIN_DEPTH`]), else
//!   `f_px·(xc/zc, yc/zc)`.
//!
//! # Example
//!
//! ```
//! use aerotrack_geometry::{CameraView, Intrinsics, PtzPose, VehicleBox, aim_at, project_box};
//! use glam::DVec3;
//!
//! let intrinsics = Intrinsics::paper();
//! let uav = DVec3::new(0.0, 0.0, 300.0);
//! let vehicle = VehicleBox::paper();
//! let on_ground = DVec3::new(250.0, -100.0, 0.0);
//!
//! // Aim the camera at the vehicle's centroid, at 50× zoom.
//! let (pan_deg, tilt_deg) = aim_at(uav, vehicle.centroid(on_ground));
//! let pose = PtzPose { pan_deg, tilt_deg, roll_deg: 0.0, zoom: 50.0 };
//! let view = CameraView::new(&intrinsics, uav, &pose);
//!
//! let seen = project_box(&view, &vehicle, on_ground, 0.3);
//! let centre = seen.centre_px.unwrap();
//! assert!(centre.length() < 1e-6); // on the optical axis
//! assert!(seen.centre_in_image && seen.visible_fraction == 1.0);
//! assert!(seen.area_px > 100.0 && seen.area_px < 1500.0); // several hundred px² at ≈ 400 m
//!
//! // And back: the image centre seen on the ground, near the vehicle.
//! let ground = view.ground_point(centre, 0.0).unwrap();
//! assert!((ground - on_ground).length() < 5.0);
//! ```
//!
//! # References
//!
//! - `docs/MODEL.md` §2: frames, camera (1024 × 768, z ∈ [1, 400], `tan(hfov/2) = K/z` with
//!   K = 8), gimbal, the vehicle box and the ground-truth image area (convex hull of the 8
//!   corners, clipped to the image), each with its source or the reason for our choice.
//! - The paper, *Air-to-Ground Active Object Tracking via Reinforcement Learning*: §3.3 (the
//!   PTZ action space: pitch, yaw, roll, zoom) and §4.2 (the camera and zoom range).
//! - Algorithms: A. M. Andrew, "Another efficient algorithm for convex hulls in two
//!   dimensions" (1979) for the monotone chain; Sutherland & Hodgman, "Reentrant polygon
//!   clipping" (1974); the shoelace formula for areas; D. Schmalstieg & R. F. Tobler, "Fast
//!   projected area computation for three-dimensional bounding boxes" (1999) for the box
//!   silhouette table used by [`project_box`].
//! - `docs/MODEL.md` §2 lists every modelling choice and constant with its source.

pub mod error;
mod trig;

mod camera;
mod intrinsics;
mod num;
mod polygon;
mod terrain;
mod vehicle;

pub use camera::{CameraView, MIN_DEPTH, PtzPose, aim_at, wrap_deg};
pub use error::{GeometryError, Result};
pub use intrinsics::{Intrinsics, IntrinsicsSpec, MAX_K, MAX_SIDE_PX, MAX_ZOOM, MIN_SIDE_PX};
pub use num::Num;
pub use polygon::{CLIP_CAP, bounding_box, clip_polygon_to_rect, convex_hull, polygon_area};
pub use terrain::{MAX_TERRAIN_AMPLITUDE_M, TERRAIN_WAVELENGTH_RANGE_M, Terrain, TerrainSpec};
pub use trig::sin_cos_deg;
pub use vehicle::{
    BoxProjection, MAX_BOX_SIDE_M, VehicleBox, VehicleBoxSpec, project_box, project_box_along,
};

// Re-exported so that users name the same glam version as this crate.
pub use glam;

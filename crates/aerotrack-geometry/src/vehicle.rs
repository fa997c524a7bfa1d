//! The vehicle as a box on the ground, and its projection into the image
//! ([`project_box`]): convex hull of the eight corners, clipped to the image, and its area.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Result, check_range};
use crate::{CameraView, MIN_DEPTH, bounding_box, clip_polygon_to_rect, polygon_area};

/// Largest accepted box side, metres (chosen: a generous bound for any ground vehicle).
pub const MAX_BOX_SIDE_M: f64 = 100.0;

/// The tracked vehicle as a rectangular box standing on the ground.
///
/// Invariant (enforced by [`VehicleBox::new`] and by deserialisation): length, width and
/// height finite and in `(0, 100]` metres. Deserialises from a [`VehicleBoxSpec`] (any
/// subset of its fields; the rest take the paper's values).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "VehicleBoxSpec", into = "VehicleBoxSpec")]
pub struct VehicleBox {
    length: f64,
    width: f64,
    height: f64,
}

/// The plain, unvalidated form of [`VehicleBox`] used in config files; defaults are the
/// paper's 4.5 × 1.8 × 1.5 m, unknown fields are an error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleBoxSpec {
    /// Length along the heading, metres (default 4.5).
    pub length: f64,
    /// Width across the heading, metres (default 1.8).
    pub width: f64,
    /// Height, metres (default 1.5).
    pub height: f64,
}

impl Default for VehicleBoxSpec {
    fn default() -> Self {
        // A car-sized box, 4.5 × 1.8 × 1.5 m (chosen: the paper gives no dimensions).
        Self {
            length: 4.5,
            width: 1.8,
            height: 1.5,
        }
    }
}

impl TryFrom<VehicleBoxSpec> for VehicleBox {
    type Error = crate::GeometryError;

    fn try_from(s: VehicleBoxSpec) -> Result<Self> {
        VehicleBox::new(s.length, s.width, s.height)
    }
}

impl From<VehicleBox> for VehicleBoxSpec {
    fn from(b: VehicleBox) -> Self {
        Self {
            length: b.length,
            width: b.width,
            height: b.height,
        }
    }
}

impl Default for VehicleBox {
    fn default() -> Self {
        Self::paper()
    }
}

impl VehicleBox {
    /// Validates and builds a box; the error names the first offending field.
    pub fn new(length: f64, width: f64, height: f64) -> Result<Self> {
        let expected = || format!("in (0, {}] metres", crate::Num(MAX_BOX_SIDE_M));
        check_range("length", length, 0.0, true, MAX_BOX_SIDE_M, false, expected)?;
        check_range("width", width, 0.0, true, MAX_BOX_SIDE_M, false, expected)?;
        check_range("height", height, 0.0, true, MAX_BOX_SIDE_M, false, expected)?;
        Ok(Self {
            length,
            width,
            height,
        })
    }

    /// The paper's vehicle as we model it: 4.5 × 1.8 × 1.5 m, the size of a mid-size car
    /// (the paper gives no dimensions; docs/MODEL.md §2).
    pub fn paper() -> Self {
        let s = VehicleBoxSpec::default();
        Self {
            length: s.length,
            width: s.width,
            height: s.height,
        }
    }

    /// Length along the heading, metres.
    #[inline]
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Width across the heading, metres.
    #[inline]
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Height, metres.
    #[inline]
    pub fn height(&self) -> f64 {
        self.height
    }

    /// The eight corners of the box standing on the ground at `ground_centre` (the centre
    /// of its footprint), its length along `heading_rad` (counter-clockwise from +x).
    ///
    /// Order: the bottom face front-left, front-right, rear-right, rear-left, then the top
    /// face in the same order.
    #[inline]
    pub fn corners(&self, ground_centre: DVec3, heading_rad: f64) -> [DVec3; 8] {
        let (s, c) = libm::sincos(heading_rad);
        let fwd = DVec3::new(c, s, 0.0) * (0.5 * self.length);
        let left = DVec3::new(-s, c, 0.0) * (0.5 * self.width);
        let up = DVec3::new(0.0, 0.0, self.height);
        let b = ground_centre;
        let bottom = [
            b + fwd + left,
            b + fwd - left,
            b - fwd - left,
            b - fwd + left,
        ];
        [
            bottom[0],
            bottom[1],
            bottom[2],
            bottom[3],
            bottom[0] + up,
            bottom[1] + up,
            bottom[2] + up,
            bottom[3] + up,
        ]
    }

    /// The box's centroid: `ground_centre` raised by half the height.
    #[inline]
    pub fn centroid(&self, ground_centre: DVec3) -> DVec3 {
        ground_centre + DVec3::new(0.0, 0.0, 0.5 * self.height)
    }
}

/// What the camera sees of the vehicle box (the simulator's ground truth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxProjection {
    /// Pixel of the box's centroid, `None` when it is behind the camera.
    pub centre_px: Option<DVec2>,
    /// Whether the centroid's pixel is inside the image (the ground truth's "visible",
    /// docs/MODEL.md §2).
    pub centre_in_image: bool,
    /// Area (px²) of the convex hull of the eight projected corners, clipped to the image.
    pub area_px: f64,
    /// Area (px²) of the unclipped hull.
    pub full_area_px: f64,
    /// `area_px / full_area_px` in `[0, 1]`; 0 when `full_area_px` is 0.
    pub visible_fraction: f64,
    /// Axis-aligned `[min, max]` of the clipped hull; `None` when `area_px` is 0.
    pub bbox_px: Option<[DVec2; 2]>,
}

/// Local signs (along the heading, to the left, up) of the corners in
/// [`VehicleBox::corners`] order.
const CORNER_SIGNS: [[f64; 3]; 8] = [
    [1.0, 1.0, -1.0],
    [1.0, -1.0, -1.0],
    [-1.0, -1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [1.0, 1.0, 1.0],
    [1.0, -1.0, 1.0],
    [-1.0, -1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// The silhouette of the box seen from each of the 26 regions around it (Schmalstieg &
/// Tobler, "Fast projected area computation for three-dimensional bounding boxes", 1999):
/// `(len, corner indices in cyclic order)`, indexed by the region code built in
/// [`project_box`] (bits 0/1: behind/ahead of the box along the heading, 2/3: right/left of
/// it, 4/5: below/above it); `len == 0` marks impossible codes and the inside.
///
/// Generated by projecting the corners from 200 random viewpoints per region and taking
/// the convex hull (one cyclic order per region came out); the tests compare it with
/// [`convex_hull`](crate::convex_hull) of all eight projected corners.
#[rustfmt::skip]
const SILHOUETTE: [(u8, [u8; 6]); 43] = [
    (0, [0; 6]),
    (4, [2, 3, 7, 6, 0, 0]), // 0b000001
    (4, [0, 1, 5, 4, 0, 0]), // 0b000010
    (0, [0; 6]),
    (4, [1, 2, 6, 5, 0, 0]), // 0b000100
    (6, [1, 2, 3, 7, 6, 5]), // 0b000101
    (6, [0, 1, 2, 6, 5, 4]), // 0b000110
    (0, [0; 6]),
    (4, [0, 3, 7, 4, 0, 0]), // 0b001000
    (6, [0, 3, 2, 6, 7, 4]), // 0b001001
    (6, [0, 1, 5, 4, 7, 3]), // 0b001010
    (0, [0; 6]),
    (0, [0; 6]),
    (0, [0; 6]),
    (0, [0; 6]),
    (0, [0; 6]),
    (4, [0, 1, 2, 3, 0, 0]), // 0b010000
    (6, [0, 1, 2, 6, 7, 3]), // 0b010001
    (6, [0, 3, 2, 1, 5, 4]), // 0b010010
    (0, [0; 6]),
    (6, [0, 1, 5, 6, 2, 3]), // 0b010100
    (6, [0, 1, 5, 6, 7, 3]), // 0b010101
    (6, [0, 3, 2, 6, 5, 4]), // 0b010110
    (0, [0; 6]),
    (6, [0, 1, 2, 3, 7, 4]), // 0b011000
    (6, [0, 1, 2, 6, 7, 4]), // 0b011001
    (6, [1, 2, 3, 7, 4, 5]), // 0b011010
    (0, [0; 6]),
    (0, [0; 6]),
    (0, [0; 6]),
    (0, [0; 6]),
    (0, [0; 6]),
    (4, [4, 5, 6, 7, 0, 0]), // 0b100000
    (6, [2, 3, 7, 4, 5, 6]), // 0b100001
    (6, [0, 1, 5, 6, 7, 4]), // 0b100010
    (0, [0; 6]),
    (6, [1, 2, 6, 7, 4, 5]), // 0b100100
    (6, [1, 2, 3, 7, 4, 5]), // 0b100101
    (6, [0, 1, 2, 6, 7, 4]), // 0b100110
    (0, [0; 6]),
    (6, [0, 3, 7, 6, 5, 4]), // 0b101000
    (6, [0, 3, 2, 6, 5, 4]), // 0b101001
    (6, [0, 1, 5, 6, 7, 3]), // 0b101010
];

/// Projects the vehicle box standing at `ground_centre` with `heading_rad` into `view`.
///
/// The result is the convex hull of the eight projected corners, clipped to the image
/// rectangle ([`clip_polygon_to_rect`]) and measured ([`polygon_area`]), with no
/// allocation. The hull is not sorted out of the eight points: the camera's region around
/// the box selects its silhouette (4 or 6 corners) from a table, which gives the same
/// polygon as [`convex_hull`](crate::convex_hull) at a third of the cost.
///
/// If any corner is on or behind the camera plane (depth ≤ [`MIN_DEPTH`]) the hull is not
/// defined: the areas and the visible fraction are 0 and `bbox_px` is `None` (the centre
/// is still projected, and may be `None`).
#[inline]
pub fn project_box(
    view: &CameraView,
    vehicle: &VehicleBox,
    ground_centre: DVec3,
    heading_rad: f64,
) -> BoxProjection {
    let (s, c) = libm::sincos(heading_rad);
    project_box_along(view, vehicle, ground_centre, DVec2::new(c, s))
}

/// [`project_box`] with the heading given as its unit vector (cos h, sin h), for callers
/// that keep it (the vehicle model does) and need not pay for a `sin_cos`.
#[inline]
pub fn project_box_along(
    view: &CameraView,
    vehicle: &VehicleBox,
    ground_centre: DVec3,
    direction: DVec2,
) -> BoxProjection {
    let centroid = vehicle.centroid(ground_centre);
    let centre_cam = view.to_camera(centroid);
    // The same arithmetic as `view.project(centroid)`.
    let centre_px = view.project_camera(centre_cam);
    let centre_in_image = centre_px.is_some_and(|c| view.in_image(c));
    let mut out = BoxProjection {
        centre_px,
        centre_in_image,
        area_px: 0.0,
        full_area_px: 0.0,
        visible_fraction: 0.0,
        bbox_px: None,
    };

    // The camera in the box's frame (origin at the centroid) picks the silhouette.
    let (c, s) = (direction.x, direction.y);
    let along = DVec3::new(c, s, 0.0);
    let left = DVec3::new(-s, c, 0.0);
    let half = 0.5 * DVec3::new(vehicle.length, vehicle.width, vehicle.height);
    let d = view.position() - centroid;
    let local = DVec3::new(d.dot(along), d.dot(left), d.z);
    let code = usize::from(local.x < -half.x)
        | usize::from(local.x > half.x) << 1
        | usize::from(local.y < -half.y) << 2
        | usize::from(local.y > half.y) << 3
        | usize::from(local.z < -half.z) << 4
        | usize::from(local.z > half.z) << 5;
    // `code` ≤ 42 by construction; 0 is the camera inside the box (or NaN), where some
    // corner is necessarily behind it.
    let (n, silhouette) = SILHOUETTE.get(code).copied().unwrap_or((0, [0; 6]));
    if n == 0 {
        return out;
    }

    // Corners in camera coordinates: the centroid plus signed half-axes.
    let axes = [
        view.direction_to_camera(along * half.x),
        view.direction_to_camera(left * half.y),
        view.direction_to_camera(DVec3::Z * half.z),
    ];
    // The nearest corner's depth decides whether the hull exists.
    let min_depth = centre_cam.z - axes[0].z.abs() - axes[1].z.abs() - axes[2].z.abs();
    if min_depth.is_nan() || min_depth <= MIN_DEPTH {
        return out;
    }
    let mut poly = [DVec2::ZERO; 6];
    let n = usize::from(n);
    for (p, &i) in poly.iter_mut().zip(&silhouette[..n]) {
        let [sx, sy, sz] = CORNER_SIGNS[usize::from(i)];
        let q = centre_cam + axes[0] * sx + axes[1] * sy + axes[2] * sz;
        match view.project_camera(q) {
            Some(px) => *p = px,
            None => return out,
        }
    }
    let hull = &poly[..n];
    let full = polygon_area(hull);
    if full.is_nan() || full <= 0.0 {
        return out;
    }
    out.full_area_px = full;
    let half_px = view.half_extent_px();
    let Some([lo, hi]) = bounding_box(hull) else {
        return out;
    };
    if lo.cmpge(-half_px).all() && hi.cmple(half_px).all() {
        // Fast path: the whole hull is in the image, nothing to clip.
        out.area_px = full;
        out.visible_fraction = 1.0;
        out.bbox_px = Some([lo, hi]);
    } else {
        let (clipped, m) = clip_polygon_to_rect(hull, -half_px, half_px);
        let clipped = &clipped[..m];
        let area = polygon_area(clipped);
        if area > 0.0 {
            out.area_px = area;
            out.visible_fraction = (area / full).clamp(0.0, 1.0);
            out.bbox_px = bounding_box(clipped);
        }
    }
    out
}

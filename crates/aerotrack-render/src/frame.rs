//! What the renderer is given (the state of a step, [`FrameState`]) and what it gives back
//! (the picture, its depth and ids, and the truth read from the ids, [`Frame`], [`Truth`]).

use aerotrack_geometry::{PtzPose, sin_cos_deg};
use aerotrack_sim::StepInfo;
use glam::{DVec2, DVec3};
use serde::Serialize;

use crate::scene::ObjectKind;

/// Id of a pixel that sees the sky.
pub const ID_SKY: u32 = 0;
/// Id of a pixel that sees the ground.
pub const ID_GROUND: u32 = 1;
/// Id of a pixel that sees the tracked vehicle.
pub const ID_VEHICLE: u32 = 2;
/// Ids from here on are the frame's objects: id − `ID_OBJECT0` indexes [`Frame::objects`].
pub const ID_OBJECT0: u32 = 3;

/// The state of one step as the renderer needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameState {
    /// The camera's position (the UAV), world metres.
    pub position: DVec3,
    /// The actual camera pose (vibration included) and zoom.
    pub pose: PtzPose,
    /// The vehicle's ground position (x, y), metres; it stands on the terrain there.
    pub vehicle_xy: DVec2,
    /// The vehicle's heading, radians counter-clockwise from east.
    pub vehicle_heading_rad: f64,
    /// The previous frame's optical axis (unit, world), for the motion blur; `None` at reset.
    pub previous_forward: Option<DVec3>,
    /// The frame number (keys the sensor noise).
    pub frame: u32,
}

/// The optical axis of a pose: `(cos θ cos ψ, cos θ sin ψ, sin θ)`, as the geometry's
/// camera computes it.
pub fn forward_of(pose: &PtzPose) -> DVec3 {
    let (sp, cp) = sin_cos_deg(pose.pan_deg);
    let (st, ct) = sin_cos_deg(pose.tilt_deg);
    DVec3::new(ct * cp, ct * sp, st)
}

fn pose_of(info: &StepInfo) -> PtzPose {
    PtzPose {
        pan_deg: info.camera.pan_deg,
        tilt_deg: info.camera.tilt_deg,
        roll_deg: info.camera.roll_deg,
        zoom: info.camera.zoom,
    }
}

impl FrameState {
    /// The state of a simulator step; `previous` is the frame before it (`None` at reset),
    /// whose camera axis gives the image motion, as the teacher's blur is computed.
    pub fn from_step(info: &StepInfo, previous: Option<&StepInfo>) -> Self {
        Self {
            position: info.uav_position,
            pose: pose_of(info),
            vehicle_xy: info.vehicle_position.truncate(),
            vehicle_heading_rad: info.vehicle_heading_rad,
            previous_forward: previous.map(|p| forward_of(&pose_of(p))),
            frame: info.step,
        }
    }
}

/// An object that hides part of the vehicle in a frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Occluder {
    /// Its id in the frame's id buffer.
    pub id: u32,
    /// What it is.
    pub kind: ObjectKind,
    /// Its centre (world, metres).
    pub centre: [f64; 3],
    /// Vehicle pixels it hides.
    pub pixels: u64,
}

/// The truth of a frame, read from its id buffer (no image analysis) and the geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct Truth {
    /// The frame number.
    pub frame: u32,
    /// Pixels that see the vehicle (its visible mask).
    pub vehicle_pixels: u64,
    /// Pixels whose ray meets the vehicle, hidden or not (in the image).
    pub covered_pixels: u64,
    /// Centroid of the visible mask, pixels relative to the image centre (x right, y down).
    pub centroid_px: Option<[f64; 2]>,
    /// Bounding box of the visible mask: `[[x_min, y_min], [x_max, y_max]]`, pixel edges
    /// relative to the image centre.
    pub bbox_px: Option<[[f64; 2]; 2]>,
    /// The geometry's projected hull area of the whole vehicle (unclipped), px².
    pub hull_area_px: f64,
    /// The share of the hull inside the image (the geometry's visible fraction).
    pub in_image_fraction: f64,
    /// `vehicle_pixels / covered_pixels`: the share not hidden by objects (1 with nothing
    /// in the way, 0 when nothing of it is in the image).
    pub unoccluded_fraction: f64,
    /// `in_image_fraction × unoccluded_fraction`.
    pub visible_fraction: f64,
    /// Whether the vehicle is in the image but hidden entirely by objects.
    pub hidden: bool,
    /// Vehicle pixels hidden by the ground (a crest in the way, or the part of the box that
    /// sinks into a slope).
    pub terrain_hidden_pixels: u64,
    /// Range from the camera to the vehicle's centroid, metres.
    pub range_m: f64,
    /// The motion blur's length along the image motion, pixels at this resolution.
    pub motion_blur_px: f64,
    /// The optics and turbulence blur, 1σ pixels.
    pub blur_sigma_px: f64,
    /// The objects that hide part of the vehicle, by id (the ground is counted apart).
    pub occluders: Vec<Occluder>,
}

/// A rendered frame: sRGB pixels, range per pixel, object ids, and the truth.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// 8-bit sRGB, row-major, 3 bytes a pixel.
    pub rgb: Vec<u8>,
    /// Range from the camera along each pixel's centre ray, metres (∞ for the sky).
    pub depth: Vec<f32>,
    /// Object id per pixel ([`ID_SKY`], [`ID_GROUND`], [`ID_VEHICLE`], or
    /// [`ID_OBJECT0`] + an index of [`Frame::objects`]).
    pub ids: Vec<u32>,
    /// The objects drawn in this frame, in id order.
    pub objects: Vec<crate::scene::Object>,
    /// The truth.
    pub truth: Truth,
}

impl Frame {
    /// The kind of object an id stands for (`None` for sky and ground).
    pub fn kind_of(&self, id: u32) -> Option<ObjectKind> {
        match id {
            ID_SKY | ID_GROUND => None,
            ID_VEHICLE => Some(ObjectKind::Vehicle),
            _ => self.objects.get((id - ID_OBJECT0) as usize).map(|o| o.kind),
        }
    }
}

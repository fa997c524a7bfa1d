//! The integration tests of `aerotrack-render`, one binary with a module per feature, and
//! the shared helpers: a camera aimed at a vehicle, a renderer with chosen settings.

mod bits;
mod errors;
mod extremes;
mod look;
mod mask;
mod page;
mod physics;

use aerotrack_geometry::{Intrinsics, PtzPose, VehicleBox, aim_at};
use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene};
use glam::{DVec2, DVec3};

/// A state with the camera at `uav` aimed at the centroid of the vehicle at `xy`.
pub fn aimed(uav: DVec3, xy: DVec2, heading: f64, zoom: f64) -> FrameState {
    let centroid = VehicleBox::paper().centroid(xy.extend(0.0));
    let (pan_deg, tilt_deg) = aim_at(uav, centroid);
    FrameState {
        position: uav,
        pose: PtzPose {
            pan_deg,
            tilt_deg,
            roll_deg: 0.0,
            zoom,
        },
        vehicle_xy: xy,
        vehicle_heading_rad: heading,
        previous_forward: None,
        frame: 0,
    }
}

/// A renderer of the paper's camera and vehicle with `settings`.
pub fn renderer(settings: &RenderSettings) -> Renderer {
    Renderer::new(&Intrinsics::paper(), &VehicleBox::paper(), settings).unwrap()
}

/// The scene of `seed` under `settings`.
pub fn scene(seed: u64, settings: &RenderSettings) -> Scene {
    Scene::new(seed, settings).unwrap()
}

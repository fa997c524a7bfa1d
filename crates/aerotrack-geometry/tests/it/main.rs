//! The integration tests of `aerotrack-geometry`, one binary (link time) with a module per
//! feature, plus the shared helpers.

mod boxes;
mod camera;
mod config;
mod props;
mod terrain;

use aerotrack_geometry::{CameraView, Intrinsics, PtzPose};
use glam::{DVec2, DVec3};

/// The camera of the hand-computed cases: the paper's 1024 × 768 px and zoom range with
/// K = 20, the wide field of view the cases were worked out for (the default camera's K is
/// calibrated to 8; `camera::paper_fields_of_view` checks both).
pub fn wide() -> Intrinsics {
    Intrinsics::new(1024, 768, 1.0, 400.0, 20.0).unwrap()
}

/// The hand-computed cases' camera ([`wide`]) at `position` with the given pan, tilt, roll
/// (degrees) and zoom.
pub fn view(position: DVec3, pan: f64, tilt: f64, roll: f64, zoom: f64) -> CameraView {
    let pose = PtzPose {
        pan_deg: pan,
        tilt_deg: tilt,
        roll_deg: roll,
        zoom,
    };
    CameraView::new(&wide(), position, &pose)
}

/// The hand-computed cases' camera 300 m above the origin looking straight down (pan 0, roll 0).
pub fn nadir(zoom: f64) -> CameraView {
    view(DVec3::new(0.0, 0.0, 300.0), 0.0, -90.0, 0.0, zoom)
}

/// Asserts `|a − b| ≤ tol` component-wise, with a message.
#[track_caller]
pub fn assert_close2(a: DVec2, b: DVec2, tol: f64, what: &str) {
    assert!(
        (a - b).abs().max_element() <= tol,
        "{what}: got {a}, expected {b}"
    );
}

/// Asserts `|a − b| ≤ tol` component-wise, with a message.
#[track_caller]
pub fn assert_close3(a: DVec3, b: DVec3, tol: f64, what: &str) {
    assert!(
        (a - b).abs().max_element() <= tol,
        "{what}: got {a}, expected {b}"
    );
}

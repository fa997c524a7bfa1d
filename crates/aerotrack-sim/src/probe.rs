//! Camera probes around a tracked vehicle: the sampling design that the state recognition
//! model's data set (`aerotrack-recognition`) and the detector's frames (`aerotrack-detect`)
//! share. While a tracker follows the vehicle, the camera is now and then teleported to a
//! new zoom and aim drawn from one of four strata (centred, in view off-centre, at the
//! image's edge, pointing away), the state is recorded or rendered, and the camera is put
//! back. Both crates draw a probe with the same functions in the same order (stratum, then
//! zoom, then offset), so that the two designs differ only in their shares and zoom
//! mixtures, which each crate documents.

use rand::Rng;

use crate::geometry::{Intrinsics, aim_at};
use crate::types::{CameraState, StepInfo};

/// Where a probe aims, relative to the vehicle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ProbeKind {
    /// At the vehicle.
    Centred,
    /// The vehicle inside the central 80 % of the image (offsets within ±0.4 of a field of
    /// view on both axes).
    InView,
    /// The vehicle at the image's edge (0.4–0.6 of a field of view on one axis): partly
    /// visible.
    Edge,
    /// 0.6–3 fields of view away on one axis: the vehicle out of view.
    Away,
}

impl ProbeKind {
    /// Every kind, in the order of a design's shares.
    pub const ALL: [ProbeKind; 4] = [
        ProbeKind::Centred,
        ProbeKind::InView,
        ProbeKind::Edge,
        ProbeKind::Away,
    ];

    /// Its name in files and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            ProbeKind::Centred => "centred",
            ProbeKind::InView => "in-view",
            ProbeKind::Edge => "edge",
            ProbeKind::Away => "away",
        }
    }
}

/// A stratum drawn with the (unnormalised) `shares` of [`ProbeKind::ALL`]: one uniform.
pub fn draw_kind(rng: &mut impl Rng, shares: &[f64; 4]) -> ProbeKind {
    let total: f64 = shares.iter().sum();
    let mut u = rng.random::<f64>() * total;
    for (k, s) in ProbeKind::ALL.iter().zip(shares) {
        if u < *s {
            return *k;
        }
        u -= s;
    }
    ProbeKind::Away
}

/// The vehicle's offset from the image centre as fractions (u, v) of the horizontal and
/// vertical fields of view, for a probe of `kind`: a magnitude uniform in the stratum's
/// band with a random sign on each axis, and for the edge and away strata a random choice
/// of which axis carries the band (the other within ±0.4, or ±1 when away).
pub fn draw_offset(rng: &mut impl Rng, kind: ProbeKind) -> (f64, f64) {
    let mut sym = |a: f64, b: f64| {
        let m = a + rng.random::<f64>() * (b - a);
        if rng.random::<bool>() { m } else { -m }
    };
    let (major, minor) = match kind {
        ProbeKind::Centred => return (0.0, 0.0),
        ProbeKind::InView => return (sym(0.0, 0.4), sym(0.0, 0.4)),
        ProbeKind::Edge => (sym(0.4, 0.6), sym(0.0, 0.4)),
        ProbeKind::Away => (sym(0.6, 3.0), sym(0.0, 1.0)),
    };
    if rng.random::<bool>() {
        (major, minor)
    } else {
        (minor, major)
    }
}

/// The camera of a probe at `zoom` that puts the vehicle of `info` at the offset `(u, v)`
/// (fractions of the fields of view at that zoom), keeping the commanded roll. A pan step
/// moves the image by cos(tilt) of itself, so the pan is divided by it (floored at 0.2,
/// near the nadir).
pub fn probe_camera(
    camera: &Intrinsics,
    info: &StepInfo,
    (u, v): (f64, f64),
    zoom: f64,
) -> CameraState {
    let (pan0, tilt0) = aim_at(info.uav_position, info.vehicle_position);
    let hfov = camera.hfov_rad(zoom).to_degrees();
    let vfov = camera.vfov_rad(zoom).to_degrees();
    let pan_scale = libm::cos(tilt0.to_radians()).max(0.2);
    CameraState {
        pan_deg: pan0 + u * hfov / pan_scale,
        tilt_deg: tilt0 + v * vfov,
        roll_deg: info.commanded.roll_deg,
        zoom,
    }
}

//! Hand-computed cases for the camera: fields of view, projection, back-projection,
//! footprint, off-axis angle and aiming.

use aerotrack_geometry::{CameraView, Intrinsics, MIN_DEPTH, aim_at};
use glam::{DVec2, DVec3};

use crate::{assert_close2, assert_close3, nadir, view, wide};

#[test]
fn paper_fields_of_view() {
    // The default camera, K = 8 (calibrated, docs/MODEL.md §1 C5): 2·atan(8/50) = 18.180°,
    // 2·atan(8/400) = 2.2916°; vfov 2·atan(384/f_px) with f_px = 3200, 25600; zoom 1:
    // 2·atan(8) = 165.750°, 2·atan(6) = 161.075°.
    let i = Intrinsics::paper();
    for (zoom, h, v) in [
        (50.0, 18.1806, 13.6855),
        (400.0, 2.2916, 1.7188),
        (1.0, 165.7500, 161.0754),
    ] {
        assert!(
            (i.hfov_rad(zoom).to_degrees() - h).abs() < 0.005,
            "hfov at {zoom}"
        );
        assert!(
            (i.vfov_rad(zoom).to_degrees() - v).abs() < 0.005,
            "vfov at {zoom}"
        );
    }
    let i = wide();
    let check = |zoom: f64, hfov_deg: f64, vfov_deg: f64| {
        assert!(
            (i.hfov_rad(zoom).to_degrees() - hfov_deg).abs() < 0.005,
            "hfov at {zoom}"
        );
        assert!(
            (i.vfov_rad(zoom).to_degrees() - vfov_deg).abs() < 0.005,
            "vfov at {zoom}"
        );
    };
    // The wide camera (K = 20): hfov 43.6° at 50×, 5.7° at 400×. 2·atan(20/50) = 43.603°,
    // 2·atan(20/400) = 5.725°; vfov 2·atan(384/f_px) with f_px = 1280, 10240.
    check(50.0, 43.6028, 33.3985);
    check(400.0, 5.7248, 4.2953);
    // Zoom 1: 2·atan(20) = 174.276°, 2·atan(15) = 172.372°.
    check(1.0, 174.2760, 172.3703);
}

#[test]
fn focal_length_and_fov_agree() {
    let i = wide();
    for zoom in [1.0, 7.5, 50.0, 400.0] {
        let f = i.focal_px(zoom);
        assert!((libm::tan(i.hfov_rad(zoom) / 2.0) * f - 512.0).abs() < 1e-9);
        assert!((libm::tan(i.vfov_rad(zoom) / 2.0) * f - 384.0).abs() < 1e-9);
    }
}

/// Projects `p` with `view` and compares with `expected` (None: behind the camera).
#[track_caller]
fn check_project(view: &CameraView, p: DVec3, expected: Option<DVec2>) {
    match (view.project(p), expected) {
        (Some(got), Some(want)) => assert_close2(got, want, 1e-9, &format!("project({p})")),
        (got, want) => assert_eq!(got, want, "project({p})"),
    }
}

#[test]
fn nadir_projection() {
    // Straight down, pan 0: right = (0, −1, 0) (south), down = (−1, 0, 0) (west), so the
    // top of the image points east. At 50×, f_px = 1280.
    let v = nadir(50.0);
    assert_close3(v.right(), DVec3::new(0.0, -1.0, 0.0), 1e-15, "right");
    assert_close3(v.down(), DVec3::new(-1.0, 0.0, 0.0), 1e-15, "down");
    assert_close3(v.forward(), DVec3::new(0.0, 0.0, -1.0), 1e-15, "forward");
    let f = 1280.0;
    check_project(&v, DVec3::ZERO, Some(DVec2::ZERO));
    check_project(
        &v,
        DVec3::new(10.0, 0.0, 0.0),
        Some(DVec2::new(0.0, -f * 10.0 / 300.0)),
    );
    check_project(
        &v,
        DVec3::new(0.0, 20.0, 0.0),
        Some(DVec2::new(-f * 20.0 / 300.0, 0.0)),
    );
    check_project(
        &v,
        DVec3::new(-30.0, -60.0, 100.0),
        Some(DVec2::new(f * 60.0 / 200.0, f * 30.0 / 200.0)),
    );
    // At the camera's height or above it: on or behind the camera plane.
    check_project(&v, DVec3::new(50.0, 0.0, 300.0), None);
    check_project(&v, DVec3::new(0.0, 0.0, 400.0), None);
    check_project(&v, DVec3::new(0.0, 0.0, 300.0 - MIN_DEPTH / 2.0), None);
    check_project(&v, DVec3::new(f64::NAN, 0.0, 0.0), None);
}

#[test]
fn nadir_pan_90_turns_the_image() {
    // Pan 90°: the top of the image points north, right is east.
    let v = view(DVec3::new(0.0, 0.0, 300.0), 90.0, -90.0, 0.0, 50.0);
    check_project(
        &v,
        DVec3::new(10.0, 0.0, 0.0),
        Some(DVec2::new(1280.0 / 30.0, 0.0)),
    );
    check_project(
        &v,
        DVec3::new(0.0, 10.0, 0.0),
        Some(DVec2::new(0.0, -1280.0 / 30.0)),
    );
}

#[test]
fn horizontal_projection() {
    // Tilt 0, pan 0: looking east; right is south, down is down.
    let v = view(DVec3::new(0.0, 0.0, 300.0), 0.0, 0.0, 0.0, 50.0);
    check_project(&v, DVec3::new(100.0, 0.0, 300.0), Some(DVec2::ZERO));
    check_project(
        &v,
        DVec3::new(100.0, 10.0, 310.0),
        Some(DVec2::new(-128.0, -128.0)),
    );
    check_project(
        &v,
        DVec3::new(100.0, -10.0, 290.0),
        Some(DVec2::new(128.0, 128.0)),
    );
    check_project(&v, DVec3::new(-100.0, 0.0, 300.0), None);
}

#[test]
fn roll_turns_the_picture_counter_clockwise_on_screen() {
    // Roll +90° from the nadir view. By (x, y) = (cosφ·x0 + sinφ·y0, −sinφ·x0 + cosφ·y0),
    // a point at the top of the roll-0 image, (0, −y0), goes to (−y0, 0): from the top
    // to the left, counter-clockwise on screen.
    let v = view(DVec3::new(0.0, 0.0, 300.0), 0.0, -90.0, 90.0, 50.0);
    let y0 = 1280.0 / 30.0;
    check_project(&v, DVec3::new(10.0, 0.0, 0.0), Some(DVec2::new(-y0, 0.0)));
    // And the right of the roll-0 image (x0 > 0, i.e. south) goes to the top.
    check_project(&v, DVec3::new(0.0, -10.0, 0.0), Some(DVec2::new(0.0, -y0)));
}

#[test]
fn in_image_bounds() {
    let v = nadir(50.0);
    let check = |px: DVec2, inside: bool| assert_eq!(v.in_image(px), inside, "{px}");
    check(DVec2::ZERO, true);
    check(DVec2::new(512.0, 384.0), true);
    check(DVec2::new(-512.0, -384.0), true);
    check(DVec2::new(512.001, 0.0), false);
    check(DVec2::new(0.0, -384.001), false);
    check(DVec2::new(f64::NAN, 0.0), false);
}

/// Compares `ground_point(px, ground_z)` with `expected`.
#[track_caller]
fn check_ground(view: &CameraView, px: DVec2, ground_z: f64, expected: Option<DVec3>) {
    match (view.ground_point(px, ground_z), expected) {
        (Some(got), Some(want)) => assert_close3(got, want, 1e-9, &format!("ground({px})")),
        (got, want) => assert_eq!(got, want, "ground_point({px})"),
    }
}

#[test]
fn ground_points() {
    let v = nadir(50.0);
    check_ground(&v, DVec2::ZERO, 0.0, Some(DVec3::ZERO));
    check_ground(
        &v,
        DVec2::new(0.0, -128.0),
        0.0,
        Some(DVec3::new(30.0, 0.0, 0.0)),
    );
    check_ground(
        &v,
        DVec2::new(0.0, -128.0),
        100.0,
        Some(DVec3::new(20.0, 0.0, 100.0)),
    );
    check_ground(&v, DVec2::ZERO, 400.0, None); // the plane is behind the camera
    let h = view(DVec3::new(0.0, 0.0, 300.0), 0.0, 0.0, 0.0, 50.0);
    check_ground(&h, DVec2::ZERO, 0.0, None); // parallel to the ground
    check_ground(&h, DVec2::new(0.0, -10.0), 0.0, None); // above the horizon
    // 100 px below the centre: depression atan(100/1280), ground range 300·1280/100 m.
    check_ground(
        &h,
        DVec2::new(0.0, 100.0),
        0.0,
        Some(DVec3::new(3840.0, 0.0, 0.0)),
    );
}

#[test]
fn pixel_ray_is_unit_and_through_the_pixel() {
    let v = view(DVec3::new(5.0, -7.0, 300.0), 33.0, -50.0, 12.0, 80.0);
    for px in [
        DVec2::ZERO,
        DVec2::new(400.0, -300.0),
        DVec2::new(-2000.0, 50.0),
    ] {
        let u = v.pixel_ray(px);
        assert!((u.length() - 1.0).abs() < 1e-12);
        assert_close2(
            v.project(v.position() + 100.0 * u).unwrap(),
            px,
            1e-9,
            "ray",
        );
    }
    assert_close3(v.pixel_ray(DVec2::ZERO), v.forward(), 1e-15, "axis");
}

#[test]
fn nadir_footprint() {
    // At 50× from 300 m the image covers 300·512/1280 = 120 m either side along image x
    // (north–south) and 300·384/1280 = 90 m along image y (east–west).
    let q = nadir(50.0).footprint(0.0).unwrap();
    let want = [
        (90.0, 120.0),
        (90.0, -120.0),
        (-90.0, -120.0),
        (-90.0, 120.0),
    ];
    for (i, (got, (x, y))) in q.iter().zip(want).enumerate() {
        assert_close3(*got, DVec3::new(x, y, 0.0), 1e-9, &format!("corner {i}"));
    }
    let area = nadir(50.0).footprint_area(0.0).unwrap();
    assert!((area - 240.0 * 180.0).abs() < 1e-6, "{area}");
}

#[test]
fn footprint_misses_the_ground() {
    // Horizontal: the top corners look above the horizon.
    let h = view(DVec3::new(0.0, 0.0, 300.0), 0.0, 0.0, 0.0, 50.0);
    assert_eq!(h.footprint(0.0), None);
    assert_eq!(h.footprint_area(0.0), None);
    // Tilt −30° at 1× (vfov 172°): the top edge is above the horizon too.
    assert_eq!(
        view(DVec3::new(0.0, 0.0, 300.0), 0.0, -30.0, 0.0, 1.0).footprint(0.0),
        None
    );
    // Tilt −45° at 50× (vfov 33.4°): the whole image sees the ground.
    assert!(
        view(DVec3::new(0.0, 0.0, 300.0), 0.0, -45.0, 0.0, 50.0)
            .footprint(0.0)
            .is_some()
    );
}

#[test]
fn off_axis_angles() {
    let v = nadir(50.0);
    let check = |p: DVec3, deg: f64| {
        let got = v.off_axis_angle_rad(p).to_degrees();
        assert!((got - deg).abs() < 1e-9, "off-axis({p}): {got}° vs {deg}°");
    };
    check(DVec3::ZERO, 0.0);
    check(DVec3::new(300.0, 0.0, 0.0), 45.0);
    check(DVec3::new(0.0, -300.0, 0.0), 45.0);
    check(DVec3::new(0.0, 1.0, 300.0), 90.0);
    check(DVec3::new(0.0, 0.0, 600.0), 180.0);
    check(DVec3::new(0.0, 0.0, 300.0), 0.0); // the camera centre itself
    // Tiny angles stay accurate: 1 µm at 300 m is 3.3e-9 rad, where acos(f·û) would
    // return exactly 0 (the cosine rounds to 1). The rest is cos(−90°) ≈ 6e-17 in f.
    let tiny = v.off_axis_angle_rad(DVec3::new(1e-6, 0.0, 0.0));
    assert!((tiny - 1e-6 / 300.0).abs() < 1e-15, "{tiny}");
}

#[test]
fn aim_at_cases() {
    let c = DVec3::new(0.0, 0.0, 300.0);
    let check = |target: DVec3, pan: f64, tilt: f64| {
        let (p, t) = aim_at(c, target);
        assert!(
            (p - pan).abs() < 1e-12 && (t - tilt).abs() < 1e-12,
            "{target}: {p}, {t}"
        );
    };
    check(DVec3::new(300.0, 0.0, 0.0), 0.0, -45.0);
    check(DVec3::new(0.0, 300.0, 0.0), 90.0, -45.0);
    check(DVec3::new(-300.0, 0.0, 0.0), 180.0, -45.0);
    check(DVec3::new(0.0, -300.0, 300.0), -90.0, 0.0);
    check(DVec3::ZERO, 0.0, -90.0); // straight below: pan 0 by convention
    check(DVec3::new(-0.0, 0.0, 0.0), 0.0, -90.0); // −0 does not give pan 180
    check(DVec3::new(0.0, 0.0, 500.0), 0.0, 90.0);
}

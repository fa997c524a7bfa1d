//! Property tests: projection round trips, zoom scaling, the roll rotation, aiming, and
//! the invariants of the hull, clip and box projection.

use aerotrack_geometry::{
    CameraView, Intrinsics, PtzPose, VehicleBox, aim_at, clip_polygon_to_rect, convex_hull,
    polygon_area, project_box,
};
use glam::{DVec2, DVec3};
use proptest::prelude::*;

use crate::view;

/// 300 m above a random point of a 2 km square.
fn uav() -> impl Strategy<Value = DVec3> {
    (-1000.0..1000.0, -1000.0..1000.0).prop_map(|(x, y)| DVec3::new(x, y, 300.0))
}

/// A gimbal pose in the simulator's range: (pan, tilt, roll, zoom).
fn pose() -> impl Strategy<Value = (f64, f64, f64, f64)> {
    (-180.0..180.0, -90.0..=-5.0, -30.0..=30.0, 1.0..=400.0)
}

/// A pixel inside the paper's 1024 × 768 image.
fn pixel() -> impl Strategy<Value = DVec2> {
    (-512.0..=512.0, -384.0..=384.0).prop_map(|(x, y)| DVec2::new(x, y))
}

fn rotate_on_screen(p: DVec2, roll_deg: f64) -> DVec2 {
    // The documented roll convention: (cosφ·x0 + sinφ·y0, −sinφ·x0 + cosφ·y0).
    let (s, c) = libm::sincos(roll_deg.to_radians());
    DVec2::new(c * p.x + s * p.y, -s * p.x + c * p.y)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn ground_point_projects_back_to_its_pixel(
        c in uav(), (pan, tilt, roll, zoom) in pose(), px in pixel(),
    ) {
        let v = view(c, pan, tilt, roll, zoom);
        match v.ground_point(px, 0.0) {
            Some(g) => {
                prop_assert_eq!(g.z, 0.0);
                let back = v.project(g).unwrap();
                // Far points (near the horizon) carry the ray's rounding error further.
                let tol = 1e-7 * (1.0 + (g - c).length() / 300.0);
                prop_assert!((back - px).length() < tol, "{} vs {}", back, px);
            }
            // A miss means the ray does not point down.
            None => prop_assert!(v.pixel_ray(px).z >= 0.0),
        }
    }

    #[test]
    fn footprint_shrinks_with_zoom(
        (pan, tilt, roll, z1) in pose(), dz in 0.5..200.0f64,
    ) {
        let z2 = z1 + dz;
        let c = DVec3::new(0.0, 0.0, 300.0);
        let a1 = view(c, pan, tilt, roll, z1).footprint_area(0.0);
        let a2 = view(c, pan, tilt, roll, z2).footprint_area(0.0);
        if let (Some(a1), Some(a2)) = (a1, a2) {
            prop_assert!(a2 < a1, "area({z2}) = {a2} ≥ area({z1}) = {a1}");
        }
        // Zooming in keeps the footprint on the ground.
        if a1.is_some() {
            prop_assert!(a2.is_some());
        }
    }

    #[test]
    fn box_area_grows_with_zoom_squared(
        range in 200.0..450.0f64, bearing in -180.0..180.0f64, heading in -3.2..3.2f64,
        roll in -30.0..=30.0f64, zoom in 1.0..=200.0f64,
    ) {
        let b = VehicleBox::paper();
        let g = DVec3::new(50.0, -20.0, 0.0);
        let (s, co) = libm::sincos(bearing.to_radians());
        let c = g + DVec3::new(range * co, range * s, 300.0);
        let (pan, tilt) = aim_at(c, b.centroid(g));
        let at = |z: f64| project_box(&view(c, pan, tilt, roll, z), &b, g, heading);
        let (p1, p2) = (at(zoom), at(2.0 * zoom));
        prop_assert_eq!(p1.visible_fraction, 1.0);
        prop_assert_eq!(p2.visible_fraction, 1.0);
        let ratio = p2.area_px / p1.area_px;
        prop_assert!((ratio / 4.0 - 1.0).abs() < 0.01, "ratio {}", ratio);
    }

    #[test]
    fn roll_rotates_the_image_about_its_centre(
        c in uav(), (pan, tilt, roll, zoom) in pose(),
        target in (-1500.0..1500.0f64, -1500.0..1500.0f64, 0.0..20.0f64),
    ) {
        let p = DVec3::new(target.0, target.1, target.2);
        let rolled = view(c, pan, tilt, roll, zoom).project(p);
        let level = view(c, pan, tilt, 0.0, zoom).project(p);
        match (rolled, level) {
            (Some(r), Some(l)) => {
                let want = rotate_on_screen(l, roll);
                prop_assert!((r - want).length() < 1e-9 * (1.0 + l.length()), "{} vs {}", r, want);
            }
            // Roll does not move the camera plane: both or neither project.
            (r, l) => prop_assert_eq!(r.is_some(), l.is_some()),
        }
    }

    #[test]
    fn aim_at_centres_the_target(
        c in uav(), roll in -180.0..180.0f64, zoom in 1.0..=400.0f64,
        target in (-2000.0..2000.0f64, -2000.0..2000.0f64, -50.0..250.0f64),
    ) {
        let t = DVec3::new(target.0, target.1, target.2);
        let (pan, tilt) = aim_at(c, t);
        prop_assert!(pan > -180.0 && pan <= 180.0 && (-90.0..=90.0).contains(&tilt));
        let px = view(c, pan, tilt, roll, zoom).project(t).unwrap();
        prop_assert!(px.length() < 1e-6, "{}", px);
    }

    #[test]
    fn hull_contains_every_point(pts in prop::array::uniform8((-100.0..100.0f64, -100.0..100.0f64))) {
        let pts = pts.map(|(x, y)| DVec2::new(x, y));
        let (h, n) = convex_hull(&pts);
        prop_assert!(n >= 3);
        let h = &h[..n];
        for i in 0..n {
            let (a, b) = (h[i], h[(i + 1) % n]);
            prop_assert!(pts.contains(&a));
            // Counter-clockwise: every point on the left of (or on) every edge.
            for p in pts {
                prop_assert!((b - a).perp_dot(p - a) >= -1e-9, "{} outside edge {}–{}", p, a, b);
            }
        }
    }

    #[test]
    fn clipped_hull_lies_in_the_rect(
        pts in prop::array::uniform8((-100.0..100.0f64, -100.0..100.0f64)),
        lo in (-80.0..0.0f64, -80.0..0.0f64), size in (1.0..120.0f64, 1.0..120.0f64),
    ) {
        let (h, n) = convex_hull(&pts.map(|(x, y)| DVec2::new(x, y)));
        let min = DVec2::new(lo.0, lo.1);
        let max = min + DVec2::new(size.0, size.1);
        let (c, m) = clip_polygon_to_rect(&h[..n], min, max);
        for p in &c[..m] {
            prop_assert!(p.cmpge(min - 1e-9).all() && p.cmple(max + 1e-9).all(), "{}", p);
        }
        let area = polygon_area(&c[..m]);
        prop_assert!(area <= polygon_area(&h[..n]) + 1e-9);
        prop_assert!(area <= size.0 * size.1 + 1e-9);
        // Clipping a clipped polygon changes nothing.
        let (c2, m2) = clip_polygon_to_rect(&c[..m], min, max);
        prop_assert!((polygon_area(&c2[..m2]) - area).abs() < 1e-9);
    }

    #[test]
    fn box_projection_invariants(
        c in uav(), (pan, tilt, roll, zoom) in pose(),
        g in (-1500.0..1500.0f64, -1500.0..1500.0f64), heading in -3.2..3.2f64,
    ) {
        let v = view(c, pan, tilt, roll, zoom);
        let s = project_box(&v, &VehicleBox::paper(), DVec3::new(g.0, g.1, 0.0), heading);
        prop_assert!((0.0..=1.0).contains(&s.visible_fraction));
        prop_assert!(s.area_px >= 0.0 && s.area_px <= s.full_area_px * (1.0 + 1e-12));
        prop_assert!(s.area_px <= 1024.0 * 768.0 * (1.0 + 1e-12));
        prop_assert_eq!(s.bbox_px.is_some(), s.area_px > 0.0);
        if let Some([lo, hi]) = s.bbox_px {
            let h = v.half_extent_px() + 1e-6;
            prop_assert!(lo.cmple(hi).all() && lo.cmpge(-h).all() && hi.cmple(h).all());
        }
        prop_assert_eq!(s.centre_in_image, s.centre_px.is_some_and(|p| v.in_image(p)));
    }

    #[test]
    fn silhouette_table_matches_the_hull_of_all_corners(
        offset in (-30.0..30.0f64, -30.0..30.0f64, -10.0..15.0f64),
        snap in 0usize..8, heading in -3.2..3.2f64, roll in -180.0..180.0f64,
    ) {
        // Cameras all around the box (above, below, beside it), aimed at its centroid; `snap`
        // puts the camera exactly on a face plane, where the table's regions meet.
        let b = VehicleBox::paper();
        let g = DVec3::new(3.0, -4.0, 0.0);
        let (s, c) = libm::sincos(heading);
        let (along, left) = (DVec3::new(c, s, 0.0), DVec3::new(-s, c, 0.0));
        let mut local = DVec3::new(offset.0, offset.1, offset.2);
        match snap {
            0 => local.x = 2.25,
            1 => local.y = -0.9,
            2 => local.z = 0.0,
            3 => local.z = 1.5,
            _ => {}
        }
        let cam = g + along * local.x + left * local.y + DVec3::Z * local.z;
        let target = b.centroid(g);
        prop_assume!((cam - target).length() > 4.0);
        let (pan, tilt) = aim_at(cam, target);
        let pose = PtzPose { pan_deg: pan, tilt_deg: tilt, roll_deg: roll, zoom: 1.0 };
        let v = CameraView::new(&Intrinsics::paper(), cam, &pose);
        let px = b.corners(g, heading).map(|p| v.project(p));
        let got = project_box(&v, &b, g, heading);
        if px.iter().all(Option::is_some) {
            let (h, n) = convex_hull(&px.map(|p| p.unwrap()));
            let want = polygon_area(&h[..n]);
            prop_assert!(
                (got.full_area_px - want).abs() <= 1e-9 * want.max(1.0),
                "table {} vs hull {}", got.full_area_px, want
            );
        } else {
            prop_assert_eq!(got.full_area_px, 0.0);
        }
    }
}

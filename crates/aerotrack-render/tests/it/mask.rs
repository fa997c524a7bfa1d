//! The id buffer's vehicle mask against the geometry crate's projected hull (IoU ≥ 0.9 and
//! centroid within 0.5 px for hulls ≥ 50 px across), and the truth of a hidden vehicle.

use aerotrack_geometry::{VehicleBox, convex_hull};
use aerotrack_render::{ID_VEHICLE, ObjectKind, RenderSettings};
use glam::{DVec2, DVec3};

/// No objects, no noise: only the ground and the vehicle.
fn bare() -> RenderSettings {
    RenderSettings {
        tree_density_per_ha: 0.0,
        bush_density_per_ha: 0.0,
        rock_density_per_ha: 0.0,
        confuser_density_per_ha: 0.0,
        noise: false,
        ..RenderSettings::default()
    }
}

/// Whether `p` is inside the convex polygon `poly` (either orientation).
fn inside(poly: &[DVec2], p: DVec2) -> bool {
    let mut sign = 0.0f64;
    for k in 0..poly.len() {
        let a = poly[k];
        let b = poly[(k + 1) % poly.len()];
        let c = (b - a).perp_dot(p - a);
        if c != 0.0 {
            if sign == 0.0 {
                sign = c.signum();
            } else if c.signum() != sign {
                return false;
            }
        }
    }
    true
}

/// The area centroid of a polygon.
fn centroid(poly: &[DVec2]) -> DVec2 {
    let (mut a, mut c) = (0.0, DVec2::ZERO);
    for k in 0..poly.len() {
        let p = poly[k];
        let q = poly[(k + 1) % poly.len()];
        let cross = p.perp_dot(q);
        a += cross;
        c += (p + q) * cross;
    }
    c / (3.0 * a)
}

#[test]
fn mask_matches_the_projected_hull() {
    let settings = bare();
    let scene = crate::scene(3, &settings);
    let mut r = crate::renderer(&settings);
    let cases = [
        (DVec3::new(-250.0, -180.0, 300.0), 0.6, 400.0, 0.0),
        (DVec3::new(300.0, 50.0, 300.0), 2.1, 250.0, 12.0),
        (DVec3::new(0.0, 420.0, 300.0), -1.2, 400.0, -20.0),
        (DVec3::new(-100.0, 120.0, 300.0), 0.0, 220.0, 5.0),
        (DVec3::new(200.0, -300.0, 300.0), 3.0, 320.0, 0.0),
    ];
    let mut checked = 0;
    for (k, &(uav, heading, zoom, roll)) in cases.iter().enumerate() {
        let xy = DVec2::new(10.0 * k as f64, -5.0 * k as f64);
        let mut s = crate::aimed(uav, xy, heading, zoom);
        s.pose.roll_deg = roll;
        // Off centre by a few pixels' worth, so the hull is not symmetric about a pixel.
        s.pose.pan_deg += 0.011;
        let f = r.render(&scene, &s);
        let view = r.view(&s);
        let corners = VehicleBox::paper().corners(xy.extend(0.0), heading);
        let pts = corners.map(|c| view.project(c).unwrap());
        let (hull, n) = convex_hull(&pts);
        let hull = &hull[..n];
        let area = aerotrack_geometry::polygon_area(hull);
        assert!(
            area.sqrt() >= 50.0,
            "case {k}: hull only {} px across",
            area.sqrt()
        );
        let (w, h) = (f.width as usize, f.height as usize);
        let (mut inter, mut union) = (0u64, 0u64);
        for j in 0..h {
            for i in 0..w {
                let p = DVec2::new(
                    i as f64 + 0.5 - w as f64 / 2.0,
                    j as f64 + 0.5 - h as f64 / 2.0,
                );
                let a = inside(hull, p);
                let b = f.ids[j * w + i] == ID_VEHICLE;
                inter += u64::from(a && b);
                union += u64::from(a || b);
            }
        }
        let iou = inter as f64 / union as f64;
        let c = DVec2::from(f.truth.centroid_px.unwrap());
        let err = (c - centroid(hull)).length();
        eprintln!(
            "case {k}: hull {:.0} px across, IoU {iou:.4}, centroid error {err:.3} px",
            area.sqrt()
        );
        assert!(iou >= 0.9, "case {k}: IoU {iou}");
        assert!(err <= 0.5, "case {k}: centroid off by {err} px");
        assert!((f.truth.hull_area_px - area).abs() < 1e-6 * area);
        assert!(!f.truth.hidden && f.truth.unoccluded_fraction == 1.0);
        checked += 1;
    }
    assert_eq!(checked, cases.len());
}

#[test]
fn a_vehicle_under_a_tree_is_reported_hidden_and_the_tree_named() {
    let settings = bare();
    let mut scene = crate::scene(5, &settings);
    let xy = DVec2::new(0.0, 0.0);
    let s = crate::aimed(DVec3::new(0.0, -120.0, 300.0), xy, 0.0, 200.0);
    // A crown of 4 m radius between the camera and the vehicle, on the line of sight.
    let uav = s.position;
    let target = VehicleBox::paper().centroid(xy.extend(0.0));
    let on_line = target + (uav - target).normalize() * 12.0;
    let tree = scene.tree(on_line.x, on_line.y, 4.0);
    let mut tree = tree;
    tree.centre = on_line;
    scene.place(tree);
    let mut r = crate::renderer(&settings);
    let f = r.render(&scene, &s);
    let t = &f.truth;
    assert!(t.covered_pixels > 500, "{t:?}");
    assert_eq!(t.vehicle_pixels, 0);
    assert!(t.hidden);
    assert_eq!(t.visible_fraction, 0.0);
    assert_eq!(t.occluders.len(), 1);
    assert_eq!(t.occluders[0].kind, ObjectKind::Tree);
    assert_eq!(t.occluders[0].pixels, t.covered_pixels);
    assert_eq!(f.kind_of(t.occluders[0].id), Some(ObjectKind::Tree));

    // Moved aside by 6 m, the tree hides only part of it.
    let mut scene2 = crate::scene(5, &settings);
    tree.centre += DVec3::new(3.2, 0.0, 0.0);
    scene2.place(tree);
    let g = r.render(&scene2, &s);
    assert!(
        g.truth.vehicle_pixels > 0 && g.truth.unoccluded_fraction < 1.0,
        "{:?}",
        g.truth
    );
    assert!(!g.truth.hidden);
}

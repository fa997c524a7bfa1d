//! States at the edges of the gimbal and beyond render without a panic and with a coherent
//! truth: the horizon at 1×, straight down at 400×, full roll, a camera 1 m above the
//! ground, the vehicle behind the camera, and a NaN pose.

use aerotrack_geometry::Terrain;
use aerotrack_render::{ID_SKY, RenderSettings};
use glam::{DVec2, DVec3};

#[test]
fn extreme_states_render_without_a_panic() {
    let settings = RenderSettings {
        width: 64,
        height: 48,
        terrain: Terrain::new(3.0, 500.0).unwrap(),
        ..RenderSettings::default()
    };
    let scene = crate::scene(9, &settings);
    let mut r = crate::renderer(&settings);
    let base = crate::aimed(DVec3::new(-250.0, 0.0, 300.0), DVec2::ZERO, 0.0, 50.0);
    let mut cases = Vec::new();
    let mut s = base;
    s.pose.tilt_deg = 0.0;
    s.pose.zoom = 1.0;
    cases.push(("horizon at 1x", s));
    let mut s = base;
    s.pose.tilt_deg = -90.0;
    s.pose.zoom = 400.0;
    cases.push(("nadir at 400x", s));
    let mut s = base;
    s.pose.roll_deg = 30.0;
    cases.push(("roll 30", s));
    cases.push((
        "1 m above the ground",
        crate::aimed(DVec3::new(-30.0, 0.0, 1.0), DVec2::ZERO, 0.0, 5.0),
    ));
    let mut s = base;
    s.pose.pan_deg += 180.0;
    cases.push(("vehicle behind", s));
    let mut s = base;
    s.pose.pan_deg = f64::NAN;
    s.previous_forward = Some(DVec3::new(f64::NAN, 0.0, 1.0));
    cases.push(("NaN pose", s));
    for (what, s) in cases {
        let f = r.render(&scene, &s);
        let t = &f.truth;
        assert_eq!(f.rgb.len(), 64 * 48 * 3, "{what}");
        assert!(t.vehicle_pixels <= t.covered_pixels, "{what}: {t:?}");
        assert!(
            (0.0..=1.0).contains(&t.visible_fraction) || t.visible_fraction.is_nan(),
            "{what}"
        );
        if what == "horizon at 1x" {
            assert!(f.ids.contains(&ID_SKY), "{what}: the sky should show");
        }
        if what == "vehicle behind" {
            assert_eq!(t.covered_pixels, 0, "{what}");
        }
    }
}

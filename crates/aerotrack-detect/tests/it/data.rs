//! The frames' labels against the truth, the design's strata, and the same bits twice.

use aerotrack_detect::data::{DataSettings, ProbeKind, generate};
use aerotrack_render::RenderSettings;
use aerotrack_sim::World;

/// 24 frames of two episodes at 128 × 96 in the rectilinear scenario.
pub fn small() -> (DataSettings, RenderSettings) {
    let world = World::paper();
    let render = aerotrack_detect::data::frame_settings(&world, 128, 1).unwrap();
    let settings = DataSettings {
        frames: 24,
        frames_per_episode: 12,
        ..DataSettings::default()
    };
    (settings, render)
}

#[test]
fn labels_come_from_the_truth_and_repeat() {
    let (settings, render) = small();
    let world = World::paper();
    let a = generate(&settings, &world, &render).unwrap();
    assert_eq!(a.len(), 24);
    assert_eq!((a[0].episode, a[23].episode), (0, 1), "two episodes of 12");
    let mut centred = 0;
    for f in &a {
        assert_eq!(f.rgb.len(), 128 * 96 * 3);
        match (f.kind, f.truth) {
            (ProbeKind::Away, t) => assert!(t.is_none(), "an away shot sees the vehicle: {f:?}"),
            (ProbeKind::Centred, Some(b)) => {
                let (cx, cy) = b.centre();
                assert!((cx - 64.0).abs() < 6.0 && (cy - 48.0).abs() < 6.0, "{b:?}");
                // aimed at the vehicle, the shot's magnification is its own projection
                let rel = (f.centred_area_px - f.hull_area_px).abs() / f.hull_area_px;
                assert!(
                    rel < 0.02,
                    "{} against {}",
                    f.centred_area_px,
                    f.hull_area_px
                );
                centred += 1;
            }
            (_, Some(b)) => {
                assert!(
                    b.x0 >= 0.0 && b.y0 >= 0.0 && b.x1 <= 128.0 && b.y1 <= 96.0,
                    "{b:?}"
                );
                assert!(b.area() >= 1.0);
            }
            (_, None) => assert!(f.visible_fraction < 0.5, "{f:?}"),
        }
        assert!((20.0..=400.0).contains(&f.zoom), "{}", f.zoom);
        assert!(
            f.centred_area_px.is_finite() && f.centred_area_px > 0.0,
            "every shot has a magnification: {}",
            f.centred_area_px
        );
    }
    assert!(centred >= 1, "no centred shot in 24");
    let b = generate(&settings, &world, &render).unwrap();
    assert!(a == b, "the same settings gave other frames");
    let other = DataSettings {
        seed: 1,
        ..settings
    };
    let c = generate(&other, &world, &render).unwrap();
    assert!(
        a[0].rgb != c[0].rgb,
        "another root seed gave the same first frame"
    );
}

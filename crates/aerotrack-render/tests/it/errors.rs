//! Bad settings give an error naming the field, never a panic.

use aerotrack_geometry::{Intrinsics, Terrain, VehicleBox};
use aerotrack_render::{RenderError, RenderSettings, Renderer, Scene};

fn field_of(settings: &RenderSettings) -> String {
    let a = Renderer::new(&Intrinsics::paper(), &VehicleBox::paper(), settings).err();
    let b = Scene::new(0, settings).err();
    match (a, b) {
        (
            Some(RenderError::OutOfRange { field, .. }),
            Some(RenderError::OutOfRange { field: f2, .. }),
        ) => {
            assert_eq!(field, f2);
            field.to_string()
        }
        other => panic!("expected an out-of-range error from both, got {other:?}"),
    }
}

#[test]
fn each_bad_setting_is_named() {
    let d = RenderSettings::default;
    let cases: Vec<(RenderSettings, &str)> = vec![
        (RenderSettings { width: 0, ..d() }, "width"),
        (
            RenderSettings {
                height: 1_000_000,
                ..d()
            },
            "height",
        ),
        (RenderSettings { width: 15, ..d() }, "width"),
        (RenderSettings { threads: 0, ..d() }, "threads"),
        (
            RenderSettings {
                tree_density_per_ha: -1.0,
                ..d()
            },
            "tree_density_per_ha",
        ),
        (
            RenderSettings {
                bush_density_per_ha: f64::NAN,
                ..d()
            },
            "bush_density_per_ha",
        ),
        (
            RenderSettings {
                rock_density_per_ha: 1e9,
                ..d()
            },
            "rock_density_per_ha",
        ),
        (
            RenderSettings {
                confuser_density_per_ha: 51.0,
                ..d()
            },
            "confuser_density_per_ha",
        ),
        (
            RenderSettings {
                terrain: Terrain::new(40.0, 200.0).unwrap(),
                ..d()
            },
            "terrain.amplitude_m",
        ),
        (
            RenderSettings {
                visibility_km: 0.0,
                ..d()
            },
            "visibility_km",
        ),
        (
            RenderSettings {
                exposure_s: -0.1,
                ..d()
            },
            "exposure_s",
        ),
        (
            RenderSettings {
                dt_s: f64::INFINITY,
                ..d()
            },
            "dt_s",
        ),
        (
            RenderSettings {
                optics_sigma_px: 100.0,
                ..d()
            },
            "optics_sigma_px",
        ),
        (
            RenderSettings {
                object_range_m: -5.0,
                ..d()
            },
            "object_range_m",
        ),
    ];
    for (settings, want) in cases {
        assert_eq!(field_of(&settings), want);
    }
}

#[test]
fn the_messages_say_what_to_change() {
    let s = RenderSettings {
        terrain: Terrain::new(40.0, 200.0).unwrap(),
        ..RenderSettings::default()
    };
    let e = Scene::new(0, &s).unwrap_err().to_string();
    assert!(
        e.contains("terrain.amplitude_m") && e.contains("slope"),
        "{e}"
    );
    let e = Scene::new(
        0,
        &RenderSettings {
            width: 0,
            ..RenderSettings::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert_eq!(e, "width must be in [16, 4096], got 0");
    // A settings file with an unknown field is refused by serde.
    let e = toml::from_str::<RenderSettings>("widht = 3")
        .unwrap_err()
        .to_string();
    assert!(e.contains("widht"), "{e}");
    // Mild terrain within the bound is accepted.
    let ok = RenderSettings {
        terrain: Terrain::new(5.0, 800.0).unwrap(),
        ..RenderSettings::default()
    };
    assert!(Scene::new(0, &ok).is_ok());
}

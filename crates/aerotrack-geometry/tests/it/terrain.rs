//! The terrain height function: flat by default, bounded, its gradient and slope bound
//! consistent with finite differences, and its validation naming the field.

use aerotrack_geometry::{GeometryError, Terrain, TerrainSpec};

#[test]
fn default_is_flat_zero_everywhere() {
    let t = Terrain::default();
    assert!(t.is_flat());
    assert_eq!(t.max_slope(), 0.0);
    for &(x, y) in &[(0.0, 0.0), (1234.5, -987.0), (-1e5, 3e4)] {
        assert_eq!(t.height(x, y).to_bits(), 0.0f64.to_bits());
    }
    assert_eq!(t.normal(5.0, 6.0), glam::DVec3::Z);
}

#[test]
fn undulation_is_bounded_and_its_gradient_matches_finite_differences() {
    let t = Terrain::new(6.0, 600.0).unwrap();
    let mut max_g: f64 = 0.0;
    for i in 0..200 {
        let x = -3000.0 + 31.7 * f64::from(i);
        let y = 1500.0 - 17.3 * f64::from(i);
        let (h, g) = t.height_and_gradient(x, y);
        assert!(h.abs() <= 6.0 + 1e-12);
        assert_eq!(h, t.height(x, y));
        let e = 1e-4;
        let gx = (t.height(x + e, y) - t.height(x - e, y)) / (2.0 * e);
        let gy = (t.height(x, y + e) - t.height(x, y - e)) / (2.0 * e);
        assert!(
            (gx - g.x).abs() < 1e-7 && (gy - g.y).abs() < 1e-7,
            "{x} {y}"
        );
        max_g = max_g.max(g.length());
    }
    assert!(max_g <= t.max_slope());
    assert!(max_g > 0.3 * t.max_slope());
}

#[test]
fn bad_parameters_name_the_field() {
    match Terrain::new(-1.0, 800.0) {
        Err(GeometryError::OutOfRange { field, .. }) => assert_eq!(field, "amplitude_m"),
        other => panic!("{other:?}"),
    }
    match Terrain::new(1.0, f64::NAN) {
        Err(GeometryError::OutOfRange { field, .. }) => assert_eq!(field, "wavelength_m"),
        other => panic!("{other:?}"),
    }
    let e = toml::from_str::<Terrain>("amplitude_m = 1e9").unwrap_err();
    assert!(e.to_string().contains("amplitude_m"), "{e}");
    let back: TerrainSpec = Terrain::new(3.0, 500.0).unwrap().into();
    assert_eq!(
        back,
        TerrainSpec {
            amplitude_m: 3.0,
            wavelength_m: 500.0
        }
    );
}

//! The same bits on every thread count (rows are split in fixed bands; each pixel depends
//! on its coordinates and the frame only) and in every SIMD build this CPU runs, from one
//! frame to the next, and for the same seed; another seed gives another scene.

use aerotrack_geometry::Terrain;
use aerotrack_render::{Frame, RenderError, RenderSettings, SimdBuild, forward_of};
use glam::{DVec2, DVec3};

fn frames(settings: &RenderSettings) -> Vec<Frame> {
    frames_in(settings, SimdBuild::active())
}

fn frames_in(settings: &RenderSettings, build: SimdBuild) -> Vec<Frame> {
    let scene = crate::scene(21, settings);
    let mut r = crate::renderer(settings);
    r.set_simd(build).unwrap();
    let mut out = Vec::new();
    for (k, zoom) in [50.0, 400.0, 3.0].into_iter().enumerate() {
        let mut s = crate::aimed(
            DVec3::new(-220.0, 140.0, 300.0),
            DVec2::new(5.0, 7.0),
            1.0,
            zoom,
        );
        let mut prev = s.pose;
        prev.pan_deg -= 0.05;
        prev.tilt_deg += 0.02;
        s.previous_forward = Some(forward_of(&prev));
        s.frame = k as u32;
        out.push(r.render(&scene, &s));
    }
    out
}

fn assert_same(a: &[Frame], b: &[Frame], what: &str) {
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.rgb, y.rgb, "{what}: frame {k} rgb");
        assert_eq!(x.ids, y.ids, "{what}: frame {k} ids");
        let bits = |f: &Frame| f.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(x), bits(y), "{what}: frame {k} depth");
        assert_eq!(x.truth, y.truth, "{what}: frame {k} truth");
    }
}

/// An odd size, so that the last band is short; terrain on, so the Newton path runs.
fn odd_settings() -> RenderSettings {
    RenderSettings {
        width: 203,
        height: 117,
        terrain: Terrain::new(4.0, 700.0).unwrap(),
        confuser_density_per_ha: 20.0,
        ..RenderSettings::default()
    }
}

#[test]
fn bits_do_not_depend_on_the_simd_build() {
    let builds = SimdBuild::available();
    assert_eq!(builds[0], SimdBuild::Baseline);
    assert!(builds.contains(&SimdBuild::active()));
    // flat ground too: its own path through the normal and the footprint
    for settings in [odd_settings(), RenderSettings::default()] {
        let want = frames_in(&settings, SimdBuild::Baseline);
        for &build in &builds[1..] {
            assert_same(&want, &frames_in(&settings, build), &format!("{build:?}"));
        }
    }
    // a build this CPU lacks is refused by name, and the renderer keeps its own
    let mut r = crate::renderer(&RenderSettings::default());
    let before = r.simd();
    match r.set_simd(SimdBuild::Avx2) {
        Ok(()) => assert_eq!(SimdBuild::detect(), SimdBuild::Avx2),
        Err(e) => {
            assert!(matches!(e, RenderError::Simd { .. }), "{e}");
            assert!(e.to_string().contains("AVX2"), "{e}");
            assert_eq!(r.simd(), before);
        }
    }
}

#[test]
fn bits_do_not_depend_on_the_thread_count() {
    let base = odd_settings();
    let one = frames(&base);
    assert!(
        one[0].objects.len() > 10,
        "the scene should have objects in view"
    );
    for threads in [2, 3, 5] {
        let many = frames(&RenderSettings {
            threads,
            ..base.clone()
        });
        assert_same(&one, &many, &format!("{threads} threads"));
    }
    // The renderer's reused buffers: a second run of the same frames gives the same bits.
    assert_same(&one, &frames(&base), "a second run");
}

#[test]
fn the_seed_decides_the_scene() {
    let settings = RenderSettings {
        width: 96,
        height: 64,
        ..RenderSettings::default()
    };
    let s = crate::aimed(DVec3::new(-220.0, 140.0, 300.0), DVec2::ZERO, 0.0, 50.0);
    let mut r = crate::renderer(&settings);
    let a = r.render(&crate::scene(1, &settings), &s);
    let b = r.render(&crate::scene(1, &settings), &s);
    let c = r.render(&crate::scene(2, &settings), &s);
    assert_eq!(a.rgb, b.rgb);
    assert_ne!(a.rgb, c.rgb);
    // The noise moves with the frame number only where noise is on.
    let mut s2 = s;
    s2.frame = 9;
    let d = r.render(&crate::scene(1, &settings), &s2);
    assert_ne!(a.rgb, d.rgb);
    assert_eq!(a.ids, d.ids);
    // Another noise seed: the same scene and camera, only the noise drawn anew.
    let other = RenderSettings {
        noise_seed: 3,
        ..settings.clone()
    };
    let e = crate::renderer(&other).render(&crate::scene(1, &other), &s);
    assert_ne!(a.rgb, e.rgb);
    assert_eq!((&a.ids, &a.truth), (&e.ids, &e.truth));
    let bits = |f: &Frame| f.depth.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&e));
    // the difference is noise-sized: a few levels of 255 on average
    let mean_abs = a
        .rgb
        .iter()
        .zip(&e.rgb)
        .map(|(x, y)| x.abs_diff(*y) as f64)
        .sum::<f64>()
        / a.rgb.len() as f64;
    assert!(mean_abs > 0.1 && mean_abs < 8.0, "{mean_abs}");
}

//! Writes sample frames under `target/render-look/` for a person to look at (no assertion
//! beyond their size): a 50× and a 400× frame of the same moment.

use aerotrack_render::{RenderSettings, write};
use glam::{DVec2, DVec3};

#[test]
fn sample_frames_for_the_eye() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("render-look");
    std::fs::create_dir_all(&dir).unwrap();
    let settings = RenderSettings::default();
    let scene = crate::scene(7, &settings);
    let mut r = crate::renderer(&settings);
    for zoom in [50.0, 400.0] {
        let s = crate::aimed(
            DVec3::new(-250.0, -180.0, 300.0),
            DVec2::new(40.0, 30.0),
            0.6,
            zoom,
        );
        let f = r.render(&scene, &s);
        assert_eq!(f.rgb.len(), 512 * 384 * 3);
        let png = write::png_rgb(f.width, f.height, &f.rgb).unwrap();
        write::write_file(&dir.join(format!("zoom{zoom}.png")), &png).unwrap();
        eprintln!("{zoom}: {:?}", f.truth);
    }
}

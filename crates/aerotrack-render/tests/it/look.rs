//! Writes sample frames under `target/tmp/render-look/` for a person to look at (the
//! README's pictures come from here): one moment of a ground-truth robustness episode seen
//! at 50× and at 400×, with its id buffer. Asserts only what the pictures must show: the
//! vehicle in both, 64× the pixels at 400× (the zoom ratio squared, within 10 %).

use aerotrack_render::{FrameState, RenderSettings, write};
use aerotrack_sim::{Env, GroundTruthController, Scenario, SimConfig, StepInfo};

#[test]
fn one_moment_at_50x_and_400x() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("render-look");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = Scenario::builtin("robustness")
        .and_then(|s| s.apply(&SimConfig::default()))
        .unwrap();
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    let infos: Vec<StepInfo> = env.episode(&mut gt, 0, 200).map(|f| f.info).collect();
    let settings = RenderSettings::for_config(cfg.get());
    let scene = crate::scene(0, &settings);
    let mut r = crate::renderer(&settings);
    let mut pixels = Vec::new();
    for zoom in [50.0, 400.0] {
        let mut s = FrameState::from_step(&infos[200], Some(&infos[199]));
        s.pose.zoom = zoom;
        let f = r.render(&scene, &s);
        let png = write::png_rgb(f.width, f.height, &f.rgb).unwrap();
        write::write_file(&dir.join(format!("moment-{zoom}x.png")), &png).unwrap();
        let ids = write::png_ids(f.width, f.height, &f.ids).unwrap();
        write::write_file(&dir.join(format!("moment-{zoom}x-ids.png")), &ids).unwrap();
        eprintln!(
            "{zoom}×: {} vehicle px, {} objects, truth {:?}",
            f.truth.vehicle_pixels,
            f.objects.len(),
            f.truth.bbox_px
        );
        pixels.push(f.truth.vehicle_pixels as f64);
    }
    assert!(pixels[0] > 20.0);
    assert!(
        (pixels[1] / pixels[0] / 64.0 - 1.0).abs() < 0.1,
        "{pixels:?}"
    );
}

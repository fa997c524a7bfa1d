//! The camera's physics measured on frames: the haze's contrast loss against
//! exp(−3.912 R / V), and the edge spread along the image motion against the teacher's blur.

use aerotrack_render::{ID_GROUND, ID_VEHICLE, RenderSettings, forward_of};
use glam::{DVec2, DVec3};

/// sRGB byte → linear (the inverse of the renderer's output table).
fn linear(v: u8) -> f64 {
    let s = f64::from(v) / 255.0;
    if s <= 0.04045 {
        s / 12.92
    } else {
        libm::pow((s + 0.055) / 1.055, 2.4)
    }
}

fn plain() -> RenderSettings {
    RenderSettings {
        tree_density_per_ha: 0.0,
        bush_density_per_ha: 0.0,
        rock_density_per_ha: 0.0,
        confuser_density_per_ha: 0.0,
        noise: true,
        texture: false,
        optics_sigma_px: 0.0,
        turbulence_urad: 0.0,
        ..RenderSettings::default()
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The vehicle-to-background contrast (green channel, linear) in a frame: the mean over
/// the vehicle's pixels minus the mean over the ground around it (the sensor noise on, as
/// a dither, so that the means resolve less than one step of the 8-bit output).
fn contrast(settings: &RenderSettings, range_scale: f64) -> (f64, f64) {
    let mut scene = crate::scene(11, settings);
    let uav = DVec3::new(-160.0, -100.0, 300.0) * range_scale;
    // The sun right behind the camera: the vehicle hides its own shadow.
    scene.set_sun(uav - DVec3::new(0.0, 0.0, 0.75));
    scene.set_vehicle_albedo([0.05, 0.05, 0.05]);
    let mut r = crate::renderer(settings);
    let s = crate::aimed(uav, DVec2::ZERO, 0.3, 200.0);
    let f = r.render(&scene, &s);
    let (mut veh, mut bg) = (Vec::new(), Vec::new());
    let w = f.width as usize;
    let [lo, hi] = f.truth.bbox_px.unwrap();
    let (cx, cy) = (w as f64 / 2.0, f.height as f64 / 2.0);
    for (k, &id) in f.ids.iter().enumerate() {
        let (x, y) = ((k % w) as f64 - cx, (k / w) as f64 - cy);
        let g = linear(f.rgb[3 * k + 1]);
        if id == ID_VEHICLE {
            veh.push(g);
        } else if id == ID_GROUND
            && x > lo[0] - 60.0
            && x < hi[0] + 60.0
            && y > lo[1] - 60.0
            && y < hi[1] + 60.0
        {
            bg.push(g);
        }
    }
    (mean(&bg) - mean(&veh), f.truth.range_m)
}

#[test]
fn haze_contrast_follows_koschmieder() {
    let clear = RenderSettings {
        visibility_km: 1e6,
        ..plain()
    };
    for (v_km, scale) in [(2.0, 1.0), (1.0, 1.0), (3.0, 2.0)] {
        let hazy = RenderSettings {
            visibility_km: v_km,
            ..plain()
        };
        let (c0, _) = contrast(&clear, scale);
        let (c1, range) = contrast(&hazy, scale);
        let want = libm::exp(-3.912 * range / (v_km * 1000.0));
        let got = c1 / c0;
        let err = (got / want - 1.0).abs();
        eprintln!(
            "V {v_km} km, R {range:.0} m: contrast ratio {got:.4} against {want:.4} ({:.2} %)",
            100.0 * err
        );
        assert!(err <= 0.05, "V {v_km} km: {got} against {want}");
    }
}

/// The 10–90 % width of the rising edge of a profile (linear values), by interpolation.
fn rise_10_90(p: &[f64]) -> f64 {
    let (lo, hi) = (p[0], p[p.len() - 1]);
    let at = |frac: f64| {
        let level = lo + frac * (hi - lo);
        for k in 1..p.len() {
            if (p[k - 1] - level) * (p[k] - level) <= 0.0 && p[k] != p[k - 1] {
                return (k - 1) as f64 + (level - p[k - 1]) / (p[k] - p[k - 1]);
            }
        }
        f64::NAN
    };
    (at(0.9) - at(0.1)).abs()
}

#[test]
fn edge_spread_along_the_image_motion_is_the_teachers_blur() {
    // A long exposure so the blur spans pixels: the camera pans while the picture is taken.
    for (exposure, pan_step) in [(0.05, 0.1), (0.08, 0.12), (0.1, 0.2)] {
        let settings = RenderSettings {
            exposure_s: exposure,
            noise: false,
            ..plain()
        };
        let mut scene = crate::scene(2, &settings);
        scene.set_sun(DVec3::new(0.0, 0.0, 1.0));
        scene.set_vehicle_albedo([0.85, 0.85, 0.85]);
        let mut r = crate::renderer(&settings);
        let uav = DVec3::new(0.0, -200.0, 300.0);
        let mut s = crate::aimed(uav, DVec2::ZERO, 0.0, 300.0);
        let mut prev = s.pose;
        prev.pan_deg -= pan_step;
        s.previous_forward = Some(forward_of(&prev));
        let f = r.render(&scene, &s);
        // The teacher's blur: the chord between the axes / dt × exposure × focal length.
        let fwd = forward_of(&s.pose);
        let rate = (fwd - forward_of(&prev)).length() / settings.dt_s;
        let focal = r.view(&s).focal_px();
        let teacher = rate * exposure * focal;
        // The pan moves the image along x: the profile across the vehicle's rear edge on a
        // row through the plain band of its near side (below the windows, above the wheels),
        // 10 px above the mask's bottom.
        let w = f.width as usize;
        let bottom = f.truth.bbox_px.unwrap()[1][1];
        let row = (bottom - 10.0 + f.height as f64 / 2.0) as usize;
        let left = (f.truth.bbox_px.unwrap()[0][0] + w as f64 / 2.0) as usize;
        let span = (teacher.ceil() as usize) + 6;
        let profile: Vec<f64> = (left - span..left + span)
            .map(|i| linear(f.rgb[3 * (row * w + i) + 1]))
            .collect();
        let spread = rise_10_90(&profile) / 0.8;
        let err = (spread / teacher - 1.0).abs();
        eprintln!(
            "exposure {exposure} s, pan {pan_step}°/step: edge spread {spread:.2} px against the teacher's {teacher:.2} px ({:.1} %)",
            100.0 * err
        );
        assert!(teacher >= 4.0, "blur too short to measure: {teacher}");
        assert!((f.truth.motion_blur_px / teacher - 1.0).abs() < 0.01);
        assert!(err <= 0.10, "spread {spread} against {teacher}");
    }
}

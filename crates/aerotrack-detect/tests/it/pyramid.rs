//! The pyramid: a level's pixel is its block's mean, a crop is the same bits as the whole
//! level, outside is mid grey, and each vehicle size has one owning level.

use aerotrack_detect::pyramid::{OWN_MAX, OWN_MIN, crop, level_size, owner, reports};

fn frame(w: usize, h: usize) -> Vec<u8> {
    (0..w * h * 3)
        .map(|i| ((i * 37 + i / 7) % 256) as u8)
        .collect()
}

#[test]
fn a_level_pixel_is_its_blocks_mean_and_a_crop_is_the_whole_levels_bits() {
    let (w, h) = (40, 24);
    let rgb = frame(w, h);
    for k in 0..3 {
        let (lw, lh) = level_size(w, h, k);
        let mut whole = Vec::new();
        crop(&rgb, (w, h), k, (0, 0), (lw, lh), &mut whole);
        // level pixel (x, y) of channel c is the mean of its 2^k × 2^k block, minus ½
        let b = 1 << k;
        let (x, y, c) = (lw - 1, lh / 2, 2);
        let sum: u32 = (0..b)
            .flat_map(|dy| (0..b).map(move |dx| (dx, dy)))
            .map(|(dx, dy)| u32::from(rgb[((y * b + dy) * w + x * b + dx) * 3 + c]))
            .sum();
        let want = sum as f32 / (255.0 * (b * b) as f32) - 0.5;
        let got = whole[(c * lh + y) * lw + x];
        assert!((got - want).abs() < 1e-6, "level {k}: {got} against {want}");
        // a crop reaching outside the level: the inside as the whole level, outside 0
        let mut part = Vec::new();
        crop(&rgb, (w, h), k, (-2, 1), (6, 5), &mut part);
        for c in 0..3 {
            for yy in 0..5 {
                for xx in 0..6 {
                    let (lx, ly) = (xx as i64 - 2, yy as i64 + 1);
                    let v = part[(c * 5 + yy) * 6 + xx];
                    if lx < 0 || ly >= lh as i64 || lx >= lw as i64 {
                        assert_eq!(v, 0.0);
                    } else {
                        let o = whole[(c * lh + ly as usize) * lw + lx as usize];
                        assert_eq!(v.to_bits(), o.to_bits(), "level {k} ({lx}, {ly})");
                    }
                }
            }
        }
    }
}

#[test]
fn every_size_has_one_owner_which_reports_it() {
    let levels = 4;
    assert_eq!(owner(10.0, levels), 0);
    assert_eq!(owner(OWN_MAX - 0.5, levels), 0);
    assert_eq!(owner(OWN_MAX, levels), 1);
    assert_eq!(owner(OWN_MAX * 2.0, levels), 2);
    assert_eq!(
        owner(10_000.0, levels),
        3,
        "the last level owns every larger vehicle"
    );
    for side in [3.0, 20.0, 31.0, 32.0, 50.0, 64.0, 100.0, 200.0, 900.0] {
        let k = owner(side, levels);
        let level_side = side / (1u64 << k) as f64;
        assert!(
            reports(k, levels, level_side),
            "{side} px: level {k} drops its own vehicle"
        );
        if k > 0 {
            assert!(level_side >= OWN_MIN, "{side} px at level {k}");
        }
    }
    assert!(
        !reports(0, levels, OWN_MAX * 1.3),
        "level 0 does not report a large box"
    );
    assert!(
        !reports(1, levels, OWN_MIN * 0.5),
        "level 1 does not report a small box"
    );
}

//! The local-contrast floor finds a dark vehicle-sized patch on noisy sand, and nothing on a
//! flat image.

use aerotrack_detect::boxes::BBox;
use aerotrack_detect::classical::ContrastDetector;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

#[test]
fn a_dark_patch_on_sand_is_the_best_box() {
    let (w, h) = (128usize, 96usize);
    let mut rng = Pcg64::seed_from_u64(3);
    let mut rgb: Vec<u8> = (0..w * h * 3)
        .map(|_| rng.random_range(170u8..190))
        .collect();
    let truth = BBox {
        x0: 60.0,
        y0: 40.0,
        x1: 72.0,
        y1: 48.0,
    };
    for y in 40..48 {
        for x in 60..72 {
            rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&[60, 60, 70]);
        }
    }
    let d = ContrastDetector::default().detect(&rgb, (w, h));
    assert!(!d.is_empty());
    assert!(d[0].bbox.iou(&truth) >= 0.4, "{:?} against {truth:?}", d[0]);
    assert!(d.windows(2).all(|p| p[0].score >= p[1].score), "best first");
    assert_eq!(
        d,
        ContrastDetector::default().detect(&rgb, (w, h)),
        "the same bits twice"
    );
    let flat = vec![180u8; w * h * 3];
    let none = ContrastDetector::default().detect(&flat, (w, h));
    assert!(none.is_empty(), "{:?}", &none[..none.len().min(3)]);
}

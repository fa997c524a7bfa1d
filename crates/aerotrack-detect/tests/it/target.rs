//! The heatmap targets from a box.

use aerotrack_detect::boxes::BBox;
use aerotrack_detect::net::STRIDE;
use aerotrack_detect::target::targets;

#[test]
fn the_centre_cell_is_one_and_the_bump_falls_off() {
    let s = STRIDE as f64;
    let (rows, cols) = (12, 16);
    // a 24 × 16 px box centred in cell (5, 7): r = ⌊16 / 8⌋ = 2 cells
    let b = BBox::centred(7.5 * s, 5.5 * s, 24.0, 16.0);
    let t = targets(Some(&b), rows, cols);
    let k = 5 * cols + 7;
    assert_eq!(t.heat[k], 1.0);
    assert!(t.heat[k + 1] > 0.0 && t.heat[k + 1] < 1.0);
    assert!(t.heat[k + 1] > t.heat[k + 2] && t.heat[k + 2] > 0.0);
    assert_eq!(t.heat[k + 3], 0.0, "outside r = 2 cells");
    assert_eq!(t.heat[k + 1], t.heat[k - 1], "symmetric");
    assert_eq!(t.heat.iter().filter(|v| **v == 1.0).count(), 1);
    let n = rows * cols;
    assert!((f64::from(t.size[k]) - libm::log(24.0)).abs() < 1e-6);
    assert!((f64::from(t.size[n + k]) - libm::log(16.0)).abs() < 1e-6);
    assert_eq!(t.size_mask.iter().sum::<f32>(), 4.0);
    // the centre sits at the cell's centre: no offset
    assert_eq!((t.size[2 * n + k], t.size[3 * n + k]), (0.0, 0.0));
    let moved = targets(
        Some(&BBox::centred(7.75 * s, 5.25 * s, 24.0, 16.0)),
        rows,
        cols,
    );
    assert_eq!(
        (moved.size[2 * n + k], moved.size[3 * n + k]),
        (0.25, -0.25)
    );
}

#[test]
fn a_small_box_is_one_cell_and_no_box_is_all_zero() {
    let t = targets(Some(&BBox::centred(10.0, 10.0, 5.0, 5.0)), 8, 8);
    assert_eq!(t.heat.iter().filter(|v| **v > 0.0).count(), 1);
    let none = targets(None, 8, 8);
    assert!(
        none.heat
            .iter()
            .chain(&none.size)
            .chain(&none.size_mask)
            .all(|v| *v == 0.0)
    );
    // a box centred outside the map is clamped onto its edge
    let edge = targets(Some(&BBox::centred(-3.0, 1000.0, 4.0, 4.0)), 8, 8);
    assert_eq!(edge.heat[7 * 8], 1.0);
}

//! IoU, peak decoding and non-maximum suppression.

use aerotrack_detect::boxes::{BBox, Detection, PART_INSIDE, nms, peaks, suppress_parts};
use aerotrack_detect::math::sigmoid;
use aerotrack_detect::net::STRIDE;

#[test]
fn iou_of_shifted_and_nested_boxes() {
    let a = BBox::centred(10.0, 10.0, 4.0, 4.0);
    // shifted by half its width: overlap 2 × 4 = 8 of a union 16 + 16 − 8 = 24
    let b = BBox::centred(12.0, 10.0, 4.0, 4.0);
    assert!((a.iou(&b) - 8.0 / 24.0).abs() < 1e-12);
    // nested: the inner box's area over the outer's
    let c = BBox::centred(10.0, 10.0, 2.0, 2.0);
    assert!((a.iou(&c) - 4.0 / 16.0).abs() < 1e-12);
    assert_eq!(a.iou(&BBox::centred(30.0, 10.0, 4.0, 4.0)), 0.0);
    assert_eq!(a.iou(&a), 1.0);
    let empty = BBox::centred(0.0, 0.0, 0.0, 0.0);
    assert_eq!(empty.iou(&empty), 0.0);
    // a level's pixels are the frame's over 2^k, less the crop's corner
    let l = BBox {
        x0: 8.0,
        y0: 4.0,
        x1: 24.0,
        y1: 12.0,
    }
    .to_level(4.0, (1.0, -2.0));
    assert_eq!((l.x0, l.y0, l.x1, l.y1), (1.0, 3.0, 5.0, 5.0));
    assert_eq!(l.longer_side(), 4.0);
}

#[test]
fn peaks_are_local_maxima_with_their_sizes() {
    let (rows, cols) = (4, 5);
    let mut heat = vec![-5.0f32; rows * cols];
    heat[6] = 2.0; // (1, 1): a peak
    heat[7] = 1.0; // its neighbour: not a peak
    heat[14] = 0.5; // (2, 4): a peak, lower
    heat[19] = 0.5; // (3, 4): equal to (2, 4), after it in memory order: not a peak
    let mut size = vec![0.0f32; 4 * rows * cols];
    size[6] = libm::logf(8.0);
    size[rows * cols + 6] = libm::logf(4.0);
    // the second peak's centre moved a quarter cell across and down by the offset planes
    size[2 * rows * cols + 14] = 0.25;
    size[3 * rows * cols + 14] = 0.25;
    let d = peaks(&heat, &size, (rows, cols), 0.1, 1.0);
    assert_eq!(d.len(), 2, "{d:?}");
    assert!(d[0].score > d[1].score);
    assert!((d[0].score - sigmoid(2.0)).abs() < 1e-12);
    let s = STRIDE as f64;
    let want = BBox::centred(1.5 * s, 1.5 * s, 8.0, 4.0);
    assert!(
        (d[0].bbox.x0 - want.x0).abs() < 1e-5 && (d[0].bbox.y1 - want.y1).abs() < 1e-5,
        "{:?}",
        d[0]
    );
    assert_eq!(d[1].bbox.centre(), (4.75 * s, 2.75 * s));
    // the pyramid's scale multiplies positions and sizes
    let d2 = peaks(&heat, &size, (rows, cols), 0.1, 2.0);
    assert_eq!(d2[0].bbox.centre(), (3.0 * s, 3.0 * s));
    // the score floor drops the low peak
    assert_eq!(peaks(&heat, &size, (rows, cols), 0.7, 1.0).len(), 1);
}

#[test]
fn nms_keeps_the_best_of_overlapping_boxes() {
    let det = |score, cx| Detection {
        score,
        bbox: BBox::centred(cx, 0.0, 10.0, 10.0),
    };
    // 0.9 at 0 and 0.8 at 2 overlap by IoU 8/12 = 0.67; 0.7 at 20 stands apart
    let kept = nms(vec![det(0.8, 2.0), det(0.7, 20.0), det(0.9, 0.0)], 0.5);
    let scores: Vec<f64> = kept.iter().map(|d| d.score).collect();
    assert_eq!(scores, vec![0.9, 0.7]);
    // with a looser threshold both overlapping boxes stay
    assert_eq!(nms(vec![det(0.8, 2.0), det(0.9, 0.0)], 0.7).len(), 2);
}

#[test]
fn a_box_inside_a_better_larger_box_is_a_part_of_it() {
    let det = |score, cx, w, h| Detection {
        score,
        bbox: BBox::centred(cx, 0.0, w, h),
    };
    // the vehicle's box, a windscreen wholly inside it (IoU 0.1: NMS keeps it), a box half
    // inside it, and a box elsewhere
    let boxes = vec![
        det(0.9, 0.0, 40.0, 20.0),
        det(0.6, 5.0, 10.0, 8.0),
        det(0.55, 20.0, 10.0, 8.0),
        det(0.5, 100.0, 10.0, 8.0),
    ];
    assert_eq!(nms(boxes.clone(), 0.5).len(), 4);
    let kept: Vec<f64> = suppress_parts(boxes, PART_INSIDE)
        .iter()
        .map(|d| d.score)
        .collect();
    assert_eq!(kept, vec![0.9, 0.55, 0.5]);
    // a better box inside a worse, larger one stays, and so does the larger one: only a
    // box that scores lower than its container is its part
    let kept = suppress_parts(
        vec![det(0.9, 0.0, 10.0, 8.0), det(0.6, 0.0, 40.0, 20.0)],
        0.8,
    );
    assert_eq!(kept.len(), 2);
    // the share decides: 4 of 8 px² inside is a part at 0.5, not at 0.8
    let half = vec![det(0.9, 0.0, 4.0, 4.0), det(0.5, 2.0, 4.0, 2.0)];
    assert_eq!(suppress_parts(half.clone(), 0.8).len(), 2);
    assert_eq!(suppress_parts(half, 0.5).len(), 1);
    // a box without area shares nothing with a box elsewhere: it is no part of it
    let empty = vec![det(0.9, 0.0, 40.0, 20.0), det(0.5, 100.0, 0.0, 0.0)];
    assert_eq!(suppress_parts(empty, 0.8).len(), 2);
}

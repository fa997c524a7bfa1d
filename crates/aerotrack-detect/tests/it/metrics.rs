//! AP50 and false positives per frame on cases worked out by hand.

use aerotrack_detect::boxes::{BBox, Detection};
use aerotrack_detect::metrics::{FrameResult, average_precision, false_positives_per_frame};

fn at(cx: f64) -> BBox {
    BBox::centred(cx, 50.0, 10.0, 10.0)
}

fn det(score: f64, cx: f64) -> Detection {
    Detection {
        score,
        bbox: at(cx),
    }
}

#[test]
fn a_perfect_detector_has_ap_one_and_none_has_ap_zero() {
    let frames: Vec<FrameResult> = (0..4)
        .map(|i| FrameResult {
            detections: vec![det(0.9, f64::from(i) * 20.0)],
            truth: Some(at(f64::from(i) * 20.0)),
        })
        .collect();
    assert_eq!(average_precision(&frames, 0.5), 1.0);
    let missed: Vec<FrameResult> = frames
        .iter()
        .map(|f| FrameResult {
            detections: vec![det(0.9, 500.0)],
            truth: f.truth,
        })
        .collect();
    assert_eq!(average_precision(&missed, 0.5), 0.0);
    assert_eq!(false_positives_per_frame(&missed, 0.5, 0.5), 1.0);
    assert_eq!(false_positives_per_frame(&missed, 0.5, 0.95), 0.0);
}

#[test]
fn ap_of_a_worked_ranking() {
    // three vehicles; ranked detections: hit (0.9), miss (0.8), hit (0.7), one vehicle never
    // found. Precision/recall: 1/1 at 1/3, 1/2 at 1/3, 2/3 at 2/3; made monotone the second
    // point is 2/3, so AP = 1/3 · 1 + 0 · 2/3 + 1/3 · 2/3 = 5/9.
    let frames = vec![
        FrameResult {
            detections: vec![det(0.9, 0.0)],
            truth: Some(at(0.0)),
        },
        FrameResult {
            detections: vec![det(0.8, 200.0)],
            truth: Some(at(0.0)),
        },
        FrameResult {
            detections: vec![det(0.7, 0.0)],
            truth: Some(at(0.0)),
        },
        FrameResult {
            detections: vec![],
            truth: None,
        },
    ];
    assert!((average_precision(&frames, 0.5) - 5.0 / 9.0).abs() < 1e-12);
    // a second hit on an already matched vehicle is a false positive
    let twice = vec![FrameResult {
        detections: vec![det(0.9, 0.0), det(0.8, 1.0)],
        truth: Some(at(0.0)),
    }];
    assert_eq!(false_positives_per_frame(&twice, 0.5, 0.0), 1.0);
    assert_eq!(average_precision(&twice, 0.5), 1.0);
}

#[test]
fn the_operating_point_is_the_lowest_threshold_within_the_false_positive_budget() {
    // four frames: hits at 0.9 and 0.6, false positives at 0.8 and 0.5
    let frames = vec![
        FrameResult {
            detections: vec![det(0.9, 0.0)],
            truth: Some(at(0.0)),
        },
        FrameResult {
            detections: vec![det(0.8, 300.0)],
            truth: None,
        },
        FrameResult {
            detections: vec![det(0.6, 0.0)],
            truth: Some(at(0.0)),
        },
        FrameResult {
            detections: vec![det(0.5, 300.0)],
            truth: None,
        },
    ];
    // at most 0.25 FP a frame: one false positive of four frames, so the threshold 0.6
    // (hits 0.9 and 0.6, the 0.8 false positive) and recall 1
    let p = aerotrack_detect::metrics::operating_point(&frames, 0.5, 0.25).unwrap();
    assert_eq!((p.threshold, p.recall, p.fp_per_frame), (0.6, 1.0, 0.25));
    // none allowed: only the first hit, at 0.9
    let p = aerotrack_detect::metrics::operating_point(&frames, 0.5, 0.0).unwrap();
    assert_eq!((p.threshold, p.recall, p.fp_per_frame), (0.9, 0.5, 0.0));
}

/// A held-out frame of 512 pixels' width with the vehicle's size `side` at the shot's
/// magnification (at 1024 × 768: √ of the hull area aimed at it) and zoom `zoom`, in view
/// (with its box) or not; out of view, its unclipped projection is stretched 40-fold, as far
/// off the axis, and must not decide its band.
fn frame(side: f64, zoom: f64, in_view: bool) -> aerotrack_detect::data::FrameSample {
    let half = side / 2.0;
    aerotrack_detect::data::FrameSample {
        rgb: Vec::new(),
        width: 512,
        height: 384,
        truth: in_view.then(|| BBox::centred(100.0, 100.0, half, half)),
        visible_fraction: if in_view { 1.0 } else { 0.0 },
        hull_area_px: if in_view {
            half * half
        } else {
            1600.0 * half * half
        },
        centred_area_px: half * half,
        zoom,
        kind: aerotrack_detect::data::ProbeKind::Centred,
        episode: 0,
        step: 0,
        confusers: Vec::new(),
    }
}

#[test]
fn every_frame_is_judged_in_its_own_size_band_and_its_own_zoom_band() {
    use aerotrack_detect::metrics::judge_band;
    // a long-focus frame with the vehicle found, and a wide-angle frame without the vehicle
    // in view holding a false box: the false box is charged to the small vehicles' band,
    // where that frame's magnification puts it, not to the large ones' (where its stretched
    // projection, 320 px, would put it)
    let frames = [frame(128.0, 300.0, true), frame(8.0, 2.0, false)];
    let dets = vec![
        vec![Detection {
            score: 0.9,
            bbox: BBox::centred(100.0, 100.0, 64.0, 64.0),
        }],
        vec![det(0.9, 300.0)],
    ];
    let large = judge_band(&dets, &frames, (64.0, f64::MAX), false);
    assert_eq!(
        (large.frames, large.ap50, large.fp_per_frame),
        (1, 1.0, 0.0)
    );
    let small = judge_band(&dets, &frames, (0.0, 32.0), false);
    assert_eq!((small.frames, small.fp_per_frame), (1, 1.0));
    let long = judge_band(&dets, &frames, (200.0, f64::MAX), true);
    assert_eq!((long.frames, long.fp_per_frame), (1, 0.0));
    let wide = judge_band(&dets, &frames, (0.0, 5.0), true);
    assert_eq!((wide.frames, wide.fp_per_frame), (1, 1.0));
}

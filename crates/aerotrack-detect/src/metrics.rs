//! Detection metrics over held-out frames, as the detection literature reports them:
//! average precision at an IoU of 0.5 (AP50; the area under the precision–recall curve with
//! precision made monotone, every recall point counted, as PASCAL VOC since 2010 and COCO
//! compute it) and false positives per frame at an operating threshold.
//!
//! Matching is per frame and greedy, best detection first: a detection is a true positive
//! when it overlaps a not yet matched ground-truth box by IoU ≥ the threshold, else a false
//! positive. A frame holds at most one vehicle, so at most one detection per frame is a
//! true positive.

use crate::boxes::{BBox, Detection, sort_best_first};

/// One frame's detections (any order) and its ground truth (`None`: no vehicle to find).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameResult {
    /// What the detector reported.
    pub detections: Vec<Detection>,
    /// The vehicle's box, if it is to be found in this frame.
    pub truth: Option<BBox>,
}

/// Every detection of `frames` scored and marked true or false positive, best first, and
/// the number of ground-truth boxes.
fn matched(frames: &[FrameResult], iou: f64) -> (Vec<(f64, bool)>, usize) {
    let mut all = Vec::new();
    let mut positives = 0;
    for f in frames {
        let mut d = f.detections.clone();
        sort_best_first(&mut d);
        let mut open = f.truth;
        positives += usize::from(f.truth.is_some());
        for x in d {
            let hit = open.is_some_and(|t| x.bbox.iou(&t) >= iou);
            if hit {
                open = None;
            }
            all.push((x.score, hit));
        }
    }
    // best first over every frame; equal scores keep frame order
    all.sort_by(|a, b| b.0.total_cmp(&a.0));
    (all, positives)
}

/// Average precision at IoU ≥ `iou` over `frames` (0 when no frame holds a vehicle).
pub fn average_precision(frames: &[FrameResult], iou: f64) -> f64 {
    let (all, positives) = matched(frames, iou);
    if positives == 0 {
        return 0.0;
    }
    // the precision–recall points, one per detection
    let mut points = Vec::with_capacity(all.len());
    let (mut tp, mut fp) = (0usize, 0usize);
    for (_, hit) in &all {
        if *hit {
            tp += 1;
        } else {
            fp += 1;
        }
        points.push((tp as f64 / positives as f64, tp as f64 / (tp + fp) as f64));
    }
    // precision made monotone from the right, then the area over recall's steps
    let mut best = 0.0f64;
    for p in points.iter_mut().rev() {
        best = best.max(p.1);
        p.1 = best;
    }
    let mut area = 0.0;
    let mut recall = 0.0;
    for (r, p) in points {
        area += (r - recall) * p;
        recall = r;
    }
    area
}

/// False positives per frame among the detections scoring at least `threshold`.
pub fn false_positives_per_frame(frames: &[FrameResult], iou: f64, threshold: f64) -> f64 {
    if frames.is_empty() {
        return 0.0;
    }
    let above: Vec<FrameResult> = frames
        .iter()
        .map(|f| FrameResult {
            detections: f
                .detections
                .iter()
                .filter(|d| d.score >= threshold)
                .copied()
                .collect(),
            truth: f.truth,
        })
        .collect();
    let (all, _) = matched(&above, iou);
    all.iter().filter(|(_, hit)| !hit).count() as f64 / frames.len() as f64
}

/// The operating point with at most `max_fp` false positives per frame and the most recall:
/// the lowest score threshold that keeps false positives per frame ≤ `max_fp`, with the
/// recall and false positives per frame there (`None` when no frame holds a vehicle).
/// Thresholds are the detections' own scores; a threshold above every score reports no
/// box at all (recall 0, no false positive).
pub fn operating_point(frames: &[FrameResult], iou: f64, max_fp: f64) -> Option<OperatingPoint> {
    let (all, positives) = matched(frames, iou);
    if positives == 0 || frames.is_empty() {
        return None;
    }
    let n = frames.len() as f64;
    let mut best = OperatingPoint {
        threshold: f64::MAX,
        recall: 0.0,
        fp_per_frame: 0.0,
    };
    let (mut tp, mut fp) = (0usize, 0usize);
    for (i, (score, hit)) in all.iter().enumerate() {
        if *hit {
            tp += 1;
        } else {
            fp += 1;
        }
        // a threshold keeps every detection of this score, so judge at the last of a tie
        let last_of_tie = all.get(i + 1).is_none_or(|next| next.0 < *score);
        if last_of_tie && fp as f64 / n <= max_fp {
            best = OperatingPoint {
                threshold: *score,
                recall: tp as f64 / positives as f64,
                fp_per_frame: fp as f64 / n,
            };
        }
    }
    Some(best)
}

/// A score threshold and what the detector does at it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatingPoint {
    /// Detections scoring at least this are reported.
    pub threshold: f64,
    /// The share of the vehicles found.
    pub recall: f64,
    /// False positives per frame.
    pub fp_per_frame: f64,
}

/// A frame's top box as the calibration sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TopBox {
    /// Its raw score.
    pub score: f64,
    /// The camera's zoom in the frame.
    pub zoom: f64,
    /// Whether it is the vehicle (IoU ≥ 0.5 with the truth box, AP50's rule).
    pub vehicle: bool,
    /// Whether it is one of the vehicle-sized confusers (IoU ≥ 0.5 with one's box).
    pub confuser: bool,
}

/// The top box of each frame that has one: `dets[i]` are the boxes of `frames[i]`, best
/// first, as [`crate::train::Detector::detect`] returns them.
pub fn top_boxes(dets: &[Vec<Detection>], frames: &[crate::data::FrameSample]) -> Vec<TopBox> {
    frames
        .iter()
        .zip(dets)
        .filter_map(|(f, d)| {
            let top = *d.first()?;
            Some(TopBox {
                score: top.score,
                zoom: f.zoom,
                vehicle: f.truth.is_some_and(|t| t.iou(&top.bbox) >= 0.5),
                confuser: f.confusers.iter().any(|c| c.iou(&top.bbox) >= 0.5),
            })
        })
        .collect()
}

/// The size bands AP50 is reported in: √ of the vehicle's hull area scaled to 1024 × 768
/// pixels, under 32, 32–64, 64–128, 128–256, 256 and more, 64 and more (the bar's band),
/// and all sizes.
pub const SIZE_BANDS: [(f64, f64); 7] = [
    (0.0, 32.0),
    (32.0, 64.0),
    (64.0, 128.0),
    (128.0, 256.0),
    (256.0, f64::MAX),
    (64.0, f64::MAX),
    (0.0, f64::MAX),
];

/// How a detector did on the held-out frames of one band.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandJudged {
    /// Frames counted (those with a vehicle in the band and every frame without one).
    pub frames: usize,
    /// AP50.
    pub ap50: f64,
    /// False positives a frame at a score of 0.5.
    pub fp_per_frame: f64,
    /// The operating point with at most 0.05 false positives a frame.
    pub operating: Option<OperatingPoint>,
}

/// A frame's vehicle size as the bands read it: √ of the hull area the vehicle has with the
/// camera aimed at it at the frame's zoom ([`FrameSample::centred_area_px`]), scaled to
/// 1024 × 768 — the shot's magnification, which a frame without the vehicle in view has too.
///
/// [`FrameSample::centred_area_px`]: crate::data::FrameSample::centred_area_px
pub fn size_at_1024(f: &crate::data::FrameSample) -> f64 {
    f.centred_area_px.sqrt() * 1024.0 / f64::from(f.width)
}

/// AP50 and false positives a frame over the held-out `frames` in `band`: of
/// [`size_at_1024`], the vehicle's size at the shot's magnification, which a frame without
/// the vehicle in view has too (it counts at the magnification it was taken at), or of the zoom
/// with `by_zoom`. Frames whose vehicle is less than half visible count neither way (the
/// literature's "difficult" objects). `dets[i]` are a detector's boxes of `frames[i]`.
pub fn judge_band(
    dets: &[Vec<Detection>],
    frames: &[crate::data::FrameSample],
    band: (f64, f64),
    by_zoom: bool,
) -> BandJudged {
    let mut results = Vec::new();
    for (f, d) in frames.iter().zip(dets) {
        let partly = f.truth.is_some() && f.visible_fraction < 0.5;
        let x = if by_zoom { f.zoom } else { size_at_1024(f) };
        if partly || !(x >= band.0 && x < band.1) {
            continue;
        }
        results.push(FrameResult {
            detections: d.clone(),
            truth: f.truth,
        });
    }
    BandJudged {
        frames: results.len(),
        ap50: average_precision(&results, 0.5),
        fp_per_frame: false_positives_per_frame(&results, 0.5, 0.5),
        operating: operating_point(&results, 0.5, 0.05),
    }
}

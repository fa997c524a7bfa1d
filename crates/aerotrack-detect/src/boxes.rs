//! Boxes and what is done with them: intersection over union, the heatmap's peaks decoded
//! into scored boxes, and greedy non-maximum suppression. Pixel coordinates from the image's
//! top-left corner, x right and y down; a box is its edges.

use crate::math::sigmoid;
use crate::net::STRIDE;

/// An axis-aligned box, pixel edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BBox {
    /// Left edge.
    pub x0: f64,
    /// Top edge.
    pub y0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y1: f64,
}

impl BBox {
    /// The box of centre (cx, cy) and size w × h.
    pub fn centred(cx: f64, cy: f64, w: f64, h: f64) -> Self {
        BBox {
            x0: cx - w / 2.0,
            y0: cy - h / 2.0,
            x1: cx + w / 2.0,
            y1: cy + h / 2.0,
        }
    }

    /// Its area (0 for an empty or inverted box).
    pub fn area(&self) -> f64 {
        (self.x1 - self.x0).max(0.0) * (self.y1 - self.y0).max(0.0)
    }

    /// Its centre.
    pub fn centre(&self) -> (f64, f64) {
        ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)
    }

    /// Its longer side (what the pyramid's levels are banded by).
    pub fn longer_side(&self) -> f64 {
        (self.x1 - self.x0).max(self.y1 - self.y0)
    }

    /// The box with every coordinate divided by `d` (a pyramid level's pixels), then moved
    /// by −(dx, dy) (a crop's corner).
    pub fn to_level(&self, d: f64, (dx, dy): (f64, f64)) -> BBox {
        BBox {
            x0: self.x0 / d - dx,
            y0: self.y0 / d - dy,
            x1: self.x1 / d - dx,
            y1: self.y1 / d - dy,
        }
    }

    /// Intersection over union with `other` (0 when both are empty).
    pub fn iou(&self, other: &BBox) -> f64 {
        let inter = intersection(self, other);
        let union = self.area() + other.area() - inter;
        if union > 0.0 { inter / union } else { 0.0 }
    }
}

/// A scored box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// The heat at its cell, σ of the logit, in [0, 1].
    pub score: f64,
    /// Where.
    pub bbox: BBox,
}

/// The peaks of one image's heatmap as boxes: every cell whose logit is at least each of
/// its eight neighbours' (and strictly above those before it in memory order, so a plateau
/// gives one peak) and whose score is at least `min_score`, with the size head's box
/// at the cell's centre moved by the box head's offset, best first (ties in cell order).
/// `heat` holds `rows × cols` logits, `size` the box head's four planes of the same cells
/// (ln w, ln h, offset across, offset down); `scale` maps the network's input
/// pixels to the reported ones (the pyramid level's factor).
pub fn peaks(
    heat: &[f32],
    size: &[f32],
    (rows, cols): (usize, usize),
    min_score: f64,
    scale: f64,
) -> Vec<Detection> {
    let at = |r: usize, c: usize| heat[r * cols + c];
    let mut out = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let v = at(r, c);
            let mut peak = true;
            for (dr, dc) in [
                (-1i64, -1i64),
                (-1, 0),
                (-1, 1),
                (0, -1),
                (0, 1),
                (1, -1),
                (1, 0),
                (1, 1),
            ] {
                let (rr, cc) = (r as i64 + dr, c as i64 + dc);
                if rr < 0 || cc < 0 || rr >= rows as i64 || cc >= cols as i64 {
                    continue;
                }
                let n = at(rr as usize, cc as usize);
                let before = (dr, dc) < (0, 0);
                if n > v || (before && n == v) {
                    peak = false;
                    break;
                }
            }
            let score = sigmoid(f64::from(v));
            if !peak || score < min_score {
                continue;
            }
            let i = r * cols + c;
            let plane = |p: usize| f64::from(size[p * rows * cols + i]);
            let (w, h) = (libm::exp(plane(0)), libm::exp(plane(1)));
            let s = STRIDE as f64;
            out.push(Detection {
                score,
                bbox: BBox::centred(
                    (c as f64 + 0.5 + plane(2)) * s * scale,
                    (r as f64 + 0.5 + plane(3)) * s * scale,
                    w * scale,
                    h * scale,
                ),
            });
        }
    }
    sort_best_first(&mut out);
    out
}

/// Sorts by score, best first; equal scores keep their order.
pub fn sort_best_first(d: &mut [Detection]) {
    d.sort_by(|a, b| b.score.total_cmp(&a.score));
}

/// The share of a box's area that must lie inside a better-scored, larger box for
/// [`suppress_parts`] to drop it.
pub const PART_INSIDE: f64 = 0.8;

/// The area `a` and `b` share.
pub fn intersection(a: &BBox, b: &BBox) -> f64 {
    let w = (a.x1.min(b.x1) - a.x0.max(b.x0)).max(0.0);
    let h = (a.y1.min(b.y1) - a.y0.max(b.y0)).max(0.0);
    w * h
}

/// Drops the boxes that are parts of a better one: best first (`d` sorted so, as [`nms`]
/// leaves it), a box is kept unless at least `inside` of its area (and some of it) lies
/// within a kept box of larger area. A detector run over a pyramid finds the windscreen or the roof of a large
/// vehicle as a small vehicle on a finer level, a box inside the vehicle's own that IoU-based
/// suppression keeps (their IoU is the part's share of the whole, often under 0.5). The top
/// box is never dropped.
pub fn suppress_parts(d: Vec<Detection>, inside: f64) -> Vec<Detection> {
    let mut kept: Vec<Detection> = Vec::with_capacity(d.len());
    for x in d {
        let area = x.bbox.area();
        let part = kept.iter().any(|k| {
            let shared = intersection(&k.bbox, &x.bbox);
            k.bbox.area() > area && shared > 0.0 && shared >= inside * area
        });
        if !part {
            kept.push(x);
        }
    }
    kept
}

/// Greedy non-maximum suppression: best first, a box is kept unless it overlaps a kept one
/// by more than `iou`. The input is sorted first, so the result is best first.
pub fn nms(mut d: Vec<Detection>, iou: f64) -> Vec<Detection> {
    sort_best_first(&mut d);
    let mut kept: Vec<Detection> = Vec::new();
    for x in d {
        if kept.iter().all(|k| k.bbox.iou(&x.bbox) <= iou) {
            kept.push(x);
        }
    }
    kept
}

//! Training targets of one image from its truth: the centre heatmap (1 at the cell of the
//! box's centre, a Gaussian bump around it whose width follows the box's size, 0 elsewhere)
//! and, at the centre cell only, the box head's targets: ln w, ln h and the centre's
//! offset within the cell.
//!
//! The bump's standard deviation is a sixth of its diameter 2r + 1 cells, with r the box's
//! smaller side over two strides (at least 0): a box a few cells across is allowed a
//! near-miss of a cell at a small penalty, a box of one cell none. CenterNet derives r from
//! the overlap a shifted box keeps; ours is simpler and said here.

use crate::boxes::BBox;
use crate::net::{BOX_PLANES, STRIDE};

/// The targets of one image of `rows × cols` heatmap cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Targets {
    /// `rows × cols` heat targets in [0, 1].
    pub heat: Vec<f32>,
    /// [`BOX_PLANES`] planes, ln w, ln h (input pixels) and the centre's offset from the
    /// cell's centre across and down (cells, in [−½, ½)), non-zero at the centre cell only.
    pub size: Vec<f32>,
    /// The same planes, 1 at the centre cell (where the box is learned), 0 elsewhere.
    pub size_mask: Vec<f32>,
}

/// The cell of an input-pixel position, clamped into the map.
fn cell(v: f64, n: usize) -> usize {
    let c = (v / STRIDE as f64).floor();
    if c <= 0.0 { 0 } else { (c as usize).min(n - 1) }
}

/// A cell's centre, in cells.
fn cell_centre(c: usize) -> f64 {
    c as f64 + 0.5
}

/// The targets of an image with `truth` (its vehicle's box in input pixels, `None`: no
/// vehicle) on a `rows × cols` map (both at least 1).
pub fn targets(truth: Option<&BBox>, rows: usize, cols: usize) -> Targets {
    let n = rows * cols;
    let mut t = Targets {
        heat: vec![0.0; n],
        size: vec![0.0; BOX_PLANES * n],
        size_mask: vec![0.0; BOX_PLANES * n],
    };
    let Some(b) = truth else { return t };
    let (cx, cy) = b.centre();
    let (ci, cj) = (cell(cy, rows), cell(cx, cols));
    let (w, h) = ((b.x1 - b.x0).max(1.0), (b.y1 - b.y0).max(1.0));
    let r = (w.min(h) / (2.0 * STRIDE as f64)).floor();
    let sigma = (2.0 * r + 1.0) / 6.0;
    let reach = r as i64;
    for di in -reach..=reach {
        for dj in -reach..=reach {
            let (i, j) = (ci as i64 + di, cj as i64 + dj);
            if i < 0 || j < 0 || i >= rows as i64 || j >= cols as i64 {
                continue;
            }
            let d2 = (di * di + dj * dj) as f64;
            let v = libm::exp(-d2 / (2.0 * sigma * sigma)) as f32;
            let k = i as usize * cols + j as usize;
            t.heat[k] = t.heat[k].max(v);
        }
    }
    let k = ci * cols + cj;
    t.heat[k] = 1.0;
    let s = STRIDE as f64;
    let offsets = [cx / s - cell_centre(cj), cy / s - cell_centre(ci)];
    for (plane, v) in [libm::log(w), libm::log(h), offsets[0], offsets[1]]
        .into_iter()
        .enumerate()
    {
        t.size[plane * n + k] = v as f32;
        t.size_mask[plane * n + k] = 1.0;
    }
    t
}

//! The classical floor: a centre–surround local-contrast detector with no learning, the kind
//! of blob detector small-target trackers used before networks. For each side s of
//! [`ContrastDetector::sides`], boxes of s × s, 1.6s × s and s × 1.6s (the vehicle's aspect,
//! lying and standing), at each position of a grid of step ⌈shorter side / 8⌉: the contrast
//! is |mean(inner) − mean(ring)| / (sd(frame) + 0.02) on the luminance, the ring being the
//! box three times as wide and high around the inner one less it (both from integral images,
//! four lookups each). A difference of box means peaks where the box fits the blob: a larger
//! box dilutes the blob, a smaller one's ring holds some of it. A position that is a maximum
//! among its eight grid neighbours is a box scored c / (1 + c); non-maximum suppression at
//! IoU 0.3 across sizes keeps one box per blob. It sees anything that stands out from its
//! surroundings (a vehicle, but also a wreck, a rock, a bush or a tree's shadow), which is
//! what a learned detector has to beat.

use crate::boxes::{BBox, Detection, nms};

/// The floor's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ContrastDetector {
    /// The box sides tried, pixels.
    pub sides: Vec<usize>,
    /// Boxes scoring under this are not reported.
    pub min_score: f64,
}

impl Default for ContrastDetector {
    /// Sides from 4 to 96 pixels in steps of about √2, a floor of 0.25 (a contrast of a third
    /// of the frame's spread), low so that faint large boxes are ranked too.
    fn default() -> Self {
        Self {
            sides: vec![4, 6, 8, 11, 16, 23, 32, 45, 64, 96],
            min_score: 0.25,
        }
    }
}

/// The integral image of a value, `(w + 1) × (h + 1)`, row-major.
struct Integral {
    w: usize,
    sum: Vec<f64>,
}

impl Integral {
    fn new(v: &[f64], w: usize, h: usize) -> Self {
        let stride = w + 1;
        let mut sum = vec![0.0; stride * (h + 1)];
        for y in 0..h {
            let mut row = 0.0;
            for x in 0..w {
                row += v[y * w + x];
                sum[(y + 1) * stride + x + 1] = sum[y * stride + x + 1] + row;
            }
        }
        Integral { w, sum }
    }

    /// The sum over [x0, x1) × [y0, y1) (inside the image: the caller's grid sees to it).
    fn rect(&self, (x0, y0): (usize, usize), (x1, y1): (usize, usize)) -> f64 {
        let at = |x: usize, y: usize| self.sum[y * (self.w + 1) + x];
        at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)
    }
}

impl ContrastDetector {
    /// The boxes of an 8-bit RGB frame, best first.
    pub fn detect(&self, rgb: &[u8], (w, h): (usize, usize)) -> Vec<Detection> {
        let lum: Vec<f64> = rgb
            .chunks_exact(3)
            .map(|p| {
                (0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]))
                    / 255.0
            })
            .collect();
        let ii = Integral::new(&lum, w, h);
        // the frame's own luminance spread: a contrast is counted in units of it
        let n = lum.len().max(1) as f64;
        let mean = lum.iter().sum::<f64>() / n;
        let var = lum.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        let norm = var.sqrt() + 0.02;
        let mut all = Vec::new();
        for &s in &self.sides {
            // square, and the vehicle's aspect (about 1.6) lying and standing
            let long = (s as f64 * 1.6).round() as usize;
            for (bw, bh) in [(s, s), (long, s), (s, long)] {
                if 3 * bw > w || 3 * bh > h {
                    continue;
                }
                all.extend(self.at_size(&ii, (w, h), (bw, bh), norm));
            }
        }
        nms(all, 0.3)
    }

    /// The local maxima of the contrast for an inner box of `bw × bh`.
    fn at_size(
        &self,
        ii: &Integral,
        (w, h): (usize, usize),
        (bw, bh): (usize, usize),
        norm: f64,
    ) -> Vec<Detection> {
        let step = bw.min(bh).div_ceil(8).max(1);
        let (nx, ny) = ((w - 3 * bw) / step + 1, (h - 3 * bh) / step + 1);
        let mut c = vec![0.0f64; nx * ny];
        for gy in 0..ny {
            for gx in 0..nx {
                // the ring's corner, then the inner box one box in from it
                let (x0, y0) = (gx * step, gy * step);
                let si = ii.rect((x0 + bw, y0 + bh), (x0 + 2 * bw, y0 + 2 * bh));
                let so = ii.rect((x0, y0), (x0 + 3 * bw, y0 + 3 * bh));
                let (ni, nr) = ((bw * bh) as f64, (8 * bw * bh) as f64);
                let (mr, mi) = ((so - si) / nr, si / ni);
                c[gy * nx + gx] = (mi - mr).abs() / norm;
            }
        }
        let mut out = Vec::new();
        for gy in 0..ny {
            for gx in 0..nx {
                let v = c[gy * nx + gx];
                let score = v / (1.0 + v);
                if score < self.min_score {
                    continue;
                }
                let peak = (gy.saturating_sub(1)..(gy + 2).min(ny))
                    .flat_map(|yy| (gx.saturating_sub(1)..(gx + 2).min(nx)).map(move |xx| (xx, yy)))
                    .all(|(xx, yy)| {
                        let n = c[yy * nx + xx];
                        n < v || (n == v && (yy, xx) >= (gy, gx))
                    });
                if peak {
                    let (x, y) = ((gx * step + bw) as f64, (gy * step + bh) as f64);
                    out.push(Detection {
                        score,
                        bbox: BBox {
                            x0: x,
                            y0: y,
                            x1: x + bw as f64,
                            y1: y + bh as f64,
                        },
                    });
                }
            }
        }
        out
    }
}

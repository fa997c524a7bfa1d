//! The image pyramid the network looks at: level k is the frame shrunk 2ᵏ times, each pixel
//! the mean of its 2ᵏ × 2ᵏ block of 8-bit values (an integer sum, so a crop and a whole
//! level give the same bits), scaled to [−½, ½]. Outside the level the value is 0, a
//! mid grey.
//!
//! Each level owns the vehicles of one size band, so that the network's receptive field
//! (31 × 31 level pixels) holds the vehicle it is asked to find: level 0 those whose longer
//! side is under [`OWN_MAX`] frame pixels, level k ≥ 1 those from `OWN_MIN`·2ᵏ to
//! `OWN_MAX`·2ᵏ, the last level everything larger.

/// The longest side, in level pixels, a level is trained to find.
pub const OWN_MAX: f64 = 32.0;
/// The shortest side, in level pixels, a level above the first is trained to find.
pub const OWN_MIN: f64 = 16.0;

/// The level that owns a vehicle whose longer side is `side` frame pixels, among `levels`.
pub fn owner(side: f64, levels: usize) -> usize {
    let mut k = 0;
    while k + 1 < levels && side >= OWN_MAX * (1u64 << k) as f64 {
        k += 1;
    }
    k
}

/// Whether level `k` of `levels` reports a box whose longer side is `side` level pixels:
/// its owned band with a margin of a quarter on each side, so a size estimate a little off
/// is not dropped between two levels.
pub fn reports(k: usize, levels: usize, side: f64) -> bool {
    let lo = if k == 0 { 0.0 } else { OWN_MIN * 0.75 };
    let hi = if k + 1 == levels {
        f64::INFINITY
    } else {
        OWN_MAX * 1.25
    };
    side >= lo && side < hi
}

/// The size of level `k` of a `width × height` frame.
pub fn level_size(width: usize, height: usize, k: usize) -> (usize, usize) {
    (width >> k, height >> k)
}

/// A `side × side` crop of level `k` of the frame `rgb` (`width × height`, 3 bytes a
/// pixel), its top-left corner at level pixel (x0, y0) (which may lie outside): planar,
/// channel by channel, appended to `out`.
pub fn crop(
    rgb: &[u8],
    (width, height): (usize, usize),
    k: usize,
    (x0, y0): (i64, i64),
    (cw, ch): (usize, usize),
    out: &mut Vec<f32>,
) {
    let (lw, lh) = level_size(width, height, k);
    let b = 1usize << k;
    let scale = 1.0 / (255.0 * (b * b) as f32);
    let start = out.len();
    out.resize(start + 3 * cw * ch, 0.0);
    let planes = &mut out[start..];
    for y in 0..ch {
        let ly = y0 + y as i64;
        if ly < 0 || ly >= lh as i64 {
            continue;
        }
        for x in 0..cw {
            let lx = x0 + x as i64;
            if lx < 0 || lx >= lw as i64 {
                continue;
            }
            let (fx, fy) = (lx as usize * b, ly as usize * b);
            let mut sum = [0u32; 3];
            for yy in fy..fy + b {
                let row = &rgb[(yy * width + fx) * 3..(yy * width + fx + b) * 3];
                for px in row.chunks_exact(3) {
                    for (s, v) in sum.iter_mut().zip(px) {
                        *s += u32::from(*v);
                    }
                }
            }
            for (c, s) in sum.iter().enumerate() {
                planes[(c * ch + y) * cw + x] = *s as f32 * scale - 0.5;
            }
        }
    }
}

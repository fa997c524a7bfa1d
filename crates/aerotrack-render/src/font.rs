//! A 3 × 5 pixel bitmap font (digits, the capitals the overlays use, a few signs) and text
//! drawn into an RGB image on a dark box, for the frame, zoom, p̄, CLE and signal-cut
//! overlay of the animations.

/// Glyphs as five rows of three bits (most significant bit on the left).
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 3, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'C' => [7, 4, 4, 4, 7],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [7, 4, 5, 5, 7],
        'I' => [7, 2, 2, 2, 7],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [7, 5, 5, 5, 7],
        'P' => [7, 5, 7, 4, 4],
        'R' => [6, 5, 6, 5, 5],
        'S' => [7, 4, 7, 1, 7],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'X' => [5, 5, 2, 5, 5],
        'Z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        ':' => [0, 2, 0, 2, 0],
        '-' => [0, 0, 7, 0, 0],
        '=' => [0, 7, 0, 7, 0],
        '%' => [5, 1, 2, 4, 5],
        _ => [0; 5],
    }
}

/// Draws `text` (upper case; unknown characters are blanks) at pixel (x, y) of an RGB image
/// `width` wide, each font pixel `scale` × `scale`, in `colour` on a dark box one font pixel
/// wider all round; clipped at the image's edges.
pub fn draw_text(
    rgb: &mut [u8],
    width: usize,
    x: usize,
    y: usize,
    scale: usize,
    text: &str,
    colour: [u8; 3],
) {
    let height = rgb.len() / (3 * width);
    let n = text.chars().count();
    let (bw, bh) = ((4 * n + 1) * scale, 7 * scale);
    let mut put = |px: usize, py: usize, c: [u8; 3]| {
        if px < width && py < height {
            let k = 3 * (py * width + px);
            rgb[k..k + 3].copy_from_slice(&c);
        }
    };
    for py in y..y + bh {
        for px in x..x + bw {
            put(px, py, [16, 16, 16]);
        }
    }
    for (i, ch) in text.chars().enumerate() {
        let g = glyph(ch.to_ascii_uppercase());
        for (row, bits) in g.iter().enumerate() {
            for col in 0..3 {
                if bits >> (2 - col) & 1 == 1 {
                    let gx = x + (1 + 4 * i + col) * scale;
                    let gy = y + (1 + row) * scale;
                    for dy in 0..scale {
                        for dx in 0..scale {
                            put(gx + dx, gy + dy, colour);
                        }
                    }
                }
            }
        }
    }
}

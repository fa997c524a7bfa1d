//! Image writers: PNG (8-bit RGB frames, 16-bit grey id buffers), APNG and animated GIF,
//! and a nearest-neighbour downscale for small animations. Every file is written whole
//! through `aerotrack_files::write_atomic` (a temporary name, synced, renamed).

use std::path::Path;

use crate::error::{RenderError, Result};

fn encode_err(what: &'static str) -> impl FnOnce(png::EncodingError) -> RenderError {
    move |e| RenderError::Encode {
        what,
        message: e.to_string(),
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    aerotrack_files::write_atomic(path, bytes).map_err(|source| RenderError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn png_bytes(
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(depth);
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header().map_err(encode_err("a PNG header"))?;
        w.write_image_data(data)
            .map_err(encode_err("a PNG image"))?;
        w.finish().map_err(encode_err("a PNG image"))?;
    }
    Ok(out)
}

/// The PNG encoding of an 8-bit RGB image (`rgb.len() == 3·width·height`).
pub fn png_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>> {
    png_bytes(
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        rgb,
    )
}

/// The PNG encoding of a 16-bit grey image (ids above 65535 are written as 65535).
pub fn png_ids(width: u32, height: u32, ids: &[u32]) -> Result<Vec<u8>> {
    let data: Vec<u8> = ids
        .iter()
        .flat_map(|&v| u16::try_from(v).unwrap_or(u16::MAX).to_be_bytes())
        .collect();
    png_bytes(
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &data,
    )
}

/// Nearest-neighbour downscale of an RGB image by an integer `factor` (1 copies).
pub fn downscale(width: u32, height: u32, rgb: &[u8], factor: u32) -> (u32, u32, Vec<u8>) {
    let f = factor.max(1) as usize;
    let (w, h) = (width as usize, height as usize);
    let (ow, oh) = (w / f, h / f);
    let mut out = Vec::with_capacity(ow * oh * 3);
    for j in 0..oh {
        for i in 0..ow {
            // The mean of the f × f block (a box filter: no aliasing of the fine texture).
            let mut acc = [0u32; 3];
            for dj in 0..f {
                for di in 0..f {
                    let k = 3 * ((j * f + dj) * w + i * f + di);
                    for c in 0..3 {
                        acc[c] += u32::from(rgb[k + c]);
                    }
                }
            }
            let n = (f * f) as u32;
            out.extend(acc.map(|a| ((a + n / 2) / n) as u8));
        }
    }
    (ow as u32, oh as u32, out)
}

/// An animation of RGB frames of one size, encoded as GIF (a palette per frame by NeuQuant)
/// and APNG.
pub struct Animation {
    width: u32,
    height: u32,
    delay_cs: u16,
    frames: Vec<Vec<u8>>,
}

impl Animation {
    /// An empty animation of `width × height` frames shown `delay_cs` hundredths of a
    /// second each.
    pub fn new(width: u32, height: u32, delay_cs: u16) -> Self {
        Self {
            width,
            height,
            delay_cs,
            frames: Vec::new(),
        }
    }

    /// Adds a frame (`rgb.len() == 3·width·height`).
    pub fn push(&mut self, rgb: Vec<u8>) {
        self.frames.push(rgb);
    }

    /// Frames so far.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The animated GIF, looping forever.
    pub fn gif(&self) -> Result<Vec<u8>> {
        let err = |e: gif::EncodingError| RenderError::Encode {
            what: "a GIF",
            message: e.to_string(),
        };
        let (w, h) = (
            u16::try_from(self.width).unwrap_or(u16::MAX),
            u16::try_from(self.height).unwrap_or(u16::MAX),
        );
        let mut out = Vec::new();
        {
            let mut enc = gif::Encoder::new(&mut out, w, h, &[]).map_err(err)?;
            enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
            for rgb in &self.frames {
                let mut f = gif::Frame::from_rgb_speed(w, h, rgb, 10);
                f.delay = self.delay_cs;
                enc.write_frame(&f).map_err(err)?;
            }
        }
        Ok(out)
    }

    /// The animated PNG (lossless, larger), looping forever.
    pub fn apng(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Fast);
            let n = u32::try_from(self.frames.len().max(1)).unwrap_or(u32::MAX);
            enc.set_animated(n, 0)
                .map_err(encode_err("an APNG header"))?;
            enc.set_frame_delay(self.delay_cs, 100)
                .map_err(encode_err("an APNG header"))?;
            let mut w = enc.write_header().map_err(encode_err("an APNG header"))?;
            for rgb in &self.frames {
                w.write_image_data(rgb)
                    .map_err(encode_err("an APNG frame"))?;
            }
            if self.frames.is_empty() {
                let blank = vec![0u8; 3 * (self.width * self.height) as usize];
                w.write_image_data(&blank)
                    .map_err(encode_err("an APNG frame"))?;
            }
            w.finish().map_err(encode_err("an APNG"))?;
        }
        Ok(out)
    }
}

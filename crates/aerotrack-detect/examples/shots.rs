//! A contact sheet of the detector's frames: `cargo run --release -p aerotrack-detect
//! --example shots -- OUT.png [FRAMES] [SEED]` renders the data set's first frames at
//! 256 × 192 and tiles them four across, the truth box in green and the confusers' boxes in
//! red, so the labels can be looked at.

use aerotrack_detect::boxes::BBox;
use aerotrack_detect::data::{DataSettings, generate};
use aerotrack_sim::World;

fn outline(rgb: &mut [u8], (w, h): (usize, usize), b: &BBox, colour: [u8; 3]) {
    let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
    let (x0, x1) = (clamp(b.x0, w), clamp(b.x1 - 1.0, w));
    let (y0, y1) = (clamp(b.y0, h), clamp(b.y1 - 1.0, h));
    for x in x0..=x1 {
        for y in [y0, y1] {
            rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&colour);
        }
    }
    for y in y0..=y1 {
        for x in [x0, x1] {
            rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&colour);
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args.first().ok_or("usage: shots OUT.png [FRAMES] [SEED]")?;
    let frames: usize = args.get(1).map_or(Ok(16), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(0), |s| s.parse())?;
    let world = World::paper();
    let render = aerotrack_detect::data::frame_settings(&world, 256, 2)?;
    let settings = DataSettings {
        frames,
        seed,
        ..DataSettings::default()
    };
    let shots = generate(&settings, &world, &render)?;
    let (w, h) = (256usize, 192usize);
    let cols = 4;
    let rows = shots.len().div_ceil(cols);
    let mut sheet = vec![0u8; rows * h * cols * w * 3];
    for (i, s) in shots.iter().enumerate() {
        let mut rgb = s.rgb.clone();
        for c in &s.confusers {
            outline(&mut rgb, (w, h), c, [255, 40, 40]);
        }
        if let Some(t) = &s.truth {
            outline(&mut rgb, (w, h), t, [40, 255, 40]);
        }
        let (r, c) = (i / cols, i % cols);
        for y in 0..h {
            let dst = ((r * h + y) * cols * w + c * w) * 3;
            sheet[dst..dst + w * 3].copy_from_slice(&rgb[y * w * 3..(y + 1) * w * 3]);
        }
        println!(
            "{i:2}: {} zoom {:6.1} visible {:.2} truth {:?} confusers {}",
            s.kind.as_str(),
            s.zoom,
            s.visible_fraction,
            s.truth.map(|b| (b.x1 - b.x0, b.y1 - b.y0)),
            s.confusers.len()
        );
    }
    let png = aerotrack_render::write::png_rgb((cols * w) as u32, (rows * h) as u32, &sheet)?;
    std::fs::write(out, png)?;
    Ok(())
}

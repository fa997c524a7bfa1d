//! The learning curve as SVG: return (moving average over 100 episodes) and mean p̄ and
//! the share of frames in view, by episode.

use std::path::Path;

use plotters::prelude::*;

use crate::error::{PpoError, Result};
use crate::train::EpisodeRecord;

/// Moving average over a trailing window.
pub fn moving_average(x: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    let mut out = Vec::with_capacity(x.len());
    let mut sum = 0.0;
    for i in 0..x.len() {
        sum += x[i];
        if i >= w {
            sum -= x[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// Draws the learning curve of `log` to `path` (atomically).
pub fn learning_curve(log: &[EpisodeRecord], path: &Path) -> Result<()> {
    let svg = aerotrack_figures::svg((900, 640), |root| {
        let (top, bottom) = root.split_vertically(320);
        let n = log.len().max(1) as f64;
        let ret: Vec<f64> = log.iter().map(|r| r.ret).collect();
        let ma = moving_average(&ret, 100);
        let lo = ma.iter().copied().fold(0.0f64, f64::min) - 1.0;
        let hi = ma.iter().copied().fold(1.0f64, f64::max) + 1.0;
        let mut c = ChartBuilder::on(&top)
            .caption(
                "return per episode (moving average over 100)",
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..n, lo..hi)?;
        c.configure_mesh()
            .x_desc("episode")
            .y_desc("return")
            .draw()?;
        c.draw_series(LineSeries::new(
            ma.iter().enumerate().map(|(i, v)| (i as f64, *v)),
            BLUE.stroke_width(2),
        ))?;
        let mut c = ChartBuilder::on(&bottom)
            .caption(
                "mean p̄ and share of frames in view (moving average over 100)",
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..n, 0f64..1.05)?;
        c.configure_mesh().x_desc("episode").draw()?;
        let p: Vec<f64> = log.iter().map(|r| r.mean_p).collect();
        let v: Vec<f64> = log.iter().map(|r| r.visible).collect();
        let colour_p = RGBColor(214, 96, 77);
        let colour_v = RGBColor(67, 147, 195);
        c.draw_series(LineSeries::new(
            moving_average(&p, 100)
                .into_iter()
                .enumerate()
                .map(|(i, v)| (i as f64, v)),
            colour_p.stroke_width(2),
        ))?
        .label("mean p̄")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 10, y)], colour_p.stroke_width(2)));
        c.draw_series(LineSeries::new(
            moving_average(&v, 100)
                .into_iter()
                .enumerate()
                .map(|(i, v)| (i as f64, v)),
            colour_v.stroke_width(2),
        ))?
        .label("in view")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 10, y)], colour_v.stroke_width(2)));
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
    .map_err(|e| PpoError::Other(format!("figure {}: {e}", path.display())))?;
    crate::error::write_atomic(path, svg.as_bytes())
}

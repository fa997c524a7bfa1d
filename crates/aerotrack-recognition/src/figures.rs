//! The SRM's figures as SVG: the label histogram (does the data cover [0, 1]?), the
//! calibration plot (predicted p against the teacher p̄ on the validation split) and the
//! learning curve (train and validation MAE per epoch).

use std::path::Path;

use aerotrack_figures::{Canvas, DrawResult};
use plotters::prelude::*;

use crate::data::SrmSample;
use crate::error::write_atomic;
use crate::error::{Result, SrmError};
use crate::train::EpochLog;

const SIZE: (u32, u32) = (720, 480);
const FONT: &str = "sans-serif";

fn fig_err(path: &Path, e: impl std::fmt::Display) -> SrmError {
    SrmError::Figure {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Draws with `draw` on a white SVG canvas ([`aerotrack_figures::svg`]), then writes it to
/// `path` atomically.
fn render(path: &Path, draw: impl FnOnce(&Canvas<'_>) -> DrawResult) -> Result<()> {
    let svg = aerotrack_figures::svg(SIZE, draw).map_err(|e| fig_err(path, e))?;
    write_atomic(path, svg.as_bytes())
}

/// Counts of labels in `bins` equal bins over [0, 1], split by f: (f = 0, f = 1).
pub fn label_counts(samples: &[SrmSample], bins: usize) -> Vec<(usize, usize)> {
    let mut counts = vec![(0usize, 0usize); bins.max(1)];
    let n = counts.len();
    for s in samples {
        let b = ((s.label * n as f64) as usize).min(n - 1);
        if s.input.flag > 0.5 {
            counts[b].1 += 1;
        } else {
            counts[b].0 += 1;
        }
    }
    counts
}

/// A histogram of the teacher labels in 20 bins, stacked by f (detector report).
pub fn label_histogram(samples: &[SrmSample], seed: u64, path: &Path) -> Result<()> {
    let counts = label_counts(samples, 20);
    let top = counts.iter().map(|(a, b)| a + b).max().unwrap_or(1).max(1) as f64 * 1.08;
    let n = counts.len() as f64;
    render(path, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "SRM labels: teacher p̄ of {} samples (seed {seed})",
                    samples.len()
                ),
                (FONT, 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..1f64, 0f64..top)?;
        chart
            .configure_mesh()
            .x_desc("teacher p̄")
            .y_desc("samples")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .light_line_style(WHITE)
            .disable_x_mesh()
            .draw()?;
        let lost = RGBColor(214, 96, 77);
        let found = RGBColor(67, 147, 195);
        chart
            .draw_series(counts.iter().enumerate().map(|(i, (f0, _))| {
                let x0 = i as f64 / n;
                Rectangle::new([(x0, 0.0), (x0 + 1.0 / n, *f0 as f64)], lost.filled())
            }))?
            .label("f = 0 (not reported)")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], lost.filled()));
        chart
            .draw_series(counts.iter().enumerate().map(|(i, (f0, f1))| {
                let x0 = i as f64 / n;
                Rectangle::new(
                    [(x0, *f0 as f64), (x0 + 1.0 / n, (*f0 + *f1) as f64)],
                    found.filled(),
                )
            }))?
            .label("f = 1 (reported)")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], found.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperMiddle)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()?;
        Ok(())
    })
}

/// Predicted p against the teacher p̄ for each sample, with the diagonal and the mean
/// prediction in 20 bins of p̄.
pub fn calibration(predictions: &[f32], samples: &[SrmSample], path: &Path) -> Result<()> {
    let mae = crate::train::mae(predictions, samples);
    let bins = 20usize;
    let mut sums = vec![(0.0f64, 0usize); bins];
    for (p, s) in predictions.iter().zip(samples) {
        let b = ((s.label * bins as f64) as usize).min(bins - 1);
        sums[b].0 += f64::from(*p);
        sums[b].1 += 1;
    }
    let binned: Vec<(f64, f64)> = sums
        .iter()
        .enumerate()
        .filter(|(_, (_, n))| *n > 0)
        .map(|(i, (sum, n))| ((i as f64 + 0.5) / bins as f64, sum / *n as f64))
        .collect();
    render(path, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "SRM calibration: {} validation samples, MAE {mae:.4}",
                    samples.len()
                ),
                (FONT, 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.02f64..1.02f64, -0.02f64..1.02f64)?;
        chart
            .configure_mesh()
            .x_desc("teacher p̄")
            .y_desc("SRM p")
            .light_line_style(WHITE)
            .draw()?;
        let dots = RGBColor(67, 147, 195).mix(0.25);
        chart
            .draw_series(
                predictions
                    .iter()
                    .zip(samples)
                    .map(|(p, s)| Circle::new((s.label, f64::from(*p)), 2, dots.filled())),
            )?
            .label("sample")
            .legend(move |(x, y)| Circle::new((x + 5, y), 3, RGBColor(67, 147, 195).filled()));
        chart
            .draw_series(LineSeries::new([(0.0, 0.0), (1.0, 1.0)], BLACK.mix(0.6)))?
            .label("p = p̄")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 10, y)], BLACK.mix(0.6)));
        let mean = RGBColor(214, 96, 77);
        chart
            .draw_series(LineSeries::new(
                binned.iter().copied(),
                mean.stroke_width(2),
            ))?
            .label("mean p per p̄ bin")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 10, y)], mean.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()?;
        Ok(())
    })
}

/// Train and validation MAE per epoch, with the 0.03 target.
pub fn learning_curve(log: &[EpochLog], target: f64, path: &Path) -> Result<()> {
    let last = log.last().map_or(1, |e| e.epoch.max(1)) as f64;
    let top = log
        .iter()
        .flat_map(|e| [e.train_mae, e.val_mae])
        .filter(|v| v.is_finite())
        .fold(target, f64::max)
        * 1.1;
    render(path, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                "SRM learning curve (L1 = MAE against the teacher)",
                (FONT, 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..last, (0.005f64..top).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("epoch")
            .y_desc("MAE")
            .y_label_formatter(&|v| format!("{v:.3}"))
            .light_line_style(WHITE)
            .draw()?;
        let series = [
            ("train", RGBColor(67, 147, 195), true),
            ("validation", RGBColor(214, 96, 77), false),
        ];
        for (name, colour, is_train) in series {
            let pts: Vec<(f64, f64)> = log
                .iter()
                .map(|e| {
                    (
                        e.epoch as f64,
                        if is_train { e.train_mae } else { e.val_mae },
                    )
                })
                .filter(|(_, v)| v.is_finite() && *v > 0.0)
                .collect();
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 10, y)], colour.stroke_width(2))
                });
        }
        chart
            .draw_series(LineSeries::new(
                [(0.0, target), (last, target)],
                BLACK.mix(0.5),
            ))?
            .label(format!("target {target}"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 10, y)], BLACK.mix(0.5)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()?;
        Ok(())
    })
}

//! SVG figures drawn with plotters: box plots of the CLE per scenario and controller (the
//! paper's Fig. 4), violin plots of Ro by inFoV/outFoV (Fig. 5), the mean p̄ curve per
//! controller, and one episode's ground track with the camera's footprint.
//!
//! Each function renders into a string and writes it atomically to the path it is given.
//! Box plots use Tukey's 1.5·IQR whiskers and the type-7 quartiles of
//! [`aerotrack_stats::box_stats`]; violins use [`aerotrack_stats::GaussianKde`] with Scott's
//! bandwidth (scipy's and seaborn's default), drawn to 2 bandwidths beyond the data (seaborn's
//! `cut = 2`) but never beyond the range Ro can take, [0, 100] %.

use std::collections::BTreeSet;
use std::path::Path;

use aerotrack_figures::{Canvas, DrawResult};
use aerotrack_sim::geometry::glam::DVec3;
use aerotrack_sim::geometry::{CameraView, Intrinsics, PtzPose};
use aerotrack_stats::{Bandwidth, BoxStats, GaussianKde, box_stats};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::{EvalError, Result};
use crate::metrics::{
    FovClass, ImageQuality, Robustness, controller_of, scenarios_in, visible_cles,
};
use crate::output::write_atomic;
use crate::record::{CleUnit, EpisodeRecord};

/// Colours per controller (matplotlib's tab10, so the figures read like the paper's).
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

const FONT: &str = "sans-serif";

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

/// A polygon on the ground (east, north).
type Quad = Vec<(f64, f64)>;

/// Renders with `draw` into a white SVG canvas of `size` ([`aerotrack_figures::svg`]) and
/// writes it to `path`.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Canvas<'_>) -> DrawResult,
) -> Result<()> {
    let svg = aerotrack_figures::svg(size, draw).map_err(|e| plot_error(path, e))?;
    write_atomic(path, svg.as_bytes())
}

fn plot_error(path: &Path, message: impl Into<String>) -> EvalError {
    EvalError::Plot {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Box plots of the visible-frame CLE per scenario (x) and controller (colour): the
/// paper's Fig. 4. `sets` holds one controller's stability records each.
///
/// # Errors
/// [`EvalError::Plot`] without records or when drawing fails; [`EvalError::Io`].
pub fn cle_boxes(path: &Path, sets: &[&[EpisodeRecord]], unit: CleUnit) -> Result<()> {
    let Some(first) = sets.first() else {
        return Err(plot_error(path, "no records"));
    };
    let names: Vec<String> = sets
        .iter()
        .map(|s| controller_of(s))
        .collect::<Result<_>>()?;
    let scenarios = scenarios_in(first);
    // stats[scenario][controller]
    let mut boxes = Vec::new();
    let mut y_max: f64 = 0.0;
    for s in &scenarios {
        let mut row = Vec::new();
        for set in sets {
            let b = box_stats(&visible_cles(set, s, unit)).ok();
            if let Some(b) = &b {
                y_max = y_max.max(b.max);
            }
            row.push(b);
        }
        boxes.push(row);
    }
    let y_max = if y_max > 0.0 { y_max * 1.05 } else { 1.0 };
    let k = sets.len() as f64;
    let slot = 0.8 / k;
    let labels = scenarios.clone();
    let y_desc = match unit {
        CleUnit::Px => "centre location error (px)",
        CleUnit::Deg => "centre location error (degrees)",
    };
    render(path, (1100, 560), |root| {
        let caption = format!(
            "CLE on visible frames ({}): box quartiles, bar median, × mean, whiskers 1.5·IQR",
            unit.as_str()
        );
        let axes = CategoryAxes {
            caption: (caption, 20),
            y_label_area: 80,
            y: 0f64..y_max,
            y_desc,
        };
        let mut chart = axes.draw(root, &labels)?;
        for (c, name) in names.iter().enumerate() {
            let col = colour(c);
            let offset = (c as f64 - (k - 1.0) / 2.0) * slot;
            let half = 0.35 * slot;
            let mut elements: Vec<DynElement<SVGBackend, (f64, f64)>> = Vec::new();
            for (i, row) in boxes.iter().enumerate() {
                let Some(b) = &row[c] else { continue };
                box_elements(&mut elements, b, i as f64 + offset, half, col, y_max);
            }
            chart
                .draw_series(elements)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 14, y + 6)], col.mix(0.5).filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// Violin plots of Ro per controller and class (the paper's Fig. 5), each with its runs as
/// points, its median as a bar and its number of runs in the label.
///
/// # Errors
/// [`EvalError::Plot`] without results or when drawing fails; [`EvalError::Io`].
pub fn ro_violins(path: &Path, results: &[Robustness]) -> Result<()> {
    if results.is_empty() {
        return Err(plot_error(path, "no robustness results"));
    }
    let mut groups = Vec::new();
    for (c, r) in results.iter().enumerate() {
        for class in [FovClass::InFov, FovClass::OutFov] {
            let v: Vec<f64> = r
                .runs
                .iter()
                .filter(|x| x.class == class)
                .map(|x| x.ro_pct)
                .collect();
            groups.push((c, format!("{} (n = {})", class.as_str(), v.len()), v));
        }
    }
    let labels: Vec<String> = groups.iter().map(|g| g.1.clone()).collect();
    // a class label per violin, each controller's colour in the legend; wide enough that
    // the labels of many controllers do not overlap
    let width = (110 * groups.len() as u32).max(1000);
    render(path, (width, 560), |root| {
        let axes = CategoryAxes {
            caption: (
                format!(
                    "Ro after the signal returns (frame {})",
                    results[0].return_frame
                ),
                22,
            ),
            y_label_area: 70,
            y: -2f64..102f64,
            y_desc: "Ro: % of frames out of view",
        };
        let mut chart = axes.draw(root, &labels)?;
        for (g, (c, _, values)) in groups.iter().enumerate() {
            let col = colour(*c);
            let x = g as f64;
            let mut elements: Vec<DynElement<SVGBackend, (f64, f64)>> = Vec::new();
            violin_elements(&mut elements, values, x, col);
            for (i, v) in values.iter().enumerate() {
                // Deterministic jitter (golden-ratio sequence) so points do not overlap.
                let j = ((i as f64 * 0.618_034).fract() - 0.5) * 0.2;
                elements.push(Circle::new((x + j, *v), 2, BLACK.mix(0.6).filled()).into_dyn());
            }
            if let Ok(b) = box_stats(values) {
                elements.push(
                    PathElement::new(
                        vec![(x - 0.1, b.median), (x + 0.1, b.median)],
                        BLACK.stroke_width(2),
                    )
                    .into_dyn(),
                );
            }
            let series = chart.draw_series(elements)?;
            if g % 2 == 0 {
                series
                    .label(results[*c].controller.clone())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 14, y + 6)], col.mix(0.5).filled())
                    });
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// The axes of a figure with one category per x position (labelled by `labels`): its
/// caption and caption font size, the width of the y labels' area, the y range and its
/// description.
struct CategoryAxes<'a> {
    caption: (String, u32),
    y_label_area: u32,
    y: std::ops::Range<f64>,
    y_desc: &'a str,
}

impl CategoryAxes<'_> {
    /// The chart on `root` with these axes and its mesh drawn, x from −½ to `labels.len()`
    /// − ½.
    fn draw<'a, 'b>(
        self,
        root: &'a Canvas<'b>,
        labels: &[String],
    ) -> std::result::Result<
        ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        Box<dyn std::error::Error>,
    > {
        let (caption, size) = self.caption;
        let mut chart = ChartBuilder::on(root)
            .caption(caption, (FONT, size))
            .margin(12)
            .margin_right(36)
            .x_label_area_size(40)
            .y_label_area_size(self.y_label_area)
            .build_cartesian_2d(-0.5f64..(labels.len() as f64 - 0.5), self.y)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(labels.len())
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(self.y_desc)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()?;
        Ok(chart)
    }
}

/// One box of a box plot at `x`, `half` wide on each side, in colour `col`, on an axis up
/// to `y_max`: the quartile box, the median bar, the whiskers, the outliers and the mean.
fn box_elements<DB: DrawingBackend>(
    elements: &mut Vec<DynElement<'static, DB, (f64, f64)>>,
    b: &BoxStats,
    x: f64,
    half: f64,
    col: RGBColor,
    y_max: f64,
) {
    let (l, r) = (x - half, x + half);
    elements.push(Rectangle::new([(l, b.q1), (r, b.q3)], col.mix(0.3).filled()).into_dyn());
    elements.push(Rectangle::new([(l, b.q1), (r, b.q3)], col.stroke_width(1)).into_dyn());
    elements.push(
        PathElement::new(vec![(l, b.median), (r, b.median)], BLACK.stroke_width(2)).into_dyn(),
    );
    for (from, to) in [(b.q1, b.whisker_low), (b.q3, b.whisker_high)] {
        elements.push(PathElement::new(vec![(x, from), (x, to)], col.stroke_width(1)).into_dyn());
        elements.push(
            PathElement::new(
                vec![(x - half / 2.0, to), (x + half / 2.0, to)],
                col.stroke_width(1),
            )
            .into_dyn(),
        );
    }
    // Outliers: one marker per distinct 1/1000 of the axis (thousands of samples would
    // otherwise bloat the SVG without changing the picture).
    let mut seen = BTreeSet::new();
    for v in &b.outliers {
        if seen.insert((v / y_max * 1000.0).round() as i64) {
            elements.push(Circle::new((x, *v), 2, col.stroke_width(1)).into_dyn());
        }
    }
    elements.push(Cross::new((x, b.mean), 3, BLACK.stroke_width(1)).into_dyn());
}

/// The violin of `values` at `x` in colour `col`: the density's outline, or a bar where
/// there is no density (one run, or all runs equal), or a note without runs.
fn violin_elements<DB: DrawingBackend>(
    elements: &mut Vec<DynElement<'static, DB, (f64, f64)>>,
    values: &[f64],
    x: f64,
    col: RGBColor,
) {
    let width = 0.4;
    match GaussianKde::new(values, Bandwidth::Scott) {
        Ok(kde) => {
            // seaborn's cut = 2 bandwidths beyond the data, but never beyond the
            // range Ro can take.
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            let h = kde.bandwidth();
            let (lo, hi) = ((lo - 2.0 * h).max(0.0), (hi + 2.0 * h).min(100.0));
            let pts: Vec<(f64, f64)> = (0..=200)
                .map(|i| {
                    let y = lo + (hi - lo) * f64::from(i) / 200.0;
                    (y, kde.evaluate(y))
                })
                .collect();
            let d_max = pts.iter().map(|p| p.1).fold(0.0, f64::max);
            if d_max > 0.0 {
                let mut outline: Vec<(f64, f64)> = pts
                    .iter()
                    .map(|(y, d)| (x - width * d / d_max, *y))
                    .collect();
                outline.extend(pts.iter().rev().map(|(y, d)| (x + width * d / d_max, *y)));
                elements.push(Polygon::new(outline.clone(), col.mix(0.35).filled()).into_dyn());
                outline.push(outline[0]);
                elements.push(PathElement::new(outline, col.stroke_width(1)).into_dyn());
            }
        }
        Err(_) if !values.is_empty() => {
            // One run, or all runs equal: no density; a bar at the value.
            let v = values[0];
            elements.push(
                PathElement::new(
                    vec![(x - width, v), (x + width, v)],
                    col.mix(0.6).stroke_width(3),
                )
                .into_dyn(),
            );
        }
        Err(_) => {
            elements.push(Text::new("no runs", (x - 0.08, 50.0), (FONT, 15).into_font()).into_dyn())
        }
    }
}

/// The mean p̄ curve of each controller over the frames, with the target as a dashed line.
///
/// # Errors
/// [`EvalError::Plot`] without results or when drawing fails; [`EvalError::Io`].
pub fn image_quality_curves(path: &Path, results: &[ImageQuality]) -> Result<()> {
    if results.is_empty() {
        return Err(plot_error(path, "no image-quality results"));
    }
    let n = results
        .iter()
        .map(|q| q.curve.len())
        .max()
        .unwrap_or(1)
        .max(2)
        - 1;
    let target = results[0].target;
    render(path, (1000, 520), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("Mean recognition probability p̄ per frame", (FONT, 22))
            .margin(12)
            .margin_right(36)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..n as f64, 0f64..1.05f64)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("frame (0 = reset, 50×)")
            .y_desc("mean teacher p̄")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()?;
        chart.draw_series(DashedLineSeries::new(
            [(0.0, target), (n as f64, target)],
            8,
            6,
            BLACK.mix(0.5).stroke_width(1),
        ))?;
        for (c, q) in results.iter().enumerate() {
            let col = colour(c);
            let label = format!(
                "{} ({} episodes; frame 0: {:.3}, tail: {:.3})",
                q.controller, q.episodes, q.at_start, q.tail_mean
            );
            chart
                .draw_series(LineSeries::new(
                    q.curve.iter().enumerate().map(|(t, p)| (t as f64, *p)),
                    col.stroke_width(2),
                ))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::MiddleRight)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// One episode's ground track seen from above (east right, north up, equal scales): the
/// vehicle's path, the UAV's path, and the camera's footprint on the ground every `every`
/// frames for each controller in `episodes` (the same episode run by each: same seed, so the
/// same paths), with the vehicle's position at those frames.
///
/// # Errors
/// [`EvalError::Plot`] without episodes, for episodes with different seeds, `every` = 0, or
/// when drawing fails; [`EvalError::Io`].
pub fn ground_track(
    path: &Path,
    episodes: &[&EpisodeRecord],
    camera: &Intrinsics,
    every: u32,
) -> Result<()> {
    let Some(first) = episodes.first() else {
        return Err(plot_error(path, "no episode"));
    };
    if every == 0 {
        return Err(plot_error(
            path,
            "footprint interval must be at least 1 frame, got 0",
        ));
    }
    if let Some(e) = episodes.iter().find(|e| e.seed != first.seed) {
        return Err(plot_error(
            path,
            format!(
                "episodes differ: seed {} and {} (not the same episode)",
                first.seed, e.seed
            ),
        ));
    }
    let track = Track::of(episodes, camera, every);
    let title = format!(
        "Ground track: {} episode {} (seed {}), footprint every {every} frames",
        first.scenario, first.episode, first.seed
    );
    render(path, (900, 960), |root| track.draw(root, title))
}

/// What the ground-track figure draws: the vehicle's and the UAV's paths, the vehicle's
/// position every `every` frames, and each controller's footprints at those frames.
struct Track {
    vehicle: Vec<(f64, f64)>,
    uav: Vec<(f64, f64)>,
    marks: Vec<(f64, f64)>,
    /// footprints[controller] = the quadrilaterals, every `every` frames.
    footprints: Vec<Vec<Quad>>,
    names: Vec<String>,
}

impl Track {
    /// The track of `episodes` (the same episode run by each controller), seen by
    /// `camera`, with footprints every `every` frames.
    fn of(episodes: &[&EpisodeRecord], camera: &Intrinsics, every: u32) -> Self {
        let first = episodes[0];
        let vehicle: Vec<(f64, f64)> = first
            .steps
            .iter()
            .map(|s| (s.vehicle[0], s.vehicle[1]))
            .collect();
        let uav: Vec<(f64, f64)> = first.steps.iter().map(|s| (s.uav[0], s.uav[1])).collect();
        let footprints: Vec<Vec<Quad>> = episodes
            .iter()
            .map(|e| {
                e.steps
                    .iter()
                    .filter(|s| s.step % every == 0)
                    .filter_map(|s| {
                        let view = CameraView::new(
                            camera,
                            DVec3::from_array(s.uav),
                            &PtzPose {
                                pan_deg: s.pan_deg,
                                tilt_deg: s.tilt_deg,
                                roll_deg: s.roll_deg,
                                zoom: s.zoom,
                            },
                        );
                        view.footprint(0.0)
                            .map(|q| q.iter().map(|p| (p.x, p.y)).collect())
                    })
                    .collect()
            })
            .collect();
        let marks: Vec<(f64, f64)> = first
            .steps
            .iter()
            .filter(|s| s.step % every == 0)
            .map(|s| (s.vehicle[0], s.vehicle[1]))
            .collect();
        let names: Vec<String> = episodes.iter().map(|e| e.controller.clone()).collect();
        Track {
            vehicle,
            uav,
            marks,
            footprints,
            names,
        }
    }

    /// A square view (equal scales) of everything drawn, with a margin: (east, north).
    fn ranges(&self) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
        let all = self
            .vehicle
            .iter()
            .chain(&self.uav)
            .chain(self.footprints.iter().flatten().flatten());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (x, y) in all {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        let span = (x1 - x0).max(y1 - y0).max(10.0) * 1.08;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (
            cx - span / 2.0..cx + span / 2.0,
            cy - span / 2.0..cy + span / 2.0,
        )
    }

    /// Draws the track on `root` under `title`.
    fn draw(&self, root: &Canvas<'_>, title: String) -> DrawResult {
        let (xr, yr) = self.ranges();
        let (vehicle, uav, names) = (&self.vehicle, &self.uav, &self.names);
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 19))
            .margin(14)
            .margin_right(36)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(xr, yr)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .x_desc("east (m)")
            .y_desc("north (m)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()?;
        for (c, fps) in self.footprints.iter().enumerate() {
            let col = colour(c);
            let mut elements: Vec<DynElement<SVGBackend, (f64, f64)>> = Vec::new();
            for q in fps {
                elements.push(Polygon::new(q.clone(), col.mix(0.08).filled()).into_dyn());
                let mut ring = q.clone();
                ring.push(q[0]);
                elements.push(PathElement::new(ring, col.stroke_width(1)).into_dyn());
            }
            chart
                .draw_series(elements)?
                .label(format!("{} footprint", names[c]))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 14, y + 6)], col.stroke_width(2))
                });
        }
        chart
            .draw_series(LineSeries::new(
                vehicle.iter().copied(),
                BLACK.stroke_width(2),
            ))?
            .label("vehicle")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
        chart.draw_series(
            self.marks
                .iter()
                .map(|p| Circle::new(*p, 3, BLACK.filled())),
        )?;
        let uav_col = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(
                uav.iter().copied(),
                6,
                4,
                uav_col.stroke_width(2),
            ))?
            .label("UAV")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], uav_col.stroke_width(2))
            });
        if let (Some(v), Some(u)) = (vehicle.first(), uav.first()) {
            chart.draw_series([
                Text::new("vehicle start", *v, (FONT, 14).into_font()),
                Text::new("UAV start", *u, (FONT, 14).into_font()),
            ])?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}

//! The detector against the teacher in detail (issue 29, item 3), from the states the
//! detector read: calibration curves each way, the transfer probability function fitted to
//! both, the two by one factor at a time, and a map of where they disagree.
//!
//! The teacher's p̄ is the Johnson/ACQUIRE TTPF of the cycle ratio r = N/N50 scaled by the
//! visible fraction, so on a fully visible state r can be read back from p̄; both p̄ are
//! then fitted, the same way, with a logistic in ln r (the TTPF with a constant exponent):
//! its 50 % point r₅₀ (in units of the teacher's N50) and its slope E. The factors are those
//! the data set varies as it varies them (a marginal sweep, the others as the states have
//! them); haze is a function of the range in this world (one visibility), so the range
//! sweep is the haze sweep, and the probe strata (centred, in view, edge, lost) are the
//! off-centre sweep.

use std::fmt::Write as _;

use aerotrack_recognition::SampleKind;
use aerotrack_sim::teacher::ttpf;

use super::versus::StateRow;
use crate::names::RENDERED_DIR;
use crate::pages::text::text_table;

/// States whose teacher p̄ is within this of 0 or 1 are not read back to a cycle ratio
/// (the inverse is flat there).
const P_EDGE: f64 = 1e-4;

/// The cycle ratio r whose TTPF is `p` (bisection on ln r), or `None` near 0 or 1.
pub fn inverse_ratio(p: f64, e0: f64, e1: f64) -> Option<f64> {
    if !(P_EDGE..=1.0 - P_EDGE).contains(&p) {
        return None;
    }
    let (mut lo, mut hi) = (-12.0f64, 12.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if ttpf(libm::exp(mid), e0, e1) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(libm::exp(0.5 * (lo + hi)))
}

/// log σ(η), finite for every finite η.
fn log_sigmoid(eta: f64) -> f64 {
    if eta > 0.0 {
        -libm::log1p(libm::exp(-eta))
    } else {
        eta - libm::log1p(libm::exp(eta))
    }
}

/// A logistic σ(a + b·x) fitted to fractional targets `y` by maximum likelihood (Newton's
/// method with step halving); `None` when the data are degenerate.
pub fn logistic_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let loglik = |a: f64, b: f64| -> f64 {
        x.iter()
            .zip(y)
            .map(|(&x, &y)| {
                let ls = log_sigmoid(a + b * x);
                // log(1 − σ(η)) = log σ(η) − η
                y * ls + (1.0 - y) * (ls - (a + b * x))
            })
            .sum()
    };
    let (mut a, mut b) = (0.0, 1.0);
    let mut ll = loglik(a, b);
    for _ in 0..200 {
        let (mut g0, mut g1, mut h00, mut h01, mut h11) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (&x, &y) in x.iter().zip(y) {
            let mu = 1.0 / (1.0 + libm::exp(-(a + b * x)));
            let w = mu * (1.0 - mu);
            g0 += y - mu;
            g1 += (y - mu) * x;
            h00 += w;
            h01 += w * x;
            h11 += w * x * x;
        }
        let det = h00 * h11 - h01 * h01;
        if !(det.is_finite() && det > 1e-12) {
            return None;
        }
        let (da, db) = ((h11 * g0 - h01 * g1) / det, (h00 * g1 - h01 * g0) / det);
        let mut step = 1.0;
        let (na, nb, nl) = loop {
            let (na, nb) = (a + step * da, b + step * db);
            let nl = loglik(na, nb);
            if nl >= ll || step < 1e-6 {
                break (na, nb, nl);
            }
            step *= 0.5;
        };
        let converged = (na - a).abs() < 1e-10 && (nb - b).abs() < 1e-10;
        (a, b, ll) = (na, nb, nl);
        if converged {
            break;
        }
    }
    (a.is_finite() && b.is_finite()).then_some((a, b))
}

/// A TTPF with a constant exponent fitted to one p̄: its 50 % point and slope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TpfFit {
    /// The cycle ratio (in units of the teacher's N50) where the fitted p̄ is 0.5.
    pub r50: f64,
    /// The exponent E: the slope of the logit of p̄ in ln r.
    pub slope: f64,
}

/// Both p̄ fitted on the fully visible states whose teacher p̄ can be read back to a cycle
/// ratio: (teacher, detector, states used).
pub fn tpf_fits(rows: &[StateRow], e0: f64, e1: f64) -> (Option<TpfFit>, Option<TpfFit>, usize) {
    let (mut x, mut t, mut d) = (Vec::new(), Vec::new(), Vec::new());
    for r in rows.iter().filter(|r| r.visible >= 0.999) {
        if let Some(ratio) = inverse_ratio(r.teacher / r.visible, e0, e1) {
            x.push(libm::log(ratio));
            t.push(r.teacher);
            d.push(r.detector);
        }
    }
    let fit = |y: &[f64]| {
        logistic_fit(&x, y).map(|(a, b)| TpfFit {
            r50: libm::exp(-a / b),
            slope: b,
        })
    };
    (fit(&t), fit(&d), x.len())
}

/// Mean teacher p̄, mean `detector_p` and the share whose top box is the vehicle.
fn means(rows: &[&StateRow]) -> (f64, f64, f64) {
    let n = rows.len().max(1) as f64;
    let sum = |f: &dyn Fn(&StateRow) -> f64| rows.iter().map(|r| f(r)).sum::<f64>() / n;
    (
        sum(&|r| r.teacher),
        sum(&|r| r.detector),
        sum(&|r| f64::from(u8::from(r.top_is_vehicle))),
    )
}

/// Table rows of `rows` binned by `key` on `edges` (the last bin open above).
fn binned(
    rows: &[&StateRow],
    key: fn(&StateRow) -> f64,
    edges: &[f64],
    unit: &str,
) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (k, &lo) in edges.iter().enumerate() {
        let hi = edges.get(k + 1).copied();
        let of: Vec<&StateRow> = rows
            .iter()
            .copied()
            .filter(|r| key(r) >= lo && hi.is_none_or(|h| key(r) < h))
            .collect();
        let label = match hi {
            Some(h) => format!("{lo}–{h}{unit}"),
            None => format!("{lo}{unit} and more"),
        };
        if of.is_empty() {
            out.push(vec![
                label,
                "0".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
            ]);
            continue;
        }
        let (t, d, v) = means(&of);
        out.push(vec![
            label,
            of.len().to_string(),
            format!("{t:.3}"),
            format!("{d:.3}"),
            format!("{:+.3}", d - t),
            format!("{v:.3}"),
        ]);
    }
    out
}

const SWEEP_HEADERS: [&str; 6] = [
    "bin",
    "n",
    "teacher p̄",
    "`detector_p`",
    "difference",
    "the top box is the vehicle",
];

/// The map's zoom bands and range bands.
const MAP_ZOOMS: [f64; 7] = [1.0, 25.0, 45.0, 55.0, 100.0, 200.0, 350.0];
const MAP_RANGES: [f64; 5] = [0.0, 400.0, 450.0, 500.0, 550.0];

/// The disagreement map's CSV: per (zoom band, range band) of the tracking and probe
/// states in view, n, both means and their difference.
pub fn map_csv(rows: &[StateRow]) -> String {
    let mut out =
        String::from("zoom_lo,zoom_hi,range_lo_m,range_hi_m,n,teacher_p,detector_p,difference\n");
    for (zi, &zlo) in MAP_ZOOMS.iter().enumerate() {
        let zhi = MAP_ZOOMS.get(zi + 1).copied().unwrap_or(401.0);
        for (ri, &rlo) in MAP_RANGES.iter().enumerate() {
            let rhi = MAP_RANGES.get(ri + 1).copied().unwrap_or(f64::INFINITY);
            let of: Vec<&StateRow> = in_view(rows)
                .filter(|r| r.zoom >= zlo && r.zoom < zhi && r.range_m >= rlo && r.range_m < rhi)
                .collect();
            let (t, d, _) = means(&of);
            let cells = if of.is_empty() {
                ",,".to_string()
            } else {
                format!("{t:.4},{d:.4},{:.4}", d - t)
            };
            let _ = writeln!(
                out,
                "{zlo},{zhi},{rlo},{},{},{cells}",
                if rhi.is_finite() {
                    rhi.to_string()
                } else {
                    "inf".into()
                },
                of.len()
            );
        }
    }
    out
}

/// The states with the vehicle at least half in view (every stratum).
fn in_view(rows: &[StateRow]) -> impl Iterator<Item = &StateRow> {
    rows.iter().filter(|r| r.visible >= 0.5)
}

/// The section: calibration both ways, the TTPF fits, the sweeps and the map.
pub fn section(p: &mut String, rows: &[StateRow], e0: f64, e1: f64) {
    let all: Vec<&StateRow> = rows.iter().collect();
    let deciles: Vec<f64> = (0..10).map(|k| f64::from(k) / 10.0).collect();
    let _ = writeln!(
        p,
        "### Calibration curves\n\nThe states binned by the teacher's p̄, each bin's mean `detector_p` beside it (where the detector reads the vehicle as the teacher would, the two means agree), and binned by `detector_p`, each bin's teacher p̄ and the share of its states whose top box is the vehicle (the detector's own reliability on these states):\n"
    );
    let mut by_teacher = binned(&all, |r| r.teacher, &deciles, "");
    by_teacher
        .iter_mut()
        .for_each(|r| r[0] = format!("teacher p̄ {}", r[0]));
    let mut by_detector = binned(&all, |r| r.detector, &deciles, "");
    by_detector
        .iter_mut()
        .for_each(|r| r[0] = format!("`detector_p` {}", r[0]));
    by_teacher.extend(by_detector);
    let _ = writeln!(p, "{}", text_table(&SWEEP_HEADERS, &by_teacher));
    let (teacher, detector, n) = tpf_fits(rows, e0, e1);
    let show = |f: Option<TpfFit>| {
        f.map_or("— (no fit)".into(), |f| {
            format!("r₅₀ {:.3}, E {:.2}", f.r50, f.slope)
        })
    };
    let _ = writeln!(
        p,
        "### The transfer probability function\n\nOn the {n} fully visible states whose teacher p̄ is within ({P_EDGE}, 1 − {P_EDGE}), the cycle ratio r = N/N50 read back from the teacher's p̄ (its TTPF, E = {e0} + {e1}·r: 50 % at r = 1, slope {:.1} there), and each p̄ fitted with σ(E·ln(r/r₅₀)) by maximum likelihood: the teacher {}; the detector {}. The window is the teacher's transition (r from about 0.03 to 5), so the detector's fit is of its p̄ there only. A 50 % point below 1 is a detector that recognises the vehicle with fewer pixels on it than the teacher asks for; a smaller E, one that changes its mind over a wider range of resolutions.\n",
        e0 + e1,
        show(teacher),
        show(detector)
    );
    let tracking: Vec<&StateRow> = rows
        .iter()
        .filter(|r| r.kind == SampleKind::Tracking)
        .collect();
    let _ = writeln!(
        p,
        "### One factor at a time\n\nThe tracking states binned by one factor, the others as the data set has them (a marginal sweep, not a controlled one); haze is a function of the range in this world, so the range is also the haze sweep, and the strata of the summary table by kind of state (centred, in view, edge, lost) are the off-centre sweep. Occlusion and clipping: the share of the vehicle visible (hidden or outside the image), over every stratum with any of it visible.\n"
    );
    let mut sweeps = Vec::new();
    for (name, key, edges, unit) in [
        (
            "range",
            (|r: &StateRow| r.range_m) as fn(&StateRow) -> f64,
            &MAP_RANGES[..],
            " m",
        ),
        (
            "motion blur",
            |r: &StateRow| r.blur_px,
            &[0.0, 0.02, 0.05, 0.1, 0.2, 0.4][..],
            " px",
        ),
    ] {
        for mut row in binned(&tracking, key, edges, unit) {
            row[0] = format!("{name} {}", row[0]);
            sweeps.push(row);
        }
    }
    let visible: Vec<&StateRow> = rows.iter().filter(|r| r.visible > 0.0).collect();
    for mut row in binned(&visible, |r| r.visible, &[0.0, 0.25, 0.5, 0.75, 0.99], "") {
        row[0] = format!("visible {}", row[0]);
        sweeps.push(row);
    }
    let _ = writeln!(p, "{}", text_table(&SWEEP_HEADERS, &sweeps));
    let _ = writeln!(
        p,
        "### Where they disagree\n\nThe mean of `detector_p` − teacher p̄ over the states with the vehicle at least half in view, by zoom (rows) and range (columns), n in brackets ([{RENDERED_DIR}/disagreement.csv]({RENDERED_DIR}/disagreement.csv)):\n"
    );
    let mut headers = vec!["zoom".to_string()];
    for (ri, &rlo) in MAP_RANGES.iter().enumerate() {
        headers.push(match MAP_RANGES.get(ri + 1) {
            Some(h) => format!("{rlo}–{h} m"),
            None => format!("{rlo} m and more"),
        });
    }
    let mut table = Vec::new();
    for (zi, &zlo) in MAP_ZOOMS.iter().enumerate() {
        let zhi = MAP_ZOOMS.get(zi + 1).copied().unwrap_or(401.0);
        let mut row = vec![format!("{zlo}–{zhi}×")];
        for (ri, &rlo) in MAP_RANGES.iter().enumerate() {
            let rhi = MAP_RANGES.get(ri + 1).copied().unwrap_or(f64::INFINITY);
            let of: Vec<&StateRow> = in_view(rows)
                .filter(|r| r.zoom >= zlo && r.zoom < zhi && r.range_m >= rlo && r.range_m < rhi)
                .collect();
            row.push(if of.is_empty() {
                "—".into()
            } else {
                let (t, d, _) = means(&of);
                format!("{:+.2} ({})", d - t, of.len())
            });
        }
        table.push(row);
    }
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    let _ = writeln!(p, "{}", text_table(&refs, &table));
}

/// Neighbours of the nearest-neighbour estimate.
pub const KNN_K: usize = 16;

/// The validation MAE of a `k`-nearest-neighbour regression of `labels` (one per sample of
/// `data`) on the SRM's own inputs: the four state features z-scored over the training
/// states (the SRM's normalisation) and the flag f, a neighbour's label averaged with equal
/// weight, each validation state's neighbours among the training states. A model-free
/// estimate of how well any function of the SRM's inputs can predict the labels; `None`
/// for a split without training or validation states.
pub fn knn_mae(
    data: &aerotrack_recognition::Dataset,
    labels: &[f64],
    split: &aerotrack_recognition::Split,
    k: usize,
) -> Option<f64> {
    if split.train.is_empty() || split.val.is_empty() || k == 0 {
        return None;
    }
    let inputs = split.train.iter().map(|&i| &data.samples[i].input);
    let norm = aerotrack_recognition::Normalization::fit(inputs).ok()?;
    let features = |i: usize| {
        let x = &data.samples[i].input;
        let raw = [x.range_m, x.aspect_deg, x.tilt_deg, x.zoom];
        // a different detector flag is farther than any difference of the state
        std::array::from_fn::<f64, 5, _>(|j| {
            if j < 4 {
                (raw[j] - norm.mean[j]) / norm.std[j]
            } else {
                10.0 * x.flag
            }
        })
    };
    let train: Vec<([f64; 5], f64)> = split
        .train
        .iter()
        .map(|&i| (features(i), labels[i]))
        .collect();
    let k = k.min(train.len());
    let mut total = 0.0;
    let mut dist: Vec<(f64, f64)> = Vec::with_capacity(train.len());
    for &v in &split.val {
        let q = features(v);
        dist.clear();
        dist.extend(train.iter().map(|(f, y)| {
            let d: f64 = f.iter().zip(&q).map(|(a, b)| (a - b) * (a - b)).sum();
            (d, *y)
        }));
        dist.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
        let mean = dist[..k].iter().map(|(_, y)| y).sum::<f64>() / k as f64;
        total += (mean - labels[v]).abs();
    }
    Some(total / split.val.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ttpf_is_read_back_to_its_ratio() {
        for r in [0.2, 0.7, 1.0, 1.9, 3.0] {
            let p = ttpf(r, 2.7, 0.7);
            let back = inverse_ratio(p, 2.7, 0.7).unwrap();
            assert!((back / r - 1.0).abs() < 1e-9, "{r} → {p} → {back}");
        }
        assert_eq!(inverse_ratio(0.0, 2.7, 0.7), None);
        assert_eq!(inverse_ratio(1.0, 2.7, 0.7), None);
    }

    #[test]
    fn a_logistic_is_fitted_back_from_its_own_values() {
        let x: Vec<f64> = (0..200).map(|k| -3.0 + 0.03 * f64::from(k)).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|&x| 1.0 / (1.0 + libm::exp(-(0.4 + 2.5 * x))))
            .collect();
        let (a, b) = logistic_fit(&x, &y).unwrap();
        assert!((a - 0.4).abs() < 1e-6 && (b - 2.5).abs() < 1e-6, "{a} {b}");
        // the 50 % point of σ(E·ln(r/r50)) comes out as e^(−a/b)
        assert!(
            logistic_fit(&[1.0, 1.0], &[0.5, 0.5]).is_none(),
            "one x: degenerate"
        );
    }
}

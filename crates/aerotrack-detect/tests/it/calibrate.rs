//! Platt scaling recovers a known logistic relation; the calibration error tells a calibrated
//! score from a raw one.

use aerotrack_detect::calibrate::{KNOTS, Platt, ZoomCalibration, expected_calibration_error};
use aerotrack_detect::math::sigmoid;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Scores uniform in (0, 1), each a true positive with probability σ(2·logit(s) − 0.5).
fn drawn(n: usize) -> (Vec<f64>, Vec<bool>) {
    let mut rng = Pcg64::seed_from_u64(11);
    let scores: Vec<f64> = (0..n).map(|_| rng.random_range(0.001..0.999)).collect();
    let labels = scores
        .iter()
        .map(|&s| {
            let z = 2.0 * libm::log(s / (1.0 - s)) - 0.5;
            rng.random::<f64>() < sigmoid(z)
        })
        .collect();
    (scores, labels)
}

#[test]
fn the_fit_recovers_the_relation_and_calibrates() {
    let (s, y) = drawn(20_000);
    let p = Platt::fit(&s, &y);
    assert!((p.a - 2.0).abs() < 0.1 && (p.b + 0.5).abs() < 0.1, "{p:?}");
    assert!(p.log_likelihood(&s, &y) > Platt::IDENTITY.log_likelihood(&s, &y));
    let (s2, y2) = {
        let (a, b) = drawn(40_000);
        (a[20_000..].to_vec(), b[20_000..].to_vec())
    };
    let calibrated: Vec<f64> = s2.iter().map(|&v| p.apply(v)).collect();
    let after = expected_calibration_error(&calibrated, &y2, 10);
    let before = expected_calibration_error(&s2, &y2, 10);
    assert!(after < 0.02, "calibrated ECE {after}");
    assert!(before > 0.05, "raw ECE {before}");
    assert_eq!(Platt::fit(&s, &y), p, "the same inputs, the same fit");
}

#[test]
fn one_class_or_no_input_leaves_the_identity() {
    assert_eq!(Platt::fit(&[0.2, 0.9], &[true, true]), Platt::IDENTITY);
    assert_eq!(Platt::fit(&[], &[]), Platt::IDENTITY);
    assert_eq!(expected_calibration_error(&[], &[], 10), 0.0);
    // a probability that is the label's frequency in its bin has no error
    let e = expected_calibration_error(&[0.5, 0.5], &[true, false], 10);
    assert!(e.abs() < 1e-12, "{e}");
}

/// Scores uniform in (0, 1) at zooms log-uniform in 1–400×, each the vehicle with
/// probability σ(1.5·x − 1 + 2u + 0.5·x·u + 3(u − u₂₀)₊ − 4(u − u₃₀)₊) (x the score's
/// logit, u = log₂(z/50)/3, u_k that of k×): an offset that rises sharply between 20× and
/// 30× and levels off.
fn drawn_with_zoom(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let u_of = |z: f64| libm::log2(z / 50.0) / 3.0;
    let (mut s, mut z, mut y) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n {
        let score: f64 = rng.random_range(0.001..0.999);
        let zoom = libm::exp(rng.random_range(0.0..libm::log(400.0)));
        let (x, u) = (libm::log(score / (1.0 - score)), u_of(zoom));
        let knee = 3.0 * (u - u_of(20.0)).max(0.0) - 4.0 * (u - u_of(30.0)).max(0.0);
        let p = sigmoid(1.5 * x - 1.0 + 2.0 * u + 0.5 * x * u + knee);
        s.push(score);
        z.push(zoom);
        y.push(rng.random::<f64>() < p);
    }
    (s, z, y)
}

#[test]
fn the_zoom_calibration_recovers_a_zoom_dependent_relation() {
    let (s, z, y) = drawn_with_zoom(40_000, 5);
    let c = ZoomCalibration::fit(&s, &z, &y);
    let want = [-1.0, 1.5, 2.0, 0.5, 0.0, 3.0, -4.0, 0.0, 0.0, 0.0];
    let mut got = vec![c.bias, c.score, c.zoom, c.score_by_zoom];
    got.extend(c.hinges);
    assert_eq!(c.hinges.len(), KNOTS.len());
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 0.6, "{c:?}");
    }
    assert!(c.log_likelihood(&s, &z, &y) > ZoomCalibration::IDENTITY.log_likelihood(&s, &z, &y));
    assert_eq!(
        ZoomCalibration::fit(&s, &z, &y),
        c,
        "the same inputs, the same fit"
    );
    // one Platt scaling over every zoom is worse on held-out draws; the zoom calibration is
    // calibrated at both ends of the zoom range and across the knee
    let (s2, z2, y2) = drawn_with_zoom(40_000, 6);
    let platt = Platt::fit(&s, &y);
    for (lo, hi) in [(1.0, 5.0), (20.0, 45.0), (200.0, 400.0)] {
        let idx: Vec<usize> = (0..s2.len())
            .filter(|&i| z2[i] >= lo && z2[i] < hi)
            .collect();
        let truth: Vec<bool> = idx.iter().map(|&i| y2[i]).collect();
        let by_zoom: Vec<f64> = idx.iter().map(|&i| c.apply(s2[i], z2[i])).collect();
        let one: Vec<f64> = idx.iter().map(|&i| platt.apply(s2[i])).collect();
        let (e_zoom, e_one) = (
            expected_calibration_error(&by_zoom, &truth, 10),
            expected_calibration_error(&one, &truth, 10),
        );
        assert!(
            e_zoom < 0.03 && e_one > 2.0 * e_zoom,
            "{lo}-{hi}x: {e_zoom} vs {e_one}"
        );
    }
}

#[test]
fn the_zoom_calibration_stays_finite_on_one_class_and_one_zoom() {
    // never the vehicle: a small probability, Platt's 1/(N + 2), not 0 and not the identity
    let s = vec![0.2, 0.5, 0.9, 0.7];
    let c = ZoomCalibration::fit(&s, &[3.0; 4], &[false; 4]);
    for &v in &s {
        let p = c.apply(v, 3.0);
        assert!(p > 0.0 && p < 0.25, "{p}");
    }
    // separable labels at one zoom: finite weights, the order of the scores kept
    let y = [false, false, true, true];
    let c = ZoomCalibration::fit(&[0.1, 0.2, 0.8, 0.9], &[50.0; 4], &y);
    assert!(c.score.is_finite() && c.score > 0.0, "{c:?}");
    assert!(c.apply(0.9, 50.0) > c.apply(0.1, 50.0));
    assert_eq!(
        ZoomCalibration::fit(&[], &[], &[]),
        ZoomCalibration::IDENTITY
    );
    assert_eq!(ZoomCalibration::IDENTITY.apply(0.3, 7.0), 0.3);
}

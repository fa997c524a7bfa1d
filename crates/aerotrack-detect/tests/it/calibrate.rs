//! Platt scaling recovers a known logistic relation; the calibration error tells a calibrated
//! score from a raw one.

use aerotrack_detect::calibrate::{Platt, expected_calibration_error};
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

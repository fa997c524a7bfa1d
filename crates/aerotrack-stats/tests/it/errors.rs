//! Bad input gives a clear error naming the field and what was expected; nothing panics.

use aerotrack_stats::{
    CliffOptions, Error, Method, SkOptions, WilcoxonOptions, cliff_delta, cohen_d, sk_esd, wilcoxon,
};

#[track_caller]
fn check_message(err: Error, parts: &[&str]) {
    let text = err.to_string();
    for p in parts {
        assert!(text.contains(p), "message {text:?} lacks {p:?}");
    }
}

#[test]
fn wilcoxon_mismatched_lengths() {
    let e = wilcoxon(&[1.0, 2.0], Some(&[1.0]), &WilcoxonOptions::default()).unwrap_err();
    assert!(matches!(
        e,
        Error::LengthMismatch {
            left_len: 2,
            right_len: 1,
            ..
        }
    ));
    check_message(e, &["x", "y", "same length", "2", "1"]);
}

#[test]
fn wilcoxon_non_finite() {
    let e = wilcoxon(&[1.0, f64::NAN], None, &WilcoxonOptions::default()).unwrap_err();
    check_message(e, &["x[1]", "finite", "NaN"]);
    let e = wilcoxon(
        &[1.0, 2.0],
        Some(&[0.0, f64::INFINITY]),
        &WilcoxonOptions::default(),
    )
    .unwrap_err();
    check_message(e, &["y[1]", "finite", "inf"]);
}

#[test]
fn wilcoxon_empty() {
    // Every difference zero is not an error (it gives scipy's answer: tests/it/all_zero.rs);
    // no differences at all is.
    let e = wilcoxon(&[], None, &WilcoxonOptions::default()).unwrap_err();
    assert!(matches!(
        e,
        Error::TooFewSamples {
            needed: 1,
            got: 0,
            ..
        }
    ));
    check_message(e, &["x needs at least 1 values, got 0"]);
    let e = wilcoxon(&[], Some(&[]), &WilcoxonOptions::default()).unwrap_err();
    assert!(matches!(e, Error::TooFewSamples { got: 0, .. }));
}

#[test]
fn wilcoxon_exact_refuses_huge_work() {
    // Signs alternate, so W⁺ sits mid-distribution and the whole distribution is needed.
    let d: Vec<f64> = (1..=6000)
        .map(|i| if i % 2 == 0 { i as f64 } else { -(i as f64) })
        .collect();
    let options = WilcoxonOptions {
        method: Method::Exact,
        ..Default::default()
    };
    let e = wilcoxon(&d, None, &options).unwrap_err();
    check_message(e, &["method", "asymptotic", "n = 6000"]);
}

#[test]
fn wilcoxon_exact_large_n_tail_is_fast_and_close_to_normal() {
    // n = 3000 with a statistic far in the tail: only the tail of the DP is needed.
    let d: Vec<f64> = (1..=3000)
        .map(|i| if i % 10 == 0 { -(i as f64) } else { i as f64 })
        .collect();
    let exact = wilcoxon(
        &d,
        None,
        &WilcoxonOptions {
            method: Method::Exact,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(exact.pvalue, 0.0, "far tail underflows to 0 (p < 1e-300)");
    // A moderate n, statistic near the centre: exact and asymptotic agree closely.
    let d: Vec<f64> = (1..=400)
        .map(|i| {
            if i % 2 == 0 {
                i as f64
            } else {
                -(i as f64) + 0.5
            }
        })
        .collect();
    let exact = wilcoxon(
        &d,
        None,
        &WilcoxonOptions {
            method: Method::Exact,
            ..Default::default()
        },
    )
    .unwrap();
    let asym = wilcoxon(
        &d,
        None,
        &WilcoxonOptions {
            method: Method::Asymptotic,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        (exact.pvalue - asym.pvalue).abs() < 2e-3,
        "{} vs {}",
        exact.pvalue,
        asym.pvalue
    );
}

#[test]
fn cliff_too_few_and_bad_level() {
    let e = cliff_delta(&[1.0], &[1.0, 2.0], &CliffOptions::default()).unwrap_err();
    check_message(e, &["x needs at least 2 values, got 1"]);
    let options = CliffOptions {
        conf_level: 1.5,
        ..Default::default()
    };
    let e = cliff_delta(&[1.0, 2.0], &[1.0, 2.0], &options).unwrap_err();
    check_message(e, &["conf_level", "[0.5, 0.9999]", "1.5"]);
    // one number form in every message: the shortest that reads back
    let options = CliffOptions {
        conf_level: 1e-300,
        ..Default::default()
    };
    let e = cliff_delta(&[1.0, 2.0], &[1.0, 2.0], &options).unwrap_err();
    let text = e.to_string();
    assert!(text.ends_with("got 1e-300"), "{text}");
}

#[test]
fn cohen_constant_samples() {
    let e = cohen_d(&[1.0, 1.0], &[1.0, 1.0]).unwrap_err();
    check_message(e, &["pooled standard deviation is zero"]);
}

#[test]
fn sk_esd_bad_inputs() {
    let e = sk_esd(
        &[("A", vec![1.0, 2.0]), ("A", vec![3.0, 4.0])],
        &SkOptions::default(),
    )
    .unwrap_err();
    check_message(e, &["\"A\" twice"]);
    let e = sk_esd(
        &[("A", vec![1.0]), ("B", vec![3.0, 4.0])],
        &SkOptions::default(),
    )
    .unwrap_err();
    check_message(e, &["treatments[\"A\"] needs at least 2 values, got 1"]);
    let e = sk_esd(&[("A", vec![1.0, f64::NAN])], &SkOptions::default()).unwrap_err();
    check_message(e, &["treatments[\"A\"][1] must be finite"]);
    let none: [(&str, Vec<f64>); 0] = [];
    assert!(sk_esd(&none, &SkOptions::default()).is_err());
    let options = SkOptions {
        alpha: 0.0,
        ..Default::default()
    };
    let e = sk_esd(&[("A", vec![1.0, 2.0])], &options).unwrap_err();
    check_message(e, &["alpha", "(0, 1)"]);
}

#[test]
fn sk_esd_single_treatment_and_constant_treatments() {
    let r = sk_esd(&[("only", vec![1.0, 2.0])], &SkOptions::default()).unwrap();
    assert_eq!(r.ranks["only"], 1);
    assert!(r.trace.is_empty());
    // Constant treatments: equal ones merge (identical), different ones split (d = ±∞).
    let r = sk_esd(
        &[
            ("a", vec![1.0, 1.0]),
            ("b", vec![1.0, 1.0]),
            ("c", vec![0.0, 0.0]),
        ],
        &SkOptions::default(),
    )
    .unwrap();
    assert_eq!((r.ranks["a"], r.ranks["b"], r.ranks["c"]), (1, 1, 2));
}

#[test]
fn wilcoxon_overflowing_difference_names_x_minus_y() {
    let e = wilcoxon(
        &[f64::MAX, 1.0],
        Some(&[-f64::MAX, 0.0]),
        &WilcoxonOptions::default(),
    )
    .unwrap_err();
    check_message(e, &["x - y[0]", "finite"]);
}

#[test]
fn sk_esd_np_all_values_identical_is_one_group() {
    let options = SkOptions {
        version: aerotrack_stats::SkVersion::Np,
        ..Default::default()
    };
    let r = sk_esd(
        &[("a", vec![2.0, 2.0]), ("b", vec![2.0, 2.0, 2.0])],
        &options,
    )
    .unwrap();
    assert_eq!((r.ranks["a"], r.ranks["b"]), (1, 1));
    assert_eq!(r.trace[0].split_scores, vec![0.0]);
}

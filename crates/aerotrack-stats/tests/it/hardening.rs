//! Inputs a careless or unkind caller sends: a line that is not UTF-8 in the JSON service,
//! samples at the ends of f64's range for Cohen's d, a treatment given twice, a CSV with a
//! byte-order mark, and a huge unknown value echoed in an error.

use aerotrack_stats::json::{MAX_ERROR, serve};
use aerotrack_stats::{Magnitude, cohen_d, read_wide_csv};
use serde_json::Value;

fn served(input: &[u8]) -> Vec<Value> {
    let mut out = Vec::new();
    serve(input, &mut out).unwrap();
    String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn a_line_that_is_not_utf8_gets_an_error_and_the_service_goes_on() {
    let mut input = b"\xff\xfe{\"test\":\"cohen_d\"}\n".to_vec();
    input.extend_from_slice(br#"{"test":"cohen_d","x":[1,2,3],"y":[2,3,4]}"#);
    input.push(b'\n');
    let r = served(&input);
    assert_eq!(r.len(), 2, "{r:?}");
    let e = r[0]["error"].as_str().unwrap();
    assert!(e.contains("line 1 is not UTF-8"), "{e}");
    assert_eq!(r[1]["estimate"], -1.0);
}

#[test]
fn cohen_d_keeps_its_value_for_samples_near_the_ends_of_the_range() {
    // d is scale-free: (1.5e200 − 1.5) / 0.5e200 = 3, where the squares overflow
    let d = cohen_d(&[1e200, 2e200], &[1.0, 2.0]).unwrap();
    assert!((d.estimate - 3.0).abs() < 1e-12, "{d:?}");
    assert_eq!(d.magnitude, Magnitude::Large);
    // near f64::MAX the sums overflow; the same samples scaled down give the same d
    let (x, y) = ([1e308, 1.5e308, 1.7e308], [1e307, 2e307, 9e307]);
    let big = cohen_d(&x, &y).unwrap();
    let small = cohen_d(&x.map(|v| v * 1e-300), &y.map(|v| v * 1e-300)).unwrap();
    assert!(big.estimate.is_finite());
    assert!((big.estimate - small.estimate).abs() < 1e-9 * small.estimate.abs());
    assert_eq!(big.magnitude, small.magnitude);
    // tiny samples: the variances underflow to zero without the scaling
    let tiny = cohen_d(
        &x.map(|v| v * 1e-300 * 1e-300),
        &y.map(|v| v * 1e-300 * 1e-300),
    )
    .unwrap();
    assert!((tiny.estimate - small.estimate).abs() < 1e-9 * small.estimate.abs());
    // ordinary samples keep their bits (the scaling is exact and not applied)
    let plain = cohen_d(&[1.0, 2.0, 4.0], &[2.0, 3.0, 7.0]).unwrap();
    let scaled = cohen_d(&[1e200, 2e200, 4e200], &[2e200, 3e200, 7e200]).unwrap();
    assert!((plain.estimate - scaled.estimate).abs() < 1e-12);
}

#[test]
fn a_treatment_given_twice_is_an_error() {
    let r = served(br#"{"test":"sk_esd","treatments":{"A":[1,2,3],"B":[4,5,6],"A":[7,8,9]}}"#);
    let e = r[0]["error"].as_str().unwrap();
    assert!(e.contains("\"A\" appears twice"), "{e}");
}

#[test]
fn a_byte_order_mark_is_not_part_of_the_first_name() {
    let cols = read_wide_csv("\u{feff}alpha,beta\n1,2\n3,4\n").unwrap();
    assert_eq!(cols[0].0, "alpha");
    assert_eq!(cols[0].1, vec![1.0, 3.0]);
}

#[test]
fn a_huge_unknown_test_is_not_echoed_in_full() {
    let name = "x".repeat(1 << 20);
    let line = format!("{{\"test\":\"{name}\"}}\n");
    let r = served(line.as_bytes());
    let e = r[0]["error"].as_str().unwrap();
    assert!(e.len() < MAX_ERROR + 100, "{} bytes", e.len());
    assert!(
        e.contains("unknown variant") && e.contains("more bytes"),
        "{}",
        &e[..200]
    );
}

//! The Wilcoxon test when every difference is zero, against scipy 1.17.1's answers in
//! `tests/data/wilcoxon-all-zero.json`: every zero method, alternative, method and
//! correction for n = 1, 5, 13, 14 and 51 (so `auto` resolves both ways). Each run is
//! checked through the Rust API (as differences and as identical paired samples) and
//! through the JSON line protocol, where a NaN p-value or z must be `null`.

use std::sync::OnceLock;

use aerotrack_stats::json::{Request, handle, handle_line};
use aerotrack_stats::{
    Alternative, Method, ResolvedMethod, WilcoxonOptions, WilcoxonResult, ZeroMethod, wilcoxon,
};
use serde_json::Value;

/// The combinations each n must cover: 3 zero methods × 3 alternatives × 4 methods × 2
/// corrections.
const COMBINATIONS: usize = 72;

/// The sample sizes of the data file.
const SIZES: &[usize] = &[1, 5, 13, 14, 51];

fn data() -> &'static Value {
    static DATA: OnceLock<Value> = OnceLock::new();
    DATA.get_or_init(|| {
        serde_json::from_str(include_str!("../data/wilcoxon-all-zero.json"))
            .expect("wilcoxon-all-zero.json is valid JSON")
    })
}

/// One run of the data file: the call and scipy's answer (`None` for NaN).
struct Run {
    n: usize,
    options: WilcoxonOptions,
    /// The option names as the JSON protocol spells them.
    names: [String; 3],
    statistic: f64,
    pvalue: Option<f64>,
    /// `None`: scipy gave no z (not asymptotic); `Some(None)`: z is NaN.
    zstatistic: Option<Option<f64>>,
}

impl Run {
    fn context(&self) -> String {
        format!(
            "n = {} {} {} {} correction {}",
            self.n, self.names[0], self.names[1], self.names[2], self.options.correction
        )
    }

    /// What `auto` resolves to in scipy 1.17: every difference is a zero, so never exact;
    /// permutation for n ≤ 13, asymptotic above.
    fn resolved(&self) -> ResolvedMethod {
        match self.options.method {
            Method::Auto if self.n <= 13 => ResolvedMethod::Permutation,
            Method::Auto | Method::Asymptotic => ResolvedMethod::Asymptotic,
            Method::Exact => ResolvedMethod::Exact,
            Method::Permutation => ResolvedMethod::Permutation,
        }
    }
}

fn runs() -> Vec<Run> {
    let runs = data()["runs"].as_array().expect("runs array");
    runs.iter()
        .map(|r| {
            let text = |key: &str| r[key].as_str().expect(key).to_owned();
            let (zm, alt, m) = (text("zero_method"), text("alternative"), text("method"));
            let options = WilcoxonOptions {
                zero_method: match zm.as_str() {
                    "wilcox" => ZeroMethod::Wilcox,
                    "pratt" => ZeroMethod::Pratt,
                    "zsplit" => ZeroMethod::Zsplit,
                    other => panic!("zero_method {other}"),
                },
                correction: r["correction"].as_bool().expect("correction"),
                alternative: match alt.as_str() {
                    "two-sided" => Alternative::TwoSided,
                    "less" => Alternative::Less,
                    "greater" => Alternative::Greater,
                    other => panic!("alternative {other}"),
                },
                method: match m.as_str() {
                    "auto" => Method::Auto,
                    "exact" => Method::Exact,
                    "asymptotic" => Method::Asymptotic,
                    "permutation" => Method::Permutation,
                    other => panic!("method {other}"),
                },
            };
            Run {
                n: r["n"].as_u64().expect("n") as usize,
                options,
                names: [zm, alt, m],
                statistic: r["statistic"].as_f64().expect("statistic is never NaN"),
                pvalue: r["pvalue"].as_f64(),
                zstatistic: r.get("zstatistic").map(Value::as_f64),
            }
        })
        .collect()
}

#[test]
fn the_data_covers_every_combination() {
    let runs = runs();
    for &n in SIZES {
        let count = runs.iter().filter(|r| r.n == n).count();
        // scipy refuses a permutation test of one observation: n = 1 lacks auto and
        // permutation (2 of the 4 methods).
        let want = if n == 1 {
            COMBINATIONS / 2
        } else {
            COMBINATIONS
        };
        assert_eq!(count, want, "runs for n = {n}");
    }
    assert_eq!(
        runs.len(),
        (SIZES.len() - 1) * COMBINATIONS + COMBINATIONS / 2
    );
    // The cases this change is about are in the data: NaN for wilcox and pratt under the
    // asymptotic method, p = 1 for zsplit two-sided.
    assert!(runs.iter().any(|r| r.pvalue.is_none()));
    assert!(
        runs.iter()
            .any(|r| r.names[0] == "zsplit" && r.pvalue == Some(1.0))
    );
}

#[track_caller]
fn check_pvalue(got: f64, want: Option<f64>, exact: bool, what: &str) {
    match want {
        None => assert!(got.is_nan(), "{what}: p = {got}, want NaN"),
        Some(w) if exact => assert_eq!(got, w, "{what}"),
        Some(w) => assert!(
            ((got - w) / w).abs() <= 1e-12,
            "{what}: p = {got:e}, want {w:e}"
        ),
    }
}

fn check_result(run: &Run, r: &WilcoxonResult, what: &str) {
    let n = run.n;
    assert_eq!(r.statistic, run.statistic, "{what}: statistic");
    assert_eq!(r.method, run.resolved(), "{what}: resolved method");
    // Exact and permutation p-values for n ≤ 50 are dyadic rationals: bit for bit.
    let exact = r.method != ResolvedMethod::Asymptotic && n <= 50;
    check_pvalue(r.pvalue, run.pvalue, exact, what);
    // Rank sums and counts follow from the zero method alone.
    let (w, used) = match run.options.zero_method {
        ZeroMethod::Wilcox => (0.0, 0),
        ZeroMethod::Pratt => (0.0, n),
        ZeroMethod::Zsplit => ((n * (n + 1)) as f64 / 4.0, n),
    };
    assert_eq!((r.r_plus, r.r_minus), (w, w), "{what}: rank sums");
    assert_eq!((r.n_zero, r.n_used), (n, used), "{what}: counts");
    assert_eq!(
        r.z.is_some(),
        r.method == ResolvedMethod::Asymptotic,
        "{what}: z only for asymptotic"
    );
    if let Some(want) = run.zstatistic {
        let got = r
            .zstatistic(run.options.alternative)
            .unwrap_or_else(|| panic!("{what}: no zstatistic"));
        match want {
            None => assert!(got.is_nan(), "{what}: zstatistic {got}, want NaN"),
            // scipy's −|z| two-sided is −0.0 here: the sign of the zero must match too.
            Some(w) if w == 0.0 => assert_eq!(got.to_bits(), w.to_bits(), "{what}: z"),
            Some(w) => assert!(((got - w) / w).abs() <= 1e-12, "{what}: z {got}, want {w}"),
        }
    }
}

#[test]
fn every_run_matches_scipy_through_the_rust_api() {
    for run in runs() {
        let what = run.context();
        let zeros = vec![0.0; run.n];
        let r = wilcoxon(&zeros, None, &run.options).unwrap_or_else(|e| panic!("{what}: {e}"));
        check_result(&run, &r, &what);
        // The same through identical paired samples (x − x = +0.0 for every pair).
        let x: Vec<f64> = (0..run.n).map(|i| 1.5 * i as f64 - 7.0).collect();
        let r = wilcoxon(&x, Some(&x), &run.options).unwrap_or_else(|e| panic!("{what}: {e}"));
        check_result(&run, &r, &format!("{what} (paired)"));
    }
}

#[test]
fn every_run_matches_scipy_through_the_json_protocol() {
    for run in runs() {
        let what = run.context();
        let zeros = vec!["0"; run.n].join(",");
        let line = format!(
            r#"{{"test":"wilcoxon","x":[{zeros}],"y":null,"zero_method":"{}","correction":{},"alternative":"{}","method":"{}"}}"#,
            run.names[0], run.options.correction, run.names[1], run.names[2]
        );
        let text = handle_line(&line);
        let r: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(r.get("error").is_none(), "{what}: {text}");
        assert_eq!(r["statistic"], run.statistic, "{what}: {text}");
        assert_eq!(r["resolved_method"], run.resolved().as_str(), "{what}");
        match run.pvalue {
            // JSON has no NaN: the p-value is written as null, literally.
            None => assert!(text.contains(r#""pvalue":null"#), "{what}: {text}"),
            Some(p) => {
                let exact = run.resolved() != ResolvedMethod::Asymptotic && run.n <= 50;
                check_pvalue(r["pvalue"].as_f64().expect("pvalue"), Some(p), exact, &what);
            }
        }
        match run.zstatistic {
            Some(None) => assert!(text.contains(r#""z":null"#), "{what}: {text}"),
            // The protocol's z is signed (not scipy's −|z|), so compare magnitudes.
            Some(Some(z)) => {
                let got = r["z"].as_f64().unwrap_or_else(|| panic!("{what}: {text}"));
                assert!(
                    (got.abs() - z.abs()).abs() <= 1e-12 * z.abs(),
                    "{what}: {text}"
                );
            }
            None => {}
        }
    }
}

#[test]
fn nan_is_null_in_every_serialisation_path() {
    // Text (handle_line) is checked above; serde_json's Value path must agree.
    let request: Request = serde_json::from_str(
        r#"{"test":"wilcoxon","x":[2,3,4],"y":[2,3,4],"method":"asymptotic"}"#,
    )
    .unwrap();
    let v = serde_json::to_value(handle(request)).unwrap();
    assert_eq!(v["statistic"], 0.0, "{v}");
    assert!(v["pvalue"].is_null(), "{v}");
    assert!(v["z"].is_null(), "{v}");
    assert_eq!(v["resolved_method"], "asymptotic");
}

#[test]
fn one_zero_difference_with_auto_or_permutation() {
    // scipy raises here (its permutation test needs two observations); we enumerate the
    // two sign flips of the single value, which leave the statistic where it is: p = 1.
    for zm in [ZeroMethod::Wilcox, ZeroMethod::Pratt, ZeroMethod::Zsplit] {
        for alt in [
            Alternative::TwoSided,
            Alternative::Less,
            Alternative::Greater,
        ] {
            for method in [Method::Auto, Method::Permutation] {
                let options = WilcoxonOptions {
                    zero_method: zm,
                    alternative: alt,
                    method,
                    ..Default::default()
                };
                let r = wilcoxon(&[0.0], None, &options).unwrap();
                let w = if zm == ZeroMethod::Zsplit { 0.5 } else { 0.0 };
                assert_eq!(
                    (r.statistic, r.pvalue, r.method),
                    (w, 1.0, ResolvedMethod::Permutation),
                    "{zm:?} {alt:?} {method:?}"
                );
            }
        }
    }
}

//! Every case of `tests/data/stats-vectors.json` (values computed with scipy 1.17.1 and with
//! effsize 0.8.1 and ScottKnottESD's algorithms), one test per case id, checking every
//! expected field: statistics and p-values to 1e-9 relative, counts, ranks, orders and
//! decisions exactly.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use aerotrack_stats::{
    Alternative, CliffAlgorithm, CliffOptions, Method, SkDecision, SkOptions, SkPairs, SkVersion,
    WilcoxonOptions, ZeroMethod, cliff_delta, sk_esd, wilcoxon,
};
use serde_json::Value;

/// Relative tolerance for every floating-point reference value.
const REL: f64 = 1e-9;

fn reference() -> &'static Value {
    static DATA: OnceLock<Value> = OnceLock::new();
    DATA.get_or_init(|| {
        // Compiled in, so the tests need nothing outside the repository at run time.
        serde_json::from_str(include_str!("../data/stats-vectors.json"))
            .expect("stats-vectors.json is valid JSON")
    })
}

fn case(id: &str) -> &'static Value {
    reference()["cases"]
        .as_array()
        .expect("cases array")
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("case {id} not in stats-vectors.json"))
}

/// The case ids this file tests; a new case in the JSON fails `every_case_is_tested`.
const TESTED: &[&str] = &[
    "W01_small_exact_n8",
    "W02_scipy_doc_corn_n15",
    "W05_ties_n10_permutation",
    "W06_zeros_n12_all_zero_methods",
    "W09_boundary_n51_asymptotic",
    "C01_effsize_small",
    "C03_identical",
    "C04_disjoint_positive",
    "C07_boundary_0147",
    "S01_near_equal_means_3",
    "S03_separated_4",
    "S04_two_clusters_5",
    "S05_significant_but_negligible_3",
    "S10_np_consistent_4",
];

#[test]
fn every_case_is_tested() {
    let ids: Vec<&str> = reference()["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap())
        .collect();
    for id in &ids {
        assert!(TESTED.contains(id), "reference case {id} has no test");
    }
    assert_eq!(ids.len(), TESTED.len());
}

fn num(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, got {v}"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(num).collect()
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|s| s.as_str().expect("string").to_owned())
        .collect()
}

#[track_caller]
fn close(got: f64, want: f64, what: &str) {
    let ok = if want == 0.0 {
        got.abs() <= 1e-12
    } else {
        ((got - want) / want).abs() <= REL
    };
    assert!(ok, "{what}: got {got:e}, want {want:e}");
}

fn param<'a>(params: &'a Value, key: &str) -> Option<&'a str> {
    params.get(key).and_then(Value::as_str)
}

// ---------------------------------------------------------------- Wilcoxon

fn check_wilcoxon(id: &str) {
    let c = case(id);
    assert_eq!(c["kind"], "wilcoxon");
    let x = floats(&c["input"]["x"]);
    let y = c["input"].get("y").filter(|v| !v.is_null()).map(floats);
    let runs = c["runs"].as_array().unwrap();
    assert!(!runs.is_empty());
    for run in runs {
        let p = &run["params"];
        let options = WilcoxonOptions {
            zero_method: match param(p, "zero_method").unwrap_or("wilcox") {
                "wilcox" => ZeroMethod::Wilcox,
                "pratt" => ZeroMethod::Pratt,
                "zsplit" => ZeroMethod::Zsplit,
                other => panic!("{id}: zero_method {other}"),
            },
            correction: p["correction"].as_bool().unwrap_or(false),
            alternative: match param(p, "alternative").unwrap_or("two-sided") {
                "two-sided" => Alternative::TwoSided,
                "less" => Alternative::Less,
                "greater" => Alternative::Greater,
                other => panic!("{id}: alternative {other}"),
            },
            method: match param(p, "method").unwrap_or("auto") {
                "auto" => Method::Auto,
                "exact" => Method::Exact,
                "asymptotic" => Method::Asymptotic,
                "permutation" => Method::Permutation,
                other => panic!("{id}: method {other}"),
            },
        };
        let ctx = format!("{id} {p}");
        let r = wilcoxon(&x, y.as_deref(), &options).unwrap_or_else(|e| panic!("{ctx}: {e}"));
        let e = run["expected"].as_object().unwrap();
        for (key, want) in e {
            let what = format!("{ctx}: {key}");
            match key.as_str() {
                // Rank sums and counts are exact.
                "statistic" => assert_eq!(r.statistic, num(want), "{what}"),
                "r_plus" => assert_eq!(r.r_plus, num(want), "{what}"),
                "r_minus" => assert_eq!(r.r_minus, num(want), "{what}"),
                "n_used" => assert_eq!(r.n_used as u64, want.as_u64().unwrap(), "{what}"),
                "n_zero" => assert_eq!(r.n_zero as u64, want.as_u64().unwrap(), "{what}"),
                "resolved_method" => assert_eq!(r.method.as_str(), want, "{what}"),
                "pvalue" => {
                    // Exact and permutation p-values with n ≤ 50 are dyadic rationals k/2ⁿ,
                    // which the dynamic programme produces exactly.
                    if r.method.as_str() != "asymptotic" && r.n_used <= 50 {
                        assert_eq!(r.pvalue, num(want), "{what}");
                    } else {
                        close(r.pvalue, num(want), &what);
                    }
                }
                "z" => close(r.z.expect("z for asymptotic"), num(want), &what),
                "zstatistic" => close(
                    r.zstatistic(options.alternative).expect("zstatistic"),
                    num(want),
                    &what,
                ),
                "se_null" => close(r.se_null, num(want), &what),
                "mean_null" => close(r.mean_null, num(want), &what),
                other => panic!("{what}: unchecked expected field {other}"),
            }
        }
        if r.method.as_str() != "asymptotic" {
            assert_eq!(r.z, None, "{ctx}: z only for asymptotic");
        }
    }
}

#[test]
fn w01_small_exact_n8() {
    check_wilcoxon("W01_small_exact_n8");
}

#[test]
fn w02_scipy_doc_corn_n15() {
    check_wilcoxon("W02_scipy_doc_corn_n15");
}

#[test]
fn w05_ties_n10_permutation() {
    check_wilcoxon("W05_ties_n10_permutation");
}

#[test]
fn w06_zeros_n12_all_zero_methods() {
    check_wilcoxon("W06_zeros_n12_all_zero_methods");
}

#[test]
fn w09_boundary_n51_asymptotic() {
    check_wilcoxon("W09_boundary_n51_asymptotic");
}

// ---------------------------------------------------------------- Cliff's delta

fn check_cliff(id: &str) {
    let c = case(id);
    assert_eq!(c["kind"], "cliff_delta");
    let x = floats(&c["input"]["x"]);
    let y = floats(&c["input"]["y"]);
    for run in c["runs"].as_array().unwrap() {
        let p = &run["params"];
        let mut options = CliffOptions::default();
        for (key, v) in p.as_object().unwrap() {
            match key.as_str() {
                "algorithm" => {
                    options.algorithm = match v.as_str().unwrap() {
                        "naive" => CliffAlgorithm::Naive,
                        "effsize_default" => CliffAlgorithm::EffsizeDefault,
                        other => panic!("{id}: algorithm {other}"),
                    }
                }
                "use_unbiased" => options.use_unbiased = v.as_bool().unwrap(),
                "use_normal" => options.use_normal = v.as_bool().unwrap(),
                "conf_level" => options.conf_level = num(v),
                other => panic!("{id}: unknown parameter {other}"),
            }
        }
        let ctx = format!("{id} {p}");
        let r = cliff_delta(&x, &y, &options).unwrap_or_else(|e| panic!("{ctx}: {e}"));
        for (key, want) in run["expected"].as_object().unwrap() {
            let what = format!("{ctx}: {key}");
            match key.as_str() {
                // δ is a ratio of integer counts: exact.
                "estimate" => assert_eq!(r.estimate, num(want), "{what}"),
                "magnitude" => assert_eq!(r.magnitude.as_str(), want, "{what}"),
                "n_greater" => assert_eq!(r.n_greater, want.as_u64().unwrap(), "{what}"),
                "n_less" => assert_eq!(r.n_less, want.as_u64().unwrap(), "{what}"),
                "n_ties" => assert_eq!(r.n_ties, want.as_u64().unwrap(), "{what}"),
                "var" => close(r.variance, num(want), &what),
                "conf_int" => {
                    let ci = floats(want);
                    close(r.ci_low, ci[0], &format!("{what}[0]"));
                    close(r.ci_high, ci[1], &format!("{what}[1]"));
                }
                "conf_level" => assert_eq!(r.conf_level, num(want), "{what}"),
                "variance" => {
                    let name = if options.use_unbiased {
                        "unbiased"
                    } else {
                        "consistent"
                    };
                    assert_eq!(name, want, "{what}");
                }
                "algorithm" => {
                    let name = match options.algorithm {
                        CliffAlgorithm::Naive => "naive",
                        CliffAlgorithm::EffsizeDefault => "effsize_default",
                    };
                    assert_eq!(name, want, "{what}");
                }
                "ci_distribution" => {
                    let name = if options.use_normal {
                        "normal"
                    } else {
                        "student-t"
                    };
                    assert_eq!(name, want, "{what}");
                }
                other => panic!("{what}: unchecked expected field {other}"),
            }
        }
    }
}

#[test]
fn c01_effsize_small() {
    check_cliff("C01_effsize_small");
}

#[test]
fn c03_identical() {
    check_cliff("C03_identical");
}

#[test]
fn c04_disjoint_positive() {
    check_cliff("C04_disjoint_positive");
}

#[test]
fn c07_boundary_0147() {
    check_cliff("C07_boundary_0147");
}

// ---------------------------------------------------------------- Scott-Knott ESD

fn check_sk(id: &str) {
    let c = case(id);
    assert_eq!(c["kind"], "sk_esd");
    let treatments: Vec<(String, Vec<f64>)> = c["input"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), floats(v)))
        .collect();
    for run in c["runs"].as_array().unwrap() {
        let p = &run["params"];
        let mut options = SkOptions::default();
        for (key, v) in p.as_object().unwrap() {
            match key.as_str() {
                "version" => {
                    options.version = match v.as_str().unwrap() {
                        "p" => SkVersion::P,
                        "np" => SkVersion::Np,
                        "o" => SkVersion::O,
                        other => panic!("{id}: version {other}"),
                    }
                }
                "pairs" => {
                    options.pairs = match v.as_str().unwrap() {
                        "endpoints" => SkPairs::Endpoints,
                        "all" => SkPairs::All,
                        other => panic!("{id}: pairs {other}"),
                    }
                }
                "alpha" => options.alpha = num(v),
                other => panic!("{id}: unknown parameter {other}"),
            }
        }
        let ctx = format!("{id} {p}");
        let r = sk_esd(&treatments, &options).unwrap_or_else(|e| panic!("{ctx}: {e}"));
        for (key, want) in run["expected"].as_object().unwrap() {
            let what = format!("{ctx}: {key}");
            match key.as_str() {
                "order" => assert_eq!(r.order, strings(want), "{what}"),
                "groups_in_order" => {
                    let g: Vec<usize> = want
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|v| v.as_u64().unwrap() as usize)
                        .collect();
                    assert_eq!(r.groups_in_order, g, "{what}");
                }
                "ranks" => {
                    let w: BTreeMap<String, usize> = want
                        .as_object()
                        .unwrap()
                        .iter()
                        .map(|(k, v)| (k.clone(), v.as_u64().unwrap() as usize))
                        .collect();
                    assert_eq!(r.ranks, w, "{what}");
                }
                "means" | "medians" => {
                    let got = if key == "means" { &r.means } else { &r.medians };
                    let w = want.as_object().unwrap();
                    assert_eq!(got.len(), w.len(), "{what}");
                    // Exactly rounded sums reproduce the reference's means (math.fsum) and
                    // medians bit for bit; the split decisions depend on it (S01's two best
                    // cuts differ by 7e-15 relative).
                    for (name, v) in w {
                        assert_eq!(got[name], num(v), "{what}[{name}]");
                    }
                }
                "trace" => check_trace(&r.trace, want, &what),
                other => panic!("{what}: unchecked expected field {other}"),
            }
        }
    }
}

fn check_trace(got: &[aerotrack_stats::SkNode], want: &Value, what: &str) {
    let want = want.as_array().unwrap();
    assert_eq!(got.len(), want.len(), "{what}: number of nodes");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let what = format!("{what}[{i}]");
        for (key, v) in w.as_object().unwrap() {
            let what = format!("{what}.{key}");
            match key.as_str() {
                "node" => assert_eq!(g.node, strings(v), "{what}"),
                "split_scores" => {
                    let s = floats(v);
                    assert_eq!(g.split_scores.len(), s.len(), "{what}");
                    for (j, (a, b)) in g.split_scores.iter().zip(&s).enumerate() {
                        close(*a, *b, &format!("{what}[{j}]"));
                    }
                }
                "best_split_after" => assert_eq!(g.best_split_after, v.as_str().unwrap(), "{what}"),
                "decision" => {
                    let d = match g.decision {
                        SkDecision::Split => "split",
                        SkDecision::Merge => "merge",
                    };
                    assert_eq!(d, v, "{what}");
                }
                "effect_checks" => {
                    let checks = v.as_array().unwrap();
                    assert_eq!(g.effect_checks.len(), checks.len(), "{what}");
                    for (j, (gc, wc)) in g.effect_checks.iter().zip(checks).enumerate() {
                        let what = format!("{what}[{j}]");
                        assert_eq!(gc.pair.to_vec(), strings(&wc["pair"]), "{what}.pair");
                        close(gc.effect, num(&wc["effect"]), &format!("{what}.effect"));
                        assert_eq!(
                            gc.negligible,
                            wc["negligible"].as_bool().unwrap(),
                            "{what}.negligible"
                        );
                    }
                }
                "lambda" | "chisq_crit" | "df" | "sigma0_sq" => {
                    let chi = g.chisq.as_ref().expect("chi-square check for version o");
                    let got = match key.as_str() {
                        "lambda" => chi.lambda,
                        "chisq_crit" => chi.chisq_crit,
                        "df" => chi.df,
                        _ => chi.sigma0_sq,
                    };
                    close(got, num(v), &what);
                }
                other => panic!("{what}: unchecked trace field {other}"),
            }
        }
    }
}

#[test]
fn s01_near_equal_means_3() {
    check_sk("S01_near_equal_means_3");
}

#[test]
fn s03_separated_4() {
    check_sk("S03_separated_4");
}

#[test]
fn s04_two_clusters_5() {
    check_sk("S04_two_clusters_5");
}

#[test]
fn s05_significant_but_negligible_3() {
    check_sk("S05_significant_but_negligible_3");
}

#[test]
fn s10_np_consistent_4() {
    check_sk("S10_np_consistent_4");
}

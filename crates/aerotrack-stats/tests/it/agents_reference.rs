//! The agent-level statistics against `tests/data/agent-stats-vectors.json`
//! (`gen_agent_stats.py`: rliable 1.2.0, statsmodels 0.15.0, scipy 1.17.1): the aggregates
//! and the probability of improvement to 1e-12 relative, Holm's adjusted values and
//! decisions exactly, the noncentral t to 1e-13 absolute, and power.t.test's n to 1e-12
//! relative.

use std::sync::OnceLock;

use aerotrack_stats::distributions::{nct_cdf, nct_sf};
use aerotrack_stats::{
    Aggregate, PowerOptions, ScoreMatrix, aggregate, holm, pooled_sd, probability_of_improvement,
    t_test_power, t_test_sample_size,
};
use serde_json::Value;

fn data() -> &'static Value {
    static DATA: OnceLock<Value> = OnceLock::new();
    DATA.get_or_init(|| {
        serde_json::from_str(include_str!("../data/agent-stats-vectors.json"))
            .expect("agent-stats-vectors.json is valid JSON")
    })
}

fn cases(section: &str) -> &'static [Value] {
    let c = data()[section].as_array().expect("a section array");
    assert!(!c.is_empty(), "{section} has no case");
    c
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array().expect("an array").iter().map(num).collect()
}

fn matrix(name: &str, v: &Value) -> ScoreMatrix {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(nums).collect();
    ScoreMatrix::from_agents(name, &rows).expect("a valid matrix")
}

#[track_caller]
fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(1e-300),
        "{what}: got {got:e}, want {want:e}"
    );
}

#[test]
fn aggregates_are_rliables() {
    for c in cases("aggregates") {
        let id = c["id"].as_str().unwrap();
        let m = matrix("scores", &c["scores"]);
        for (which, key) in [
            (Aggregate::Iqm, "iqm"),
            (Aggregate::Mean, "mean"),
            (Aggregate::Median, "median"),
        ] {
            close(
                aggregate(&m, which),
                num(&c[key]),
                1e-12,
                &format!("{id} {key}"),
            );
        }
    }
}

#[test]
fn probability_of_improvement_is_rliables() {
    for c in cases("improvement") {
        let id = c["id"].as_str().unwrap();
        let (x, y) = (matrix("x", &c["x"]), matrix("y", &c["y"]));
        let p = probability_of_improvement(&x, &y).unwrap();
        close(p, num(&c["probability"]), 1e-12, id);
    }
}

#[test]
fn holm_is_statsmodels_bit_for_bit() {
    for c in cases("holm") {
        let id = c["id"].as_str().unwrap();
        let h = holm(&nums(&c["pvalues"]), num(&c["alpha"])).unwrap();
        let want = nums(&c["adjusted"]);
        assert_eq!(
            h.adjusted.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "{id}: {:?} vs {want:?}",
            h.adjusted
        );
        let reject: Vec<bool> = c["reject"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_bool().unwrap())
            .collect();
        assert_eq!(h.reject, reject, "{id}");
    }
}

#[test]
fn noncentral_t_is_scipys() {
    for c in cases("nct") {
        let (t, df, nc) = (num(&c["t"]), num(&c["df"]), num(&c["nc"]));
        let what = format!("t {t} df {df} nc {nc}");
        assert!(
            (nct_sf(t, df, nc) - num(&c["sf"])).abs() < 1e-13,
            "{what} sf"
        );
        assert!(
            (nct_cdf(t, df, nc) - num(&c["cdf"])).abs() < 1e-13,
            "{what} cdf"
        );
    }
}

fn design(c: &Value, strict: bool) -> PowerOptions {
    PowerOptions {
        alpha: num(&c["alpha"]),
        power: num(&c["power"]),
        strict,
    }
}

/// 1e-12 for any number of seeds a study trains; beyond a few hundred per group the
/// crate's Student-t quantile (thousands of degrees of freedom, see `distributions`) limits
/// the agreement to a few 1e-12.
fn tolerance(n: f64) -> f64 {
    if n < 200.0 { 1e-12 } else { 5e-12 }
}

#[test]
fn sample_size_is_power_t_tests() {
    for c in data()["power"]["solve"].as_array().unwrap() {
        let id = c["id"].as_str().unwrap();
        let (delta, sd) = (num(&c["delta"]), num(&c["sd"]));
        for (strict, key) in [(false, "upper"), (true, "strict")] {
            let s = t_test_sample_size(delta, sd, &design(c, strict)).unwrap();
            let what = format!("{id} {key}");
            let want = num(&c[&format!("n_{key}")]);
            close(s.n, want, tolerance(want), &what);
            assert_eq!(
                s.seeds as f64,
                num(&c[&format!("n_{key}")]).ceil(),
                "{what}"
            );
            let at_ceil = num(&c[&format!("power_at_ceil_{key}")]);
            close(s.power, at_ceil, 1e-12, &what);
        }
        // statsmodels solves the strict form with its own root finder (to ~1e-9).
        let s = t_test_sample_size(delta, sd, &design(c, true)).unwrap();
        close(s.n, num(&c["n_strict_statsmodels"]), 1e-7, id);
    }
}

#[test]
fn power_is_power_t_tests() {
    for c in data()["power"]["power_at"].as_array().unwrap() {
        let strict = c["strict"].as_bool().unwrap();
        let o = PowerOptions {
            alpha: num(&c["alpha"]),
            power: 0.8,
            strict,
        };
        let p = t_test_power(num(&c["n"]), num(&c["delta"]), num(&c["sd"]), &o).unwrap();
        close(p, num(&c["power"]), 1e-12, &format!("{c}"));
    }
}

#[test]
fn pooled_sd_of_the_recipes_ro() {
    let ro = &data()["power"]["ro"];
    let sd = pooled_sd(&nums(&ro["ours"]), &nums(&ro["paper"])).unwrap();
    close(sd, num(&ro["pooled_sd"]), 1e-14, "pooled sd");
}

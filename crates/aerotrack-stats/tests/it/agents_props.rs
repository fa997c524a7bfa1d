//! Properties of the agent-level bootstrap, which cannot match rliable's random numbers:
//! its intervals against the exact bootstrap distribution (every resample enumerated), the
//! same bits for a seed on any thread count, joint resampling wider than per-scenario where
//! an agent's scores move together, scale equivariance; the probability of improvement's
//! symmetry, Holm's monotonicity, the simulated sample size beside the t-test's; and every
//! bad input's error.

use aerotrack_stats::{
    Aggregate, BOOTSTRAP_REPLICATES, BootstrapOptions, Error, PowerOptions, Resampling,
    ScoreMatrix, SimulationOptions, aggregate, aggregate_interval, holm, improvement_interval,
    pooled_sd, probability_of_improvement, simulated_sample_size, t_test_power, t_test_sample_size,
};
use proptest::prelude::*;

const AGGREGATES: [Aggregate; 3] = [Aggregate::Iqm, Aggregate::Mean, Aggregate::Median];
const RESAMPLINGS: [Resampling; 2] = [Resampling::Joint, Resampling::PerScenario];

fn m(rows: &[Vec<f64>]) -> ScoreMatrix {
    ScoreMatrix::from_agents("scores", rows).unwrap()
}

fn opts(replicates: usize, seed: u64, resampling: Resampling) -> BootstrapOptions {
    BootstrapOptions {
        replicates,
        seed,
        resampling,
        ..BootstrapOptions::default()
    }
}

/// Every index tuple in 0..n of length k, in lexicographic order.
fn tuples(n: usize, k: usize) -> Vec<Vec<usize>> {
    (0..n.pow(k as u32))
        .map(|mut code| {
            (0..k)
                .map(|_| {
                    let d = code % n;
                    code /= n;
                    d
                })
                .collect()
        })
        .collect()
}

/// `lo` and `hi` are the 2.5 % and 97.5 % quantiles of the exact bootstrap distribution
/// `exact` (equally likely values), to within `tol` in probability.
#[track_caller]
fn brackets(exact: &[f64], lo: f64, hi: f64, tol: f64) {
    let n = exact.len() as f64;
    let below = |v: f64| exact.iter().filter(|e| **e < v).count() as f64 / n;
    let at_most = |v: f64| exact.iter().filter(|e| **e <= v).count() as f64 / n;
    for (v, q) in [(lo, 0.025), (hi, 0.975)] {
        assert!(
            below(v) <= q + tol && at_most(v) >= q - tol,
            "{v}: P(<) {} P(≤) {} for the {q} quantile",
            below(v),
            at_most(v)
        );
    }
}

fn scores_5x3() -> Vec<Vec<f64>> {
    vec![
        vec![0.113, 0.121, 0.104],
        vec![0.164, 0.171, 0.152],
        vec![0.102, 0.117, 0.099],
        vec![0.133, 0.141, 0.126],
        vec![0.110, 0.125, 0.108],
    ]
}

#[test]
fn joint_interval_matches_the_exact_bootstrap_distribution() {
    // 5 agents: 5⁵ = 3125 equally likely resamples, each a whole set of rows.
    let rows = scores_5x3();
    for which in AGGREGATES {
        let exact: Vec<f64> = tuples(5, 5)
            .iter()
            .map(|t| {
                aggregate(
                    &m(&t.iter().map(|&i| rows[i].clone()).collect::<Vec<_>>()),
                    which,
                )
            })
            .collect();
        let i = aggregate_interval(&m(&rows), which, &opts(40_000, 11, Resampling::Joint)).unwrap();
        brackets(&exact, i.lo, i.hi, 0.005);
    }
}

#[test]
fn per_scenario_interval_matches_the_exact_bootstrap_distribution() {
    // 3 agents × 2 scenarios resampled separately: 3³ · 3³ = 729 resamples.
    let rows = [vec![1.0, 10.0], vec![2.5, 11.0], vec![7.0, 19.0]];
    let draws = tuples(3, 3);
    for which in AGGREGATES {
        let mut exact = Vec::new();
        for a in &draws {
            for b in &draws {
                let cols: Vec<Vec<f64>> =
                    (0..3).map(|k| vec![rows[a[k]][0], rows[b[k]][1]]).collect();
                exact.push(aggregate(&m(&cols), which));
            }
        }
        let o = opts(40_000, 5, Resampling::PerScenario);
        let i = aggregate_interval(&m(&rows), which, &o).unwrap();
        brackets(&exact, i.lo, i.hi, 0.005);
    }
}

#[test]
fn improvement_interval_matches_the_exact_bootstrap_distribution() {
    // x: 3 agents, y: 3 agents, both resampled jointly over 2 scenarios: 27 · 27 resamples.
    let x = [vec![0.4, 0.9], vec![0.6, 0.2], vec![0.8, 0.7]];
    let y = [vec![0.5, 0.3], vec![0.1, 0.6], vec![0.7, 0.25]];
    let pick =
        |rows: &[Vec<f64>], t: &[usize]| m(&t.iter().map(|&i| rows[i].clone()).collect::<Vec<_>>());
    let mut exact = Vec::new();
    for a in tuples(3, 3) {
        for b in tuples(3, 3) {
            exact.push(probability_of_improvement(&pick(&x, &a), &pick(&y, &b)).unwrap());
        }
    }
    let o = opts(40_000, 9, Resampling::Joint);
    let i = improvement_interval(&m(&x), &m(&y), &o).unwrap();
    brackets(&exact, i.lo, i.hi, 0.005);
}

#[test]
fn the_same_seed_gives_the_same_bits_on_any_thread_count() {
    let x = m(&scores_5x3());
    let y = m(&[
        vec![0.12, 0.13, 0.11],
        vec![0.2, 0.1, 0.15],
        vec![0.09, 0.14, 0.13],
    ]);
    for resampling in RESAMPLINGS {
        let base = opts(1_001, 42, resampling);
        let with = |threads| BootstrapOptions { threads, ..base };
        for which in AGGREGATES {
            let one = aggregate_interval(&x, which, &with(1)).unwrap();
            for t in [2, 3, 8, 2000] {
                assert_eq!(
                    one,
                    aggregate_interval(&x, which, &with(t)).unwrap(),
                    "{which:?} {t}"
                );
            }
            // A matrix with many distinct resamples: another seed moves the ends.
            let wide = correlated(12, 0.0);
            let a = aggregate_interval(&wide, which, &base).unwrap();
            let b = aggregate_interval(&wide, which, &BootstrapOptions { seed: 43, ..base });
            assert_ne!(a, b.unwrap(), "{which:?}: the seed matters");
        }
        let one = improvement_interval(&x, &y, &with(1)).unwrap();
        for t in [2, 5, 16] {
            assert_eq!(one, improvement_interval(&x, &y, &with(t)).unwrap(), "{t}");
        }
    }
}

/// Agents whose level differs and whose scenarios move with it (an agent that learned
/// scores well everywhere).
fn correlated(agents: usize, shift: f64) -> ScoreMatrix {
    let rows: Vec<Vec<f64>> = (0..agents)
        .map(|a| {
            let level = shift + libm::sin(a as f64 * 0.37) * 3.0;
            (0..7)
                .map(|s| level + 0.05 * libm::cos((a * 7 + s) as f64))
                .collect()
        })
        .collect();
    m(&rows)
}

#[test]
fn joint_resampling_is_wider_where_an_agents_scenarios_move_together() {
    let x = correlated(8, 0.0);
    let width = |i: aerotrack_stats::Interval| i.hi - i.lo;
    for which in [Aggregate::Iqm, Aggregate::Mean] {
        let joint =
            width(aggregate_interval(&x, which, &opts(10_000, 1, Resampling::Joint)).unwrap());
        let apart = width(
            aggregate_interval(&x, which, &opts(10_000, 1, Resampling::PerScenario)).unwrap(),
        );
        // Independent columns would shrink the spread by about √7.
        assert!(
            joint > 2.0 * apart,
            "{which:?}: joint {joint} per scenario {apart}"
        );
    }
    let y = correlated(6, 0.5);
    let joint = width(improvement_interval(&x, &y, &opts(10_000, 1, Resampling::Joint)).unwrap());
    let apart =
        width(improvement_interval(&x, &y, &opts(10_000, 1, Resampling::PerScenario)).unwrap());
    assert!(
        joint > 1.5 * apart,
        "P(X > Y): joint {joint} per scenario {apart}"
    );
}

#[test]
fn intervals_scale_with_the_scores() {
    let rows = scores_5x3();
    let scaled = |c: f64| {
        m(&rows
            .iter()
            .map(|r| r.iter().map(|v| v * c).collect())
            .collect::<Vec<_>>())
    };
    for resampling in RESAMPLINGS {
        let o = opts(2_000, 3, resampling);
        for which in AGGREGATES {
            let base = aggregate_interval(&m(&rows), which, &o).unwrap();
            // A power of two scales every operation exactly.
            let four = aggregate_interval(&scaled(4.0), which, &o).unwrap();
            assert_eq!(
                (four.estimate, four.lo, four.hi),
                (4.0 * base.estimate, 4.0 * base.lo, 4.0 * base.hi)
            );
            let other = aggregate_interval(&scaled(3.7), which, &o).unwrap();
            for (a, b) in [
                (other.estimate, base.estimate),
                (other.lo, base.lo),
                (other.hi, base.hi),
            ] {
                assert!(
                    (a - 3.7 * b).abs() <= 1e-12 * a.abs(),
                    "{which:?}: {a} vs 3.7 × {b}"
                );
            }
        }
        // Only comparisons: a common increasing map leaves P(X > Y) as it is.
        let y = m(&[vec![0.12, 0.13, 0.11], vec![0.2, 0.1, 0.15]]);
        let y4 = m(&[vec![0.48, 0.52, 0.44], vec![0.8, 0.4, 0.6]]);
        assert_eq!(
            improvement_interval(&m(&rows), &y, &o).unwrap(),
            improvement_interval(&scaled(4.0), &y4, &o).unwrap()
        );
    }
}

#[test]
fn identical_agents_leave_no_spread_and_identical_sets_tie() {
    let x = m(&vec![vec![0.3, 0.7, 0.1]; 4]);
    for resampling in RESAMPLINGS {
        for which in AGGREGATES {
            let i = aggregate_interval(&x, which, &opts(500, 2, resampling)).unwrap();
            assert_eq!((i.lo, i.hi), (i.estimate, i.estimate), "{which:?}");
        }
        let p = improvement_interval(&x, &x, &opts(500, 2, resampling)).unwrap();
        assert_eq!((p.lo, p.estimate, p.hi), (0.5, 0.5, 0.5));
    }
    assert_eq!(BootstrapOptions::default().replicates, BOOTSTRAP_REPLICATES);
    const { assert!(BOOTSTRAP_REPLICATES >= 10_000) };
}

#[test]
fn layouts_agree() {
    let rows = scores_5x3();
    let cols: Vec<Vec<f64>> = (0..3)
        .map(|s| rows.iter().map(|r| r[s]).collect())
        .collect();
    let (a, b) = (
        m(&rows),
        ScoreMatrix::from_scenarios("scores", &cols).unwrap(),
    );
    assert_eq!(a, b);
    assert_eq!(
        (a.agents(), a.scenarios(), a.get(1, 2)),
        (5, 3, Some(rows[1][2]))
    );
    assert_eq!((a.get(5, 0), a.get(0, 3)), (None, None));
}

#[test]
fn simulated_sample_size_is_near_the_t_tests_for_normal_spreads() {
    // 400 evenly spaced normal quantiles, sd ≈ 1: the t-test needs 17 per group for Δ = 1;
    // Mann–Whitney's efficiency against normal data (3/π) asks a little more.
    let normal: Vec<f64> = (0..400)
        .map(|i| aerotrack_stats::distributions::normal_ppf((i as f64 + 0.5) / 400.0))
        .collect();
    let sd = pooled_sd(&normal, &normal).unwrap();
    let t = t_test_sample_size(1.0, sd, &PowerOptions::default()).unwrap();
    let o = SimulationOptions::default();
    let s = simulated_sample_size(&normal, &normal, 1.0, &o).unwrap();
    assert!(
        (t.seeds..=t.seeds + 3).contains(&s.seeds),
        "t {t:?}, simulated {s:?}"
    );
    assert!(s.power >= 0.8);
    assert_eq!(s, simulated_sample_size(&normal, &normal, 1.0, &o).unwrap());
    let bigger = simulated_sample_size(&normal, &normal, 2.0, &o).unwrap();
    assert!(bigger.seeds < s.seeds, "{bigger:?} vs {s:?}");
}

#[track_caller]
fn says(e: Error, parts: &[&str]) {
    let text = e.to_string();
    for p in parts {
        assert!(text.contains(p), "{text:?} lacks {p:?}");
    }
}

#[test]
fn bad_matrices_are_named() {
    says(
        ScoreMatrix::from_agents("x", &[]).unwrap_err(),
        &["x needs at least 1"],
    );
    says(
        ScoreMatrix::from_agents("x", &[vec![]]).unwrap_err(),
        &["x[0] needs at least 1"],
    );
    says(
        ScoreMatrix::from_agents("scores", &[vec![1.0, 2.0], vec![1.0]]).unwrap_err(),
        &["scores[0] and scores[1]", "same length", "2 and 1"],
    );
    says(
        ScoreMatrix::from_agents("y", &[vec![1.0], vec![f64::NAN]]).unwrap_err(),
        &["y[1][0] must be finite, got NaN"],
    );
    says(
        ScoreMatrix::from_scenarios("s", &[vec![1.0, f64::INFINITY]]).unwrap_err(),
        &["s[0][1] must be finite, got inf"],
    );
}

#[test]
fn bad_options_are_named() {
    let x = m(&scores_5x3());
    let bad = |o: BootstrapOptions| aggregate_interval(&x, Aggregate::Iqm, &o).unwrap_err();
    let d = BootstrapOptions::default();
    says(
        bad(BootstrapOptions { replicates: 0, ..d }),
        &["replicates must be at least 1, got 0"],
    );
    says(
        bad(BootstrapOptions { threads: 0, ..d }),
        &["threads must be at least 1"],
    );
    for level in [0.0, 1.0, -0.5, 1.5, f64::NAN] {
        says(
            bad(BootstrapOptions { level, ..d }),
            &["level must be in (0, 1)"],
        );
    }
    let e = improvement_interval(&x, &x, &BootstrapOptions { level: 2.0, ..d }).unwrap_err();
    says(e, &["level must be in (0, 1), got 2"]);
    let y = m(&[vec![1.0, 2.0]]);
    says(
        probability_of_improvement(&x, &y).unwrap_err(),
        &["x scenarios and y scenarios", "3 and 2"],
    );
    says(
        improvement_interval(&x, &y, &d).unwrap_err(),
        &["x scenarios"],
    );
}

#[test]
fn bad_tests_and_designs_are_named() {
    says(holm(&[], 0.05).unwrap_err(), &["pvalues needs at least 1"]);
    says(
        holm(&[0.1, f64::NAN], 0.05).unwrap_err(),
        &["pvalues[1]", "[0, 1]", "NaN"],
    );
    says(holm(&[1.5], 0.05).unwrap_err(), &["pvalues[0]", "1.5"]);
    says(
        holm(&[0.5], 0.0).unwrap_err(),
        &["alpha must be in (0, 1), got 0"],
    );
    let d = PowerOptions::default();
    says(
        t_test_sample_size(0.0, 1.0, &d).unwrap_err(),
        &["delta must be finite and > 0, got 0"],
    );
    says(
        t_test_sample_size(1.0, f64::NAN, &d).unwrap_err(),
        &["sd must be finite and > 0, got NaN"],
    );
    says(
        t_test_power(1.5, 1.0, 1.0, &d).unwrap_err(),
        &["n must be finite and ≥ 2, got 1.5"],
    );
    let o = PowerOptions { power: 1.0, ..d };
    says(
        t_test_sample_size(1.0, 1.0, &o).unwrap_err(),
        &["power must be in (0, 1), got 1"],
    );
    let o = PowerOptions { alpha: -0.1, ..d };
    says(
        t_test_power(3.0, 1.0, 1.0, &o).unwrap_err(),
        &["alpha must be in (0, 1), got -0.1"],
    );
    says(
        t_test_sample_size(1e-9, 1.0, &d).unwrap_err(),
        &["delta", "more than 1e7"],
    );
    says(
        pooled_sd(&[1.0], &[1.0, 2.0]).unwrap_err(),
        &["a needs at least 2 values, got 1"],
    );
    let s = SimulationOptions::default();
    let few = SimulationOptions {
        experiments: 0,
        ..s
    };
    says(
        simulated_sample_size(&[1.0, 2.0], &[1.0, 3.0], 1.0, &few).unwrap_err(),
        &["experiments"],
    );
    let small = SimulationOptions { max_n: 1, ..s };
    says(
        simulated_sample_size(&[1.0, 2.0], &[1.0, 3.0], 1.0, &small).unwrap_err(),
        &["max_n must be at least 2"],
    );
    let short = SimulationOptions {
        max_n: 4,
        experiments: 200,
        ..s
    };
    says(
        simulated_sample_size(&[0.0, 50.0], &[0.0, 50.0], 1.0, &short).unwrap_err(),
        &["delta", "more than 4 per group"],
    );
}

fn small_matrix(agents: std::ops::Range<usize>) -> impl Strategy<Value = Vec<Vec<f64>>> {
    (agents, 1usize..5).prop_flat_map(|(n, k)| {
        prop::collection::vec(
            prop::collection::vec((-8i32..=8).prop_map(|v| f64::from(v) / 4.0), k),
            n,
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn improvement_is_a_probability_and_complements(x in small_matrix(1..6), y in small_matrix(1..6)) {
        prop_assume!(x[0].len() == y[0].len());
        let (x, y) = (m(&x), m(&y));
        let p = probability_of_improvement(&x, &y).unwrap();
        let q = probability_of_improvement(&y, &x).unwrap();
        prop_assert!((0.0..=1.0).contains(&p));
        prop_assert!((p + q - 1.0).abs() <= 1e-15, "{} + {}", p, q);
    }

    #[test]
    fn intervals_lie_within_the_scores(rows in small_matrix(1..7), seed in any::<u64>()) {
        let x = m(&rows);
        let (lo, hi) = rows.iter().flatten().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        for resampling in RESAMPLINGS {
            for which in AGGREGATES {
                let i = aggregate_interval(&x, which, &opts(200, seed, resampling)).unwrap();
                prop_assert!(lo <= i.lo && i.lo <= i.hi && i.hi <= hi, "{:?} {:?}", which, i);
                prop_assert!(lo <= i.estimate && i.estimate <= hi);
            }
        }
    }

    #[test]
    fn holm_is_monotone_and_between_p_and_bonferroni(
        p in prop::collection::vec((0u32..=1000).prop_map(|v| f64::from(v) / 1000.0), 1..25),
    ) {
        let h = holm(&p, 0.05).unwrap();
        let k = p.len() as f64;
        for i in 0..p.len() {
            prop_assert!(p[i] <= h.adjusted[i] && h.adjusted[i] <= (k * p[i]).min(1.0));
            for j in 0..p.len() {
                if p[i] <= p[j] {
                    prop_assert!(h.adjusted[i] <= h.adjusted[j]);
                }
                if p[i] < p[j] && h.reject[j] {
                    prop_assert!(h.reject[i]);
                }
            }
        }
    }
}

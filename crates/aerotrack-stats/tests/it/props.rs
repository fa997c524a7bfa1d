//! Properties: Cliff's delta is antisymmetric and invariant under monotone transforms;
//! Wilcoxon p-values lie in [0, 1] (NaN only where scipy's are: asymptotic, every difference
//! zero, `wilcox` or `pratt`), are unchanged by swapping x and y (two-sided), and the
//! permutation method equals brute-force enumeration of sign flips; Scott-Knott ranks are
//! invariant under relabelling and input order. Case counts are kept modest.

use aerotrack_stats::{
    Alternative, CliffOptions, Method, ResolvedMethod, SkOptions, SkPairs, SkVersion,
    WilcoxonOptions, ZeroMethod, cliff_delta, sk_esd, wilcoxon,
};
use proptest::prelude::*;

fn small_ints(len: std::ops::Range<usize>) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec((-20i32..=20).prop_map(f64::from), len)
}

fn zero_method() -> impl Strategy<Value = ZeroMethod> {
    prop_oneof![
        Just(ZeroMethod::Wilcox),
        Just(ZeroMethod::Pratt),
        Just(ZeroMethod::Zsplit)
    ]
}

fn alternative() -> impl Strategy<Value = Alternative> {
    prop_oneof![
        Just(Alternative::TwoSided),
        Just(Alternative::Less),
        Just(Alternative::Greater)
    ]
}

fn method() -> impl Strategy<Value = Method> {
    prop_oneof![
        Just(Method::Auto),
        Just(Method::Exact),
        Just(Method::Asymptotic),
        Just(Method::Permutation)
    ]
}

/// Average ranks of |d| over the values the zero method ranks, and the observed W⁺ over the
/// non-zero ones: written independently of the crate, for the brute-force check.
fn brute_force_permutation(d: &[f64], zm: ZeroMethod) -> (f64, f64) {
    let ranked: Vec<f64> = match zm {
        ZeroMethod::Wilcox => d.iter().copied().filter(|v| *v != 0.0).collect(),
        _ => d.to_vec(),
    };
    let rank = |v: f64| {
        let a = v.abs();
        let below = ranked.iter().filter(|w| w.abs() < a).count() as f64;
        let equal = ranked.iter().filter(|w| w.abs() == a).count() as f64;
        below + (equal + 1.0) / 2.0
    };
    let nonzero: Vec<(f64, bool)> = ranked
        .iter()
        .filter(|v| **v != 0.0)
        .map(|&v| (rank(v), v > 0.0))
        .collect();
    let observed: f64 = nonzero.iter().filter(|(_, pos)| *pos).map(|(r, _)| r).sum();
    let m = nonzero.len();
    let (mut le, mut ge) = (0u64, 0u64);
    for mask in 0u32..(1 << m) {
        let s: f64 = (0..m)
            .filter(|i| mask >> i & 1 == 1)
            .map(|i| nonzero[i].0)
            .sum();
        le += u64::from(s <= observed);
        ge += u64::from(s >= observed);
    }
    let total = (1u64 << m) as f64;
    (le as f64 / total, ge as f64 / total)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn cliff_delta_is_antisymmetric(x in small_ints(2..30), y in small_ints(2..30)) {
        let o = CliffOptions::default();
        let a = cliff_delta(&x, &y, &o).unwrap();
        let b = cliff_delta(&y, &x, &o).unwrap();
        prop_assert_eq!(a.estimate, -b.estimate);
        prop_assert_eq!(a.magnitude, b.magnitude);
        prop_assert!((a.variance - b.variance).abs() <= 1e-12 * a.variance.abs().max(1e-12));
        prop_assert!((a.ci_low + b.ci_high).abs() <= 1e-12);
        prop_assert!((a.ci_high + b.ci_low).abs() <= 1e-12);
    }

    #[test]
    fn cliff_delta_is_invariant_under_monotone_transforms(
        x in small_ints(2..30),
        y in small_ints(2..30),
    ) {
        let o = CliffOptions::default();
        let base = cliff_delta(&x, &y, &o).unwrap();
        let transforms: [fn(f64) -> f64; 3] = [
            |v| v * v * v + 3.0 * v + 7.0,
            |v| libm::exp(v / 8.0),
            |v| 1e6 - 2.5 * (-v),
        ];
        for f in transforms {
            let fx: Vec<f64> = x.iter().map(|&v| f(v)).collect();
            let fy: Vec<f64> = y.iter().map(|&v| f(v)).collect();
            let t = cliff_delta(&fx, &fy, &o).unwrap();
            // Everything depends on the data only through dominance counts: bit-identical.
            prop_assert_eq!(t.estimate.to_bits(), base.estimate.to_bits());
            prop_assert_eq!(t.variance.to_bits(), base.variance.to_bits());
            prop_assert_eq!(t.ci_low.to_bits(), base.ci_low.to_bits());
            prop_assert_eq!(t.ci_high.to_bits(), base.ci_high.to_bits());
        }
    }

    #[test]
    fn wilcoxon_pvalue_in_unit_interval(
        x in small_ints(1..40),
        zm in zero_method(),
        alt in alternative(),
        m in method(),
        correction in any::<bool>(),
    ) {
        let o = WilcoxonOptions { zero_method: zm, correction, alternative: alt, method: m };
        let r = wilcoxon(&x, None, &o);
        prop_assert!(r.is_ok(), "unexpected error {:?}", r);
        let r = r.unwrap();
        // The null variance is zero only when nothing non-zero is ranked.
        let undefined = x.iter().all(|v| *v == 0.0)
            && r.method == ResolvedMethod::Asymptotic
            && zm != ZeroMethod::Zsplit;
        if undefined {
            prop_assert!(r.pvalue.is_nan(), "p = {}", r.pvalue);
        } else {
            prop_assert!((0.0..=1.0).contains(&r.pvalue), "p = {}", r.pvalue);
        }
    }

    #[test]
    fn wilcoxon_two_sided_is_symmetric_in_x_and_y(
        pairs in prop::collection::vec((-15i32..=15, -15i32..=15), 1..35),
        zm in zero_method(),
        m in method(),
        correction in any::<bool>(),
    ) {
        // scipy's `exact` with zero_method pratt uses a null for n including the zeros while
        // W⁺ + W⁻ excludes their ranks, so it is not symmetric; we mirror scipy there.
        prop_assume!(!(m == Method::Exact && zm == ZeroMethod::Pratt));
        let x: Vec<f64> = pairs.iter().map(|p| f64::from(p.0)).collect();
        let y: Vec<f64> = pairs.iter().map(|p| f64::from(p.1)).collect();
        let o = WilcoxonOptions { zero_method: zm, correction, alternative: Alternative::TwoSided, method: m };
        let a = wilcoxon(&x, Some(&y), &o).unwrap();
        let b = wilcoxon(&y, Some(&x), &o).unwrap();
        prop_assert_eq!(a.pvalue.to_bits(), b.pvalue.to_bits());
        prop_assert_eq!(a.statistic, b.statistic);
        prop_assert_eq!(a.method, b.method);
    }

    #[test]
    fn wilcoxon_permutation_equals_brute_force(
        d in prop::collection::vec(-4i32..=4, 1..13),
        zm in zero_method(),
    ) {
        let d: Vec<f64> = d.into_iter().map(f64::from).collect();
        let (less, greater) = brute_force_permutation(&d, zm);
        for (alt, want) in [
            (Alternative::Less, less),
            (Alternative::Greater, greater),
            (Alternative::TwoSided, (2.0 * less.min(greater)).min(1.0)),
        ] {
            let o = WilcoxonOptions { zero_method: zm, alternative: alt, method: Method::Permutation, ..Default::default() };
            let r = wilcoxon(&d, None, &o).unwrap();
            prop_assert_eq!(r.pvalue, want, "{:?} {:?}", zm, alt);
        }
    }
}

/// Treatments with well-separated random offsets and noise, as (name, values).
fn treatments() -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(
        (
            -40i32..40,
            prop::collection::vec(-1_000_000i32..1_000_000, 3..15),
        )
            .prop_map(|(offset, noise)| {
                noise
                    .into_iter()
                    .map(|e| f64::from(offset) * 0.25 + f64::from(e) * 1e-6)
                    .collect()
            }),
        2..7,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn scott_knott_ranks_invariant_under_relabelling_and_order(
        data in treatments(),
        seed in any::<u64>(),
        version in prop_oneof![Just(SkVersion::P), Just(SkVersion::Np), Just(SkVersion::O)],
        pairs in prop_oneof![Just(SkPairs::Endpoints), Just(SkPairs::All)],
    ) {
        let options = SkOptions { version, pairs, ..Default::default() };
        let named: Vec<(String, Vec<f64>)> =
            data.iter().enumerate().map(|(i, v)| (format!("t{i}"), v.clone())).collect();
        let base = sk_esd(&named, &options).unwrap();
        // A deterministic shuffle from the seed: permute treatments, rename them with a
        // label that sorts differently, and reverse-rotate each treatment's observations.
        let g = data.len();
        let mut perm: Vec<usize> = (0..g).collect();
        let mut s = seed | 1;
        for i in (1..g).rev() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            perm.swap(i, (s % (i as u64 + 1)) as usize);
        }
        let relabel = |i: usize| format!("z{}", g - i);
        let shuffled: Vec<(String, Vec<f64>)> = perm
            .iter()
            .map(|&i| {
                let mut v = data[i].clone();
                v.reverse();
                let k = (seed as usize) % v.len();
                v.rotate_left(k);
                (relabel(i), v)
            })
            .collect();
        let other = sk_esd(&shuffled, &options).unwrap();
        for i in 0..g {
            prop_assert_eq!(base.ranks[&format!("t{i}")], other.ranks[&relabel(i)]);
        }
        let mapped: Vec<String> = base
            .order
            .iter()
            .map(|n| relabel(n[1..].parse::<usize>().unwrap()))
            .collect();
        prop_assert_eq!(mapped, other.order);
    }
}

//! Pairing two controllers' CLE for the Wilcoxon test, the paired tests themselves, the
//! comparison table and the Scott-Knott ranks, on hand-made records.

use aerotrack_eval::{CleUnit, compare, paired_cle, paired_test, scott_knott_ranks};
use aerotrack_stats::Magnitude;

use crate::helpers::{episode, visible};

#[test]
fn pairs_are_episode_and_frame_where_both_see_the_vehicle() {
    let a = vec![
        episode(
            "a",
            "s",
            0,
            &[
                (true, 0.5),
                (true, 1.0),
                (false, 2.0),
                (true, 3.0),
                (true, 4.0),
            ],
        ),
        episode("a", "s", 1, &[(true, 0.5), (true, 5.0), (true, 6.0)]),
        episode("a", "s", 2, &[(true, 0.5), (true, 7.0)]), // not run by b: skipped
        episode("a", "t", 0, &[(true, 0.5), (true, 8.0)]), // another scenario
    ];
    let b = vec![
        episode("b", "s", 1, &[(true, 0.5), (false, 50.0), (true, 60.0)]),
        episode(
            "b",
            "s",
            0,
            &[
                (true, 0.5),
                (true, 10.0),
                (true, 20.0),
                (false, 30.0),
                (true, 40.0),
            ],
        ),
    ];
    // Frame 0 is never paired; a lost frame on either side drops the pair.
    let (x, y) = paired_cle(&a, &b, "s", CleUnit::Px).unwrap();
    assert_eq!(x, vec![1.0, 4.0, 6.0]);
    assert_eq!(y, vec![10.0, 40.0, 60.0]);
    let (x, y) = paired_cle(&a, &b, "s", CleUnit::Deg).unwrap();
    assert_eq!((x.len(), y[0]), (3, 0.1));
    let (x, _) = paired_cle(&a, &b, "t", CleUnit::Px).unwrap();
    assert!(x.is_empty());
}

#[test]
fn frames_pair_by_number_even_when_one_record_is_missing_frames() {
    let a = vec![episode(
        "a",
        "s",
        0,
        &[(true, 0.0), (true, 1.0), (true, 2.0), (true, 3.0)],
    )];
    let mut b = vec![episode(
        "b",
        "s",
        0,
        &[(true, 0.0), (true, 10.0), (true, 20.0), (true, 30.0)],
    )];
    b[0].steps.remove(2); // frame 2 missing for b
    let (x, y) = paired_cle(&a, &b, "s", CleUnit::Px).unwrap();
    assert_eq!((x, y), (vec![1.0, 3.0], vec![10.0, 30.0]));
}

#[test]
fn episodes_with_different_seeds_are_not_paired() {
    let a = vec![visible("a", "s", 0, &[0.0, 1.0])];
    let mut b = vec![visible("b", "s", 0, &[0.0, 2.0])];
    b[0].seed = 7;
    let msg = paired_cle(&a, &b, "s", CleUnit::Px)
        .unwrap_err()
        .to_string();
    assert_eq!(
        msg,
        "inconsistent records: episode 0 of 's' has seed 1000 for 'a' but 7 for 'b': not paired"
    );
}

#[test]
fn paired_test_matches_scipy_and_effsize() {
    // scipy.stats.wilcoxon's documentation example (Wilcoxon 1945): exact two-sided
    // p = 0.041259765625 for these differences; here as x − y with y = 0.
    let d = [
        6.0, 8.0, 14.0, 16.0, 23.0, 24.0, 28.0, 29.0, 41.0, -48.0, 49.0, 56.0, 60.0, -67.0, 75.0,
    ];
    let t = paired_test(&d, &[0.0; 15]);
    assert_eq!(t.n_pairs, 15);
    assert!((t.wilcoxon_p.unwrap() - 0.041259765625).abs() < 1e-15);
    // Cliff's δ of d against fifteen zeros: (13·15 − 2·15) / 225 = 11/15, large.
    assert!((t.cliff_delta.unwrap() - 11.0 / 15.0).abs() < 1e-15);
    assert_eq!(t.magnitude, Some(Magnitude::Large));
    assert_eq!(t.note, None);
    assert!((t.mean_difference - d.iter().sum::<f64>() / 15.0).abs() < 1e-12);
}

#[test]
fn undefined_statistics_are_missing_with_a_reason() {
    let t = paired_test(&[1.0], &[2.0]);
    assert_eq!((t.n_pairs, t.cliff_delta), (1, None));
    assert!(
        t.note.as_deref().unwrap().contains("Cliff's delta"),
        "{:?}",
        t.note
    );
    let t = paired_test(&[], &[]);
    assert_eq!((t.wilcoxon_p, t.cliff_delta), (None, None));
}

#[test]
fn identical_samples_follow_scipy() {
    // Every difference zero: scipy's auto picks its permutation test up to 13 pairs (p = 1)
    // and the normal approximation above, whose p-value is NaN: missing, with a reason.
    let x: Vec<f64> = (0..20).map(|i| f64::from(i) * 0.5).collect();
    let t = paired_test(&x[..13], &x[..13]);
    assert_eq!((t.wilcoxon_p, t.note), (Some(1.0), None));
    let t = paired_test(&x, &x);
    assert_eq!(t.wilcoxon_p, None);
    assert_eq!(t.cliff_delta, Some(0.0));
    let note = t.note.unwrap();
    assert!(note.contains("every difference is zero"), "{note}");
}

#[test]
fn comparison_rows_hold_both_summaries_and_the_tests() {
    let a = vec![
        visible("a", "s", 0, &[0.0, 5.0, 6.0, 7.0, 8.0]),
        visible("a", "only-a", 0, &[0.0, 1.0]),
    ];
    let b = vec![visible("b", "s", 0, &[0.0, 1.0, 2.0, 3.0, 4.0])];
    let c = compare(&a, &b).unwrap();
    assert_eq!((c.a.as_str(), c.b.as_str(), c.rows.len()), ("a", "b", 1));
    let r = &c.rows[0];
    assert_eq!(
        (r.a.cle_px.unwrap().mean, r.b.cle_px.unwrap().mean),
        (6.5, 2.5)
    );
    assert_eq!(
        (r.px.n_pairs, r.px.cliff_delta, r.px.mean_difference),
        (4, Some(1.0), 4.0)
    );
    let md = c.to_markdown();
    assert!(md.contains("| s "), "{md}");
    assert!(md.contains("+1.000 (large)"), "{md}");
}

#[test]
fn scott_knott_ranks_the_highest_cle_first() {
    // Two scenarios around 1 px, one around 5 px: two groups, the 5 px one ranked 1 (the
    // paper's Tables 1 and 2 put the scenarios with the larger errors in group 1).
    let ep =
        |s: &str, base: f64| visible("c", s, 0, &[0.0, base - 0.1, base, base + 0.1, base + 0.05]);
    let records = vec![ep("low", 1.0), ep("high", 5.0), ep("low2", 1.005)];
    let t = scott_knott_ranks(&records, &["low", "high", "low2"], CleUnit::Px).unwrap();
    let ranks: Vec<(&str, usize)> = t
        .rows
        .iter()
        .map(|r| (r.scenario.as_str(), r.rank))
        .collect();
    assert_eq!(ranks, vec![("low", 2), ("high", 1), ("low2", 2)]);
    assert_eq!(t.groups, 2);
    assert_eq!(
        t.grouped(),
        vec![(1, vec!["high"]), (2, vec!["low", "low2"])]
    );
    assert_eq!(t.rows[1].n, 4);
    assert!((t.rows[1].median - 5.025).abs() < 1e-12);
    let err = scott_knott_ranks(&records, &["low", "missing"], CleUnit::Px).unwrap_err();
    assert_eq!(
        err.to_string(),
        "no records: no episode of scenario 'missing' for 'c'"
    );
}

//! The sampling design: coverage of f and of the label range, strata, determinism, CSV,
//! the episode split and config validation.

use aerotrack_recognition::data::CSV_HEADER;
use aerotrack_recognition::{DataConfig, SampleKind, SrmError, generate, generate_visiting};

use crate::tiny_data;

#[test]
fn covers_both_flags_and_the_whole_label_range() {
    let d = tiny_data();
    assert_eq!(d.samples.len(), 2_000);
    let f1 = d.samples.iter().filter(|s| s.input.flag == 1.0).count();
    let f0 = d.samples.iter().filter(|s| s.input.flag == 0.0).count();
    assert_eq!(f0 + f1, d.samples.len(), "f is 0 or 1");
    assert!(f0 > 200 && f1 > 1000, "f = 0: {f0}, f = 1: {f1}");
    // Every tenth of [0, 1] holds labels, and the extremes are reached.
    let mut deciles = [0usize; 10];
    for s in &d.samples {
        assert!((0.0..=1.0).contains(&s.label));
        deciles[((s.label * 10.0) as usize).min(9)] += 1;
    }
    assert!(deciles.iter().all(|&n| n >= 20), "deciles {deciles:?}");
    let min = d.samples.iter().map(|s| s.label).fold(1.0, f64::min);
    let max = d.samples.iter().map(|s| s.label).fold(0.0, f64::max);
    assert!(min == 0.0 && max > 0.99, "labels span [{min}, {max}]");
}

#[test]
fn every_stratum_is_drawn_and_behaves_as_designed() {
    let d = tiny_data();
    for kind in SampleKind::ALL {
        let of_kind: Vec<_> = d.samples.iter().filter(|s| s.kind == kind).collect();
        assert!(of_kind.len() >= 50, "{kind:?}: {}", of_kind.len());
        let share_found =
            of_kind.iter().filter(|s| s.input.flag == 1.0).count() as f64 / of_kind.len() as f64;
        match kind {
            SampleKind::Lost => {
                assert!(
                    share_found < 0.1,
                    "lost views are rarely reported: {share_found}"
                );
                let p = of_kind.iter().map(|s| s.label).sum::<f64>() / of_kind.len() as f64;
                assert!(p < 0.05, "and unrecognisable: mean p̄ {p}");
            }
            SampleKind::Edge => {
                let partial = of_kind
                    .iter()
                    .filter(|s| s.visible_fraction > 0.0 && s.visible_fraction < 1.0)
                    .count();
                assert!(partial > 0, "some edge views are partly visible");
            }
            _ => assert!(share_found > 0.5, "{kind:?}: reported share {share_found}"),
        }
    }
    // Tracking samples carry motion blur from the slewing camera; probes do not.
    assert!(
        d.samples
            .iter()
            .any(|s| s.kind == SampleKind::Tracking && s.motion_blur_px > 0.01)
    );
    assert!(
        d.samples
            .iter()
            .filter(|s| s.kind != SampleKind::Tracking)
            .all(|s| s.motion_blur_px < 0.05)
    );
}

#[test]
fn zooms_cover_the_whole_range() {
    let d = tiny_data();
    let zmin = d
        .samples
        .iter()
        .map(|s| s.input.zoom)
        .fold(f64::MAX, f64::min);
    let zmax = d.samples.iter().map(|s| s.input.zoom).fold(0.0, f64::max);
    assert!(zmin < 2.0 && zmax > 390.0, "zoom in [{zmin}, {zmax}]");
}

/// The visitor sees every sample once, in order, with the state it was read from: a
/// tracking sample with the step before it, a probe without; and visiting changes no bit.
#[test]
fn the_visitor_sees_each_sample_with_its_state() {
    let cfg = DataConfig {
        samples: 400,
        seed: 9,
        ..DataConfig::default()
    };
    let world = aerotrack_sim::World::paper();
    let mut seen = Vec::new();
    let visited = generate_visiting(&cfg, &world, &mut |v| {
        assert_eq!(v.sample.step, v.info.step);
        assert_eq!(v.sample.label.to_bits(), v.info.teacher_p.to_bits());
        assert_eq!(v.sample.input, v.info.srm);
        assert_eq!(
            aerotrack_sim::STABILITY_SCENARIOS[usize::from(v.sample.scenario)],
            v.scenario
        );
        match (v.sample.kind, v.previous) {
            (SampleKind::Tracking, Some(p)) => assert_eq!(p.step + 1, v.info.step),
            (SampleKind::Tracking, None) => panic!("a tracking sample without its step before"),
            (_, p) => assert!(p.is_none(), "a probe with a step before"),
        }
        seen.push((*v.sample, v.seed));
    })
    .unwrap();
    let plain = generate(&cfg, &world).unwrap();
    assert_eq!(visited.to_csv(), plain.to_csv());
    assert_eq!(seen.len(), plain.samples.len());
    for ((s, seed), p) in seen.iter().zip(&plain.samples) {
        assert_eq!(s, p);
        let scenario = world
            .scenario(aerotrack_sim::STABILITY_SCENARIOS[usize::from(p.scenario)])
            .unwrap();
        let round = u64::from(p.episode) / aerotrack_sim::STABILITY_SCENARIOS.len() as u64;
        assert_eq!(*seed, scenario.episode_seed(cfg.seed, round));
    }
}

#[test]
fn generation_is_deterministic_and_seeded() {
    let cfg = DataConfig {
        samples: 300,
        seed: 5,
        ..DataConfig::default()
    };
    let a = generate(&cfg, &aerotrack_sim::World::paper()).unwrap();
    let b = generate(&cfg, &aerotrack_sim::World::paper()).unwrap();
    assert_eq!(a.to_csv(), b.to_csv());
    let c = generate(
        &DataConfig { seed: 6, ..cfg },
        &aerotrack_sim::World::paper(),
    )
    .unwrap();
    assert_ne!(a.to_csv(), c.to_csv());
}

#[test]
fn csv_has_a_header_and_one_row_per_sample() {
    let d = tiny_data();
    let csv = d.to_csv();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER));
    assert!(CSV_HEADER.starts_with("range_m,aspect_deg,tilt_deg,zoom,flag,teacher_p"));
    let cols = CSV_HEADER.split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), d.samples.len());
    assert!(rows.iter().all(|r| r.split(',').count() == cols));
}

#[test]
fn split_is_by_episode_and_about_ninety_ten() {
    let d = tiny_data();
    let s = d.split(0.1).unwrap();
    assert_eq!(s.train.len() + s.val.len(), d.samples.len());
    let val_eps: std::collections::BTreeSet<u32> =
        s.val.iter().map(|&i| d.samples[i].episode).collect();
    assert!(
        s.train
            .iter()
            .all(|&i| !val_eps.contains(&d.samples[i].episode)),
        "no episode is on both sides"
    );
    let share = s.val.len() as f64 / d.samples.len() as f64;
    assert!((0.05..=0.2).contains(&share), "validation share {share}");
    assert_eq!(s, d.split(0.1).unwrap(), "the split is seeded");
}

fn check_invalid(cfg: DataConfig, field: &str) {
    match generate(&cfg, &aerotrack_sim::World::paper()) {
        Err(SrmError::Invalid { field: f, .. }) => assert_eq!(f, field),
        other => panic!("expected an Invalid {field}, got {other:?}"),
    }
}

#[test]
fn invalid_designs_name_the_field() {
    let d = DataConfig::default;
    check_invalid(DataConfig { samples: 0, ..d() }, "data.samples");
    check_invalid(
        DataConfig {
            samples_per_episode: 0,
            ..d()
        },
        "data.samples_per_episode",
    );
    check_invalid(
        DataConfig {
            snapshot_stride: 0,
            ..d()
        },
        "data.snapshot_stride",
    );
    check_invalid(
        DataConfig {
            log_zoom_share: f64::NAN,
            ..d()
        },
        "data.log_zoom_share",
    );
    check_invalid(
        DataConfig {
            band_zoom_share: 1.5,
            ..d()
        },
        "data.band_zoom_share",
    );
    check_invalid(
        DataConfig {
            log_zoom_share: 0.7,
            band_zoom_share: 0.7,
            ..d()
        },
        "data.log_zoom_share + data.band_zoom_share",
    );
    check_invalid(
        DataConfig {
            band_zoom: [200.0, 25.0],
            ..d()
        },
        "data.band_zoom",
    );
    check_invalid(
        DataConfig {
            probe_shares: [0.0; 4],
            ..d()
        },
        "data.probe_shares",
    );
    check_invalid(
        DataConfig {
            probe_shares: [1.0, -1.0, 1.0, 1.0],
            ..d()
        },
        "data.probe_shares",
    );
}

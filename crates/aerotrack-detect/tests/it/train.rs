//! Training: the same bits twice, mining that changes what is learnt only once it has
//! mined something, and settings that make no crop refused.

use aerotrack_detect::data::{DataSettings, generate};
use aerotrack_detect::train::{TrainSettings, train};
use aerotrack_sim::World;

/// Twelve small frames of one episode ([`crate::data::small`]'s first).
pub fn frames() -> Vec<aerotrack_detect::data::FrameSample> {
    let (settings, render) = crate::data::small();
    let settings = DataSettings {
        frames: 12,
        ..settings
    };
    generate(&settings, &World::paper(), &render).unwrap()
}

fn weights(frames: &[aerotrack_detect::data::FrameSample], s: &TrainSettings) -> Vec<u32> {
    let det = train(frames, s, |_, loss| assert!(loss.is_finite())).unwrap();
    det.net
        .vars()
        .iter()
        .flat_map(|v| v.flatten_all().unwrap().to_vec1::<f32>().unwrap())
        .map(f32::to_bits)
        .collect()
}

#[test]
fn training_repeats_and_mining_changes_the_crops_once_it_finds_boxes() {
    let frames = frames();
    let base = TrainSettings {
        steps: 6,
        batch: 4,
        crop: 32,
        levels: 2,
        ..TrainSettings::default()
    };
    let plain = weights(&frames, &base);
    assert_eq!(plain, weights(&frames, &base), "the same bits twice");
    // a round that mines nothing (no box can score above 1) leaves the crops alone
    let barren = TrainSettings {
        mine_every: 3,
        mine_frames: 4,
        mine_score: 1.5,
        ..base.clone()
    };
    assert_eq!(weights(&frames, &barren), plain);
    // a round that mines every box (any score) draws crops around them from then on
    let mining = TrainSettings {
        mine_score: 0.0,
        mined_share: 1.0,
        ..barren
    };
    let mined = weights(&frames, &mining);
    assert_eq!(mined, weights(&frames, &mining), "mining repeats");
    assert_ne!(mined, plain);
}

#[test]
fn settings_that_make_no_crop_are_errors() {
    let frames = frames();
    for bad in [
        TrainSettings {
            batch: 0,
            ..TrainSettings::default()
        },
        TrainSettings {
            crop: 30,
            ..TrainSettings::default()
        },
        TrainSettings {
            levels: 0,
            ..TrainSettings::default()
        },
    ] {
        let e = train(&frames, &bad, |_, _| {}).unwrap_err();
        assert!(e.to_string().contains("training needs"), "{e}");
    }
    assert!(train(&[], &TrainSettings::default(), |_, _| {}).is_err());
}

//! The bindings' argument handling in Rust (an embedded interpreter for the error texts);
//! the Python behaviour is tested by `python/tests`.

use pyo3::prelude::*;

use crate::env::action_of;
use crate::train::config_of;

fn message(e: PyErr) -> String {
    Python::attach(|py| e.value(py).to_string())
}

#[test]
fn actions_are_indices_in_0_to_4() {
    Python::initialize();
    let a = action_of([0, 1, 2, 4], "action").expect("in range");
    assert_eq!(a, aerotrack_sim::Action::Discrete([-2, -1, 0, 2]));
    let e = message(action_of([0, 5, 2, 2], "action").expect_err("5 is out of range"));
    assert!(e.contains("action") && e.contains("0..=4"), "{e}");
}

#[test]
fn a_training_config_is_the_recipe_with_the_overrides() {
    Python::initialize();
    let (c, teacher) = config_of(Some("paper"), r#"{"episodes": 12, "envs": 3}"#).expect("valid");
    let paper = aerotrack_registry::recipes::recipe("paper").expect("exists");
    let base = paper.config(&aerotrack_ppo::TrainConfig::default());
    assert_eq!((c.episodes, c.envs), (12, 3));
    assert_eq!(c.hidden, base.hidden);
    assert_eq!(teacher, paper.teacher_p);
    let e = message(config_of(None, r#"{"no_such_field": 1}"#).expect_err("unknown"));
    assert!(e.contains("no_such_field"), "{e}");
    let e = message(config_of(Some("magic"), "{}").expect_err("no such recipe"));
    assert!(e.contains("recipe") && e.contains("ours"), "{e}");
    let e = message(config_of(None, r#"{"episodes": 0}"#).expect_err("out of range"));
    assert!(e.contains("episodes"), "{e}");
}

#[test]
fn the_shown_training_config_is_the_one_a_run_uses() {
    Python::initialize();
    let shown = crate::train::train_config(Some("paper"), r#"{"episodes": 12}"#).expect("valid");
    let (c, _) = config_of(Some("paper"), r#"{"episodes": 12}"#).expect("valid");
    let back: aerotrack_ppo::TrainConfig = serde_json::from_str(&shown).expect("a TrainConfig");
    assert_eq!(back, c);
    let e = message(crate::train::train_config(None, r#"{"hidden": 0}"#).expect_err("range"));
    assert!(e.contains("hidden"), "{e}");
}

#[test]
fn a_bad_render_size_names_the_argument() {
    Python::initialize();
    let cfg = aerotrack_sim::SimConfig::default();
    let ok = crate::render::settings_of(&cfg, 64, 48).expect("in range");
    assert_eq!((ok.width, ok.height), (64, 48));
    assert_eq!(
        ok.visibility_km, cfg.teacher.visibility_km,
        "the world's haze"
    );
    for (w, h, field) in [
        (0, 48, "render_width"),
        (-3, 48, "render_width"),
        (64, 1 << 40, "render_height"),
        (64, 5000, "render_height"),
    ] {
        let e = message(crate::render::settings_of(&cfg, w, h).expect_err("out of range"));
        assert!(e.starts_with(field), "{e}");
    }
}

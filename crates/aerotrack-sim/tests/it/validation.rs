//! Bad configs are rejected with an error that names the field and the allowed range.

use aerotrack_sim::{Scenario, SimConfig, SimError};

/// Asserts that the TOML `text` is rejected with a message containing every `needle`.
fn check_rejected(text: &str, needles: &[&str]) {
    match SimConfig::from_toml_str(text, "test.toml") {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => {
            let msg = e.to_string();
            for n in needles {
                assert!(msg.contains(n), "'{msg}' should mention '{n}'");
            }
            assert!(!msg.contains('\n'), "one line: {msg}");
        }
    }
}

#[test]
fn out_of_range_values_name_the_field_and_range() {
    check_rejected("dt_s = 0.0", &["dt_s", "[0.001, 1]", "got 0"]);
    check_rejected("episode_steps = 0", &["episode_steps"]);
    check_rejected(
        "[gimbal]\ninitial_zoom = 500.0",
        &["gimbal.initial_zoom", "[1, 400]"],
    );
    check_rejected("[gimbal]\nalpha = -1.0", &["gimbal.alpha"]);
    check_rejected("[gimbal]\ntilt_min_deg = -100.0", &["gimbal.tilt_min_deg"]);
    check_rejected("[teacher]\nn50 = nan", &["teacher.n50", "NaN"]);
    check_rejected("[teacher]\nexposure_s = inf", &["teacher.exposure_s"]);
    check_rejected(
        "[sensor]\nlatency_frames = 3",
        &["sensor.latency_frames", "0 or 1"],
    );
    check_rejected("[reward]\nm = -0.5", &["reward.m"]);
    check_rejected(
        "signal_cut = { start_step = 120, end_step = 100 }",
        &["signal_cut", "start_step < end_step"],
    );
    check_rejected("[camera]\nzoom_max = 0.5", &["zoom_max"]);
}

/// Every error message prints a number in one form, the shortest that reads back
/// (`aerotrack_geometry::Num`): a tiny or huge value with an exponent, not `0.000…` with
/// three hundred zeros; an ordinary one as before (`got 0`, `[0.001, 1]`).
#[test]
fn tiny_and_huge_numbers_are_printed_short() {
    for (text, needles) in [
        ("dt_s = 1e-300", &["dt_s", "[0.001, 1]", "got 1e-300"][..]),
        ("dt_s = -2.5e300", &["got -2.5e300"]),
        (
            "[vehicle.limits]\nmax_accel_mps2 = -1e-300",
            &["vehicle.limits.max_accel_mps2", "(0, 20]", "got -1e-300"],
        ),
        (
            "[camera]\nzoom_min = 1e-300\nzoom_max = 1e-301",
            &["zoom_max", "(zoom_min = 1e-300, 10000]", "got 1e-301"],
        ),
        (
            "[gimbal]\ntilt_min_deg = -1e-200\ntilt_max_deg = -1e-100",
            &["gimbal.tilt_max_deg", "[-1e-200, 0]", "got -1e-100"],
        ),
    ] {
        check_rejected(text, needles);
        let msg = SimConfig::from_toml_str(text, "test.toml")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(msg.len() < 200, "{} bytes: {msg}", msg.len());
        assert!(!msg.contains("0.0000"), "{msg}");
    }
}

#[test]
fn sub_model_errors_carry_their_path() {
    check_rejected(
        "[vehicle]\nnominal_speed_mps = nan",
        &["vehicle.", "nominal_speed_mps"],
    );
    check_rejected("[uav]\naltitude_m = -5.0", &["uav.", "altitude_m"]);
    check_rejected(
        "[vibration]\nsigma_deg = -1.0",
        &["vibration.", "sigma_deg"],
    );
}

#[test]
fn unknown_fields_and_bad_syntax_are_errors() {
    check_rejected("dt = 0.1", &["test.toml", "dt"]);
    check_rejected("[gimbal]\nalpah = 50.0", &["alpah"]);
    check_rejected("dt_s = ", &["test.toml"]);
}

#[test]
fn partial_configs_keep_the_other_defaults() {
    let cfg = SimConfig::from_toml_str("[gimbal]\nalpha = 40.0", "x.toml").unwrap();
    assert_eq!(cfg.get().gimbal.alpha, 40.0);
    assert_eq!(cfg.get().gimbal.beta, 5.0);
    assert_eq!(cfg.get().episode_steps, 400);
}

#[test]
fn unknown_scenarios_list_the_known_ones() {
    match Scenario::builtin("zigzag") {
        Err(e @ SimError::UnknownScenario { .. }) => {
            let m = e.to_string();
            assert!(m.contains("zigzag") && m.contains("s-curve") && m.contains("robustness"));
        }
        other => panic!("expected UnknownScenario, got {other:?}"),
    }
}

#[test]
fn missing_files_are_io_errors_naming_the_path() {
    let e = SimConfig::load(std::path::Path::new("/nonexistent/world.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/world.toml"));
}

#[test]
fn scenarios_have_distinct_seed_streams() {
    let a = Scenario::builtin("normal").unwrap().episode_seed(1, 0);
    let b = Scenario::builtin("rectilinear").unwrap().episode_seed(1, 0);
    assert_ne!(
        a, b,
        "normal and rectilinear are the same world but different samples"
    );
}

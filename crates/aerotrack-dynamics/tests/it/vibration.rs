//! The vibration process has the configured stationary std and correlation.

use aerotrack_dynamics::{Vibration, VibrationConfig};

use crate::rng;

#[test]
fn vibration_std_and_autocorrelation_match_the_config() {
    let config = VibrationConfig::default();
    let dt = 0.1;
    let mut r = rng(21);
    let mut vibration = Vibration::new(&config, dt, &mut r);
    let n = 200_000;
    let (mut tilt, mut roll) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let (t, r_) = vibration.step(&mut r);
        tilt.push(t);
        roll.push(r_);
    }
    let a = libm::exp(-dt / config.tau_s);
    let stats = |xs: &[f64]| {
        let m = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / xs.len() as f64;
        let cov =
            xs.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>() / (xs.len() - 1) as f64;
        (m, var.sqrt(), cov / var)
    };
    for (name, xs) in [("tilt", &tilt), ("roll", &roll)] {
        let (m, std, rho) = stats(xs);
        eprintln!("vibration {name}: mean {m:.4}°, std {std:.4}°, lag-1 ρ {rho:.4} (a = {a:.4})");
        assert!(
            (std - config.sigma_deg).abs() < 0.15 * config.sigma_deg,
            "{name} std {std}"
        );
        assert!((rho - a).abs() < 0.02, "{name} rho {rho}");
        assert!(m.abs() < 0.01, "{name} mean {m}");
    }
    let cross = tilt.iter().zip(&roll).map(|(t, r_)| t * r_).sum::<f64>() / n as f64;
    assert!(
        (cross / 0.01).abs() < 0.05,
        "tilt and roll are independent: {cross}"
    );
}

#[test]
fn zero_sigma_turns_vibration_off() {
    let config = VibrationConfig {
        sigma_deg: 0.0,
        ..VibrationConfig::default()
    };
    let mut r = rng(22);
    let mut vibration = Vibration::new(&config, 0.1, &mut r);
    for _ in 0..100 {
        assert_eq!(vibration.step(&mut r), (0.0, 0.0));
        assert_eq!(vibration.rates_deg_s(), (0.0, 0.0));
    }
}

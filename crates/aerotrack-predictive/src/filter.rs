//! A scalar constant-velocity Kalman filter: one line-of-sight angle and its rate.
//!
//! The state is x = [θ, θ̇] (degrees, degrees per second). A step of dt predicts
//! x ← F·x, P ← F·P·Fᵀ + Q with F = [[1, dt], [0, 1]] and the white-acceleration process
//! noise Q = q·[[dt³/3, dt²/2], [dt²/2, dt]]; a measurement z of θ with variance r updates
//! x ← x + K·(z − θ), P ← (I − K·H)·P with H = [1, 0], S = P₀₀ + r, K = P·Hᵀ/S.

use serde::{Deserialize, Serialize};

/// One axis of the line of sight: angle, rate and their covariance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisFilter {
    /// Angle (degrees).
    pub angle: f64,
    /// Rate (degrees per second).
    pub rate: f64,
    /// Covariance [[P_θθ, P_θθ̇], [P_θ̇θ, P_θ̇θ̇]] (degrees², degrees²/s, degrees²/s²).
    pub cov: [[f64; 2]; 2],
}

impl AxisFilter {
    /// A filter at `angle` with zero rate, standard deviations `sigma_angle` (degrees) and
    /// `sigma_rate` (degrees per second), uncorrelated.
    pub fn new(angle: f64, sigma_angle: f64, sigma_rate: f64) -> Self {
        Self {
            angle,
            rate: 0.0,
            cov: [
                [sigma_angle * sigma_angle, 0.0],
                [0.0, sigma_rate * sigma_rate],
            ],
        }
    }

    /// Advances the state by `dt` seconds with process noise intensity `q` (degrees² per
    /// second³: the spectral density of the rate's random walk).
    pub fn predict(&mut self, dt: f64, q: f64) {
        let [[p00, p01], [p10, p11]] = self.cov;
        self.angle += self.rate * dt;
        let (dt2, dt3) = (dt * dt, dt * dt * dt);
        let n00 = p00 + dt * (p01 + p10) + dt2 * p11 + q * dt3 / 3.0;
        let n01 = p01 + dt * p11 + q * dt2 / 2.0;
        let n10 = p10 + dt * p11 + q * dt2 / 2.0;
        let n11 = p11 + q * dt;
        self.cov = [[n00, n01], [n10, n11]];
    }

    /// Folds in a measurement `z` of the angle with variance `r` (degrees²); returns the
    /// normalised innovation (z − θ)/√S.
    pub fn update(&mut self, z: f64, r: f64) -> f64 {
        let [[p00, p01], [p10, p11]] = self.cov;
        let s = p00 + r;
        let innovation = z - self.angle;
        let (k0, k1) = (p00 / s, p10 / s);
        self.angle += k0 * innovation;
        self.rate += k1 * innovation;
        self.cov = [
            [(1.0 - k0) * p00, (1.0 - k0) * p01],
            [p10 - k1 * p00, p11 - k1 * p01],
        ];
        innovation / s.sqrt()
    }

    /// The angle predicted `horizon_s` seconds ahead (constant rate).
    pub fn angle_at(&self, horizon_s: f64) -> f64 {
        self.angle + self.rate * horizon_s
    }

    /// The standard deviation of the angle predicted `horizon_s` seconds ahead, without
    /// process noise over the horizon (that is added by the caller's [`AxisFilter::predict`]
    /// when it matters).
    pub fn sigma_at(&self, horizon_s: f64) -> f64 {
        let [[p00, p01], [p10, p11]] = self.cov;
        let h = horizon_s;
        (p00 + h * (p01 + p10) + h * h * p11).max(0.0).sqrt()
    }

    /// The standard deviation of the rate (degrees per second).
    pub fn sigma_rate(&self) -> f64 {
        self.cov[1][1].max(0.0).sqrt()
    }
}

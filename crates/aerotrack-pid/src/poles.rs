//! Closed-loop poles of the per-axis PID loop, to show which gains are stable at which zoom.
//!
//! Plant (one image axis, small angles): the error moves by g pixels per degree of command,
//! e_{k+1} = e_k + g·u_k + disturbance, with g = f_px·π/180 (22.3 px/° at 50×, 8× that at
//! 400×). The controller sees the error `latency` frames late. With the PID
//! C(z) = Kp + Ki·z/(z − 1) + Kd·(z − 1)/z the characteristic polynomial is
//! (z − 1)²·z^(L+1) − g·[Kp·(z − 1)·z + Ki·z² + Kd·(z − 1)²] = 0.

use crate::PidGains;

/// A complex number, just enough for polynomial roots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    fn div(self, o: Self) -> Self {
        let d = o.re * o.re + o.im * o.im;
        Self::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
    /// The modulus |z|.
    pub fn norm(self) -> f64 {
        libm::hypot(self.re, self.im)
    }
}

/// Monic polynomial roots by the Durand–Kerner iteration (`coeffs` from the highest power,
/// leading coefficient non-zero).
fn roots(coeffs: &[f64]) -> Vec<Complex> {
    let n = coeffs.len() - 1;
    let lead = coeffs[0];
    let c: Vec<f64> = coeffs.iter().map(|v| v / lead).collect();
    let eval = |z: Complex| {
        c.iter().fold(Complex::new(0.0, 0.0), |acc, &a| {
            acc.mul(z).add(Complex::new(a, 0.0))
        })
    };
    let seed = Complex::new(0.4, 0.9);
    let mut z: Vec<Complex> = (0..n)
        .scan(Complex::new(1.0, 0.0), |p, _| {
            *p = p.mul(seed);
            Some(*p)
        })
        .collect();
    for _ in 0..500 {
        let mut delta = 0.0f64;
        for i in 0..n {
            let mut den = Complex::new(1.0, 0.0);
            for j in 0..n {
                if i != j {
                    den = den.mul(z[i].sub(z[j]));
                }
            }
            let step = eval(z[i]).div(den);
            z[i] = z[i].sub(step);
            delta = delta.max(step.norm());
        }
        if delta < 1e-14 {
            break;
        }
    }
    z
}

/// The closed-loop poles of one PID axis with plant gain `g` (pixels per degree) and the
/// error seen `latency` frames late. The loop is stable when every |pole| < 1.
pub fn closed_loop_poles(gains: &PidGains, g: f64, latency: usize) -> Vec<Complex> {
    // (z − 1)² z^(L+1): coefficients of z^(L+3) … z^0.
    let degree = latency + 3;
    let mut p = vec![0.0; degree + 1];
    p[0] = 1.0;
    p[1] = -2.0;
    p[2] = 1.0;
    // − g·[Kp (z² − z) + Ki z² + Kd (z² − 2z + 1)] on the last three coefficients.
    let (kp, ki, kd) = (gains.kp, gains.ki, gains.kd);
    p[degree - 2] -= g * (kp + ki + kd);
    p[degree - 1] -= g * (-kp - 2.0 * kd);
    p[degree] -= g * kd;
    roots(&p)
}

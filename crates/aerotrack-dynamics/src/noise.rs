//! Normal and exponential draws in plain arithmetic and the `libm` crate, so that a seed
//! gives the same numbers on every CPU. `rand_distr`'s ziggurat samplers call the system's
//! `exp` and `ln` in their rare wedge and tail branches (about one draw in 4,000), and glibc
//! picks FMA or non-FMA code for those at run time, whose last bits differ.
//!
//! Normals come from Marsaglia's polar method: draw (u, v) uniform on the square
//! (−1, 1)², keep it when 0 < s = u² + v² < 1 (π/4 of the time), and then
//! u·√(−2 ln s / s) and v·√(−2 ln s / s) are two independent standard normals. Exponentials
//! are −ln(1 − U) for U uniform on [0, 1).

use rand::Rng;
use rand::distr::Distribution;

/// Two independent standard normal draws (one accepted pair of the polar method).
#[inline]
pub fn normal_pair<R: Rng + ?Sized>(rng: &mut R) -> [f64; 2] {
    loop {
        let u = rng.random::<f64>() * 2.0 - 1.0;
        let v = rng.random::<f64>() * 2.0 - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            let f = (-2.0 * libm::log(s) / s).sqrt();
            return [u * f, v * f];
        }
    }
}

/// The standard normal distribution N(0, 1): the first of a [`normal_pair`].
#[derive(Clone, Copy, Debug, Default)]
pub struct StandardNormal;

impl Distribution<f64> for StandardNormal {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        normal_pair(rng)[0]
    }
}

/// The exponential distribution with rate 1: −ln(1 − U).
#[derive(Clone, Copy, Debug, Default)]
pub struct Exp1;

impl Distribution<f64> for Exp1 {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        -libm::log(1.0 - rng.random::<f64>())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_draws_have_their_distributions_moments() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let n = 200_000;
        let (mut s1, mut s2, mut s4, mut cross) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..n / 2 {
            let [a, b] = normal_pair(&mut rng);
            for x in [a, b] {
                s1 += x;
                s2 += x * x;
                s4 += x * x * x * x;
            }
            cross += a * b;
        }
        let nf = n as f64;
        assert!((s1 / nf).abs() < 0.01, "mean {}", s1 / nf);
        assert!((s2 / nf - 1.0).abs() < 0.02, "variance {}", s2 / nf);
        assert!((s4 / nf - 3.0).abs() < 0.1, "fourth moment {}", s4 / nf);
        assert!((cross / (nf / 2.0)).abs() < 0.02, "the pair's correlation");
        let (mut e1, mut e2) = (0.0, 0.0);
        for _ in 0..n {
            let x: f64 = rng.sample(Exp1);
            assert!(x >= 0.0 && x.is_finite());
            e1 += x;
            e2 += x * x;
        }
        assert!((e1 / nf - 1.0).abs() < 0.01, "mean {}", e1 / nf);
        assert!((e2 / nf - 2.0).abs() < 0.05, "second moment {}", e2 / nf);
    }
}

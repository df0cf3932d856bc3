//! Seeded Gaussian noise: ChaCha8 and Box-Muller, so the same seed gives the same samples on
//! every platform.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded source of standard normal samples.
#[derive(Clone, Debug)]
pub struct GaussianNoise {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl GaussianNoise {
    /// A source seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// Uniform in `(0, 1]`.
    fn uniform(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// One standard normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let r = (-2.0 * self.uniform().ln()).sqrt();
        let phi = 2.0 * core::f64::consts::PI * self.uniform();
        self.spare = Some(r * phi.sin());
        r * phi.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_and_determinism() {
        let mut a = GaussianNoise::new(7);
        let mut b = GaussianNoise::new(7);
        let n = 20_000;
        let (mut m, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let z = a.sample();
            assert_eq!(z, b.sample());
            m += z;
            s2 += z * z;
        }
        m /= n as f64;
        s2 /= n as f64;
        assert!(m.abs() < 0.03, "mean {m}");
        assert!((s2 - 1.0).abs() < 0.05, "var {s2}");
    }
}

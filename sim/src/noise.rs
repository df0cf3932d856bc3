//! Seeded localisation noise on the pose a controller is given.
//!
//! This generator and the plant's velocity noise
//! ([`crate::plant::GaussianNoise`]) stay two: both are Box-Muller on a `ChaCha8Rng`,
//! but they draw different streams (this one takes `1 - U[0, 1)` for the radius, computes
//! both normals of a pair and discards one of every second pair; the plant's takes
//! `(k + 1) 2^-53` and keeps the spare), and the default run's outputs depend on both streams
//! bit for bit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seeded Gaussian localisation noise (Box-Muller on a `ChaCha8Rng`), independent at every
/// measurement.
#[derive(Clone, Debug)]
pub struct LocalisationNoise {
    rng: ChaCha8Rng,
    position_m: f64,
    heading_rad: f64,
}

impl LocalisationNoise {
    /// Noise with standard deviations `position_m` per axis and `heading_rad`, seeded by
    /// `seed`.
    pub fn new(position_m: f64, heading_rad: f64, seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            position_m,
            heading_rad,
        }
    }

    fn gaussian_pair(&mut self) -> (f64, f64) {
        let u1: f64 = 1.0 - self.rng.random::<f64>(); // (0, 1]
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        (r * c, r * s)
    }

    /// The measured pose: `pose` plus noise.
    ///
    /// # Allocation
    /// None.
    pub fn measure(&mut self, pose: &[f64; 3]) -> [f64; 3] {
        let (a, b) = self.gaussian_pair();
        let (c, _) = self.gaussian_pair();
        [
            pose[0] + self.position_m * a,
            pose[1] + self.position_m * b,
            pose[2] + self.heading_rad * c,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_seeded() {
        let mut a = LocalisationNoise::new(0.01, 0.01, 7);
        let mut b = LocalisationNoise::new(0.01, 0.01, 7);
        let xs: Vec<[f64; 3]> = (0..1000).map(|_| a.measure(&[0.0; 3])).collect();
        let ys: Vec<[f64; 3]> = (0..1000).map(|_| b.measure(&[0.0; 3])).collect();
        assert_eq!(xs, ys);
        let sd = (xs.iter().map(|p| p[0] * p[0]).sum::<f64>() / 1000.0).sqrt();
        assert!((sd - 0.01).abs() < 0.001, "{sd}");
    }
}

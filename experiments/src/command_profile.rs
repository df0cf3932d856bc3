//! The piecewise-constant velocity commands the low-level experiments track: recorded
//! ([`CommandProfile::from_samples`]), interpolated from knots, or the built-in MPC-like
//! profile of the RESO-against-PID comparison ([`CommandProfile::mpc_like`]).

use super::DynamicsError;
use agv_runtime::limits::KinematicLimits;

/// A piecewise-constant velocity command: one `[v_r, omega_r]` per period.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandProfile {
    period_s: f64,
    samples: Vec<[f64; 2]>,
}

impl CommandProfile {
    /// A profile from recorded commands (e.g. the tracking MPC's).
    ///
    /// # Errors
    /// [`DynamicsError::Profile`] if `period_s` is not positive and finite, `samples` is
    /// empty, or a sample is not finite.
    pub fn from_samples(period_s: f64, samples: Vec<[f64; 2]>) -> Result<Self, DynamicsError> {
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(DynamicsError::Profile("period must be positive and finite"));
        }
        if samples.is_empty() {
            return Err(DynamicsError::Profile("no samples"));
        }
        if samples.iter().flatten().any(|x| !x.is_finite()) {
            return Err(DynamicsError::Profile("a sample is not finite"));
        }
        Ok(Self { period_s, samples })
    }

    /// A profile sampled every `period_s` from the piecewise-linear interpolation of knots
    /// `(t_s, v_r, omega_r)` (times increasing, first at 0).
    ///
    /// # Errors
    /// As [`CommandProfile::from_samples`], and if the knots are fewer than two or not
    /// increasing in time.
    pub fn from_knots(period_s: f64, knots: &[(f64, f64, f64)]) -> Result<Self, DynamicsError> {
        if knots.len() < 2
            || knots
                .windows(2)
                .any(|w| w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater))
        {
            return Err(DynamicsError::Profile(
                "knots must be two or more, increasing in time",
            ));
        }
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(DynamicsError::Profile("period must be positive and finite"));
        }
        let end = knots[knots.len() - 1].0;
        let n = (end / period_s).floor() as usize + 1;
        let mut j = 0;
        let samples = (0..n)
            .map(|i| {
                let t = i as f64 * period_s;
                while j + 2 < knots.len() && t > knots[j + 1].0 {
                    j += 1;
                }
                let (a, b) = (knots[j], knots[j + 1]);
                let s = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
                [a.1 + s * (b.1 - a.1), a.2 + s * (b.2 - a.2)]
            })
            .collect();
        Self::from_samples(period_s, samples)
    }

    /// A 35 s command at 20 Hz with the character of the tracking MPC's output within the
    /// paper's limits (`0 <= v <= 0.4`, `|omega| <= 0.4`, `v + 0.8 |omega| <= 0.6`): start,
    /// acceleration at 0.4 m/s^2, cruise, a slowed 90-degree-class turn, an S-bend, a stop,
    /// a spin in place, a short move and a hard stop (0.5 m/s^2).
    pub fn mpc_like() -> Self {
        const KNOTS: [(f64, f64, f64); 24] = [
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (2.0, 0.4, 0.0),
            (6.0, 0.4, 0.0),
            (7.0, 0.2, 0.0),
            (7.5, 0.2, 0.4),
            (10.5, 0.2, 0.4),
            (11.0, 0.2, 0.0),
            (12.0, 0.4, 0.0),
            (16.0, 0.4, 0.0),
            (16.5, 0.25, -0.2),
            (18.0, 0.25, -0.4),
            (19.5, 0.25, 0.3),
            (21.0, 0.3, 0.0),
            (24.0, 0.3, 0.0),
            (25.5, 0.0, 0.0),
            (27.0, 0.0, 0.0),
            (27.5, 0.0, 0.4),
            (30.0, 0.0, 0.4),
            (30.5, 0.0, 0.0),
            (31.5, 0.2, 0.0),
            (33.0, 0.2, 0.0),
            (33.4, 0.0, 0.0),
            (35.0, 0.0, 0.0),
        ];
        Self::from_knots(0.05, &KNOTS).expect("the built-in knots are valid")
    }

    /// Command period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The commands `[v_r, omega_r]`.
    pub fn samples(&self) -> &[[f64; 2]] {
        &self.samples
    }

    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        self.period_s * self.samples.len() as f64
    }

    /// True when every sample is within `limits` up to `tol`.
    pub fn within(&self, limits: &KinematicLimits, tol: f64) -> bool {
        self.samples
            .iter()
            .all(|&[v, w]| limits.contains(v, w, tol))
    }
}

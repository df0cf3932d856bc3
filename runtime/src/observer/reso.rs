//! One RESO channel for a first-order plant `eta' = f(eta, w) + b u` (`eq2`): the observer
//! (`eq4`), its output (`eq5`), the control law (`eq6`) and its saturation (`eq7`).

use super::error::{negative_gain, ResoError};
use super::sat::sat_eps;
use crate::real::Real;
use crate::setting::{positive, BadSetting};

/// How the continuous observer `eq4` is turned into a difference equation at step `h`.
///
/// With `a = L / eps` the observer is `s' = a (eta - s) + b0 u`, `xi_hat = a (eta - s)`.
///
/// * [`Discretisation::Euler`] (default): `s+ = s + h (a (eta - s) + b0 u)`. At the paper's
///   `eps = 0.01`, `L = 1`, `h = 0.01` we have `h a = 1`, so `s+ = eta + h b0 u` and the
///   estimate becomes the one-step difference `xi_hat_k = (eta_k - eta_{k-1}) / h - b0 u_{k-1}`:
///   a deadbeat observer that reproduces exactly what the last interval revealed about the
///   uncertainty. Stable for `0 < h a < 2`.
/// * [`Discretisation::Zoh`]: the exact solution for `eta` and `u` held over the step,
///   `s+ = p s + (1 - p)(eta + b0 u / a)` with `p = exp(-h a)`. Stable for every `h`, but at
///   `h a = 1` it keeps `p = 0.37` of the old state, and `eta` is not in fact held (the
///   plant moves during the step): the estimate lags and is biased while `eta` moves. In the
///   RESO-vs-PID experiment this triples the RMSE of `v` in case 1 and lowers the 100 Hz
///   stability boundary from `b / b0 = 1.950` to `1.933`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Discretisation {
    /// Forward Euler (deadbeat at `h L / eps = 1`).
    #[default]
    Euler,
    /// Zero-order-hold exact discretisation.
    Zoh,
}

/// Settings of one RESO channel. Defaults are the paper's (Section V): `eps = 0.01`,
/// `L = 1`, `b0 = 1`, `K = -5`, `M_u = 10`, at 100 Hz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelSettings {
    /// Small constant `eps` of `eq4`-`eq7` (also the width of `sat_eps`). Must be > 0.
    /// Default 0.01.
    pub eps: f64,
    /// Observer gain `L` of `eq4`. Must be > 0. Default 1.
    pub observer_gain: f64,
    /// Nominal control gain `b0` of `eq4`/`eq6`: only its sign must match the plant's.
    /// Must be > 0 (a plant with a negative gain is handled by negating `u`). Default 1.
    pub b0: f64,
    /// Feedback gain `K` of `eq6`. Must be < 0. Default -5.
    pub k: f64,
    /// Saturation bound `M_u` of `eq7`. Must be > 0. Default 10.
    pub m_u: f64,
    /// Sampling step `h` (s). Must be > 0. Default 0.01 (100 Hz).
    pub dt_s: f64,
    /// Discretisation of the observer. Default [`Discretisation::Euler`].
    pub discretisation: Discretisation,
}

impl Default for ChannelSettings {
    fn default() -> Self {
        Self {
            eps: 0.01,
            observer_gain: 1.0,
            b0: 1.0,
            k: -5.0,
            m_u: 10.0,
            dt_s: 0.01,
            discretisation: Discretisation::Euler,
        }
    }
}

impl ChannelSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("eps", self.eps)?;
        positive("observer_gain", self.observer_gain)?;
        positive("b0", self.b0)?;
        negative_gain("k", self.k)?;
        positive("m_u", self.m_u)?;
        positive("dt_s", self.dt_s)
    }
}

/// What one control step computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelStep<T = f64> {
    /// Saturated control `u` of `eq7`.
    pub u: T,
    /// Unsaturated control `psi` of `eq6`.
    pub psi: T,
    /// Estimate `xi_hat` of the total uncertainty (`eq5`).
    pub xi_hat: T,
}

/// One RESO channel: observer state and the control law, in the scalar `T` (`f64`, or `f32`
/// on a single-precision FPU; the settings stay `f64` and are converted once). `Copy`, no
/// allocation, `no_std`.
///
/// Per sample call [`ResoChannel::control`] with the measurement, then
/// [`ResoChannel::observe`] with the input actually applied (after any further actuator
/// limit), or [`ResoChannel::step`] for both at once.
#[derive(Clone, Copy, Debug)]
pub struct ResoChannel<T = f64> {
    settings: ChannelSettings,
    /// `a = L / eps`.
    a: T,
    /// The observer update `s+ = c[0] s + c[1] eta + c[2] u` of the chosen discretisation.
    c: [T; 3],
    /// `1 / b0`.
    inv_b0: T,
    /// `c[2] / b0`, to move `b0` ([`ResoChannel::set_b0`]).
    c2_per_b0: T,
    /// `1 / M_u`.
    inv_m_u: T,
    /// `K`, `M_u`, `eps`, `h`, `b0` in `T`.
    k: T,
    m_u: T,
    eps: T,
    dt: T,
    b0: T,
    /// Observer state `s` (`varsigma` of `eq4`).
    s: T,
    /// Last finite measurement used by `control`.
    eta: T,
    xi_hat: T,
    initialised: bool,
}

impl ResoChannel {
    /// `f64`: [`ResoChannel::create`] with the scalar fixed, so that `ResoChannel::new(settings)` needs
    /// no type annotation. For `f32`: `ResoChannel::<f32>::create(settings)`.
    ///
    /// # Errors
    /// As [`ResoChannel::create`].
    pub fn new(settings: ChannelSettings) -> Result<Self, ResoError> {
        Self::create(settings)
    }
}

impl<T: Real> ResoChannel<T> {
    /// A channel with validated settings. The observer initialises itself on the first
    /// measurement (`s = eta`, so `xi_hat = 0`), which avoids the peaking of an arbitrary
    /// initial error; [`ResoChannel::reset`] sets it explicitly.
    ///
    /// # Errors
    /// [`ResoError::Setting`] as [`ChannelSettings::validate`].
    pub fn create(settings: ChannelSettings) -> Result<Self, ResoError> {
        settings.validate()?;
        // The coefficients in f64, then once into T.
        let a = settings.observer_gain / settings.eps;
        let c = match settings.discretisation {
            Discretisation::Euler => {
                let ha = settings.dt_s * a;
                [1.0 - ha, ha, settings.dt_s * settings.b0]
            }
            Discretisation::Zoh => {
                let p = libm::exp(-settings.dt_s * a);
                [p, 1.0 - p, (1.0 - p) * settings.b0 / a]
            }
        };
        let f = T::from_f64;
        Ok(Self {
            settings,
            a: f(a),
            c: c.map(f),
            inv_b0: f(1.0 / settings.b0),
            c2_per_b0: f(c[2] / settings.b0),
            inv_m_u: f(1.0 / settings.m_u),
            k: f(settings.k),
            m_u: f(settings.m_u),
            eps: f(settings.eps),
            dt: f(settings.dt_s),
            b0: f(settings.b0),
            s: T::ZERO,
            eta: T::ZERO,
            xi_hat: T::ZERO,
            initialised: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &ChannelSettings {
        &self.settings
    }

    /// Set the observer state `s`. `reset(eta)` gives a zero estimate at measurement `eta`.
    pub fn reset(&mut self, s: T) {
        self.s = s;
        self.eta = s;
        self.xi_hat = T::ZERO;
        self.initialised = true;
    }

    /// The nominal gain `b0` in use.
    pub fn b0(&self) -> T {
        self.b0
    }

    /// Replace the nominal gain `b0` (of `eq4` and `eq6`) from the next step on, e.g. by a
    /// payload estimate ([`super::adaptive`]). The observer state is kept. `b0` must be
    /// finite and > 0; otherwise nothing changes.
    #[inline]
    pub fn set_b0(&mut self, b0: T) {
        if b0.is_finite() && b0 > T::ZERO {
            self.b0 = b0;
            self.inv_b0 = T::ONE / b0;
            self.c[2] = self.c2_per_b0 * b0;
        }
    }

    /// Observer state `s` of `eq4`.
    pub fn state(&self) -> T {
        self.s
    }

    /// Last estimate `xi_hat` (`eq5`).
    pub fn xi_hat(&self) -> T {
        self.xi_hat
    }

    /// The control of `eq5`-`eq7` for measurement `eta`, reference `r` and its derivative
    /// `r_dot`. Stores `eta` for the following [`ResoChannel::observe`]. `eta` must be finite
    /// (the two-channel controller screens it).
    #[inline]
    pub fn control(&mut self, eta: T, r: T, r_dot: T) -> ChannelStep<T> {
        self.control_bounded(eta, r, r_dot, T::NEG_INFINITY, T::INFINITY)
    }

    /// [`ResoChannel::control`] with the demanded acceleration `K (eta - r) + r_dot` of `eq6`
    /// kept within `[accel_lo, accel_hi]` (a velocity envelope, [`super::VelocityEnvelope`])
    /// before the uncertainty is cancelled.
    #[inline]
    pub fn control_bounded(
        &mut self,
        eta: T,
        r: T,
        r_dot: T,
        accel_lo: T,
        accel_hi: T,
    ) -> ChannelStep<T> {
        if !self.initialised {
            self.reset(eta);
        }
        self.eta = eta;
        self.xi_hat = self.a * (eta - self.s);
        let feedback = self.k * (eta - r);
        // Without bounds, `eq6` in its own order of operations, so that the unbounded
        // controller's outputs are the same to the last bit as before the bounds existed.
        let psi = if accel_lo == T::NEG_INFINITY && accel_hi == T::INFINITY {
            (feedback - self.xi_hat + r_dot) * self.inv_b0
        } else {
            let demand = (feedback + r_dot).min(accel_hi).max(accel_lo);
            (demand - self.xi_hat) * self.inv_b0
        };
        let u = self.m_u * sat_eps(psi * self.inv_m_u, self.eps);
        ChannelStep {
            u,
            psi,
            xi_hat: self.xi_hat,
        }
    }

    /// Advance the observer one step with the applied input `u` and the measurement given to
    /// the last [`ResoChannel::control`].
    #[inline]
    pub fn observe(&mut self, u: T) {
        let c = &self.c;
        self.s = c[0] * self.s + c[1] * self.eta + c[2] * u;
    }

    /// Advance the observer without a measurement: `s+ = s + h (xi_hat + b0 u)`, the model
    /// prediction with the last estimate held. Used when a sample is not finite.
    #[inline]
    pub fn predict(&mut self, u: T) {
        self.s += self.dt * (self.xi_hat + self.b0 * u);
        self.eta = self.s + self.xi_hat / self.a;
    }

    /// [`ResoChannel::control`] then [`ResoChannel::observe`] with the saturated `u`.
    #[inline]
    pub fn step(&mut self, eta: T, r: T, r_dot: T) -> ChannelStep<T> {
        let out = self.control(eta, r, r_dot);
        self.observe(out.u);
        out
    }
}

//! Payload adaptation of the RESO's nominal gains `b0` (`eq18`, `eq19`): an online estimate of
//! the vehicle's mass and yaw inertia from the velocities it measures and the inputs it applies.
//!
//! ## Why
//! At 100 Hz the deadbeat observer's loop has bandwidth in proportion to `b / b0`, so with a
//! fixed `b0` a payload that lowers the true gain `b` slows the loop (the paper's `b0 = 1` gives
//! `b / b0 = 0.33` empty and `0.083` at three times the vehicle's mass). The loop is stable for
//! `b / b0 < 1.95` ([`super`]'s "Sampled time"), so `b0` may be lowered towards `b` only as far
//! as a sudden removal of the payload, which raises `b` at once, keeps that bound.
//!
//! ## The estimate
//! Per channel, `eta' = f + b u` with `f` slowly varying (external force, friction; under motor
//! drive the back-EMF is moved to the input side, `u_eff = u - e eta`). Over two adjacent
//! windows of `N` samples the velocity changes are `eta_k - eta_{k-N} = b h Sum u + f N h`; their
//! difference cancels a constant `f`:
//!
//! ```text
//! y_k = eta_k - 2 eta_{k-N} + eta_{k-2N}          (measured)
//! x_k = h (Sum_{j=k-N}^{k-1} u_j - Sum_{j=k-2N}^{k-N-1} u_j)
//! y_k = b x_k + noise
//! ```
//!
//! a regression with one parameter and no intercept, written `x_k = theta y_k` with
//! `theta = 1 / b` (in proportion to the mass) so that the regressor, the measured velocity
//! change, has the same size whatever the payload and data from before a payload change do not
//! outweigh the new. `theta` is estimated by recursive least squares in information form with
//! forgetting `lambda`, updated only when the excitation is
//! enough (`|b_hat x_k| >= min_excitation`, i.e. the input changed enough to move the velocity
//! measurably: the start and end of an acceleration or a turn). The estimate does not drift
//! while there is nothing to learn (no forgetting without an update).
//!
//! The mass follows as `M_hat = g c_v theta_v` (`c_v = 1 / r_w`, the input gain `g` = 1 for
//! wheel torques, `k_t / R_a` for motor voltages), the inertia as `I_hat = g c_w theta_w`
//! (`c_w = l_w / (2 r_w)`), with `b_hat = 1 / theta`, as in [`crate::vehicle::VehicleParams::gains`].
//!
//! ## The gain used
//! `b0 = clamp(b_hat, b_empty / max_ratio, b_empty)`: never above the empty vehicle's gain
//! (the true gain is never above it: a payload only adds mass), never below `b_empty /
//! max_ratio`, so that `b / b0 <= max_ratio` (default 1.8 < 1.95) holds at every step for every
//! payload, also in the instant a payload is removed. A heavy vehicle therefore runs at
//! `b / b0 = max_ratio M_0 / M` rather than the fixed gain's `b / b_paper`; the empty one at
//! `b / b0 = 1`.

use crate::real::Real;
use crate::setting::{positive, require, BadSetting};

/// Longest window `N` (samples) of [`PayloadAdaptation::window`].
pub const MAX_WINDOW: usize = 32;
const RING: usize = 2 * MAX_WINDOW + 1;

/// Settings of the payload adaptation ([`super::ResoSettings::adaptation`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadAdaptation {
    /// Gain `b_empty` of the `v` channel for the empty vehicle (`g / (M_0 r_w)`): the upper
    /// bound of the true gain, and the first estimate. Must be > 0.
    pub b_empty_v: f64,
    /// Gain `b_empty` of the `omega` channel (`g l_w / (2 I_0 r_w)`). Must be > 0.
    pub b_empty_omega: f64,
    /// `g c_v` with `M = g c_v / b_v` (kg m/s^2 per input unit): `g / r_w`. Must be > 0.
    pub mass_factor: f64,
    /// `g c_w` with `I = g c_w / b_omega`: `g l_w / (2 r_w)`. Must be > 0.
    pub inertia_factor: f64,
    /// Back-EMF `e` of each channel (input units per m/s, per rad/s), moved to the input side:
    /// 0 for wheel torques; `2 k_e / r_w` and `2 k_e l_w / r_w` for motor voltages. Must be
    /// finite and >= 0.
    pub back_emf: [f64; 2],
    /// Largest `b / b0` allowed for any payload: `b0 >= b_empty / max_ratio`. Must be in
    /// `[1, 1.95)`. Default 1.8.
    pub max_ratio: f64,
    /// Window `N` (samples). Must be in `2..=MAX_WINDOW`. Default 25 (0.25 s at 100 Hz):
    /// `y` grows with `N` (an acceleration change `a` gives `a N h`) while its noise does not.
    pub window: usize,
    /// Forgetting factor per accepted update. Must be in `(0, 1]`. Default 0.97.
    pub forgetting: f64,
    /// Smallest `|b0 x|` (m/s, rad/s) for an update: the velocity change the controller asked
    /// for (its noise, `sqrt(2 N)` times the measurement's, does not depend on the payload),
    /// some three of its standard deviations at 0.001 m/s and 0.003 rad/s. Must be > 0.
    /// Default `[0.02, 0.06]`.
    pub min_excitation: [f64; 2],
}

impl PayloadAdaptation {
    /// For a vehicle of empty mass `mass_kg`, yaw inertia `inertia_kgm2`, wheel radius `r_w`
    /// and half track `l_w`, driven by wheel torques.
    pub fn for_torques(mass_kg: f64, inertia_kgm2: f64, r_w: f64, l_w: f64) -> Self {
        Self::new(mass_kg, inertia_kgm2, r_w, l_w, 1.0, [0.0; 2])
    }

    /// As [`PayloadAdaptation::for_torques`] for DC motors with resistance `r_a`, torque
    /// constant `k_t` and back-EMF constant `k_e` at the wheel, driven by voltage.
    pub fn for_motors(
        mass_kg: f64,
        inertia_kgm2: f64,
        r_w: f64,
        l_w: f64,
        [r_a, k_t, k_e]: [f64; 3],
    ) -> Self {
        let e = [2.0 * k_e / r_w, 2.0 * k_e * l_w / r_w];
        Self::new(mass_kg, inertia_kgm2, r_w, l_w, k_t / r_a, e)
    }

    fn new(m: f64, i: f64, r_w: f64, l_w: f64, g: f64, back_emf: [f64; 2]) -> Self {
        let mass_factor = g / r_w;
        let inertia_factor = g * l_w / (2.0 * r_w);
        Self {
            b_empty_v: mass_factor / m,
            b_empty_omega: inertia_factor / i,
            mass_factor,
            inertia_factor,
            back_emf,
            max_ratio: 1.8,
            window: 25,
            forgetting: 0.9,
            min_excitation: [0.02, 0.06],
        }
    }

    /// Check every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field, prefixed `adaptation.`.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("adaptation.b_empty_v", self.b_empty_v)?;
        positive("adaptation.b_empty_omega", self.b_empty_omega)?;
        positive("adaptation.mass_factor", self.mass_factor)?;
        positive("adaptation.inertia_factor", self.inertia_factor)?;
        for e in self.back_emf {
            require(
                e.is_finite() && e >= 0.0,
                "adaptation.back_emf",
                e,
                "must be finite and >= 0",
            )?;
        }
        require(
            self.max_ratio >= 1.0 && self.max_ratio < 1.95,
            "adaptation.max_ratio",
            self.max_ratio,
            "must be in [1, 1.95) (the 100 Hz loop is unstable beyond b / b0 = 1.95)",
        )?;
        require(
            (2..=MAX_WINDOW).contains(&self.window),
            "adaptation.window",
            self.window as f64,
            "must be in 2..=32",
        )?;
        require(
            self.forgetting > 0.0 && self.forgetting <= 1.0,
            "adaptation.forgetting",
            self.forgetting,
            "must be in (0, 1]",
        )?;
        for m in self.min_excitation {
            positive("adaptation.min_excitation", m)?;
        }
        Ok(())
    }
}

/// One channel's estimator: the last `2 N + 1` measurements and inputs, and the RLS state of
/// the inverse gain `theta = 1 / b` (input per unit of acceleration, in proportion to the mass).
#[derive(Clone, Copy, Debug)]
struct GainEstimator<T> {
    eta: [T; RING],
    u: [T; RING],
    /// Samples stored since the last reset (saturates at `RING`).
    filled: usize,
    /// Index of the newest sample.
    head: usize,
    theta: T,
    info: T,
    theta_lo: T,
    theta_hi: T,
    updates: u32,
}

impl<T: Real> GainEstimator<T> {
    fn new(b_empty: T, min_excitation: T) -> Self {
        Self {
            eta: [T::ZERO; RING],
            u: [T::ZERO; RING],
            filled: 0,
            head: 0,
            theta: T::ONE / b_empty,
            // The prior weighs as one update at the smallest excitation.
            info: min_excitation * min_excitation,
            // Bounds of the estimate itself: the empty vehicle at least, ten times its mass at
            // most.
            theta_lo: T::ONE / b_empty,
            theta_hi: T::from_f64(10.0) / b_empty,
            updates: 0,
        }
    }

    /// `eta_k` measured, `u_prev` the effective input applied over the last step.
    #[inline]
    fn push(&mut self, eta: T, u_prev: T, n: usize, [h, lambda, min_exc, b0]: [T; 4]) {
        self.head = (self.head + 1) % RING;
        self.eta[self.head] = eta;
        self.u[self.head] = u_prev;
        self.filled = (self.filled + 1).min(RING);
        if self.filled < 2 * n + 1 {
            return;
        }
        let at = |i: usize| (self.head + RING - i) % RING;
        let y = self.eta[at(0)] - T::TWO * self.eta[at(n)] + self.eta[at(2 * n)];
        // u[at(i)] was applied over [k-1-i, k-i].
        let (mut s1, mut s2) = (T::ZERO, T::ZERO);
        for i in 0..n {
            s1 += self.u[at(i)];
            s2 += self.u[at(n + i)];
        }
        let x = h * (s1 - s2);
        if !(x.is_finite() && y.is_finite()) || (b0 * x).abs() < min_exc {
            return;
        }
        // x = theta y: the regressor is the measured velocity change, whose size does not
        // depend on the payload, so old and new data weigh alike after a payload change.
        self.info = lambda * self.info + y * y;
        let theta = self.theta + y * (x - self.theta * y) / self.info;
        self.theta = theta.clamp(self.theta_lo, self.theta_hi);
        self.updates = self.updates.saturating_add(1);
    }

    fn gain(&self) -> T {
        T::ONE / self.theta
    }

    fn reset_window(&mut self) {
        self.filled = 0;
    }
}

/// The payload adaptation's state: both channels' estimators. `Copy`, no allocation.
#[derive(Clone, Copy, Debug)]
pub struct PayloadEstimator<T = f64> {
    settings: PayloadAdaptation,
    v: GainEstimator<T>,
    omega: GainEstimator<T>,
    h: T,
    lambda: T,
    min_exc: [T; 2],
    back_emf: [T; 2],
    b0_lo: [T; 2],
    b0_hi: [T; 2],
}

impl<T: Real> PayloadEstimator<T> {
    /// An estimator at step `h_s` (s); its first estimate is the empty vehicle.
    ///
    /// # Errors
    /// [`BadSetting`] as [`PayloadAdaptation::validate`].
    pub fn new(settings: PayloadAdaptation, h_s: f64) -> Result<Self, BadSetting> {
        settings.validate()?;
        positive("dt_s", h_s)?;
        let f = T::from_f64;
        let s = &settings;
        let b_empty = [f(s.b_empty_v), f(s.b_empty_omega)];
        let min_exc = s.min_excitation.map(f);
        Ok(Self {
            settings,
            v: GainEstimator::new(b_empty[0], min_exc[0]),
            omega: GainEstimator::new(b_empty[1], min_exc[1]),
            h: f(h_s),
            lambda: f(s.forgetting),
            min_exc,
            back_emf: s.back_emf.map(f),
            b0_lo: [
                f(s.b_empty_v / s.max_ratio),
                f(s.b_empty_omega / s.max_ratio),
            ],
            b0_hi: b_empty,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &PayloadAdaptation {
        &self.settings
    }

    /// One sample: the finite measurements `(v, omega)` of this step and the inputs
    /// `(u_v, u_omega)` applied over the previous one; returns [`PayloadEstimator::b0`] after
    /// it. Allocation: none.
    #[inline]
    pub fn update(&mut self, v: T, omega: T, u_prev: [T; 2]) -> [T; 2] {
        let n = self.settings.window;
        let (h, l) = (self.h, self.lambda);
        // The back-EMF of the previous step's speed, as the input saw it.
        let uv = u_prev[0] - self.back_emf[0] * self.v.eta[self.v.head];
        let uw = u_prev[1] - self.back_emf[1] * self.omega.eta[self.omega.head];
        let b0 = self.b0();
        self.v.push(v, uv, n, [h, l, self.min_exc[0], b0[0]]);
        self.omega
            .push(omega, uw, n, [h, l, self.min_exc[1], b0[1]]);
        self.b0()
    }

    /// A sample was missing (non-finite) on channel `0` (v) or `1` (omega): its windows
    /// start again.
    pub fn skip(&mut self, channel: usize) {
        match channel {
            0 => self.v.reset_window(),
            _ => self.omega.reset_window(),
        }
    }

    /// The gains `[b0_v, b0_omega]` to use: the estimates within `[b_empty / max_ratio,
    /// b_empty]`.
    #[inline]
    pub fn b0(&self) -> [T; 2] {
        [
            self.v.gain().clamp(self.b0_lo[0], self.b0_hi[0]),
            self.omega.gain().clamp(self.b0_lo[1], self.b0_hi[1]),
        ]
    }

    /// The estimated gains `[b_v, b_omega]` themselves.
    pub fn gains(&self) -> [T; 2] {
        [self.v.gain(), self.omega.gain()]
    }

    /// Estimated total mass (kg).
    pub fn mass_kg(&self) -> f64 {
        self.settings.mass_factor * self.v.theta.to_f64()
    }

    /// Estimated total yaw inertia (kg m^2).
    pub fn inertia_kgm2(&self) -> f64 {
        self.settings.inertia_factor * self.omega.theta.to_f64()
    }

    /// Accepted updates `[v, omega]` so far.
    pub fn updates(&self) -> [u32; 2] {
        [self.v.updates, self.omega.updates]
    }
}

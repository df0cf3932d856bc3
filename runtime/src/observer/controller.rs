//! The AGV's RESO dynamic controller: two channels (`eq18`-`eq21`) and the torque split
//! (`eq22`), tick-driven, `no_std`, no allocation.

use super::adaptive::{PayloadAdaptation, PayloadEstimator};
use super::error::{negative_gain, ResoError};
use super::reso::{ChannelSettings, ChannelStep, Discretisation, ResoChannel};
use crate::limits::KinematicLimits;
use crate::real::Real;
use crate::setting::{positive, require, BadSetting};

/// How the derivative `r_dot` of the piecewise-constant command (`v_r`, `omega_r` of
/// `eq20`/`eq21`, updated at the high-level rate) is formed at the low-level rate.
///
/// The command is a staircase, so its true derivative is a train of impulses that a sampled
/// controller cannot apply; one has to choose.
///
/// * [`CommandDerivative::Zero`]: `r_dot = 0`. The feedback `K (eta - r)` alone then has to
///   follow a ramp, which leaves a mean lag of `slope / |K|` (0.1 m/s for 0.5 m/s^2 at
///   `K = -5`).
/// * [`CommandDerivative::HeldSlope`] (default): `r_dot = (r_j - r_{j-1}) / T_cmd`, the slope
///   of the last two commands, held until the next one. On a ramp this feeds the
///   acceleration forward and the mean lag vanishes; what is left is the staircase itself.
/// * [`CommandDerivative::Filtered`]: a dirty derivative `s / (tau s + 1)` of the staircase
///   at the low-level rate, `tau = derivative_filter_s`.
/// * [`CommandDerivative::Ramp`]: the reference itself ramps from where it was to the new
///   command over one command period (a first-order hold one period late) and its slope is
///   fed forward until it arrives. The reference never leaves the range of the commands, so
///   a command at a speed limit is approached without the held slope pushing past it; the
///   price is one command period of delay.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CommandDerivative {
    /// No feed-forward.
    Zero,
    /// Slope of the last two commands, held.
    #[default]
    HeldSlope,
    /// First-order filtered difference.
    Filtered,
    /// The reference ramps to each new command over one command period.
    Ramp,
}

/// The vehicle's velocity limits as the low level keeps them: `|v| <= v_max`,
/// `|omega| <= w_max`, `|v| + k_vw |omega| <= v_lim` (the paper's diamond), for the true
/// vehicle rather than for the command alone.
///
/// A command inside the limits can still be overshot: the held slope of a ramp that ends at
/// the limit is fed forward for one more command period, and a loop slowed by a payload
/// (`b / b0 < 1`) lags its demand. So the demanded acceleration `K (eta - r) + r_dot` of each
/// channel (`eq20`, `eq21`) is kept within `gain (+-cap - eta)`, a barrier that lets the
/// measured velocity approach `cap` no faster than with time constant `1 / gain`; `cap` is the
/// channel's limit, the diamond's share left by the other channel's measured velocity, times
/// `1 + margin`. Inside the limits with the command steady the barrier is not active.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityEnvelope {
    /// The limits kept: `v_max`, `w_max` and the diamond's `k_vw`, `v_lim` (the same
    /// [`KinematicLimits`] the planners and the MPC take; `v_min` is not used, the envelope is
    /// symmetric in `v`). `v_max`, `w_max`, `v_lim` must be > 0, `k_vw` finite and >= 0 (0: no
    /// diamond).
    pub limits: KinematicLimits,
    /// Barrier gain (1/s). Must be > 0. Default 5 (the paper's `|K|`).
    pub gain: f64,
    /// Caps at `(1 + margin)` times the limits. Must be in `[-0.5, 0.5]`. Default 0.
    pub margin: f64,
}

impl VelocityEnvelope {
    /// `limits` kept with the default gain and margin.
    pub fn new(limits: KinematicLimits) -> Self {
        Self {
            limits,
            gain: 5.0,
            margin: 0.0,
        }
    }

    /// Check every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field, prefixed `envelope.`.
    pub fn validate(&self) -> Result<(), BadSetting> {
        let l = &self.limits;
        positive("envelope.v_max", l.v_max)?;
        positive("envelope.w_max", l.w_max)?;
        require(
            l.k_vw.is_finite() && l.k_vw >= 0.0,
            "envelope.k_vw",
            l.k_vw,
            "must be finite and >= 0",
        )?;
        positive("envelope.v_lim", l.v_lim)?;
        positive("envelope.gain", self.gain)?;
        require(
            (-0.5..=0.5).contains(&self.margin),
            "envelope.margin",
            self.margin,
            "must be in [-0.5, 0.5]",
        )
    }
}

/// Settings of [`ResoController`]. Defaults are the paper's (Section V): `eps = 0.01`,
/// `L = 1`, `b0_v = b0_omega = 1`, `K_v = K_omega = -5`, `M_v = M_omega = 10`, 100 Hz low
/// level under a 20 Hz command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResoSettings {
    /// `eps` of `eq18`-`eq21` and of `sat_eps`. Must be > 0. Default 0.01.
    pub eps: f64,
    /// Observer gain `L`. Must be > 0. Default 1.
    pub observer_gain: f64,
    /// Nominal gain `b0_v` of the `v` channel. Must be > 0, and should bound the true
    /// `1 / (M r_w)` from above (at 100 Hz the loop is unstable beyond about `2 b0`).
    /// Default 1.
    pub b0_v: f64,
    /// Nominal gain `b0_omega` of the `omega` channel; same rules. Default 1.
    pub b0_omega: f64,
    /// `K_v` of `eq20`. Must be < 0. Default -5.
    pub k_v: f64,
    /// `K_omega` of `eq21`. Must be < 0. Default -5.
    pub k_omega: f64,
    /// Saturation bound `M_v` of `eq20` (units of `u_v`, N m). Must be > 0. Default 10.
    pub m_v: f64,
    /// Saturation bound `M_omega` of `eq21`. Must be > 0. Default 10.
    pub m_omega: f64,
    /// Low-level step `h` (s). Must be > 0. Default 0.01.
    pub dt_s: f64,
    /// Observer discretisation. Default [`Discretisation::Euler`].
    pub discretisation: Discretisation,
    /// Command derivative. Default [`CommandDerivative::HeldSlope`].
    pub command_derivative: CommandDerivative,
    /// Command period (s) used by [`CommandDerivative::HeldSlope`]. Must be > 0.
    /// Default 0.05 (20 Hz).
    pub command_period_s: f64,
    /// Filter constant (s) of [`CommandDerivative::Filtered`]. Must be > 0. Default 0.05.
    pub derivative_filter_s: f64,
    /// Limit on each wheel's output after `eq22` (N m, or V when driving motors); the observer
    /// is fed the input after this limit. Must be > 0; `f64::INFINITY` disables it.
    /// Default infinity.
    pub wheel_output_max: f64,
    /// Consecutive non-finite samples of a channel for which its last output is held; after
    /// that the channel outputs 0. Default 5 (50 ms, one command period).
    pub max_held_ticks: u32,
    /// Payload adaptation of `b0_v`, `b0_omega` ([`super::adaptive`]); when set, `b0_v` and
    /// `b0_omega` are not used (the estimate starts at the empty vehicle). Default `None`
    /// (the paper's fixed gains).
    pub adaptation: Option<PayloadAdaptation>,
    /// Velocity envelope kept by the true vehicle ([`VelocityEnvelope`]). Default `None`.
    pub envelope: Option<VelocityEnvelope>,
}

impl Default for ResoSettings {
    fn default() -> Self {
        Self {
            eps: 0.01,
            observer_gain: 1.0,
            b0_v: 1.0,
            b0_omega: 1.0,
            k_v: -5.0,
            k_omega: -5.0,
            m_v: 10.0,
            m_omega: 10.0,
            dt_s: 0.01,
            discretisation: Discretisation::Euler,
            command_derivative: CommandDerivative::HeldSlope,
            command_period_s: 0.05,
            derivative_filter_s: 0.05,
            wheel_output_max: f64::INFINITY,
            max_held_ticks: 5,
            adaptation: None,
            envelope: None,
        }
    }
}

impl ResoSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field (`eps`, `observer_gain`, `b0_v`, `b0_omega`,
    /// `k_v`, `k_omega`, `m_v`, `m_omega`, `dt_s`, `command_period_s`,
    /// `derivative_filter_s`, `wheel_output_max`).
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("eps", self.eps)?;
        positive("observer_gain", self.observer_gain)?;
        positive("b0_v", self.b0_v)?;
        positive("b0_omega", self.b0_omega)?;
        negative_gain("k_v", self.k_v)?;
        negative_gain("k_omega", self.k_omega)?;
        positive("m_v", self.m_v)?;
        positive("m_omega", self.m_omega)?;
        positive("dt_s", self.dt_s)?;
        positive("command_period_s", self.command_period_s)?;
        positive("derivative_filter_s", self.derivative_filter_s)?;
        require(
            self.wheel_output_max > 0.0,
            "wheel_output_max",
            self.wheel_output_max,
            "must be > 0 (infinity: no limit)",
        )?;
        if let Some(a) = &self.adaptation {
            a.validate()?;
        }
        if let Some(e) = &self.envelope {
            e.validate()?;
        }
        Ok(())
    }

    fn channel(&self, b0: f64, k: f64, m_u: f64) -> ChannelSettings {
        ChannelSettings {
            eps: self.eps,
            observer_gain: self.observer_gain,
            b0,
            k,
            m_u,
            dt_s: self.dt_s,
            discretisation: self.discretisation,
        }
    }
}

/// What the controller did with one channel's sample.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SampleStatus {
    /// Finite measurement: the control law of `eq20`/`eq21`.
    #[default]
    Nominal,
    /// Non-finite measurement: the channel's previous output is held (what an actuator does
    /// when a controller sample is skipped) and its observer runs open loop on the last
    /// estimate. The next finite sample resumes normal control.
    Held,
    /// Non-finite for more than `max_held_ticks` samples in a row: the channel outputs 0
    /// (the vehicle coasts on that channel) until a finite sample arrives.
    Zeroed,
}

/// One step's output of [`ResoController`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResoOutput<T = f64> {
    /// Right wheel command `T_r` of `eq22` (N m; V when driving motors).
    pub right: T,
    /// Left wheel command `T_l` of `eq22`.
    pub left: T,
    /// Applied `u_v = T_r + T_l` (`eq16`), after the wheel limit.
    pub u_v: T,
    /// Applied `u_omega = T_r - T_l`.
    pub u_omega: T,
    /// Estimate of the total uncertainty `d_v` (`eq18`), m/s^2.
    pub d_v_hat: T,
    /// Estimate of `d_omega` (`eq19`), rad/s^2.
    pub d_omega_hat: T,
    /// Status of the `v` sample.
    pub v_status: SampleStatus,
    /// Status of the `omega` sample.
    pub omega_status: SampleStatus,
}

impl<T> ResoOutput<T> {
    /// True when both samples were finite.
    pub fn is_nominal(&self) -> bool {
        self.v_status == SampleStatus::Nominal && self.omega_status == SampleStatus::Nominal
    }
}

/// The piecewise-constant command of one channel and its derivative.
#[derive(Clone, Copy, Debug)]
struct CommandShaper<T> {
    r: T,
    slope: T,
    filtered: T,
    /// The ramping reference of [`CommandDerivative::Ramp`].
    ramp: T,
    /// Its slope towards `r` (0 once there).
    ramp_slope: T,
    has_command: bool,
}

impl<T: Real> CommandShaper<T> {
    const fn new() -> Self {
        Self {
            r: T::ZERO,
            slope: T::ZERO,
            filtered: T::ZERO,
            ramp: T::ZERO,
            ramp_slope: T::ZERO,
            has_command: false,
        }
    }

    fn set(&mut self, r: T, period_s: T) {
        if self.has_command {
            self.slope = (r - self.r) / period_s;
            self.ramp_slope = (r - self.ramp) / period_s;
        } else {
            self.filtered = r;
            self.slope = T::ZERO;
            self.ramp = r;
            self.ramp_slope = T::ZERO;
        }
        self.r = r;
        self.has_command = true;
    }

    /// `(r, r_dot)` for this tick; advances the derivative filter `tau f' = r - f` exactly
    /// over one tick (`alpha = 1 - exp(-h / tau)`, `inv_tau = 1 / tau`) and the ramp by one
    /// tick of `h` seconds (stopping at `r`).
    #[inline]
    fn sample(&mut self, mode: CommandDerivative, alpha: T, inv_tau: T, h: T) -> (T, T) {
        let out = match mode {
            CommandDerivative::Zero => (self.r, T::ZERO),
            CommandDerivative::HeldSlope => (self.r, self.slope),
            CommandDerivative::Filtered => (self.r, (self.r - self.filtered) * inv_tau),
            CommandDerivative::Ramp => (self.ramp, self.ramp_slope),
        };
        self.filtered += alpha * (self.r - self.filtered);
        let next = self.ramp + self.ramp_slope * h;
        let zero = T::ZERO;
        if (self.ramp_slope > zero && next >= self.r) || (self.ramp_slope < zero && next <= self.r)
        {
            self.ramp = self.r;
            self.ramp_slope = T::ZERO;
        } else {
            self.ramp = next;
        }
        out
    }
}

/// The RESO dynamic controller of the paper (`eq18`-`eq22`).
///
/// Tick-driven: call [`ResoController::set_command`] whenever the kinematic controller
/// produces `(v_r, omega_r)` (20 Hz), and [`ResoController::step`] every low-level tick
/// (100 Hz) with the measured `(v, omega)`. Until the first command the references are 0.
///
/// # Allocation
/// None: the controller is a `Copy` value of a few hundred bytes.
#[derive(Clone, Copy, Debug)]
pub struct ResoController<T = f64> {
    settings: ResoSettings,
    v: ResoChannel<T>,
    omega: ResoChannel<T>,
    cmd_v: CommandShaper<T>,
    cmd_omega: CommandShaper<T>,
    /// Last applied `(u_v, u_omega)`.
    last_u: [T; 2],
    /// Consecutive non-finite samples per channel.
    bad_ticks: [u32; 2],
    /// `1 - exp(-h / tau)` of the command filter.
    filter_alpha: T,
    /// `1 / tau` of the command filter.
    filter_inv_tau: T,
    /// The step `h`, the command period and the wheel limit, in `T`.
    dt: T,
    period: T,
    lim: T,
    estimator: Option<PayloadEstimator<T>>,
    /// `[v_max, w_max, k_vw, v_lim, gain]` of the envelope (caps with the margin), in `T`.
    envelope: Option<[T; 5]>,
    /// The turn channel's output left out of `eq22` ([`ResoController::set_translation_only`]).
    translation_only: bool,
}

impl ResoController {
    /// `f64`: [`ResoController::create`] with the scalar fixed, so that `ResoController::new(settings)` needs
    /// no type annotation. For `f32`: `ResoController::<f32>::create(settings)`.
    ///
    /// # Errors
    /// As [`ResoController::create`].
    pub fn new(settings: ResoSettings) -> Result<Self, ResoError> {
        Self::create(settings)
    }
}

impl<T: Real> ResoController<T> {
    /// A controller with validated settings.
    ///
    /// # Errors
    /// [`ResoError::Setting`] as [`ResoSettings::validate`].
    pub fn create(settings: ResoSettings) -> Result<Self, ResoError> {
        settings.validate()?;
        let s = &settings;
        let estimator = match s.adaptation {
            Some(a) => Some(PayloadEstimator::new(a, s.dt_s)?),
            None => None,
        };
        let (b0_v, b0_omega) = match s.adaptation {
            Some(a) => (a.b_empty_v, a.b_empty_omega),
            None => (s.b0_v, s.b0_omega),
        };
        let envelope = s.envelope.map(|e| {
            let m = 1.0 + e.margin;
            [
                e.limits.v_max * m,
                e.limits.w_max * m,
                e.limits.k_vw,
                e.limits.v_lim * m,
                e.gain,
            ]
            .map(T::from_f64)
        });
        Ok(Self {
            settings,
            v: ResoChannel::create(s.channel(b0_v, s.k_v, s.m_v))?,
            omega: ResoChannel::create(s.channel(b0_omega, s.k_omega, s.m_omega))?,
            cmd_v: CommandShaper::new(),
            cmd_omega: CommandShaper::new(),
            last_u: [T::ZERO; 2],
            bad_ticks: [0; 2],
            filter_alpha: T::from_f64(1.0 - libm::exp(-s.dt_s / s.derivative_filter_s)),
            filter_inv_tau: T::from_f64(1.0 / s.derivative_filter_s),
            dt: T::from_f64(s.dt_s),
            period: T::from_f64(s.command_period_s),
            lim: T::from_f64(s.wheel_output_max),
            estimator,
            envelope,
            translation_only: false,
        })
    }

    /// With `on`, `eq22` takes the linear channel's output alone (both wheels the same input):
    /// the translation is controlled and the turn left free. For a vehicle that has lost a
    /// motor, the other wheel can then still brake the translation, which with both channels
    /// it cannot (one input, two velocities). Off by default.
    /// Switching it on clears the linear channel's estimate (the two channels' fight over one
    /// wheel is not a disturbance the braking should carry on with); the payload estimate no
    /// longer updates the gains (one wheel's response is not the payload's).
    ///
    /// # Allocation
    /// None.
    pub fn set_translation_only(&mut self, on: bool) {
        if on && !self.translation_only {
            let s = self.v.state();
            self.v.reset(s);
        }
        self.translation_only = on;
    }

    /// The payload estimator, when [`ResoSettings::adaptation`] is set.
    pub fn estimator(&self) -> Option<&PayloadEstimator<T>> {
        self.estimator.as_ref()
    }

    /// The nominal gains `[b0_v, b0_omega]` in use.
    pub fn b0(&self) -> [T; 2] {
        [self.v.b0(), self.omega.b0()]
    }

    /// Acceleration bounds `[[lo_v, hi_v], [lo_w, hi_w]]` of the envelope at the measured
    /// `(v, omega)` (infinite without an envelope or a finite measurement).
    #[inline]
    fn accel_bounds(&self, v: T, omega: T) -> [[T; 2]; 2] {
        let free = [T::NEG_INFINITY, T::INFINITY];
        let Some([v_max, w_max, k, v_lim, g]) = self.envelope else {
            return [free; 2];
        };
        if !(v.is_finite() && omega.is_finite()) {
            return [free; 2];
        }
        let zero = T::ZERO;
        let cap_v = v_max.min(v_lim - k * omega.abs()).max(zero);
        let cap_w = if k > zero {
            w_max.min((v_lim - v.abs()) / k).max(zero)
        } else {
            w_max
        };
        [
            [g * (-cap_v - v), g * (cap_v - v)],
            [g * (-cap_w - omega), g * (cap_w - omega)],
        ]
    }

    /// The settings.
    pub fn settings(&self) -> &ResoSettings {
        &self.settings
    }

    /// A new command from the kinematic controller, held until the next one.
    ///
    /// # Errors
    /// [`ResoError::NonFiniteCommand`] naming `v_r` or `omega_r`; the previous command is
    /// kept.
    pub fn set_command(&mut self, v_r: T, omega_r: T) -> Result<(), ResoError> {
        for (name, value) in [("v_r", v_r), ("omega_r", omega_r)] {
            if !value.is_finite() {
                return Err(ResoError::NonFiniteCommand {
                    name,
                    value: value.to_f64(),
                });
            }
        }
        let period = self.period;
        self.cmd_v.set(v_r, period);
        self.cmd_omega.set(omega_r, period);
        Ok(())
    }

    /// One low-level tick with the measured linear velocity `v` (m/s) and angular velocity
    /// `omega` (rad/s). A non-finite measurement is handled as [`SampleStatus`] describes.
    ///
    /// # Allocation
    /// None.
    #[inline]
    pub fn step(&mut self, v: T, omega: T) -> ResoOutput<T> {
        let s = &self.settings;
        let (mode, max_held, lim) = (s.command_derivative, s.max_held_ticks, self.lim);
        let (alpha, inv_tau) = (self.filter_alpha, self.filter_inv_tau);
        let h = self.dt;
        let (rv, rv_dot) = self.cmd_v.sample(mode, alpha, inv_tau, h);
        let (rw, rw_dot) = self.cmd_omega.sample(mode, alpha, inv_tau, h);
        if let Some(est) = &mut self.estimator {
            let [b0_v, b0_w] = if v.is_finite() && omega.is_finite() {
                est.update(v, omega, self.last_u)
            } else {
                for (ch, x) in [(0, v), (1, omega)] {
                    if !x.is_finite() {
                        est.skip(ch);
                    }
                }
                est.b0()
            };
            if !self.translation_only {
                self.v.set_b0(b0_v);
                self.omega.set_b0(b0_w);
            }
        }
        let [bv, bw] = self.accel_bounds(v, omega);

        let (uv, v_status) = Self::channel_control(
            &mut self.v,
            &mut self.bad_ticks[0],
            self.last_u[0],
            max_held,
            v,
            [rv, rv_dot],
            bv,
        );
        let (uw, omega_status) = Self::channel_control(
            &mut self.omega,
            &mut self.bad_ticks[1],
            self.last_u[1],
            max_held,
            omega,
            [rw, rw_dot],
            bw,
        );

        let uw = if self.translation_only { T::ZERO } else { uw };
        // eq22, then the per-wheel limit; the observers see what is actually applied.
        let right = (T::HALF * (uv + uw)).clamp(-lim, lim);
        let left = (T::HALF * (uv - uw)).clamp(-lim, lim);
        let u_v = right + left;
        let u_omega = right - left;
        for (ch, status, u) in [
            (&mut self.v, v_status, u_v),
            (&mut self.omega, omega_status, u_omega),
        ] {
            if status == SampleStatus::Nominal {
                ch.observe(u);
            } else {
                ch.predict(u);
            }
        }
        self.last_u = [u_v, u_omega];
        ResoOutput {
            right,
            left,
            u_v,
            u_omega,
            d_v_hat: self.v.xi_hat(),
            d_omega_hat: self.omega.xi_hat(),
            v_status,
            omega_status,
        }
    }

    #[inline]
    fn channel_control(
        ch: &mut ResoChannel<T>,
        bad_ticks: &mut u32,
        last_u: T,
        max_held: u32,
        eta: T,
        [r, r_dot]: [T; 2],
        [lo, hi]: [T; 2],
    ) -> (T, SampleStatus) {
        if eta.is_finite() {
            *bad_ticks = 0;
            let ChannelStep { u, .. } = ch.control_bounded(eta, r, r_dot, lo, hi);
            (u, SampleStatus::Nominal)
        } else {
            *bad_ticks = bad_ticks.saturating_add(1);
            if *bad_ticks <= max_held {
                (last_u, SampleStatus::Held)
            } else {
                (T::ZERO, SampleStatus::Zeroed)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The controller in `f32` follows the one in `f64` on a closed loop of one second
    /// (a first-order vehicle with gains below `b0` and constant disturbances): the wheel
    /// inputs agree to 1e-3 of their scale, the statuses exactly.
    #[test]
    fn f32_follows_f64() {
        let s = ResoSettings::default();
        let mut c64 = ResoController::new(s).unwrap();
        let mut c32 = ResoController::<f32>::create(s).unwrap();
        c64.set_command(0.3, 0.2).unwrap();
        c32.set_command(0.3, 0.2).unwrap();
        let (mut v, mut w) = (0.0f64, 0.0f64);
        let (mut v32, mut w32) = (0.0f32, 0.0f32);
        for k in 0..100 {
            let a = c64.step(v, w);
            let b = c32.step(v32, w32);
            for (x, y) in [(a.right, b.right), (a.left, b.left)] {
                assert!(
                    (x - f64::from(y)).abs() <= 1e-3 * (1.0 + x.abs()),
                    "step {k}: {x} vs {y}"
                );
            }
            assert_eq!((a.v_status, a.omega_status), (b.v_status, b.omega_status));
            v += 0.01 * (0.5 * a.u_v - 0.4);
            w += 0.01 * (0.7 * a.u_omega + 0.3);
            v32 += 0.01 * (0.5 * b.u_v - 0.4);
            w32 += 0.01 * (0.7 * b.u_omega + 0.3);
        }
        assert!((v - 0.3).abs() < 0.01 && (w - 0.2).abs() < 0.01, "{v} {w}");
    }
}

//! The RESO-vs-PID experiment of the paper's Section V, and the measurements around it.
//!
//! A velocity command `(v_r, omega_r)` at 20 Hz (piecewise constant) is tracked at 100 Hz by
//! the RESO controller ([`agv_runtime::observer::ResoController`]) and by the PID baseline
//! ([`crate::pid::VelocityPid`]) on the plant of `eq1` ([`agv_runtime::plant::Plant`], RK4
//! at 1 kHz, seeded noise), in two cases:
//!
//! * case 1: no payload, no disturbance;
//! * case 2: a payload of three times the vehicle's own mass and `f_e = 0.2 M`,
//!   `tau_e = 0.2 I` with `M`, `I` the loaded vehicle's total mass and inertia.
//!
//! The PID is tuned ([`tune_pid`]) on the unloaded vehicle to the paper's specification (zero
//! overshoot, 0.2 s rise time); the RESO uses the paper's parameters unchanged. The
//! simulator here is the only place where controller and plant meet.

use agv_runtime::limits::KinematicLimits;
use agv_runtime::observer::{
    ChannelSettings, ResoChannel, ResoController, ResoError, ResoSettings,
};
use agv_runtime::plant::{
    Disturbance, NoiseSettings, ParamError, Payload, Plant, PlantSettings, VehicleParams,
    WheelInput,
};

use crate::pid::{PidError, PidGains, PidSettings, VelocityPid};

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum DynamicsError {
    /// A plant parameter is bad.
    #[error(transparent)]
    Plant(#[from] ParamError),
    /// A RESO setting is bad.
    #[error(transparent)]
    Reso(#[from] ResoError),
    /// A PID setting is bad.
    #[error(transparent)]
    Pid(#[from] PidError),
    /// The command profile is unusable.
    #[error("command profile: {0}")]
    Profile(&'static str),
    /// The experiment's own settings are unusable.
    #[error("experiment setting `{0}` is out of range")]
    Setting(&'static str),
}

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

/// The two cases of the paper's comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// No payload, no disturbance.
    One,
    /// Payload of three times the vehicle's mass, `f_e = 0.2 M`, `tau_e = 0.2 I`.
    Two,
}

/// Offset of the case-2 payload from the vehicle's centre (m): 0.1 m forward, so its inertia
/// is not simply four times the empty vehicle's.
pub const CASE2_PAYLOAD_OFFSET_M: [f64; 2] = [0.1, 0.0];

impl Case {
    /// Case 1 or 2 by number.
    pub fn from_number(n: u32) -> Option<Case> {
        match n {
            1 => Some(Case::One),
            2 => Some(Case::Two),
            _ => None,
        }
    }

    /// The plant of this case for vehicle `params` with `noise`.
    pub fn plant_settings(self, params: &VehicleParams, noise: NoiseSettings) -> PlantSettings {
        let (payload, disturbance) = match self {
            Case::One => (Payload::default(), Disturbance::None),
            Case::Two => {
                let payload = Payload {
                    mass_kg: 3.0 * params.mass_kg,
                    offset_m: CASE2_PAYLOAD_OFFSET_M,
                };
                let m = params.loaded_mass_kg(&payload);
                let i = params.loaded_inertia_kgm2(&payload);
                (
                    payload,
                    Disturbance::Constant {
                        force_n: 0.2 * m,
                        torque_nm: 0.2 * i,
                    },
                )
            }
        };
        PlantSettings {
            params: *params,
            payload,
            disturbance,
            noise,
            ..PlantSettings::default()
        }
    }
}

/// Error statistics of one signal.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ErrorStats {
    /// Root mean square.
    pub rmse: f64,
    /// Largest absolute value.
    pub max: f64,
}

#[derive(Clone, Copy, Debug, Default)]
struct Accumulator {
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl Accumulator {
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.max = self.max.max(e.abs());
        self.n += 1;
    }

    fn stats(&self) -> ErrorStats {
        ErrorStats {
            rmse: (self.sum_sq / self.n.max(1) as f64).sqrt(),
            max: self.max,
        }
    }
}

/// Tracking result of one controller on one case.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TrackingReport {
    /// `v - v_r` (m/s), true `v` at every low-level tick.
    pub v: ErrorStats,
    /// `omega - omega_r` (rad/s).
    pub omega: ErrorStats,
    /// RESO only: `d_v_hat - d_v` (m/s^2), with `d_v = v' - b0_v u_v` the true total
    /// uncertainty at the sample under the input held over the previous interval.
    pub d_v: Option<ErrorStats>,
    /// RESO only: `d_omega_hat - d_omega` (rad/s^2).
    pub d_omega: Option<ErrorStats>,
}

/// Both controllers on one case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaseReport {
    /// The RESO controller.
    pub reso: TrackingReport,
    /// The PID baseline.
    pub pid: TrackingReport,
}

/// The PID tuning target: the paper's "overshoot of zero and a rise time of 0.2 seconds".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidSpec {
    /// 10-90 % rise time of the closed-loop step response (s). Default 0.2.
    pub rise_time_s: f64,
    /// Gains whose shape (`k_I / k_P`, `k_D / k_P`, `k_N`) is kept while their scale is
    /// searched. Default [`PidGains::PAPER`].
    pub shape: PidGains,
    /// Largest overshoot (fraction). `None` (default) keeps the shape as it is: the paper's
    /// gains themselves overshoot by 2.4 % on their plant, so this reproduces the paper's
    /// PID response on the vehicle. `Some(x)` also lowers `k_I / k_P` (the largest ratio up
    /// to the shape's) until the overshoot is at most `x`.
    pub overshoot_max: Option<f64>,
}

impl Default for PidSpec {
    fn default() -> Self {
        Self {
            rise_time_s: 0.2,
            shape: PidGains::PAPER,
            overshoot_max: None,
        }
    }
}

/// Step-response figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// 10-90 % rise time (s).
    pub rise_time_s: f64,
    /// Overshoot as a fraction of the step.
    pub overshoot: f64,
}

/// Tuned PID gains and their step response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TunedPid {
    /// The gains.
    pub gains: PidGains,
    /// Their step response on the plant they were tuned for.
    pub response: StepMetrics,
}

/// Settings shared by the experiment's runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExperimentSettings {
    /// The vehicle. Default [`VehicleParams::default`].
    pub params: VehicleParams,
    /// The RESO controller; its `wheel_output_max` is replaced by the vehicle's torque limit.
    /// Default the paper's ([`ResoSettings::default`]).
    pub reso: ResoSettings,
    /// PID tuning target. Default [`PidSpec::default`].
    pub pid_spec: PidSpec,
    /// PID output limit per loop (N m), the RESO's `M_v` for a fair comparison. Default 10.
    pub pid_output_max: f64,
    /// Measurement noise: default 0.001 m/s and 0.003 rad/s (about what 100 Hz encoder
    /// differences give), seed 1.
    pub noise: NoiseSettings,
}

impl Default for ExperimentSettings {
    fn default() -> Self {
        Self {
            params: VehicleParams::default(),
            reso: ResoSettings::default(),
            pid_spec: PidSpec::default(),
            pid_output_max: 10.0,
            noise: NoiseSettings {
                v_std_mps: 0.001,
                omega_std_radps: 0.003,
                seed: 1,
            },
        }
    }
}

/// Which velocity loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Linear velocity `v`.
    Linear,
    /// Angular velocity `omega`.
    Angular,
}

/// Input of one simulated tick to the controller under test.
struct Tick {
    command: Option<[f64; 2]>,
    reference: [f64; 2],
    v: f64,
    omega: f64,
}

/// Output of one simulated tick: wheel inputs, applied `(u_v, u_omega)` and estimates.
struct Act {
    input: WheelInput,
    u: [f64; 2],
    d_hat: Option<[f64; 2]>,
}

/// One low-level tick of a traced run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow {
    /// Time (s).
    pub t_s: f64,
    /// Command `[v_r, omega_r]`.
    pub reference: [f64; 2],
    /// True `[v, omega]` at the tick.
    pub velocity: [f64; 2],
    /// Applied `[u_v, u_omega]` from this tick on.
    pub u: [f64; 2],
    /// True total uncertainty `[d_v, d_omega]` at the tick (w.r.t. the RESO's `b0`; 0 for
    /// the PID).
    pub d: [f64; 2],
    /// RESO estimate `[d_v_hat, d_omega_hat]` (NaN for the PID).
    pub d_hat: [f64; 2],
}

/// Run `profile` on the plant `plant_settings` with a controller at step `dt_s`.
fn simulate(
    plant_settings: PlantSettings,
    profile: &CommandProfile,
    dt_s: f64,
    b0: [f64; 2],
    mut trace: Option<&mut Vec<TraceRow>>,
    mut controller: impl FnMut(Tick) -> Act,
) -> Result<TrackingReport, DynamicsError> {
    let per_cmd = (profile.period_s() / dt_s).round() as usize;
    if per_cmd == 0 || ((per_cmd as f64) * dt_s - profile.period_s()).abs() > 1e-9 {
        return Err(DynamicsError::Setting(
            "dt_s (the command period must be a multiple)",
        ));
    }
    let mut plant = Plant::new(plant_settings)?;
    let [mut ev, mut ew, mut edv, mut edw] = [Accumulator::default(); 4];
    let mut has_estimate = false;
    let mut last = Act {
        input: WheelInput::default(),
        u: [0.0; 2],
        d_hat: None,
    };
    for k in 0..profile.samples().len() * per_cmd {
        let reference = profile.samples()[k / per_cmd];
        let command = (k % per_cmd == 0).then_some(reference);
        let truth = *plant.state();
        ev.add(truth.v_mps - reference[0]);
        ew.add(truth.omega_radps - reference[1]);
        // True total uncertainty now, under the input held since the last tick.
        let (v_dot, w_dot) = plant.acceleration(last.input);
        let d = [v_dot - b0[0] * last.u[0], w_dot - b0[1] * last.u[1]];
        let m = plant.measure();
        let act = controller(Tick {
            command,
            reference,
            v: m.v_mps,
            omega: m.omega_radps,
        });
        if let (Some(d_hat), true) = (act.d_hat, k > 0) {
            edv.add(d_hat[0] - d[0]);
            edw.add(d_hat[1] - d[1]);
            has_estimate = true;
        }
        if let Some(rows) = trace.as_deref_mut() {
            rows.push(TraceRow {
                t_s: k as f64 * dt_s,
                reference,
                velocity: [truth.v_mps, truth.omega_radps],
                u: act.u,
                d,
                d_hat: act.d_hat.unwrap_or([f64::NAN; 2]),
            });
        }
        plant.advance(act.input, dt_s);
        last = act;
    }
    Ok(TrackingReport {
        v: ev.stats(),
        omega: ew.stats(),
        d_v: has_estimate.then(|| edv.stats()),
        d_omega: has_estimate.then(|| edw.stats()),
    })
}

/// Run the RESO controller `reso` on `plant_settings` along `profile`.
///
/// # Errors
/// Bad plant or RESO settings, or a command period that is not a multiple of `reso.dt_s`.
pub fn run_reso(
    plant_settings: PlantSettings,
    reso: ResoSettings,
    profile: &CommandProfile,
) -> Result<TrackingReport, DynamicsError> {
    run_reso_traced(plant_settings, reso, profile, None)
}

/// [`run_reso`], appending one [`TraceRow`] per tick to `trace` if given.
///
/// # Errors
/// As [`run_reso`].
pub fn run_reso_traced(
    plant_settings: PlantSettings,
    reso: ResoSettings,
    profile: &CommandProfile,
    trace: Option<&mut Vec<TraceRow>>,
) -> Result<TrackingReport, DynamicsError> {
    let mut ctrl = ResoController::new(reso)?;
    simulate(
        plant_settings,
        profile,
        reso.dt_s,
        [reso.b0_v, reso.b0_omega],
        trace,
        |t| {
            if let Some([v, w]) = t.command {
                // Finite by construction of the profile.
                let _ = ctrl.set_command(v, w);
            }
            let out = ctrl.step(t.v, t.omega);
            Act {
                input: WheelInput {
                    right: out.right,
                    left: out.left,
                },
                u: [out.u_v, out.u_omega],
                d_hat: Some([out.d_v_hat, out.d_omega_hat]),
            }
        },
    )
}

/// Run the PID baseline with gains `(v, omega)` on `plant_settings` along `profile`.
///
/// # Errors
/// Bad plant or PID settings.
pub fn run_pid(
    plant_settings: PlantSettings,
    gains: [PidGains; 2],
    output_max: f64,
    dt_s: f64,
    profile: &CommandProfile,
) -> Result<TrackingReport, DynamicsError> {
    run_pid_traced(plant_settings, gains, output_max, dt_s, profile, None)
}

/// [`run_pid`], appending one [`TraceRow`] per tick to `trace` if given.
///
/// # Errors
/// As [`run_pid`].
pub fn run_pid_traced(
    plant_settings: PlantSettings,
    gains: [PidGains; 2],
    output_max: f64,
    dt_s: f64,
    profile: &CommandProfile,
    trace: Option<&mut Vec<TraceRow>>,
) -> Result<TrackingReport, DynamicsError> {
    let lim = plant_settings.params.wheel_torque_max_nm;
    let s = |gains| PidSettings {
        gains,
        dt_s,
        output_max,
    };
    let mut pid = VelocityPid::new(s(gains[0]), s(gains[1]), lim)?;
    simulate(plant_settings, profile, dt_s, [0.0; 2], trace, |t| {
        let out = pid.step(t.reference[0], t.reference[1], t.v, t.omega);
        Act {
            input: WheelInput {
                right: out.right,
                left: out.left,
            },
            u: [out.u_v, out.u_omega],
            d_hat: None,
        }
    })
}

/// Step-response figures of a sampled trace `y` (step at index 0, size `step`).
fn step_metrics(y: &[f64], dt_s: f64, step: f64) -> StepMetrics {
    let crossing = |level: f64| -> f64 {
        let target = level * step;
        y.windows(2)
            .position(|w| w[1] >= target)
            .map(|i| {
                let (a, b) = (y[i], y[i + 1]);
                let frac = if b > a {
                    ((target - a) / (b - a)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (i as f64 + frac) * dt_s
            })
            .unwrap_or(f64::INFINITY)
    };
    let peak = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    StepMetrics {
        rise_time_s: crossing(0.9) - crossing(0.1),
        overshoot: ((peak - step) / step).max(0.0),
    }
}

/// Closed-loop step response of one PID loop on a plant given as `advance(u, dt) -> y`,
/// sampled every `sub` plant steps of `dt_s / sub`.
fn pid_step(
    gains: PidGains,
    dt_s: f64,
    output_max: f64,
    sub: usize,
    mut advance: impl FnMut(f64, f64) -> f64,
) -> Result<StepMetrics, DynamicsError> {
    const STEP: f64 = 0.01;
    const DURATION_S: f64 = 3.0;
    let mut pid = crate::pid::Pid::new(PidSettings {
        gains,
        dt_s,
        output_max,
    })?;
    let mut y = 0.0;
    // Settle the derivative filter at zero error before the step.
    let _ = pid.step(0.0);
    let h = dt_s / sub as f64;
    let mut trace = vec![0.0];
    for _ in 0..(DURATION_S / dt_s).round() as usize {
        let u = pid.step(STEP - y);
        for _ in 0..sub {
            y = advance(u, h);
            trace.push(y);
        }
    }
    Ok(step_metrics(&trace, h, STEP))
}

/// Step response of `gains` at step `dt_s` on the integrator `y' = b u` (the plant the
/// paper's gains were tuned for has `b` about 1).
///
/// # Errors
/// Bad PID settings.
pub fn pid_step_on_integrator(
    gains: PidGains,
    b: f64,
    dt_s: f64,
    output_max: f64,
) -> Result<StepMetrics, DynamicsError> {
    let mut y = 0.0;
    pid_step(gains, dt_s, output_max, 10, |u, h| {
        y += b * u * h;
        y
    })
}

/// Step response of `gains` on one loop of the unloaded, undisturbed, noise-free vehicle
/// `params` (RK4 at 1 kHz, torque split of `eq22`).
///
/// # Errors
/// Bad vehicle or PID settings.
pub fn pid_step_on_vehicle(
    gains: PidGains,
    params: &VehicleParams,
    channel: Channel,
    dt_s: f64,
    output_max: f64,
) -> Result<StepMetrics, DynamicsError> {
    let mut plant = Plant::new(PlantSettings {
        params: *params,
        ..PlantSettings::default()
    })?;
    let lim = params.wheel_torque_max_nm;
    pid_step(gains, dt_s, output_max, 10, |u, h| {
        let half = (0.5 * u).clamp(-lim, lim);
        let input = match channel {
            Channel::Linear => WheelInput {
                right: half,
                left: half,
            },
            Channel::Angular => WheelInput {
                right: half,
                left: -half,
            },
        };
        plant.rk4_step(input, h);
        match channel {
            Channel::Linear => plant.state().v_mps,
            Channel::Angular => plant.state().omega_radps,
        }
    })
}

/// Tune one PID loop of the unloaded vehicle to `spec`: keep the shape of `spec.shape`,
/// bisect its scale (on a log scale) until the 10-90 % rise time of the closed-loop step
/// response is `spec.rise_time_s`; with `spec.overshoot_max`, bisect the integral ratio
/// too (see [`PidSpec`]).
///
/// # Errors
/// Bad settings, or [`DynamicsError::Setting`] if no scale in `[1e-2, 1e3]` reaches the
/// rise time.
pub fn tune_pid(
    params: &VehicleParams,
    channel: Channel,
    spec: &PidSpec,
    dt_s: f64,
    output_max: f64,
) -> Result<TunedPid, DynamicsError> {
    let fit = |shape: PidGains| -> Result<TunedPid, DynamicsError> {
        let rise = |scale: f64| {
            pid_step_on_vehicle(shape.scaled(scale), params, channel, dt_s, output_max)
        };
        let (mut lo, mut hi) = (1e-2f64, 1e3f64);
        if rise(lo)?.rise_time_s < spec.rise_time_s || rise(hi)?.rise_time_s > spec.rise_time_s {
            return Err(DynamicsError::Setting(
                "pid_spec.rise_time_s (not reachable)",
            ));
        }
        for _ in 0..50 {
            let mid = (lo * hi).sqrt();
            if rise(mid)?.rise_time_s > spec.rise_time_s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(TunedPid {
            gains: shape.scaled(hi),
            response: rise(hi)?,
        })
    };
    let shape = spec.shape;
    let full = fit(shape)?;
    let Some(max) = spec.overshoot_max else {
        return Ok(full);
    };
    if full.response.overshoot <= max {
        return Ok(full);
    }
    let with_ki = |m: f64| {
        fit(PidGains {
            k_i: shape.k_i * m,
            ..shape
        })
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut best = with_ki(0.0)?;
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        let t = with_ki(mid)?;
        if t.response.overshoot <= max {
            lo = mid;
            best = t;
        } else {
            hi = mid;
        }
    }
    Ok(best)
}

/// Both loops of `settings.params` tuned by [`tune_pid`]: `[v, omega]`.
///
/// # Errors
/// As [`tune_pid`].
pub fn tune_vehicle_pid(settings: &ExperimentSettings) -> Result<[TunedPid; 2], DynamicsError> {
    let dt = settings.reso.dt_s;
    let out = settings.pid_output_max;
    Ok([
        tune_pid(
            &settings.params,
            Channel::Linear,
            &settings.pid_spec,
            dt,
            out,
        )?,
        tune_pid(
            &settings.params,
            Channel::Angular,
            &settings.pid_spec,
            dt,
            out,
        )?,
    ])
}

/// Run both controllers on `case` along `profile`; the PID with gains tuned on the unloaded
/// vehicle ([`tune_vehicle_pid`]).
///
/// # Errors
/// Bad settings.
pub fn run_case(
    case: Case,
    settings: &ExperimentSettings,
    profile: &CommandProfile,
) -> Result<CaseReport, DynamicsError> {
    let tuned = tune_vehicle_pid(settings)?;
    run_case_with_pid(case, settings, profile, [tuned[0].gains, tuned[1].gains])
}

/// [`run_case`] with given PID gains `[v, omega]`.
///
/// # Errors
/// Bad settings.
pub fn run_case_with_pid(
    case: Case,
    settings: &ExperimentSettings,
    profile: &CommandProfile,
    pid_gains: [PidGains; 2],
) -> Result<CaseReport, DynamicsError> {
    let plant = case.plant_settings(&settings.params, settings.noise);
    let reso = ResoSettings {
        wheel_output_max: settings.params.wheel_torque_max_nm,
        ..settings.reso
    };
    Ok(CaseReport {
        reso: run_reso(plant, reso, profile)?,
        pid: run_pid(
            plant,
            pid_gains,
            settings.pid_output_max,
            reso.dt_s,
            profile,
        )?,
    })
}

/// [`run_case`] with one [`TraceRow`] per tick of each controller: `(report, RESO trace, PID
/// trace)`.
///
/// # Errors
/// Bad settings.
pub fn run_case_traced(
    case: Case,
    settings: &ExperimentSettings,
    profile: &CommandProfile,
) -> Result<(CaseReport, Vec<TraceRow>, Vec<TraceRow>), DynamicsError> {
    let tuned = tune_vehicle_pid(settings)?;
    let plant = case.plant_settings(&settings.params, settings.noise);
    let reso = ResoSettings {
        wheel_output_max: settings.params.wheel_torque_max_nm,
        ..settings.reso
    };
    let (mut tr, mut tp) = (Vec::new(), Vec::new());
    let report = CaseReport {
        reso: run_reso_traced(plant, reso, profile, Some(&mut tr))?,
        pid: run_pid_traced(
            plant,
            [tuned[0].gains, tuned[1].gains],
            settings.pid_output_max,
            reso.dt_s,
            profile,
            Some(&mut tp),
        )?,
    };
    Ok((report, tr, tp))
}

/// Writes traced rows as CSV: `t,v_ref,w_ref,v,w,u_v,u_w,d_v,d_w,d_v_hat,d_w_hat` (the
/// estimates are NaN for the PID).
///
/// # Errors
/// The writer's.
pub fn write_trace_csv<W: std::io::Write>(rows: &[TraceRow], mut out: W) -> std::io::Result<()> {
    writeln!(out, "t,v_ref,w_ref,v,w,u_v,u_w,d_v,d_w,d_v_hat,d_w_hat")?;
    for r in rows {
        writeln!(
            out,
            "{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            r.t_s,
            r.reference[0],
            r.reference[1],
            r.velocity[0],
            r.velocity[1],
            r.u[0],
            r.u[1],
            r.d[0],
            r.d[1],
            r.d_hat[0],
            r.d_hat[1]
        )?;
    }
    out.flush()
}

/// Whether one [`ResoChannel`] with `settings` stabilises the sampled plant
/// `eta+ = eta + h b u` (the exact ZOH discretisation of `eta' = b u`) with
/// `b = beta b0`: from a step of the reference, the error must fall below 1 % of the step
/// within 30 s and stay there.
pub fn sampled_loop_is_stable(settings: ChannelSettings, beta: f64) -> bool {
    let Ok(mut ch) = ResoChannel::new(settings) else {
        return false;
    };
    let b = beta * settings.b0;
    let h = settings.dt_s;
    let n = (30.0 / h).round() as usize;
    let mut eta = 0.0;
    let mut worst_tail: f64 = 0.0;
    ch.reset(0.0);
    for k in 0..n {
        let out = ch.step(eta, 1.0, 0.0);
        eta += h * b * out.u;
        if !eta.is_finite() {
            return false;
        }
        if k >= n - (1.0 / h) as usize {
            worst_tail = worst_tail.max((eta - 1.0).abs());
        }
    }
    worst_tail < 0.01
}

/// The largest `beta = b / b0` for which [`sampled_loop_is_stable`] holds, by bisection in
/// `[1, beta_max]` to `1e-3` (`beta_max` if stable there, 1 if not even at 1).
pub fn sampled_stability_boundary(settings: ChannelSettings, beta_max: f64) -> f64 {
    if sampled_loop_is_stable(settings, beta_max) {
        return beta_max;
    }
    if !sampled_loop_is_stable(settings, 1.0) {
        return 1.0;
    }
    let (mut lo, mut hi) = (1.0, beta_max);
    while hi - lo > 1e-3 {
        let mid = 0.5 * (lo + hi);
        if sampled_loop_is_stable(settings, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The boundary of the Euler (deadbeat) loop in closed form: with `h L / eps = 1` the loop
/// polynomial is `z^2 - (2 - beta + h K beta) z + (1 - beta)`, which Jury's test makes
/// stable for `0 < beta < 4 / (2 - h K)`.
pub fn euler_stability_boundary(k: f64, dt_s: f64) -> f64 {
    4.0 / (2.0 - dt_s * k)
}

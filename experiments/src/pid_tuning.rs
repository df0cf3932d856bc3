//! PID step responses (on an integrator, on one loop of the vehicle) and the tuning of the
//! paper's PID to its specification: zero overshoot and a 0.2 s rise time (Section V).

use super::DynamicsError;
use agv_controllers::control::pid::{Pid, PidGains, PidSettings};
use agv_runtime::setting::BadSetting;
use agv_runtime::vehicle::{VehicleParams, WheelInput};
use agv_sim::plant::{Plant, PlantSettings};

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

/// Which velocity loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Linear velocity `v`.
    Linear,
    /// Angular velocity `omega`.
    Angular,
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
    let mut pid = Pid::new(PidSettings {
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
/// Bad settings, or [`DynamicsError::Setting`] naming `pid_spec.rise_time_s` if no scale in
/// `[1e-2, 1e3]` reaches the rise time.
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
            return Err(BadSetting::new(
                "pid_spec.rise_time_s",
                spec.rise_time_s,
                "not reachable by a gain scale in [1e-2, 1e3]",
            )
            .into());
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

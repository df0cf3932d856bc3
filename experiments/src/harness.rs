//! A low-level controller (the RESO or the PID baseline) on the plant of `eq1` along a
//! command profile, at its own step, scored on the true velocities: the harness of the
//! RESO-against-PID experiment. The one place where a low-level controller and the plant meet
//! outside the hierarchy.

use super::command_profile::CommandProfile;
use super::DynamicsError;
use agv_controllers::control::pid::{PidGains, PidSettings, VelocityPid};
use agv_runtime::observer::{ResoController, ResoSettings};
use agv_runtime::setting::BadSetting;
use agv_runtime::vehicle::{Payload, WheelInput};
use agv_sim::metrics::{ErrorAccumulator, ErrorStats};
use agv_sim::plant::{Plant, PlantSettings};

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
    /// Payload-adaptive RESO only: the final estimate `[mass (kg), inertia (kg m^2)]`.
    pub estimate: Option<[f64; 2]>,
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
    /// The RESO's `[b0_v, b0_omega]` at this tick.
    b0: Option<[f64; 2]>,
    /// The RESO's payload estimate `[mass, inertia]`, when adaptive.
    estimate: Option<[f64; 2]>,
}

/// A payload put on or taken off at a time (s) of a run ([`run_reso_with_step`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadStep {
    /// When (s).
    pub at_s: f64,
    /// The payload from then on.
    pub payload: Payload,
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
    /// The RESO's `[b0_v, b0_omega]` (NaN for the PID).
    pub b0: [f64; 2],
    /// The RESO's payload estimate `[mass (kg), inertia (kg m^2)]` (NaN for the PID and a
    /// fixed `b0`).
    pub estimate: [f64; 2],
    /// The true gains `[b_v, b_omega]` of the plant at the tick.
    pub b: [f64; 2],
}

/// Run `profile` on the plant `plant_settings` with a controller at step `dt_s`.
fn run_profile(
    plant_settings: PlantSettings,
    profile: &CommandProfile,
    dt_s: f64,
    b0: [f64; 2],
    step: Option<PayloadStep>,
    mut trace: Option<&mut Vec<TraceRow>>,
    mut controller: impl FnMut(Tick) -> Act,
) -> Result<TrackingReport, DynamicsError> {
    let per_cmd = (profile.period_s() / dt_s).round() as usize;
    if per_cmd == 0 || ((per_cmd as f64) * dt_s - profile.period_s()).abs() > 1e-9 {
        return Err(BadSetting::new(
            "dt_s",
            dt_s,
            "the command period must be a whole multiple of it",
        )
        .into());
    }
    let mut plant = Plant::new(plant_settings)?;
    let [mut ev, mut ew, mut edv, mut edw] = [ErrorAccumulator::default(); 4];
    let mut has_estimate = false;
    let mut last = Act {
        input: WheelInput::default(),
        u: [0.0; 2],
        d_hat: None,
        b0: None,
        estimate: None,
    };
    let mut pending = step;
    for k in 0..profile.samples().len() * per_cmd {
        let t_s = k as f64 * dt_s;
        if let Some(s) = pending.filter(|s| t_s >= s.at_s - 1e-9) {
            plant.set_payload(s.payload)?;
            pending = None;
        }
        let reference = profile.samples()[k / per_cmd];
        let command = (k % per_cmd == 0).then_some(reference);
        let truth = *plant.state();
        ev.add(truth.v_mps - reference[0]);
        ew.add(truth.omega_radps - reference[1]);
        // True total uncertainty now, under the input held since the last tick.
        let (v_dot, w_dot) = plant.acceleration(last.input);
        let b0 = last.b0.unwrap_or(b0);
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
                t_s,
                reference,
                velocity: [truth.v_mps, truth.omega_radps],
                u: act.u,
                d,
                d_hat: act.d_hat.unwrap_or([f64::NAN; 2]),
                b0: act.b0.unwrap_or([f64::NAN; 2]),
                estimate: act.estimate.unwrap_or([f64::NAN; 2]),
                b: {
                    let (bv, bw) = plant.gains();
                    [bv, bw]
                },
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
        estimate: last.estimate,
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
    run_reso_with_step(plant_settings, reso, profile, None, trace)
}

/// [`run_reso_traced`] with the payload changed to `step.payload` at `step.at_s` (the
/// estimate of a payload-adaptive RESO has to follow it).
///
/// # Errors
/// As [`run_reso`], and a payload out of range.
pub fn run_reso_with_step(
    plant_settings: PlantSettings,
    reso: ResoSettings,
    profile: &CommandProfile,
    step: Option<PayloadStep>,
    trace: Option<&mut Vec<TraceRow>>,
) -> Result<TrackingReport, DynamicsError> {
    let mut ctrl = ResoController::new(reso)?;
    run_profile(
        plant_settings,
        profile,
        reso.dt_s,
        [reso.b0_v, reso.b0_omega],
        step,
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
                b0: Some(ctrl.b0()),
                estimate: ctrl.estimator().map(|e| [e.mass_kg(), e.inertia_kgm2()]),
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
    run_profile(plant_settings, profile, dt_s, [0.0; 2], None, trace, |t| {
        let out = pid.step(t.reference[0], t.reference[1], t.v, t.omega);
        Act {
            input: WheelInput {
                right: out.right,
                left: out.left,
            },
            u: [out.u_v, out.u_omega],
            d_hat: None,
            b0: None,
            estimate: None,
        }
    })
}

/// A CSV cell: the value to 6 decimals, or empty when it is not defined (not finite).
fn cell(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.6}")
    } else {
        String::new()
    }
}

/// Writes traced rows as CSV:
/// `t,v_ref,w_ref,v,w,u_v,u_w,d_v,d_w,d_v_hat,d_w_hat,b0_v,b0_w,mass_hat,inertia_hat,b_v,b_w`.
/// The PID has no estimates and no `b0`, a fixed-gain RESO no payload estimate: those cells
/// are empty (never `NaN`).
///
/// # Errors
/// The writer's.
pub fn write_trace_csv<W: std::io::Write>(rows: &[TraceRow], mut out: W) -> std::io::Result<()> {
    writeln!(
        out,
        "t,v_ref,w_ref,v,w,u_v,u_w,d_v,d_w,d_v_hat,d_w_hat,b0_v,b0_w,mass_hat,inertia_hat,b_v,b_w"
    )?;
    for r in rows {
        writeln!(
            out,
            "{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{},{:.6},{:.6}",
            r.t_s,
            r.reference[0],
            r.reference[1],
            r.velocity[0],
            r.velocity[1],
            r.u[0],
            r.u[1],
            r.d[0],
            r.d[1],
            cell(r.d_hat[0]),
            cell(r.d_hat[1]),
            cell(r.b0[0]),
            cell(r.b0[1]),
            cell(r.estimate[0]),
            cell(r.estimate[1]),
            r.b[0],
            r.b[1]
        )?;
    }
    out.flush()
}

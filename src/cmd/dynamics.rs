//! `agv dynamics`: the RESO-vs-PID comparison of the paper's Section V.
//!
//! `agv dynamics --case 1|2` prints
//! `{"reso": {"v": {"rmse", "max"}, "omega": {"rmse", "max"}, "estimate_rmse": {"d_v",
//! "d_omega"}}, "pid": {"v": {"rmse", "max"}, "omega": {"rmse", "max"}}}` (m/s, rad/s,
//! m/s^2, rad/s^2), and with the payload-adaptive `b0` (the default; `--b0 1` is the paper's
//! fixed gain) the final `mass_estimate_kg` and `inertia_estimate_kgm2`; `--out DIR` also
//! writes the runs' CSV logs. `agv dynamics --study` prints the measurements behind the design: PID
//! tuning, the sampled-time stability boundary of `b / b0`, and both cases for each observer
//! discretisation and command derivative.

use super::output::say;
use super::CliError;
use agv_controllers::control::pid::PidGains;
use agv_experiments::command_profile::CommandProfile;
use agv_experiments::harness::write_trace_csv;
use agv_experiments::pid_tuning::{
    pid_step_on_integrator, pid_step_on_vehicle, Channel, StepMetrics, TunedPid,
};
use agv_experiments::reso_vs_pid::{
    run_case_traced, run_case_with_pid, tune_vehicle_pid, Case, CaseReport, ExperimentSettings,
};
use agv_experiments::stability::{euler_stability_boundary, sampled_stability_boundary};
use agv_runtime::observer::{ChannelSettings, CommandDerivative, Discretisation};
use agv_sim::metrics::ErrorStats;
use serde_json::{json, Value};

/// Observer discretisation on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ObserverArg {
    /// Forward Euler (deadbeat at the paper's parameters).
    Euler,
    /// Zero-order-hold exact discretisation.
    Zoh,
}

/// Command derivative on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum DerivativeArg {
    /// r' = 0.
    Zero,
    /// Slope of the last two commands, held.
    HeldSlope,
    /// Filtered difference.
    Filtered,
    /// The reference ramps to each new command over one command period.
    Ramp,
}

/// Nominal gains `b0` on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum B0Arg {
    /// The paper's `b0_v = b0_omega = 1` (also `--b0 1`).
    #[value(alias = "1")]
    Paper,
    /// The empty vehicle's own gains `1 / (M_0 r_w)`, `l_w / (2 I_0 r_w)`: the tightest
    /// upper bound of the true gains for any payload.
    Vehicle,
    /// From an online estimate of the mass and inertia (the default).
    Adaptive,
}

/// Arguments of `agv dynamics`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["case", "study"])))]
#[command(
    after_help = "Examples:\n  agv dynamics --case 1\n  agv dynamics --case 2 --b0 vehicle --derivative filtered\n  agv dynamics --study"
)]
pub struct Args {
    /// Case 1 (no payload, no disturbance) or 2 (payload 3x the vehicle's mass,
    /// f_e = 0.2 M, tau_e = 0.2 I).
    #[arg(long)]
    case: Option<u32>,
    /// Print the design measurements instead of one case.
    #[arg(long)]
    study: bool,
    /// Observer discretisation.
    #[arg(long, value_enum, default_value = "euler")]
    observer: ObserverArg,
    /// Command derivative.
    #[arg(long, value_enum, default_value = "held-slope")]
    derivative: DerivativeArg,
    /// Nominal control gains of the RESO.
    #[arg(long, value_enum, default_value = "adaptive")]
    b0: B0Arg,
    /// Tune the PID for at most this overshoot (fraction) by lowering k_I / k_P; default:
    /// the paper's shape as it is (2.3 % overshoot, as the paper's gains on their plant).
    #[arg(long)]
    pid_overshoot_max: Option<f64>,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// No measurement noise.
    #[arg(long)]
    no_noise: bool,
    /// With `--case`: also write `DIR/reso_caseN.csv` and `DIR/pid_caseN.csv`, one row per
    /// 100 Hz tick (the RESO's `b0` and payload estimate over time among the columns).
    #[arg(long, requires = "case", conflicts_with = "study")]
    out: Option<std::path::PathBuf>,
}

fn stats(s: &ErrorStats) -> Value {
    json!({"rmse": s.rmse, "max": s.max})
}

fn case_json(r: &CaseReport) -> Value {
    // An estimate that is not there is left out (never `null`).
    let mut estimate = serde_json::Map::new();
    for (key, s) in [("d_v", &r.reso.d_v), ("d_omega", &r.reso.d_omega)] {
        if let Some(s) = s.filter(|s| s.rmse.is_finite()) {
            estimate.insert(key.into(), json!(s.rmse));
        }
    }
    let mut out = json!({
        "reso": {
            "v": stats(&r.reso.v),
            "omega": stats(&r.reso.omega),
            "estimate_rmse": estimate,
        },
        "pid": {"v": stats(&r.pid.v), "omega": stats(&r.pid.omega)},
    });
    // The payload-adaptive RESO's final estimate (left out with a fixed b0).
    if let (Some([m, i]), Some(map)) = (r.reso.estimate, out.as_object_mut()) {
        map.insert("mass_estimate_kg".into(), json!(m));
        map.insert("inertia_estimate_kgm2".into(), json!(i));
    }
    out
}

fn gains_json(g: &PidGains) -> Value {
    json!({"k_p": g.k_p, "k_i": g.k_i, "k_d": g.k_d, "k_n": g.k_n})
}

fn step_json(m: &StepMetrics) -> Value {
    json!({"rise_time_s": m.rise_time_s, "overshoot": m.overshoot})
}

fn internal(e: impl std::fmt::Display) -> CliError {
    CliError::Internal(e.to_string())
}

fn settings_for(a: &Args) -> ExperimentSettings {
    let mut s = ExperimentSettings::default();
    s.reso.discretisation = match a.observer {
        ObserverArg::Euler => Discretisation::Euler,
        ObserverArg::Zoh => Discretisation::Zoh,
    };
    s.reso.command_derivative = match a.derivative {
        DerivativeArg::Zero => CommandDerivative::Zero,
        DerivativeArg::HeldSlope => CommandDerivative::HeldSlope,
        DerivativeArg::Filtered => CommandDerivative::Filtered,
        DerivativeArg::Ramp => CommandDerivative::Ramp,
    };
    match a.b0 {
        B0Arg::Adaptive => {}
        B0Arg::Paper => s.reso.adaptation = None,
        B0Arg::Vehicle => {
            let (b_v, b_w) = s.params.gains(&Default::default());
            s.reso.adaptation = None;
            s.reso.b0_v = b_v;
            s.reso.b0_omega = b_w;
        }
    }
    s.pid_spec.overshoot_max = a.pid_overshoot_max;
    s.noise.seed = a.seed;
    if a.no_noise {
        s.noise.v_std_mps = 0.0;
        s.noise.omega_std_radps = 0.0;
    }
    s
}

/// Run `agv dynamics`.
///
/// # Errors
/// [`CliError::Input`] for a case other than 1 or 2; [`CliError::Internal`] if a run fails.
pub fn run(a: Args) -> Result<(), CliError> {
    if let Some(x) = a.pid_overshoot_max {
        if !(x.is_finite() && x >= 0.0) {
            return Err(CliError::Input(format!(
                "--pid-overshoot-max must be >= 0, got {x}"
            )));
        }
    }
    let settings = settings_for(&a);
    let profile = CommandProfile::mpc_like();
    let tuned = tune_vehicle_pid(&settings).map_err(internal)?;
    let pid = [tuned[0].gains, tuned[1].gains];
    let out = if let Some(n) = a.case {
        let case = Case::from_number(n)
            .ok_or_else(|| CliError::Input(format!("--case must be 1 or 2, got {n}")))?;
        if let Some(dir) = &a.out {
            super::output::prepare_dir(dir, "--out")?;
            let (r, tr, tp) = run_case_traced(case, &settings, &profile).map_err(internal)?;
            super::write_file(dir, &format!("reso_case{n}.csv"), |w| {
                write_trace_csv(&tr, w)
            })?;
            super::write_file(dir, &format!("pid_case{n}.csv"), |w| {
                write_trace_csv(&tp, w)
            })?;
            case_json(&r)
        } else {
            case_json(&run_case_with_pid(case, &settings, &profile, pid).map_err(internal)?)
        }
    } else {
        study(&settings, &profile, pid, &tuned)?
    };
    say!("{}", super::output::json_text(&out)?)?;
    Ok(())
}

fn study(
    base: &ExperimentSettings,
    profile: &CommandProfile,
    pid: [PidGains; 2],
    tuned: &[TunedPid; 2],
) -> Result<Value, CliError> {
    let dt = base.reso.dt_s;
    let out_max = base.pid_output_max;
    let params = &base.params;
    let paper = PidGains::PAPER;
    let (b_v, b_w) = params.gains(&Default::default());
    let paper_unit = pid_step_on_integrator(paper, 1.0, dt, out_max).map_err(internal)?;
    let paper_v =
        pid_step_on_vehicle(paper, params, Channel::Linear, dt, out_max).map_err(internal)?;
    let paper_w =
        pid_step_on_vehicle(paper, params, Channel::Angular, dt, out_max).map_err(internal)?;

    let channel = |d: Discretisation| ChannelSettings {
        discretisation: d,
        ..Default::default()
    };
    let euler_beta = sampled_stability_boundary(channel(Discretisation::Euler), 20.0);
    let zoh_beta = sampled_stability_boundary(channel(Discretisation::Zoh), 20.0);

    let mut variants = serde_json::Map::new();
    for (name, disc, deriv) in [
        (
            "euler/held-slope",
            Discretisation::Euler,
            CommandDerivative::HeldSlope,
        ),
        ("euler/zero", Discretisation::Euler, CommandDerivative::Zero),
        (
            "euler/filtered",
            Discretisation::Euler,
            CommandDerivative::Filtered,
        ),
        (
            "zoh/held-slope",
            Discretisation::Zoh,
            CommandDerivative::HeldSlope,
        ),
        ("zoh/zero", Discretisation::Zoh, CommandDerivative::Zero),
        (
            "zoh/filtered",
            Discretisation::Zoh,
            CommandDerivative::Filtered,
        ),
    ] {
        let mut s = *base;
        s.reso.discretisation = disc;
        s.reso.command_derivative = deriv;
        let c1 = run_case_with_pid(Case::One, &s, profile, pid).map_err(internal)?;
        let c2 = run_case_with_pid(Case::Two, &s, profile, pid).map_err(internal)?;
        variants.insert(
            name.into(),
            json!({
                "case1": case_json(&c1),
                "case2": case_json(&c2),
                "ratios": {
                    "reso_v_case2_over_case1": c2.reso.v.rmse / c1.reso.v.rmse,
                    "reso_omega_case2_over_case1": c2.reso.omega.rmse / c1.reso.omega.rmse,
                    "pid_v_case2_over_case1": c2.pid.v.rmse / c1.pid.v.rmse,
                    "pid_omega_case2_over_case1": c2.pid.omega.rmse / c1.pid.omega.rmse,
                    "case2_reso_over_pid_v": c2.reso.v.rmse / c2.pid.v.rmse,
                    "case2_reso_over_pid_omega": c2.reso.omega.rmse / c2.pid.omega.rmse,
                },
            }),
        );
    }
    let case2 = Case::Two.plant_settings(params, base.noise);
    let (b2_v, b2_w) = params.gains(&case2.payload);
    Ok(json!({
        "reso_b0": {"b0_v": base.reso.b0_v, "b0_omega": base.reso.b0_omega},
        "plant_gains": {"case1": {"b_v": b_v, "b_omega": b_w}, "case2": {"b_v": b2_v, "b_omega": b2_w}},
        "pid_tuning": {
            "tuned_v": {"gains": gains_json(&tuned[0].gains), "step": step_json(&tuned[0].response)},
            "tuned_omega": {"gains": gains_json(&tuned[1].gains), "step": step_json(&tuned[1].response)},
            "paper": {
                "gains": gains_json(&paper),
                "step_on_unit_gain_integrator": step_json(&paper_unit),
                "step_on_vehicle_v": step_json(&paper_v),
                "step_on_vehicle_omega": step_json(&paper_w),
            },
        },
        "stability_boundary_b_over_b0_100hz": {
            "euler_measured": euler_beta,
            "euler_closed_form": euler_stability_boundary(-5.0, dt),
            "zoh_measured": zoh_beta,
        },
        "variants": Value::Object(variants),
    }))
}

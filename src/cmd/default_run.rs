//! `agv` with no arguments: the embedded default scenario. Needs no files.
//!
//! 1. The engine on the anchors' tracking problem (built in): the NMPC by SQP and one
//!    real-time iteration, with their times.
//! 2. The paper's task (its Fig. 3) on the project's own warehouse map: A -> B -> C by A*,
//!    MPC smoothing with corridors (Algorithm 1) and velocity planning.
//! 3. Table I: MPC + PID, A* + MPC and MPC + MPC on the kinematic model.
//! 4. The dynamic controllers (paper Section V): RESO against PID, case 1 (empty) and case 2
//!    (payload three times the vehicle's mass, f_e = 0.2 M, tau_e = 0.2 I).
//!
//! Writes into `out/`: `report.md` (the tables and the figures), `summary.json`, the figures as
//! SVG and PNG ([`crate::report::figures`]), and CSV logs of every run.

use super::output::say;
use super::plan::plan_poses;
use super::{write_file, CliError};
use crate::report::{self, figures, figures::FigureData};
use agv_controllers::planning::warehouse;
use agv_controllers::solvers::{paper_input_set, realtime_dual_settings, UnicycleDual20};
use agv_experiments::command_profile::CommandProfile;
use agv_experiments::harness::{write_trace_csv, TraceRow};
use agv_experiments::reso_vs_pid::{run_case_traced, Case, ExperimentSettings};
use agv_experiments::table1::{plan_paper, run_scheme, ScenarioSettings, Scheme};
use agv_runtime::nmpc::{unicycle_step, Nmpc, NmpcMode, NmpcSettings};
use agv_runtime::solver::WarmStart;
use agv_sim::hierarchy::{run_hierarchy_observed, HierarchySettings};
use agv_sim::load::Load;
use serde_json::json;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

fn internal(e: impl std::fmt::Display) -> CliError {
    CliError::Internal(e.to_string())
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.to_string()
}

/// The anchors' tracking problem (`../shared/anchors/common.py`) at H = 20: the references
/// are the arc the discrete model drives from the origin under `u_r = (0.4, 0.25)` with
/// `dt = 0.05`; the vehicle starts offset at `(0.05, -0.03, 0.05)`. Returns
/// `(z0, refs, u_ref, dt)`.
fn anchor_problem() -> ([f64; 3], Vec<f64>, Vec<f64>, Vec<f64>) {
    let (u_r, dt) = ([0.4, 0.25], 0.05);
    let mut z = [0.0; 3];
    let mut refs = Vec::with_capacity(3 * 20);
    for _ in 0..20 {
        z = unicycle_step(&z, &u_r, dt);
        refs.extend_from_slice(&z);
    }
    ([0.05, -0.03, 0.05], refs, u_r.repeat(20), vec![dt; 20])
}

/// Runs the default scenario, writing into `out`.
///
/// # Errors
/// [`CliError::Internal`] when a stage fails or `out` cannot be written.
pub fn run(out: &Path, mcap: crate::record::McapSwitch) -> Result<(), CliError> {
    let t_all = Instant::now();
    super::output::prepare_dir(out, "--out")?;
    // Engine, planning, 6 kinematic runs, 5 hierarchy runs, 2 dynamics cases, figures.
    let progress = super::progress_bar(15, "engine");
    say!("agv: hierarchical MPC + RESO controller (Li, Ran, Xie), embedded default scenario\n")?;

    // 1. Engine.
    let EngineCheck {
        info,
        rinfo,
        sqp_us,
        rti_us,
    } = engine_check()?;
    tracing::info!(sqp_us, rti_us, j = info.objective, "engine checked");
    progress.inc(1);
    // 2. The paper's task on the built-in map.
    progress.set_message("planning");
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .map_err(internal)?;
    let poses = warehouse::paper_poses();
    let planned = plan_poses(&grid, &poses.as_array(), 0.4)?;
    say!("Planning (built-in warehouse map, A -> B -> C)")?;
    say!(
        "  A* length {:.2} m in {:.1} ms; smoothed {:.2} m in {:.1} ms ({})",
        planned.original_length_m,
        planned.planning_time_ms,
        planned.smoothed_length_m,
        planned.smoothing_time_ms,
        planned.status.as_str()
    )?;
    say!(
        "  largest deviation from A* {:.3} m, smallest clearance {:.3} m, duration {:.1} s\n",
        planned.max_deviation_m,
        planned.min_clearance_m,
        planned.trajectory.duration()
    )?;
    progress.inc(1);

    // 3. Table I on the kinematic model (commands held at 20 Hz, first-order velocity response,
    //    acceleration limits, localisation noise; errors on the true pose): the tuned baselines
    //    with MPC + MPC, then the paper's controllers as written.
    let plain = ScenarioSettings::plain();
    let lag = plain.tuned();
    let scen = plan_paper(&lag).map_err(internal)?;
    let mut table = Vec::new();
    let mut md_rows = Vec::new();
    let mut kept_runs = Vec::new();
    let mut beats = Vec::new();
    progress.set_message("Table I");
    say!(
        "Table I (kinematic model, seed {}; position error against the time-indexed reference, m)",
        lag.sim.seed
    )?;
    say!(
        "  {:<44} {:>8} {:>8} {:>8} {:>9}  {:>5} {:>9}   paper (MPC+MPC 0.028 / 0.008 / 0.011)",
        "scheme",
        "e_max",
        "e_mean",
        "e_rmse",
        "/ MPC+MPC",
        "goals",
        "collision"
    )?;
    for (label, st) in [("", &lag), (" (paper's controller as written)", &plain)] {
        let runs = Scheme::ALL
            .iter()
            .map(|&scheme| run_scheme(&scen, scheme, st).map_err(internal))
            .collect::<Result<Vec<_>, _>>()?;
        let best = runs
            .iter()
            .find(|r| r.scheme == Scheme::MpcMpc)
            .map(|r| r.report.position)
            .ok_or_else(|| internal("no MPC + MPC run"))?;
        for run in runs {
            let scheme = run.scheme;
            let e = run.report.position;
            let controller = match (label.is_empty(), scheme) {
                (false, _) => "plain",
                (true, Scheme::MpcMpc) => "lag_aware",
                (true, _) => "tuned",
            };
            let name = format!("{}{label}", scheme.as_str());
            let ratio = (scheme != Scheme::MpcMpc).then(|| e.max / best.max);
            // Metrics on which a baseline beats MPC + MPC (of its group).
            let better: Vec<&str> = [
                ("e_max", e.max, best.max),
                ("e_mean", e.mean, best.mean),
                ("e_rmse", e.rmse, best.rmse),
            ]
            .into_iter()
            .filter(|&(_, b, c)| scheme != Scheme::MpcMpc && b < c)
            .map(|(m, _, _)| m)
            .collect();
            let collision = if run.report.collision_free {
                "free".to_string()
            } else {
                format!("{:.3} m", run.report.min_clearance_m)
            };
            say!(
                "  {:<44} {:>8.4} {:>8.4} {:>8.4} {:>9}  {:>5} {:>9}",
                name,
                e.max,
                e.mean,
                e.rmse,
                ratio.map_or("-".to_string(), |r| format!("{r:.2}x")),
                format!(
                    "{}/{}",
                    run.report.goals.iter().filter(|g| g.reached).count(),
                    run.report.goals.len()
                ),
                collision
            )?;
            if !better.is_empty() {
                beats.push(format!("`{name}` beats MPC + MPC on {}", better.join(", ")));
            }
            md_rows.push(vec![
                format!("`{name}`"),
                controller.to_string(),
                format!("{:.4}", e.max),
                format!("{:.4}", e.mean),
                format!("{:.4}", e.rmse),
                ratio.map_or("-".to_string(), |r| format!("{r:.2}x")),
                format!("{:.4}", run.report.cross_track.max),
                yes(run.report.goals_reached()),
                yes(run.report.collision_free),
                if better.is_empty() {
                    "-".to_string()
                } else {
                    format!("better on {}", better.join(", "))
                },
            ]);
            let mut row = json!({"scheme": scheme.as_str(), "controller": controller,
                              "e_max": e.max, "e_mean": e.mean, "e_rmse": e.rmse, "goals_reached": run.report.goals_reached(),
                              "collision_free": run.report.collision_free, "min_clearance_m": run.report.min_clearance_m,
                              "beats_mpc_mpc_on": better});
            if let Some(r) = ratio {
                row["e_max_over_mpc_mpc"] = json!(r);
            }
            table.push(row);
            tracing::info!(scheme = name.as_str(), e_max = e.max, "kinematic run");
            if label.is_empty() {
                write_file(out, &format!("{}.csv", scheme.as_str()), |w| {
                    run.report.write_csv(w)
                })?;
                kept_runs.push(run);
            }
            progress.inc(1);
        }
    }
    for b in &beats {
        say!("  note: {}", b.replace('`', ""))?;
    }
    progress.set_message("hierarchy");
    say!("  full hierarchy (MPC 20 Hz + RESO 100 Hz + eq1 plant 1 kHz; paper's experiment 0 kg 0.071 / 0.019, 60 kg 0.105 / 0.029)")?;
    let mut hier_rows = Vec::new();
    let mut motor_runs = Vec::new();
    let runs = [
        (Load::Payload { mass_kg: 0.0 }, false),
        (Load::Payload { mass_kg: 60.0 }, false),
        (Load::Case2, false),
        (Load::Payload { mass_kg: 0.0 }, true),
        (Load::Payload { mass_kg: 60.0 }, true),
    ];
    for (load, motors) in runs {
        let mut hs = HierarchySettings::with(load, lag.sim.seed);
        if motors {
            hs = hs.with_motors();
        }
        let key = if motors {
            format!("{}_motors", load.scheme_key())
        } else {
            load.scheme_key()
        };
        let dest = match mcap {
            crate::record::McapSwitch::On => Some(crate::record::path_in(out, &key)?),
            crate::record::McapSwitch::Off => None,
        };
        let info = crate::record::RunInfo {
            name: &key,
            scenario: "paper (the default run)",
            settings: &hs,
            faults: &[],
        };
        let r = crate::record::observed(
            dest.as_deref().map(|d| (d, &info, &scen)),
            |obs| run_hierarchy_observed(&scen, &hs, obs),
            |_| true,
        )?;
        let e = r.position;
        let drive = if motors {
            "motor voltages"
        } else {
            "wheel torques"
        };
        say!(
            "  {:<44} {:>8.4} {:>8.4} {:>8.4}",
            format!("hierarchy, {}, {drive}", load.name()),
            e.max,
            e.mean,
            e.rmse
        )?;
        hier_rows.push(vec![
            format!("`{key}`"),
            drive.to_string(),
            format!("{:.4}", e.max),
            format!("{:.4}", e.mean),
            format!("{:.4}", e.rmse),
            format!(
                "{:.3} {}",
                r.max_wheel_input,
                if motors { "V" } else { "N m" }
            ),
            format!("{:.3}", r.max_velocity[0]),
            format!("{:.3}", r.max_velocity[1]),
            format!("{:.3}", r.max_diamond),
            yes(r.goals_reached()),
            yes(r.collision_free),
        ]);
        table.push(json!({"scheme": "hierarchy", "load": load.name(), "drive": if motors { "voltage" } else { "torque" },
                          "e_max": e.max, "e_mean": e.mean, "e_rmse": e.rmse,
                          "max_v": r.max_velocity[0], "max_omega": r.max_velocity[1], "max_diamond": r.max_diamond,
                          "goals_reached": r.goals_reached(), "collision_free": r.collision_free}));
        write_file(out, &format!("{key}.csv"), |w| r.write_csv(w))?;
        tracing::info!(run = key.as_str(), e_max = e.max, "hierarchy run");
        if motors {
            motor_runs.push(figures::HierarchyRun {
                label: load.label(),
                report: r,
                voltage: true,
            });
        }
        progress.inc(1);
    }
    say!()?;

    // 4. Dynamics.
    let Dynamics {
        cases,
        rows: dyn_rows,
        traces,
    } = dynamics(out, &progress)?;

    let mut orig = String::from("x,y\n");
    for q in &planned.original {
        orig.push_str(&format!("{},{}\n", q[0], q[1]));
    }
    write_file(out, "original.csv", |w| w.write_all(orig.as_bytes()))?;
    write_file(out, "trajectory.csv", |w| planned.trajectory.write_csv(w))?;

    // 5. Figures and the report.
    progress.set_message("figures");
    let data = FigureData {
        plan: &scen,
        map_name: "built-in warehouse map",
        schemes: &kept_runs,
        hierarchy: &motor_runs,
        dynamics: &traces,
    };
    // A figure that cannot be written is the environment's doing: exit 2, naming the folder.
    let figures = figures::write_all(out, &data)
        .map_err(|e| CliError::Input(format!("writing the figures into {}: {e}", out.display())))?;
    tracing::info!(figures = figures.len(), "figures written");
    progress.inc(1);
    let sections = vec![
        (
            "Engine".to_string(),
            format!(
                "Tracking NMPC (H = 20) on the anchors' problem: J = {:.10} (IPOPT 0.0384907398), {} SQP / {} QP iterations, {:.1} us per solve; one warm real-time iteration {:.1} us.\n",
                info.objective, info.iterations, info.qp_iterations, sqp_us, rti_us
            ),
        ),
        (
            "Planning".to_string(),
            format!(
                "The paper's task A -> B -> C on the built-in warehouse map: A* {:.2} m, smoothed {:.2} m ({}), largest deviation from A* {:.3} m, smallest clearance {:.3} m, {:.1} s of driving.\n",
                planned.original_length_m,
                planned.smoothed_length_m,
                planned.status.as_str(),
                planned.max_deviation_m,
                planned.min_clearance_m,
                planned.trajectory.duration()
            ),
        ),
        (
            "Table I: tracking on the kinematic model".to_string(),
            format!(
                "Position error of the true pose against the time-indexed reference (m), seed {}. Commands held at 20 Hz, first-order velocity response (0.1 s), acceleration limits 0.5 m/s^2 and 1 rad/s^2, localisation noise 1 cm and 0.5 degrees. The first three rows: the tuned baselines (controller `tuned`: the lag-aware trackers with the PID tracker's gains and scheme b's reference timing from `agv tune-baselines` on the tuning scenario, README \"Baselines\") and MPC + MPC (the lag-aware tracker: a lead of one time constant and a pose filter, as the baselines); the last three are the paper's controllers as written (`plain`). All schemes share the A* path and the MPC weights. `e_max / MPC + MPC` is each baseline's e_max over MPC + MPC's of its group (the paper's Table I: 1.7x for MPC + PID, 1.6x for A* + MPC). Paper (Stage), MPC + MPC: 0.028 / 0.008 / 0.011.\n\n{}\n{}",
                lag.sim.seed,
                report::md_table(
                    &["scheme", "controller", "e_max", "e_mean", "e_rmse", "e_max / MPC + MPC", "cross-track max", "goals reached", "collision-free", "against MPC + MPC"],
                    &md_rows
                ),
                if beats.is_empty() {
                    "No baseline beats MPC + MPC on e_max, e_mean or e_rmse.\n".to_string()
                } else {
                    format!("{}.\n", beats.join("; "))
                }
            ),
        ),
        (
            "The full hierarchy".to_string(),
            format!(
                "Tracking MPC at 20 Hz, RESO at 100 Hz with the payload-adaptive b0 and the speed limiter, the eq1 plant at 1 kHz, localisation noise 1 cm / 0.5 degrees, errors in m; the reference cruises at 0.97 of the limits. The true vehicle's largest |v|, |omega| and |v| + 0.8 |omega| at every 1 kHz step, against the limits 0.4 m/s, 0.4 rad/s and 0.6 m/s. The paper's experiment: 0 kg 0.071 / 0.019, 60 kg 0.105 / 0.029 (e_max / e_mean). Figs. 12-14 show the motor-voltage runs.\n\n{}",
                report::md_table(
                    &["run", "drive", "e_max", "e_mean", "e_rmse", "max wheel input", "max v (m/s)", "max omega (rad/s)", "max v + 0.8 omega (m/s)", "goals reached", "collision-free"],
                    &hier_rows
                )
            ),
        ),
        (
            "Dynamic control: RESO against PID".to_string(),
            format!(
                "RMSE of v (m/s) and omega (rad/s) on the MPC-like command profile.\n\n{}",
                report::md_table(&["case", "RESO v", "RESO omega", "PID v", "PID omega"], &dyn_rows)
            ),
        ),
    ];
    let md = report::report_markdown(
        "agv: the embedded default scenario",
        "Written by `cargo run --release` (no arguments). CSV logs beside this file: `mpc_pid.csv`, `astar_mpc.csv`, `mpc_mpc.csv` (kinematic runs), `hierarchy_*.csv` (100 Hz: pose, reference, commands, wheel torques or motor voltages, RESO estimates), `reso_case*.csv` and `pid_case*.csv` (dynamic control), `original.csv` and `trajectory.csv` (the plan).",
        &sections,
        &figures,
    );
    write_file(out, "report.md", |w| w.write_all(md.as_bytes()))?;
    progress.finish_and_clear();
    let summary = json!({
        "engine": {"J": info.objective, "sqp_iterations": info.iterations, "qp_iterations": info.qp_iterations, "sqp_solve_us": sqp_us, "rti_tick_us": rti_us, "rti_J": rinfo.objective},
        "planning": {"status": planned.status.as_str(), "original_length_m": planned.original_length_m, "smoothed_length_m": planned.smoothed_length_m,
                     "planning_time_ms": planned.planning_time_ms, "smoothing_time_ms": planned.smoothing_time_ms, "max_deviation_m": planned.max_deviation_m,
                     "min_clearance_m": planned.min_clearance_m, "duration_s": planned.trajectory.duration()},
        "table_i": table,
        "dynamics": cases,
    });
    // The summary last: when it is there, everything else is.
    let text = super::output::json_text(&summary)?;
    write_file(out, "summary.json", |w| w.write_all(text.as_bytes()))?;
    say!(
        "\nWrote {}/report.md, summary.json, {} figures (SVG and PNG) and the CSV logs in {:.1} s",
        out.display(),
        figures.len(),
        t_all.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// The engine's check on the anchors' problem: the NMPC by SQP to convergence and one warm
/// RTI tick, each the mean of 200 solves, printed.
struct EngineCheck {
    info: agv_runtime::solver::SolveInfo,
    rinfo: agv_runtime::solver::SolveInfo,
    sqp_us: f64,
    rti_us: f64,
}

fn engine_check() -> Result<EngineCheck, CliError> {
    let (z0, refs, u_ref, dt) = anchor_problem();
    let w = UnicycleDual20::default_weights();
    let mk =
        || UnicycleDual20::new(w, &paper_input_set(20), realtime_dual_settings()).map_err(internal);
    let mut sqp = Nmpc::new(
        mk()?,
        NmpcSettings {
            step_tol: 1e-7,
            ..NmpcSettings::default()
        },
    )
    .map_err(internal)?;
    let mut rti = Nmpc::new(
        mk()?,
        NmpcSettings {
            mode: NmpcMode::RealTimeIteration,
            ..NmpcSettings::default()
        },
    )
    .map_err(internal)?;
    let reps = 200;
    let t0 = Instant::now();
    let mut info = sqp.solve(&z0, &refs, &u_ref, &dt, None, WarmStart::Cold);
    for _ in 1..reps {
        info = sqp.solve(&z0, &refs, &u_ref, &dt, None, WarmStart::Cold);
    }
    let sqp_us = t0.elapsed().as_secs_f64() * 1e6 / reps as f64;
    let t0 = Instant::now();
    let mut rinfo = rti.solve(&z0, &refs, &u_ref, &dt, None, WarmStart::Cold);
    for _ in 1..reps {
        rinfo = rti.solve(&z0, &refs, &u_ref, &dt, None, WarmStart::Previous);
    }
    let rti_us = t0.elapsed().as_secs_f64() * 1e6 / reps as f64;
    say!("Engine (tracking NMPC, H = 20, anchors' problem; IPOPT: J* = 0.0384907398 in 7.1 ms)")?;
    say!("  SQP to convergence : J = {:.10}  {} SQP / {} QP iterations  {:.1} us/solve (mean of {reps})", info.objective, info.iterations, info.qp_iterations, sqp_us)?;
    say!(
        "  one RTI tick, warm : J = {:.10}  {:.1} us/tick\n",
        rinfo.objective,
        rti_us
    )?;

    Ok(EngineCheck {
        info,
        rinfo,
        sqp_us,
        rti_us,
    })
}

/// RESO against PID, cases 1 and 2 (`Fig_sim_ADRC_0`, `Fig_sim_ADRC_3`): printed, their
/// traces written to `out`.
struct Dynamics {
    /// summary.json's `dynamics`.
    cases: Vec<serde_json::Value>,
    /// The report's table.
    rows: Vec<Vec<String>>,
    /// Per case, the RESO's and the PID's traces (Figs. 8-9).
    traces: Vec<(u32, Vec<TraceRow>, Vec<TraceRow>)>,
}

fn dynamics(out: &Path, progress: &indicatif::ProgressBar) -> Result<Dynamics, CliError> {
    progress.set_message("RESO vs PID");
    let settings = ExperimentSettings::default();
    let profile = CommandProfile::mpc_like();
    let mut cases = Vec::new();
    let mut dyn_rows = Vec::new();
    let mut traces = Vec::new();
    say!("Dynamic control (RMSE of v in m/s, of omega in rad/s)")?;
    say!(
        "  {:<44} {:>10} {:>10} {:>10} {:>10}",
        "case",
        "RESO v",
        "RESO w",
        "PID v",
        "PID w"
    )?;
    for (n, case) in [(1u32, Case::One), (2, Case::Two)] {
        let (r, tr, tp) = run_case_traced(case, &settings, &profile).map_err(internal)?;
        let name = if n == 1 {
            "1: no payload, no disturbance"
        } else {
            "2: payload 3 M0, f_e = 0.2 M, tau_e = 0.2 I"
        };
        say!(
            "  {:<44} {:>10.5} {:>10.5} {:>10.5} {:>10.5}",
            name,
            r.reso.v.rmse,
            r.reso.omega.rmse,
            r.pid.v.rmse,
            r.pid.omega.rmse
        )?;
        dyn_rows.push(vec![
            name.to_string(),
            format!("{:.5}", r.reso.v.rmse),
            format!("{:.5}", r.reso.omega.rmse),
            format!("{:.5}", r.pid.v.rmse),
            format!("{:.5}", r.pid.omega.rmse),
        ]);
        cases.push(json!({"case": n, "reso": {"v_rmse": r.reso.v.rmse, "omega_rmse": r.reso.omega.rmse, "v_max": r.reso.v.max, "omega_max": r.reso.omega.max},
                          "pid": {"v_rmse": r.pid.v.rmse, "omega_rmse": r.pid.omega.rmse, "v_max": r.pid.v.max, "omega_max": r.pid.omega.max}}));
        write_file(out, &format!("reso_case{n}.csv"), |w| {
            write_trace_csv(&tr, w)
        })?;
        write_file(out, &format!("pid_case{n}.csv"), |w| {
            write_trace_csv(&tp, w)
        })?;
        traces.push((n, tr, tp));
        progress.inc(1);
    }
    Ok(Dynamics {
        cases,
        rows: dyn_rows,
        traces,
    })
}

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
//! Writes `out/summary.json`, `out/original.csv` and `out/trajectory.csv`.

use super::plan::plan_poses;
use super::CliError;
use agv_controllers::dynamics::{run_case, Case, CommandProfile, ExperimentSettings};
use agv_controllers::hierarchy::{run_hierarchy, Load};
use agv_controllers::scenario::{plan_paper, run_scheme, ScenarioSettings, Scheme};
use agv_controllers::solvers::{
    paper_input_set, realtime_fista_settings, TrackingFixture, UnicycleFista20,
};
use agv_controllers::warehouse;
use agv_runtime::nmpc::{Nmpc, NmpcMode, NmpcSettings, NmpcStart};
use serde_json::json;
use std::path::Path;
use std::time::Instant;

fn internal(e: impl std::fmt::Display) -> CliError {
    CliError::Internal(e.to_string())
}

/// Runs the default scenario, writing into `out`.
///
/// # Errors
/// [`CliError::Internal`] when a stage fails or `out` cannot be written.
pub fn run(out: &Path) -> Result<(), CliError> {
    let t_all = Instant::now();
    println!("agv: hierarchical MPC + RESO controller (Li, Ran, Xie), embedded default scenario\n");

    // 1. Engine.
    let fx = TrackingFixture::new(20, 0);
    let w = UnicycleFista20::default_weights();
    let mk = || {
        UnicycleFista20::new(w, &paper_input_set(20), realtime_fista_settings()).map_err(internal)
    };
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
    let (refs, u_ref, dt) = (fx.refs(0), fx.u_ref(), vec![fx.dt; 20]);
    let reps = 200;
    let t0 = Instant::now();
    let mut info = sqp.solve(&fx.z0, &refs, &u_ref, &dt, None, NmpcStart::Reference);
    for _ in 1..reps {
        info = sqp.solve(&fx.z0, &refs, &u_ref, &dt, None, NmpcStart::Reference);
    }
    let sqp_us = t0.elapsed().as_secs_f64() * 1e6 / reps as f64;
    let t0 = Instant::now();
    let mut rinfo = rti.solve(&fx.z0, &refs, &u_ref, &dt, None, NmpcStart::Reference);
    for _ in 1..reps {
        rinfo = rti.solve(&fx.z0, &refs, &u_ref, &dt, None, NmpcStart::Previous);
    }
    let rti_us = t0.elapsed().as_secs_f64() * 1e6 / reps as f64;
    println!(
        "Engine (tracking NMPC, H = 20, anchors' problem; IPOPT: J* = 0.0384907398 in 7.1 ms)"
    );
    println!("  SQP to convergence : J = {:.10}  {} SQP / {} QP iterations  {:.1} us/solve (mean of {reps})", info.objective, info.sqp_iterations, info.qp_iterations, sqp_us);
    println!(
        "  one RTI tick, warm : J = {:.10}  {:.1} us/tick\n",
        rinfo.objective, rti_us
    );

    // 2. The paper's task on the built-in map.
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .map_err(internal)?;
    let poses = warehouse::paper_poses();
    let planned = plan_poses(&grid, &poses.as_array(), 0.4)?;
    println!("Planning (built-in warehouse map, A -> B -> C)");
    println!(
        "  A* length {:.2} m in {:.1} ms; smoothed {:.2} m in {:.1} ms ({})",
        planned.original_length_m,
        planned.planning_time_ms,
        planned.smoothed_length_m,
        planned.smoothing_time_ms,
        planned.status.as_str()
    );
    println!(
        "  largest deviation from A* {:.3} m, smallest clearance {:.3} m, duration {:.1} s\n",
        planned.max_deviation_m,
        planned.min_clearance_m,
        planned.trajectory.duration()
    );

    // 3. Table I on the kinematic model (commands held at 20 Hz, first-order velocity response,
    //    acceleration limits, localisation noise; errors on the true pose).
    let plain = ScenarioSettings::plain();
    let lag = plain.lag_aware();
    let scen = plan_paper(&lag).map_err(internal)?;
    let mut table = Vec::new();
    println!(
        "Table I (kinematic model, seed {}; position error against the time-indexed reference, m)",
        lag.sim.seed
    );
    println!(
        "  {:<44} {:>8} {:>8} {:>8}   paper (MPC+MPC 0.028 / 0.008 / 0.011)",
        "scheme", "e_max", "e_mean", "e_rmse"
    );
    for (label, st) in [("", &lag), (" (paper's controller as written)", &plain)] {
        for scheme in Scheme::ALL {
            let run = run_scheme(&scen, scheme, st).map_err(internal)?;
            let e = run.report.position;
            println!(
                "  {:<44} {:>8.4} {:>8.4} {:>8.4}",
                format!("{}{label}", scheme.as_str()),
                e.max,
                e.mean,
                e.rmse
            );
            table.push(json!({"scheme": scheme.as_str(), "controller": if label.is_empty() { "lag_aware" } else { "plain" },
                              "e_max": e.max, "e_mean": e.mean, "e_rmse": e.rmse, "goals_reached": run.report.goals_reached(),
                              "collision_free": run.report.collision_free}));
        }
    }
    println!("  full hierarchy (MPC 20 Hz + RESO 100 Hz + eq1 plant 1 kHz; paper's experiment 0 kg 0.071 / 0.019, 60 kg 0.105 / 0.029)");
    for load in [
        Load::Payload { mass_kg: 0.0 },
        Load::Payload { mass_kg: 60.0 },
        Load::Case2,
    ] {
        let r = run_hierarchy(&scen, load, lag.sim.seed).map_err(internal)?;
        let e = r.position;
        println!(
            "  {:<44} {:>8.4} {:>8.4} {:>8.4}",
            format!("hierarchy, {}", load.name()),
            e.max,
            e.mean,
            e.rmse
        );
        table.push(json!({"scheme": "hierarchy", "load": load.name(), "e_max": e.max, "e_mean": e.mean, "e_rmse": e.rmse,
                          "goals_reached": r.goals.iter().all(|g| g.reached), "collision_free": r.collision_free}));
    }
    println!();

    // 4. Dynamics.
    let settings = ExperimentSettings::default();
    let profile = CommandProfile::mpc_like();
    let mut cases = Vec::new();
    println!("Dynamic control (RMSE of v in m/s, of omega in rad/s)");
    println!(
        "  {:<44} {:>10} {:>10} {:>10} {:>10}",
        "case", "RESO v", "RESO w", "PID v", "PID w"
    );
    for (n, case) in [(1, Case::One), (2, Case::Two)] {
        let r = run_case(case, &settings, &profile).map_err(internal)?;
        let name = if n == 1 {
            "1: no payload, no disturbance"
        } else {
            "2: payload 3 M0, f_e = 0.2 M, tau_e = 0.2 I"
        };
        println!(
            "  {:<44} {:>10.5} {:>10.5} {:>10.5} {:>10.5}",
            name, r.reso.v.rmse, r.reso.omega.rmse, r.pid.v.rmse, r.pid.omega.rmse
        );
        cases.push(json!({"case": n, "reso": {"v_rmse": r.reso.v.rmse, "omega_rmse": r.reso.omega.rmse, "v_max": r.reso.v.max, "omega_max": r.reso.omega.max},
                          "pid": {"v_rmse": r.pid.v.rmse, "omega_rmse": r.pid.omega.rmse, "v_max": r.pid.v.max, "omega_max": r.pid.omega.max}}));
    }

    std::fs::create_dir_all(out)
        .map_err(|e| CliError::Internal(format!("{}: {e}", out.display())))?;
    let mut orig = String::from("x,y\n");
    for q in &planned.original {
        orig.push_str(&format!("{},{}\n", q[0], q[1]));
    }
    std::fs::write(out.join("original.csv"), orig).map_err(internal)?;
    let f = std::fs::File::create(out.join("trajectory.csv")).map_err(internal)?;
    planned
        .trajectory
        .write_csv(std::io::BufWriter::new(f))
        .map_err(internal)?;
    let summary = json!({
        "engine": {"J": info.objective, "sqp_iterations": info.sqp_iterations, "qp_iterations": info.qp_iterations, "sqp_solve_us": sqp_us, "rti_tick_us": rti_us, "rti_J": rinfo.objective},
        "planning": {"status": planned.status.as_str(), "original_length_m": planned.original_length_m, "smoothed_length_m": planned.smoothed_length_m,
                     "planning_time_ms": planned.planning_time_ms, "smoothing_time_ms": planned.smoothing_time_ms, "max_deviation_m": planned.max_deviation_m,
                     "min_clearance_m": planned.min_clearance_m, "duration_s": planned.trajectory.duration()},
        "table_i": table,
        "dynamics": cases,
    });
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary).map_err(internal)?,
    )
    .map_err(internal)?;
    println!(
        "\nWrote {}/summary.json, original.csv, trajectory.csv in {:.1} s",
        out.display(),
        t_all.elapsed().as_secs_f64()
    );
    Ok(())
}

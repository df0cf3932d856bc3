//! `agv simulate`: Table I (`tab:tracking_error`) on the kinematic simulator.
//!
//! `agv simulate [--scenario paper|FILE.toml] [--seed N] [--timing uniform|waypoints] --out DIR`
//! plans the paper's scenario (A to B, back to C, on the built-in warehouse map) or that of a
//! scenario file ([`agv_experiments::scenario_file`]: a built-in or ROS map, waypoints, vehicle,
//! limits, load, noise, seed; `--seed` overrides the file's), runs the three schemes
//! (MPC + PID, A* + MPC, MPC + MPC) on the same kinematic simulator (20 Hz held commands,
//! first-order velocity lag 0.1 s, rate limits 0.5 m/s^2 and 1 rad/s^2, seeded localisation
//! noise 1 cm / 0.5 degrees), writes `DIR/<scheme>.csv` logs and `DIR/<scheme>_reference.csv`
//! (the trajectory tracked), and prints JSON. `schemes` holds the runs with the lag-aware
//! trackers (lead of one time constant, pose filter; the same for all three) and the tuned
//! baselines (the scenario's `[baselines]`: the PID tracker's gains, scheme b's reference
//! timing; [`ScenarioSettings::tuned`]), `plain` the paper's controllers as they are (logs
//! `DIR/plain_<scheme>.csv`):
//!
//! ```text
//! {"scenario": "paper", "seed": N, "planning": {...},
//!  "schemes": {"mpc_pid": {"e_max", "e_mean", "e_rmse",            (m, position error)
//!                          "cross_track": {"e_max", "e_mean", "e_rmse"},
//!                          "goals": [...], "goals_reached", "limit_violations",
//!                          "fallbacks", "ticks", "collision_free", "min_clearance_m",
//!                          "tick_time_us": {"mean", "max"}}, "astar_mpc": ..., "mpc_mpc": ...},
//!  "plain": {"mpc_pid": ..., "astar_mpc": ..., "mpc_mpc": ...}}
//! ```
//!
//! `schemes` also holds the hierarchy runs (MPC, RESO, the `eq1` plant), keyed by
//! [`Load::scheme_key`]: `hierarchy_0kg`, `hierarchy_60kg` and `hierarchy_case2` for `paper`,
//! the file's load for a scenario file. A start or goal outside the map, in an obstacle or
//! unreachable is bad input (exit code 2).

use super::output::say;
use super::CliError;
use crate::record::{self, McapSwitch, RunInfo};
use crate::report::figures::{self, FigureData, HierarchyRun};
use agv_controllers::control::tracking::{StepTiming, TrackingSettings};
use agv_controllers::planning::route::{plan_route, PlannedRoute, RouteError};
use agv_experiments::scenario_file::{MapSource, Scenario};
use agv_experiments::table1::{run_scheme, ScenarioSettings, Scheme};
use agv_runtime::vehicle::Actuation;
use agv_sim::faults::{run_with_faults_observed, Fault};
use agv_sim::hierarchy::{run_hierarchy_observed, HierarchySettings};
use agv_sim::load::Load;
use agv_sim::metrics::ErrorStats;
use serde_json::{json, Value};
use std::io::Write as _;
use std::path::PathBuf;

/// Prediction step timing of the tracking MPC.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum TimingArg {
    /// Uniform steps of one tick (default).
    Uniform,
    /// The trajectory's own samples, first step T*_{k+1} - t.
    Waypoints,
}

/// Run the paper's Table I comparison on the kinematic simulator.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  agv simulate --scenario paper --seed 1 --out out/sim\n  agv simulate --scenario scenarios/tour.toml --out out/tour\n  agv simulate --fault dropout@10,for=2 --fault payload_step@30,kg=90 --out out/faulted"
)]
pub struct Args {
    /// Scenario: `paper` (Fig. 3 on the built-in warehouse map), `tuning` (the baselines'
    /// tuning task) or a TOML scenario file
    /// (see scenarios/default.toml).
    #[arg(long, default_value = "paper", value_parser = super::ScenarioArg::value_parser())]
    pub scenario: super::ScenarioArg,
    /// Seed of the noise; overrides a scenario file's `seed` (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Prediction step timing of the tracking MPC.
    #[arg(long, value_enum, default_value_t = TimingArg::Uniform)]
    pub timing: TimingArg,
    /// Faults `KIND@T[,KEY=VALUE...]` for an extra hierarchy run per load with all of them,
    /// supervised (repeatable; `agv faults --help` lists the kinds): adds `faults` to the JSON
    /// and writes `events.csv`.
    #[arg(long = "fault")]
    pub faults: Vec<String>,
    /// Output directory for the CSV logs.
    #[arg(long)]
    pub out: PathBuf,
    /// MCAP recordings (Foxglove) of the hierarchy runs in `OUT/mcap/`: `on` or `off`.
    #[arg(long, value_enum, default_value_t = McapSwitch::On)]
    pub mcap: McapSwitch,
}

fn stats(s: &ErrorStats) -> Value {
    json!({ "e_max": s.max, "e_mean": s.mean, "e_rmse": s.rmse })
}

/// A planning failure: bad input when a pose is outside the map, in an obstacle or unreachable
/// (or there are too few, or the map cannot be inflated), internal otherwise.
fn planning_error(e: RouteError) -> CliError {
    match e {
        RouteError::Plan { .. }
        | RouteError::TooFewPoses { .. }
        | RouteError::TooLong { .. }
        | RouteError::Map(_)
        | RouteError::Setting(_) => CliError::Input(format!("planning: {e}")),
        _ => CliError::Internal(e.to_string()),
    }
}

/// The scenario named by `--scenario` and the loads of its hierarchy runs.
fn scenario_of(name: &super::ScenarioArg) -> Result<(Scenario, Vec<Load>), CliError> {
    if *name == super::ScenarioArg::Paper {
        // The paper's scenario: the hierarchy with no payload, 60 kg, and case 2.
        let loads = vec![
            Load::Payload { mass_kg: 0.0 },
            Load::Payload { mass_kg: 60.0 },
            Load::Case2,
        ];
        return Ok((Scenario::paper(), loads));
    }
    let s = super::scenario_arg(name)?;
    let loads = vec![s.hierarchy.load];
    Ok((s, loads))
}

/// Runs `agv simulate`.
///
/// # Errors
/// [`CliError::Input`] for an unknown scenario, a bad scenario file, a start or goal outside
/// the map, in an obstacle or unreachable, or an unwritable output directory;
/// [`CliError::Internal`] when planning or simulation fails otherwise.
pub fn run(a: Args) -> Result<(), CliError> {
    if a.faults.len() > 100 {
        return Err(CliError::Input(format!(
            "--fault given {} times: allowed at most 100",
            a.faults.len()
        )));
    }
    let faults = a
        .faults
        .iter()
        .map(|t| Fault::parse(t).map_err(|e| CliError::Input(format!("--fault {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let (scenario, loads) = scenario_of(&a.scenario)?;
    // Within what the scenario's vehicle is specified for (its own faults are checked when
    // it is read).
    for f in &faults {
        f.for_vehicle(&scenario.hierarchy.controller)
            .map_err(|e| CliError::Input(format!("--fault {e}")))?;
    }
    // The scenario file's `[[faults]]`, then the command line's.
    let faults = [scenario.faults.clone(), faults].concat();
    let boxes = faults
        .iter()
        .filter(|f| f.kind() == agv_sim::faults::FaultKind::Obstacle)
        .count();
    let most = agv_controllers::control::obstacles::MAX_OBSTACLES;
    if boxes > most {
        return Err(CliError::Input(format!(
            "{boxes} obstacle faults (the scenario's and --fault): allowed at most {most}"
        )));
    }
    let scenario = match a.seed {
        Some(seed) => scenario.with_seed(seed),
        None => scenario,
    };
    let seed = scenario.seed();
    let timing = match a.timing {
        TimingArg::Uniform => StepTiming::Uniform,
        TimingArg::Waypoints => StepTiming::Waypoints,
    };
    let plain = ScenarioSettings {
        tracking: TrackingSettings {
            timing,
            ..scenario.kinematic.tracking
        },
        ..scenario.kinematic
    };
    let settings = plain.tuned();
    super::output::prepare_dir(&a.out, "--out")?;
    let plan =
        plan_route(&scenario.map, &scenario.poses, &settings.route).map_err(planning_error)?;
    // Table I's six kinematic runs, a hierarchy run per load, and one more per load with
    // the faults when there are any.
    let per_load = if faults.is_empty() { 1 } else { 2 };
    super::budget::check_runs(
        &format!("--scenario {}", a.scenario),
        6 + per_load * loads.len(),
        plan.mpc_reference.duration(),
    )?;
    // Steps: the six runs, each hierarchy run, the figures.
    let progress = super::progress_bar(7 + loads.len() as u64, "kinematic runs");
    let mut kept_runs = Vec::new();
    let mut groups = Vec::new();
    for (prefix, settings) in [("", &settings), ("plain_", &plain)] {
        let mut schemes = serde_json::Map::new();
        for scheme in Scheme::ALL {
            let run = run_scheme(&plan, scheme, settings)
                .map_err(|e| CliError::Internal(e.to_string()))?;
            let r = &run.report;
            super::write_file(&a.out, &format!("{prefix}{}.csv", scheme.as_str()), |w| {
                r.write_csv(w)
            })?;
            if prefix.is_empty() {
                super::write_file(&a.out, &format!("{}_reference.csv", scheme.as_str()), |w| {
                    run.reference.write_csv(w)
                })?;
            }
            let goals: Vec<Value> = r
                .goals
                .iter()
                .map(|g| {
                    json!({ "x": g.goal.x, "y": g.goal.y, "theta": g.goal.theta, "position_error_m": g.position_error_m,
                            "heading_error_rad": g.heading_error_rad, "reached": g.reached })
                })
                .collect();
            let mut entry = stats(&r.position);
            let o = entry.as_object_mut().expect("object");
            o.insert("cross_track".into(), stats(&r.cross_track));
            o.insert("goals".into(), Value::Array(goals));
            o.insert("goals_reached".into(), json!(r.goals_reached()));
            o.insert(
                "limit_violations".into(),
                json!(r.limit_violations + r.non_finite_commands),
            );
            o.insert("fallbacks".into(), json!(r.fallbacks));
            o.insert("ticks".into(), json!(r.ticks));
            o.insert("collision_free".into(), json!(r.collision_free));
            o.insert("min_clearance_m".into(), json!(r.min_clearance_m));
            o.insert(
                "tick_time_us".into(),
                json!({ "mean": run.tick_time_us.0, "max": run.tick_time_us.1 }),
            );
            schemes.insert(scheme.as_str().into(), entry);
            tracing::info!(
                scheme = scheme.as_str(),
                prefix,
                e_max = r.position.max,
                "kinematic run"
            );
            if prefix.is_empty() {
                kept_runs.push(run);
            }
            progress.inc(1);
        }
        groups.push(Value::Object(schemes));
    }
    let plain_schemes = groups.pop().expect("two groups");
    let mut schemes = groups.pop().expect("two groups");
    // The full hierarchy (tracking MPC at 20 Hz, RESO at 100 Hz, the eq1 plant at 1 kHz), named
    // by load: for `paper` hierarchy_0kg, hierarchy_60kg, and hierarchy_case2 (3 M0 payload,
    // f_e, tau_e); for a file its load's key.
    progress.set_message("hierarchy runs");
    let mut hier_runs = Vec::new();
    for &load in &loads {
        let hs = HierarchySettings {
            load,
            ..scenario.hierarchy
        };
        let name = load.scheme_key();
        let dest = recording(&a.out, a.mcap, &name)?;
        let info = RunInfo {
            name: &name,
            scenario: &scenario.name,
            settings: &hs,
            faults: &[],
        };
        let r = record::observed(
            dest.as_deref().map(|d| (d, &info, &plan)),
            |obs| run_hierarchy_observed(&plan, &hs, obs),
            |_| true,
        )?;
        super::write_file(&a.out, &format!("{name}.csv"), |w| r.write_csv(w))?;
        tracing::info!(run = name.as_str(), e_max = r.position.max, "hierarchy run");
        let mut entry = stats(&r.position);
        if let Value::Object(o) = &mut entry {
            o.insert("cross_track".into(), stats(&r.cross_track));
            o.insert(
                "goals_reached".into(),
                json!(r.goals.iter().all(|g| g.reached)),
            );
            o.insert("fallbacks".into(), json!(r.fallbacks));
            o.insert("max_torque_nm".into(), json!(r.max_torque_nm));
            o.insert("collision_free".into(), json!(r.collision_free));
            o.insert("min_clearance_m".into(), json!(r.min_clearance_m));
        }
        if let Value::Object(m) = &mut schemes {
            m.insert(name, entry);
        }
        let label = load.label();
        hier_runs.push(HierarchyRun {
            label,
            report: r,
            voltage: hs.controller.actuation == Actuation::DcMotor,
        });
        progress.inc(1);
    }
    // The same loads with the faults, supervised: their rows and every transition.
    let fault_rows = if faults.is_empty() {
        Vec::new()
    } else {
        progress.set_message("fault runs");
        fault_runs(
            &a,
            &scenario.name,
            &plan,
            &scenario.hierarchy,
            &loads,
            &faults,
        )?
    };
    progress.set_message("figures");
    let map_name = match &scenario.map_source {
        MapSource::Builtin(_) => "built-in warehouse map".to_string(),
        MapSource::File(p) => format!(
            "map {}",
            p.file_name()
                .map_or(String::new(), |f| f.to_string_lossy().into_owned())
        ),
    };
    let data = FigureData {
        plan: &plan,
        map_name: &map_name,
        schemes: &kept_runs,
        hierarchy: &hier_runs,
        dynamics: &[],
    };
    let figs = figures::write_all(&a.out, &data).map_err(|e| {
        CliError::Input(format!("writing the figures into {}: {e}", a.out.display()))
    })?;
    progress.finish_and_clear();
    let mut out = json!({
        "scenario": scenario.name,
        "map": match &scenario.map_source {
            MapSource::Builtin(_) => "builtin:paper".to_string(),
            MapSource::File(p) => p.display().to_string(),
        },
        "seed": seed,
        "timing": format!("{timing:?}").to_lowercase(),
        "planning": {
            "smoothing_status": plan.smoothing_status.as_str(),
            "leg_smoothing": plan.smoothing.iter().map(|l| l.as_str()).collect::<Vec<_>>(),
            "footprint_radius_m": plan.footprint.radius_m(),
            "planning_time_ms": plan.planning_time_ms,
            "mpc_reference_duration_s": plan.mpc_reference.duration(),
            "astar_reference_duration_s": kept_runs.iter().find(|r| r.scheme == Scheme::AstarMpc).map(|r| r.reference.duration()),
            "length_m": plan.mpc_reference.length_m(),
        },
        "schemes": schemes,
        "plain": plain_schemes,
        "figures": figs.iter().map(|f| format!("{}.png", f.stem)).collect::<Vec<_>>(),
    });
    if !fault_rows.is_empty() {
        out["faults"] = json!(fault_rows);
    }
    say!("{}", super::output::json_text(&out)?)?;
    Ok(())
}

/// The hierarchy for each of `loads` with `faults`, supervised: summary.json's rows, and
/// every supervisor transition into `events.csv` in `out`.
fn fault_runs(
    a: &Args,
    scenario: &str,
    plan: &PlannedRoute,
    hierarchy: &HierarchySettings,
    loads: &[Load],
    faults: &[agv_sim::faults::Fault],
) -> Result<Vec<Value>, CliError> {
    let mut rows = Vec::new();
    let mut events = Vec::new();
    for &load in loads {
        let hs = HierarchySettings { load, ..*hierarchy };
        let name = load.scheme_key();
        let file = format!("{name}_faults");
        let dest = recording(&a.out, a.mcap, &file)?;
        let info = RunInfo {
            name: &file,
            scenario,
            settings: &hs,
            faults,
        };
        let r = record::observed(
            dest.as_deref().map(|d| (d, &info, plan)),
            |obs| run_with_faults_observed(plan, &hs, faults, obs),
            |_| true,
        )?;
        for e in &r.events {
            events.push((name.clone(), *e));
        }
        let mut row = super::faults::report_json(&r);
        row["load"] = json!(name);
        rows.push(row);
    }
    super::write_file(&a.out, "events.csv", |w| {
        writeln!(w, "load,t,from,to,reason")?;
        for (load, e) in &events {
            writeln!(w, "{load},{e}")?;
        }
        Ok(())
    })?;
    Ok(rows)
}

/// Where the run `name` is recorded: `OUT/mcap/NAME.mcap` with `--mcap on`.
fn recording(
    out: &std::path::Path,
    mcap: McapSwitch,
    name: &str,
) -> Result<Option<PathBuf>, CliError> {
    match mcap {
        McapSwitch::On => record::path_in(out, name).map(Some),
        McapSwitch::Off => Ok(None),
    }
}

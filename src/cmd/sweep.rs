//! `agv sweep`: Monte-Carlo runs of the full hierarchy over payload, disturbance and noise
//! seeds, spread over the cores.
//!
//! `agv sweep [--payloads 0,30,60,90] [--disturbances 0,0.2] [--seeds 4] [--drive torque|voltage]
//! [--jobs N] --out DIR` plans the paper's task once, then runs the hierarchy (tracking MPC
//! 20 Hz, RESO 100 Hz, eq1 plant 1 kHz) for every payload `m`, disturbance fraction `f`
//! (constant `f_e = f M`, `tau_e = f I` with the loaded `M`, `I`, as the paper's case 2 with
//! `f = 0.2`) and seed `1..=seeds` (localisation and encoder noise). Runs are independent and
//! seeded, so the results do not depend on `--jobs` or on the order rayon runs them in.
//!
//! Writes `DIR/sweep.csv` (one row per run:
//! `payload_kg,disturbance,seed,e_max,e_mean,e_rmse,cross_track_max,goals_reached,collision_free,max_wheel_input,fallbacks,max_v,max_omega,max_diamond`, the last three the true
//! vehicle's peaks at 1 kHz: m/s, rad/s, and `|v| + k_vw |omega|` in m/s),
//! `DIR/summary.json` (per payload and disturbance over the seeds: `e_max` and `e_mean` as
//! `{"mean", "max"}`, `goals_reached` as a count) and `DIR/sweep_error_vs_payload.{svg,png}`,
//! and prints the summary table.

use super::output::say;
use super::CliError;
use crate::report::plot::{self, chart, headroom, legend, line, range_of, render, PALETTE};
use agv_runtime::vehicle::{Actuation, Payload, VehicleParams};
use agv_sim::hierarchy::{run_hierarchy_with, HierarchyReport, HierarchySettings};
use agv_sim::load::Load;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::json;
use std::io::Write as _;
use std::path::PathBuf;

/// What the RESO drives.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum DriveArg {
    /// Wheel torques (eq1 as written).
    Torque,
    /// Motor voltages through the DC motors, as on the paper's vehicle.
    Voltage,
}

/// Monte-Carlo runs of the hierarchy over payload, disturbance and seeds.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  agv sweep --out out/sweep\n  agv sweep --payloads 0,45,90 --disturbances 0,0.1,0.2 --seeds 8 --drive voltage --out out/sweep"
)]
pub struct Args {
    /// Scenario: `paper` (the task A -> B -> C on the built-in map), `tuning` or a TOML
    /// scenario file
    /// (its map, waypoints, vehicle, controller and noise; its load is replaced by the sweep's).
    #[arg(long, default_value = "paper", value_parser = super::ScenarioArg::value_parser())]
    pub scenario: super::ScenarioArg,
    /// Payload masses (kg), comma-separated, each within 0 ..= 3 times the vehicle's mass.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,30,60,90",
        allow_hyphen_values = true
    )]
    pub payloads: Vec<f64>,
    /// Disturbance fractions f (f_e = f M, tau_e = f I), comma-separated, each in 0 ..= 0.5.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,0.2",
        allow_hyphen_values = true
    )]
    pub disturbances: Vec<f64>,
    /// Noise seeds per combination (seeds 1..=N), 1 ..= 1000.
    #[arg(long, default_value_t = 4)]
    pub seeds: u64,
    /// What the RESO drives (default: the scenario's, wheel torques for `paper`).
    #[arg(long, value_enum)]
    pub drive: Option<DriveArg>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// One run of the sweep.
#[derive(Clone, Debug)]
struct Run {
    payload_kg: f64,
    disturbance: f64,
    seed: u64,
    report: HierarchyReport,
}

/// Checks the arguments against the vehicle.
fn validate(a: &Args, params: &VehicleParams) -> Result<(), CliError> {
    let m_max = 3.0 * params.mass_kg;
    if a.payloads.is_empty() || a.disturbances.is_empty() {
        return Err(CliError::Input(
            "--payloads and --disturbances need at least one value each".into(),
        ));
    }
    for &m in &a.payloads {
        if !(m.is_finite() && (0.0..=m_max).contains(&m)) {
            return Err(CliError::Input(format!(
                "--payloads {m}: out of range, allowed 0 <= payload <= {m_max} kg (three times the vehicle's mass)"
            )));
        }
    }
    for &f in &a.disturbances {
        if !(f.is_finite() && (0.0..=0.5).contains(&f)) {
            return Err(CliError::Input(format!(
                "--disturbances {f}: out of range, allowed 0 <= f <= 0.5 (f_e = f M, tau_e = f I)"
            )));
        }
    }
    if !(1..=1000).contains(&a.seeds) {
        return Err(CliError::Input(format!(
            "--seeds {}: out of range, allowed 1 <= seeds <= 1000",
            a.seeds
        )));
    }
    if let Some(j) = a.jobs {
        if !(1..=MAX_JOBS).contains(&j) {
            return Err(CliError::Input(format!(
                "--jobs {j}: out of range, allowed 1 <= jobs <= {MAX_JOBS}"
            )));
        }
    }
    let runs = a.payloads.len() as u64 * a.disturbances.len() as u64 * a.seeds;
    if runs > MAX_RUNS {
        return Err(CliError::Input(format!(
            "--payloads x --disturbances x --seeds = {} x {} x {} = {runs} runs: allowed at most {MAX_RUNS}",
            a.payloads.len(),
            a.disturbances.len(),
            a.seeds
        )));
    }
    Ok(())
}

/// Most threads `--jobs` may ask for (a thread per run is already more than any machine has
/// cores for).
const MAX_JOBS: usize = 256;

/// Most runs of one sweep: a run of the paper's task takes about 70 ms of one core (32 runs
/// in 1.1 s on two), so this bounds a sweep of it to about 35 s on two cores.
const MAX_RUNS: u64 = 1000;

/// The load of payload `m` with disturbance fraction `f`.
fn load_of(params: &VehicleParams, m: f64, f: f64) -> Load {
    let payload = Payload {
        mass_kg: m,
        offset_m: [0.0, 0.0],
    };
    Load::Custom {
        mass_kg: m,
        force_n: f * params.loaded_mass_kg(&payload),
        torque_nm: f * params.loaded_inertia_kgm2(&payload),
    }
}

/// Runs `agv sweep`.
///
/// # Errors
/// [`CliError::Input`] for bad arguments or an unwritable `--out`; [`CliError::Internal`] when
/// planning or a run fails.
pub fn run(a: Args) -> Result<(), CliError> {
    let scenario = super::scenario_arg(&a.scenario)?;
    let base = scenario.hierarchy;
    validate(&a, &base.controller.params)?;
    super::output::prepare_dir(&a.out, "--out")?;
    let plan = scenario
        .plan()
        .map_err(|e| CliError::Input(format!("--scenario {}: planning: {e}", a.scenario)))?;
    let mut cases = Vec::new();
    for &m in &a.payloads {
        for &f in &a.disturbances {
            for seed in 1..=a.seeds {
                cases.push((m, f, seed));
            }
        }
    }
    super::budget::check_runs(
        &format!("--scenario {}", a.scenario),
        cases.len(),
        plan.mpc_reference.duration(),
    )?;
    tracing::info!(runs = cases.len(), "sweep planned");
    let bar = super::progress_bar(cases.len() as u64, "hierarchy runs");
    let run_one = |&(m, f, seed): &(f64, f64, u64)| -> Result<Run, CliError> {
        let mut hs = HierarchySettings {
            seed,
            load: load_of(&base.controller.params, m, f),
            ..base
        };
        match a.drive {
            Some(DriveArg::Voltage) => hs = hs.with_motors(),
            Some(DriveArg::Torque) => {
                let d = agv_runtime::observer::ResoSettings::default();
                hs.controller.actuation = Actuation::Torque;
                hs.controller.reso.m_v = d.m_v;
                hs.controller.reso.m_omega = d.m_omega;
            }
            None => {}
        }
        let mut report = run_hierarchy_with(&plan, &hs)
            .map_err(|e| CliError::Internal(format!("payload {m} kg, f {f}, seed {seed}: {e}")))?;
        // Only the report's figures are kept: memory stays flat in the number of runs (the
        // log of one run on a long route is tens of MB).
        report.log = Vec::new();
        tracing::debug!(m, f, seed, e_max = report.position.max, "run done");
        bar.inc(1);
        Ok(Run {
            payload_kg: m,
            disturbance: f,
            seed,
            report,
        })
    };
    let runs = super::parallel(a.jobs, &cases, run_one);
    bar.finish_and_clear();
    let runs = runs?;
    let drive = match a.drive {
        Some(DriveArg::Voltage) => "voltage",
        Some(DriveArg::Torque) => "torque",
        None if base.controller.actuation == Actuation::DcMotor => "voltage",
        None => "torque",
    };
    write_outputs(&a, drive, &runs)
}

/// One (payload, disturbance) combination over its seeds.
struct Group {
    e_max_mean: f64,
    e_max_max: f64,
    e_mean_mean: f64,
    e_mean_max: f64,
    goals_reached: usize,
    runs: usize,
}

/// The runs of payload `m` and disturbance `f` summarised over their seeds.
fn summarise(runs: &[Run], m: f64, f: f64) -> Group {
    let sel: Vec<&Run> = runs
        .iter()
        .filter(|r| r.payload_kg == m && r.disturbance == f)
        .collect();
    let n = sel.len().max(1) as f64;
    let emax: Vec<f64> = sel.iter().map(|r| r.report.position.max).collect();
    let emean: Vec<f64> = sel.iter().map(|r| r.report.position.mean).collect();
    Group {
        e_max_mean: emax.iter().sum::<f64>() / n,
        e_max_max: emax.iter().copied().fold(0.0, f64::max),
        e_mean_mean: emean.iter().sum::<f64>() / n,
        e_mean_max: emean.iter().copied().fold(0.0, f64::max),
        goals_reached: sel.iter().filter(|r| r.report.goals_reached()).count(),
        runs: sel.len(),
    }
}

fn write_outputs(a: &Args, drive: &str, runs: &[Run]) -> Result<(), CliError> {
    super::write_file(&a.out, "sweep.csv", |csv| {
        writeln!(csv, "payload_kg,disturbance,seed,e_max,e_mean,e_rmse,cross_track_max,goals_reached,collision_free,max_wheel_input,fallbacks,max_v,max_omega,max_diamond")?;
        for r in runs {
            let p = &r.report;
            writeln!(
                csv,
                "{},{},{},{:.6},{:.6},{:.6},{:.6},{},{},{:.4},{},{:.6},{:.6},{:.6}",
                r.payload_kg,
                r.disturbance,
                r.seed,
                p.position.max,
                p.position.mean,
                p.position.rmse,
                p.cross_track.max,
                u8::from(p.goals_reached()),
                u8::from(p.collision_free),
                p.max_wheel_input,
                p.fallbacks,
                p.max_velocity[0],
                p.max_velocity[1],
                p.max_diamond
            )?;
        }
        Ok(())
    })?;

    say!(
        "Sweep: {} runs of the hierarchy ({} drive), seeds 1..={}; position error (m) over the seeds",
        runs.len(),
        drive,
        a.seeds
    )?;
    say!(
        "  {:>10} {:>6} {:>12} {:>11} {:>12} {:>11} {:>7}",
        "payload kg",
        "f",
        "e_max mean",
        "e_max max",
        "e_mean mean",
        "e_mean max",
        "goals"
    )?;
    let mut groups = Vec::new();
    for &m in &a.payloads {
        for &f in &a.disturbances {
            let g = summarise(runs, m, f);
            let (mx, mxx, mn, mnx, ok, n) = (
                g.e_max_mean,
                g.e_max_max,
                g.e_mean_mean,
                g.e_mean_max,
                g.goals_reached,
                g.runs,
            );
            say!(
                "  {m:>10.1} {f:>6.2} {mx:>12.4} {mxx:>11.4} {mn:>12.4} {mnx:>11.4} {:>7}",
                format!("{ok}/{n}")
            )?;
            groups.push(json!({"payload_kg": m, "disturbance": f, "runs": n,
                "e_max": {"mean": mx, "max": mxx}, "e_mean": {"mean": mn, "max": mnx}, "goals_reached": ok}));
        }
    }
    let summary = json!({"scenario": a.scenario.to_string(), "drive": drive, "seeds": a.seeds, "groups": groups,
        "all_goals_reached": runs.iter().all(|r| r.report.goals_reached()),
        "all_collision_free": runs.iter().all(|r| r.report.collision_free),
        "max_v": runs.iter().map(|r| r.report.max_velocity[0]).fold(0.0, f64::max),
        "max_omega": runs.iter().map(|r| r.report.max_velocity[1]).fold(0.0, f64::max),
        "max_diamond": runs.iter().map(|r| r.report.max_diamond).fold(0.0, f64::max)});
    let plot = || -> Result<(), Box<dyn std::error::Error>> {
        render!(
            a.out,
            "sweep_error_vs_payload",
            (960, 560),
            draw_sweep,
            a,
            runs
        );
        Ok(())
    };
    plot().map_err(|e| {
        CliError::Input(format!("writing the figure into {}: {e}", a.out.display()))
    })?;
    // The summary last: when it is there, everything else is.
    let text = super::output::json_text(&summary)?;
    super::write_file(&a.out, "summary.json", |w| w.write_all(text.as_bytes()))?;
    say!(
        "Wrote {}/sweep.csv, summary.json, sweep_error_vs_payload.svg and .png",
        a.out.display()
    )?;
    Ok(())
}

fn draw_sweep<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    a: &Args,
    runs: &[Run],
) -> plot::DrawResult
where
    DB::ErrorType: 'static,
{
    let x = range_of(a.payloads.iter().copied(), 0.08);
    let x_span = x.end - x.start;
    let y_max = runs
        .iter()
        .map(|r| r.report.position.max)
        .fold(1e-3, f64::max);
    let mut c = chart(
        root,
        "Tracking error of the hierarchy against payload",
        x,
        headroom(0.0..1.1 * y_max),
        "payload (kg)",
        "position error (m)",
    )?;
    for (k, &f) in a.disturbances.iter().enumerate() {
        let color = PALETTE[(1 + k) % PALETTE.len()];
        let pts = |pick: fn(&Group) -> f64| {
            a.payloads
                .iter()
                .map(|&m| (m, pick(&summarise(runs, m, f))))
                .collect::<Vec<_>>()
        };
        line(
            &mut c,
            pts(|g| g.e_max_mean),
            color,
            2,
            &format!("e_max, mean over seeds, f = {f}"),
        )?;
        plot::dashed(
            &mut c,
            pts(|g| g.e_mean_mean),
            color,
            2,
            &format!("e_mean, mean over seeds, f = {f}"),
        )?;
        // Every run's e_max as a dot, shifted a little per disturbance level so that
        // coinciding levels stay visible.
        let dx = 0.01 * (x_span * k as f64);
        c.draw_series(runs.iter().filter(|r| r.disturbance == f).map(|r| {
            Circle::new(
                (r.payload_kg + dx, r.report.position.max),
                3,
                color.filled(),
            )
        }))?;
    }
    legend(&mut c, SeriesLabelPosition::UpperLeft)
}

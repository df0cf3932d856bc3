//! `agv faults`: the fault campaign. Every fault kind (`agv_sim::faults`) at
//! 0 kg, 60 kg and in case 2 over the seeds, on all cores; each run scored for what the
//! supervisor made of it.
//!
//! Prints JSON `{"faults": [...]}`, one row per run with the keys `kind`, `fault`, `load`,
//! `seed`, `outcome` (`goal_reached`, `protective_stop` or `failed`), `stop_reason`,
//! `collisions`, `nan_count`, `limit_violations`, `e_max`, `min_clearance_m`, `max_v`,
//! `max_decel`; writes `DIR/faults.csv` (the same columns), `DIR/events.csv` (every
//! transition of the supervisor: `kind,load,seed,t,from,to,reason`), `DIR/faults.{svg,png}`
//! (e_max after recovery per fault and load, the outcome by marker) and `DIR/report.md` (the
//! figure and the table).

use super::output::say;
use super::CliError;
use crate::report::plot::{self, legend, render, FONT_FAMILY, PALETTE};
use agv_controllers::control::hierarchy::HIGH_TICK_S;
use agv_sim::faults::{
    run_with_faults_observed, Fault, FaultKind, FaultRunReport, FaultSpec, Outcome,
};
use agv_sim::hierarchy::HierarchySettings;
use agv_sim::load::Load;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::json;
use std::io::Write as _;
use std::path::PathBuf;

/// The fault campaign.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  agv faults --out out/faults\n  agv faults --seeds 4 --jobs 2 --out out/faults\n  agv faults --fault dropout@10,for=2 --fault payload_step@20,kg=90 --out out/two\n\n\
A fault is KIND@T[,KEY=VALUE...] (T: seconds on the reference's clock; `for`: its duration).\n\
Kinds and keys: dropout, nan_pose, stale_pose (for); jump (for, m, rad); noise_burst (for, std);\n\
payload_step (kg, at most 3 times the vehicle's mass: 90); force_step, impulse (for, n, nm);\n\
torque_saturation (for, fraction, at least what brakes the heaviest vehicle at the stop's deceleration: 0.25);\n\
weak_motor, wheel_slip (for, wheel=right|left, fraction); stuck_motor (for, wheel); tick_jitter (for, ms);\n\
mpc_iteration_cap (for, iterations); mpc_failure (ticks); obstacle (m ahead, size, across)."
)]
pub struct Args {
    /// Scenario: `paper`, `tuning` (the baselines' tuning task) or a TOML scenario file (its
    /// load is replaced by the campaign's).
    #[arg(long, default_value = "paper", value_parser = super::ScenarioArg::value_parser())]
    pub scenario: super::ScenarioArg,
    /// Noise seeds per fault and load (seeds 1..=N), 1 ..= 100; at most 600 runs in all
    /// (the campaign's 20 faults: `--seeds` up to 10).
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Worker threads (default: one per core), 1 ..= 256.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Faults to run instead of the campaign's (repeatable; each run alone). Without it a
    /// scenario file's `[[faults]]` are run, each alone, or else the campaign.
    #[arg(long = "fault")]
    pub faults: Vec<String>,
    /// The safety supervisor (and its collision monitor): `on`, or `off` to see what the
    /// faults do without it.
    #[arg(long, value_enum, default_value_t = Switch::On)]
    pub supervisor: Switch,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// MCAP recordings (Foxglove) in `OUT/mcap/KIND_LOAD_sSEED.mcap`: `stopped` for the runs
    /// that ended in a protective stop or failed, `on` for every run, `off` for none.
    #[arg(long, value_enum, default_value_t = FaultMcap::Stopped)]
    pub mcap: FaultMcap,
}

/// `agv faults --mcap`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultMcap {
    /// The runs that stopped or failed (default).
    Stopped,
    /// Every run.
    On,
    /// None.
    Off,
}

/// On or off.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

/// Most runs of one campaign: a run of the paper's task takes about 0.1 s of a core, so 600
/// stay within a minute on two cores.
const MAX_RUNS: usize = 600;

/// Start of the campaign's faults (s): the vehicle is cruising on the first leg.
const AT_S: f64 = 10.0;

/// The campaign: each kind with the sizes the issue names, and the variants whose outcome
/// differs (a short and a long dropout, the payload up and down).
fn campaign() -> Vec<(&'static str, Fault)> {
    let f = |kind| Fault::new(kind, AT_S);
    let mut out = Vec::new();
    for kind in FaultKind::ALL {
        let label = kind.as_str();
        match kind {
            FaultKind::Dropout => {
                out.push((
                    "dropout",
                    Fault {
                        duration_s: 0.3,
                        ..f(kind)
                    },
                ));
                out.push((
                    "dropout_long",
                    Fault {
                        duration_s: 2.0,
                        ..f(kind)
                    },
                ));
            }
            FaultKind::MpcFailure => {
                out.push(("mpc_failure", f(kind)));
                out.push((
                    "mpc_failure_long",
                    Fault {
                        spec: FaultSpec::MpcFailure { ticks: 10 },
                        duration_s: 10.0 * HIGH_TICK_S,
                        ..f(kind)
                    },
                ));
            }
            FaultKind::Obstacle => {
                out.push(("obstacle", f(kind)));
                out.push((
                    "obstacle_blocking",
                    Fault {
                        spec: FaultSpec::Obstacle {
                            m: 2.0,
                            size: 0.4,
                            across: 100.0,
                        },
                        ..f(kind)
                    },
                ));
            }
            FaultKind::PayloadStep => {
                out.push(("payload_step", f(kind)));
                out.push((
                    "payload_step_down",
                    Fault {
                        spec: FaultSpec::PayloadStep { kg: 0.0 },
                        ..f(kind)
                    },
                ));
            }
            _ => out.push((label, f(kind))),
        }
    }
    out
}

/// One run of the campaign.
struct Row {
    label: String,
    fault: Fault,
    load: &'static str,
    seed: u64,
    report: FaultRunReport,
}

/// Runs `agv faults`.
///
/// # Errors
/// [`CliError::Input`] for bad arguments or an unwritable `--out`; [`CliError::Internal`] when
/// a run fails.
pub fn run(a: Args) -> Result<(), CliError> {
    if !(1..=100).contains(&a.seeds) {
        return Err(CliError::Input(format!(
            "--seeds {}: out of range, allowed 1 <= seeds <= 100",
            a.seeds
        )));
    }
    if let Some(j) = a.jobs {
        if !(1..=256).contains(&j) {
            return Err(CliError::Input(format!(
                "--jobs {j}: out of range, allowed 1 <= jobs <= 256"
            )));
        }
    }
    if a.faults.len() > 100 {
        return Err(CliError::Input(format!(
            "--fault given {} times: allowed at most 100",
            a.faults.len()
        )));
    }
    let scenario = super::scenario_arg(&a.scenario)?;
    let faults: Vec<(String, Fault)> = if a.faults.is_empty() && !scenario.faults.is_empty() {
        // A scenario's `[[faults]]`: each run alone, as `--fault`.
        scenario
            .faults
            .iter()
            .map(|f| (f.kind().as_str().to_string(), *f))
            .collect()
    } else if a.faults.is_empty() {
        campaign()
            .into_iter()
            .map(|(l, f)| (l.to_string(), f))
            .collect()
    } else {
        a.faults
            .iter()
            .map(|t| {
                Fault::parse(t)
                    .map(|f| (f.kind().as_str().to_string(), f))
                    .map_err(|e| CliError::Input(format!("--fault {e}")))
            })
            .collect::<Result<_, _>>()?
    };
    // Within what the scenario's vehicle is specified for (a payload at most three times its
    // mass, a torque saturation it can still brake with), before any run.
    for (_, f) in &faults {
        f.for_vehicle(&scenario.hierarchy.controller)
            .map_err(|e| CliError::Input(format!("--fault {e}")))?;
    }
    super::output::prepare_dir(&a.out, "--out")?;
    let plan = scenario
        .plan()
        .map_err(|e| CliError::Input(format!("--scenario {}: planning: {e}", a.scenario)))?;
    let mut base = scenario.hierarchy;
    base.controller.supervisor.enabled = a.supervisor == Switch::On;
    let loads = [
        ("0kg", Load::Payload { mass_kg: 0.0 }),
        ("60kg", Load::Payload { mass_kg: 60.0 }),
        ("case2", Load::Case2),
    ];
    let mut cases = Vec::new();
    for (label, fault) in &faults {
        for (load_name, load) in loads {
            for seed in 1..=a.seeds {
                cases.push((label.clone(), *fault, load_name, load, seed));
            }
        }
    }
    if cases.len() > MAX_RUNS {
        return Err(CliError::Input(format!(
            "{} faults x 3 loads x {} seeds = {} runs: allowed at most {MAX_RUNS} (fewer --seeds or faults)",
            faults.len(),
            a.seeds,
            cases.len()
        )));
    }
    super::budget::check_runs(
        &format!("--scenario {}", a.scenario),
        cases.len(),
        plan.mpc_reference.duration(),
    )?;
    let mcap_dir = a.out.join("mcap");
    if a.mcap != FaultMcap::Off {
        super::output::prepare_dir(&mcap_dir, "--out")?;
    }
    let bar = super::progress_bar(cases.len() as u64, "fault runs");
    let run_one = |(label, fault, load_name, load, seed): &(
        String,
        Fault,
        &'static str,
        Load,
        u64,
    )|
     -> Result<Row, CliError> {
        let hs = HierarchySettings {
            seed: *seed,
            load: *load,
            ..base
        };
        let name = format!("{label}_{load_name}_s{seed}");
        let dest = match a.mcap {
            FaultMcap::Off => None,
            _ => Some(mcap_dir.join(format!("{name}.mcap"))),
        };
        let info = crate::record::RunInfo {
            name: &name,
            scenario: &scenario.name,
            settings: &hs,
            faults: std::slice::from_ref(fault),
        };
        let report = crate::record::observed(
            dest.as_deref().map(|d| (d, &info, &plan)),
            |obs| run_with_faults_observed(&plan, &hs, std::slice::from_ref(fault), obs),
            |r| a.mcap == FaultMcap::On || r.outcome != Outcome::GoalReached,
        )
        .map_err(|e| match e {
            CliError::Internal(m) => {
                CliError::Internal(format!("{label}, {load_name}, seed {seed}: {m}"))
            }
            e => e,
        })?;
        bar.inc(1);
        Ok(Row {
            label: label.clone(),
            fault: *fault,
            load: load_name,
            seed: *seed,
            report,
        })
    };
    let rows = super::parallel(a.jobs, &cases, run_one);
    bar.finish_and_clear();
    write_outputs(&a, &rows?)
}

/// The score of a fault run as JSON: `outcome`, `stop_reason`, `collisions`, `nan_count`,
/// `limit_violations`, `e_max`, `min_clearance_m`, `max_v`, `max_decel`, `replans`,
/// `replan_ms`, and `stop_clearance_m` after a stop for an obstacle.
pub fn report_json(p: &FaultRunReport) -> serde_json::Value {
    let mut v = json!({
        "outcome": p.outcome.as_str(),
        "stop_reason": p.stop_reason.as_str(),
        "collisions": p.collisions,
        "nan_count": p.nan_count,
        "limit_violations": p.limit_violations,
        "e_max": p.e_max,
        "min_clearance_m": p.min_clearance_m,
        "max_v": p.max_v,
        "max_decel": p.max_decel,
        "replans": p.replans,
        "replan_ms": p.replan_ms,
    });
    if let (Some(c), Some(o)) = (p.stop_clearance_m, v.as_object_mut()) {
        o.insert("stop_clearance_m".into(), json!(c));
    }
    v
}

fn write_outputs(a: &Args, rows: &[Row]) -> Result<(), CliError> {
    let header = "kind,fault,load,seed,outcome,stop_reason,collisions,nan_count,limit_violations,e_max,min_clearance_m,max_v,max_decel,replans,replan_ms,stop_clearance_m";
    let line = |r: &Row| {
        let p = &r.report;
        format!(
            "{},\"{}\",{},{},{},{},{},{},{},{:.6},{:.4},{:.4},{:.4},{},{:.1},{}",
            r.label,
            r.fault.text(),
            r.load,
            r.seed,
            p.outcome.as_str(),
            p.stop_reason.as_str(),
            p.collisions,
            p.nan_count,
            p.limit_violations,
            p.e_max,
            p.min_clearance_m,
            p.max_v,
            p.max_decel,
            p.replans,
            p.replan_ms,
            p.stop_clearance_m
                .map_or(String::new(), |c| format!("{c:.4}"))
        )
    };
    super::write_file(&a.out, "faults.csv", |csv| {
        writeln!(csv, "{header}")?;
        for r in rows {
            writeln!(csv, "{}", line(r))?;
        }
        Ok(())
    })?;
    super::write_file(&a.out, "events.csv", |csv| {
        writeln!(csv, "kind,load,seed,t,from,to,reason")?;
        for r in rows {
            for e in &r.report.events {
                writeln!(csv, "{},{},{},{e}", r.label, r.load, r.seed)?;
            }
        }
        Ok(())
    })?;
    super::write_file(&a.out, "report.md", |md| {
        writeln!(md, "# Fault campaign\n")?;
        writeln!(
            md,
            "Command: `agv faults --seeds {}{}{}`. e_max from 2 s after the return to tracking.\n",
            a.seeds,
            if a.scenario == super::ScenarioArg::Paper {
                String::new()
            } else {
                format!(" --scenario {}", a.scenario)
            },
            if a.supervisor == Switch::Off {
                " --supervisor off"
            } else {
                ""
            }
        )?;
        writeln!(
            md,
            "![e_max after recovery per fault and load; the outcome by marker](faults.png) ([SVG](faults.svg))\n"
        )?;
        writeln!(md, "| {} |", header.replace(',', " | "))?;
        writeln!(md, "|{}", "---|".repeat(header.split(',').count()))?;
        for r in rows {
            let cells = line(r).replacen(&format!("\"{}\"", r.fault.text()), "FAULT", 1);
            let cells = cells.replace(',', " | ").replace("FAULT", &r.fault.text());
            writeln!(md, "| {cells} |")?;
        }
        Ok(())
    })?;
    let out: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let mut row = json!({
                "kind": r.label,
                "fault": r.fault.text(),
                "load": r.load,
                "seed": r.seed,
            });
            if let (Some(o), serde_json::Value::Object(p)) =
                (row.as_object_mut(), report_json(&r.report))
            {
                o.extend(p);
            }
            row
        })
        .collect();
    let plot = || -> Result<(), Box<dyn std::error::Error>> {
        render!(a.out, "faults", (980, 760), draw_campaign, rows);
        Ok(())
    };
    plot().map_err(|e| {
        CliError::Input(format!("writing the figure into {}: {e}", a.out.display()))
    })?;
    let text = super::output::json_text(&json!({ "faults": out }))?;
    super::write_file(&a.out, "faults.json", |f| writeln!(f, "{text}"))?;
    say!("{text}")
}

/// Right end of the figure's error axis (m): larger errors are drawn at it.
const FIGURE_E_MAX: f64 = 0.08;

/// The campaign's figure: per fault (a row) and load (a colour), `e_max` after recovery, the
/// marker telling the outcome (disc: goal reached; cross: protective stop; triangle: failed);
/// a run with a collision is ringed. The bound, 0.05 m, dashed.
fn draw_campaign<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    rows: &[Row],
) -> plot::DrawResult
where
    DB::ErrorType: 'static,
{
    let mut kinds: Vec<&str> = Vec::new();
    for r in rows {
        if !kinds.contains(&r.label.as_str()) {
            kinds.push(&r.label);
        }
    }
    let mut loads: Vec<&str> = Vec::new();
    for r in rows {
        if !loads.contains(&r.load) {
            loads.push(r.load);
        }
    }
    let n = kinds.len().max(1);
    let names = kinds.clone();
    let label = move |y: &f64| {
        let i = y.round();
        if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
            names[names.len() - 1 - i as usize].to_string()
        } else {
            String::new()
        }
    };
    let mut c = ChartBuilder::on(root)
        .caption(
            format!(
                "Fault campaign: e_max after recovery by fault and load (beyond {FIGURE_E_MAX} m drawn at the edge)"
            ),
            (FONT_FAMILY, 17),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(150)
        .build_cartesian_2d(0.0..FIGURE_E_MAX, -0.6..(n as f64 - 0.4))?;
    c.configure_mesh()
        .y_labels(n + 1)
        .y_label_formatter(&label)
        .x_desc("e_max after recovery (m)")
        .label_style((FONT_FAMILY, 13))
        .axis_desc_style((FONT_FAMILY, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()?;
    plot::dashed(
        &mut c,
        [(0.05, -0.6), (0.05, n as f64 - 0.4)],
        RGBColor(120, 120, 120),
        1,
        "bound 0.05 m",
    )?;
    for (li, load) in loads.iter().enumerate() {
        let color = PALETTE[(1 + li) % PALETTE.len()];
        let offset = 0.25 * (li as f64 - 0.5 * (loads.len() as f64 - 1.0));
        let at = |r: &Row| {
            let k = kinds.iter().position(|k| *k == r.label).unwrap_or(0);
            (
                r.report.e_max.min(FIGURE_E_MAX),
                (n - 1 - k) as f64 - offset,
            )
        };
        let mine = || rows.iter().filter(move |r| r.load == *load);
        let s = c.draw_series(
            mine()
                .filter(|r| r.report.outcome == Outcome::GoalReached)
                .map(|r| Circle::new(at(r), 5, color.filled())),
        )?;
        s.label(format!("{load}: goal reached"))
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
        let s = c.draw_series(
            mine()
                .filter(|r| r.report.outcome == Outcome::ProtectiveStop)
                .map(|r| Cross::new(at(r), 6, color.stroke_width(2))),
        )?;
        s.label(format!("{load}: protective stop"))
            .legend(move |(x, y)| Cross::new((x + 10, y), 6, color.stroke_width(2)));
        c.draw_series(
            mine()
                .filter(|r| r.report.outcome == Outcome::Failed)
                .map(|r| TriangleMarker::new(at(r), 6, color.filled())),
        )?;
        c.draw_series(
            mine()
                .filter(|r| r.report.collisions > 0)
                .map(|r| Circle::new(at(r), 10, RGBColor(0, 0, 0).stroke_width(1))),
        )?;
    }
    legend(&mut c, SeriesLabelPosition::LowerRight)
}

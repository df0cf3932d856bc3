//! `agv tune-baselines`: Table I's baselines at their best, tuned on the tuning scenario
//! ([`agv_experiments::baseline_tuning`]).
//!
//! `agv tune-baselines [--scenario tuning|paper|FILE.toml] [--jobs N] [--out DIR]` plans the
//! scenario (by default the built-in tuning scenario, `scenarios/tuning.toml`), runs the grid
//! and the compass search of each baseline's own part (the PID tracker's gains for `mpc_pid`,
//! the constant-speed reference's timing for `astar_mpc`), and prints JSON:
//!
//! ```text
//! {"scenario": "tuning", "seed": 2, "jobs": N, "time_s": ...,
//!  "baselines": {"mpc_pid": {"dimensions": [{"name", "grid", "range", "min_step"}],
//!                            "best": {"point": {...}, "e_max", "e_mean", "goals_reached",
//!                                     "collision_free", "min_clearance_m"},
//!                            "grid_best": {...}, "evaluations", "feasible", "iterations",
//!                            "time_s"},
//!                "astar_mpc": {...}},
//!  "toml": "[baselines.mpc_pid]\n..."}
//! ```
//!
//! `toml` is the `[baselines]` section to freeze into a scenario file (`scenarios/default.toml`).
//! With `--out DIR`: also `DIR/tuning_mpc_pid.csv` and `DIR/tuning_astar_mpc.csv` (every
//! evaluation, in order) and `DIR/baselines.toml`. The results are the same for any `--jobs`.

use super::output::say;
use super::CliError;
use agv_experiments::baseline_tuning::{
    baselines_toml, tune, Baseline, Evaluation, Map, TuningError, TuningSettings,
};
use serde_json::{json, Value};
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Tune Table I's baselines (MPC + PID's gains, A* + MPC's reference timing) on a tuning
/// scenario.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  agv tune-baselines\n  agv tune-baselines --jobs 2 --out out/tuning\n  agv tune-baselines --scenario scenarios/tuning.toml"
)]
pub struct Args {
    /// Scenario to tune on: `tuning` (the built-in tuning task, scenarios/tuning.toml),
    /// `paper`, or a TOML scenario file.
    #[arg(long, default_value = "tuning", value_parser = super::ScenarioArg::value_parser())]
    pub scenario: super::ScenarioArg,
    /// Threads (default one per core); the results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub jobs: Option<u16>,
    /// Output directory for every evaluation (CSV) and the `[baselines]` section (TOML).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Batches on a rayon pool, results in order.
struct Rayon<'a>(&'a rayon::ThreadPool);

impl Map for Rayon<'_> {
    fn map<T: Sync, R: Send>(&self, items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
        use rayon::prelude::*;
        self.0.install(|| items.par_iter().map(f).collect())
    }
}

fn evaluation_json(b: Baseline, s: &TuningSettings, e: &Evaluation) -> Value {
    let point: serde_json::Map<String, Value> = s
        .dimensions(b)
        .iter()
        .zip(&e.point)
        .map(|(d, x)| (d.name.to_string(), json!(x)))
        .collect();
    json!({"point": point, "e_max": e.e_max, "e_mean": e.e_mean, "goals_reached": e.goals_reached,
           "collision_free": e.collision_free, "min_clearance_m": e.min_clearance_m})
}

/// Runs `agv tune-baselines`.
///
/// # Errors
/// [`CliError::Input`] for an unknown scenario, a bad scenario file or an unplannable task, an
/// unwritable output directory; [`CliError::Internal`] when a run fails.
pub fn run(a: Args) -> Result<(), CliError> {
    let t_all = Instant::now();
    let scenario = super::scenario_arg(&a.scenario)?;
    if let Some(out) = &a.out {
        super::output::prepare_dir(out, "--out")?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.map_or(0, usize::from))
        .build()
        .map_err(|e| CliError::Internal(e.to_string()))?;
    let jobs = pool.current_num_threads();
    let base = scenario.kinematic;
    let plan = scenario
        .plan()
        .map_err(|e| CliError::Input(format!("--scenario {}: planning: {e}", a.scenario)))?;
    let settings = TuningSettings::default();
    let evaluations: usize = Baseline::ALL
        .iter()
        .map(|&b| settings.max_evaluations(b))
        .sum();
    super::budget::check_tuning(
        &format!("--scenario {}", a.scenario),
        evaluations,
        plan.mpc_reference.duration(),
    )?;
    let spinner = super::spinner("tuning mpc_pid");
    let mut results = Vec::new();
    let mut out = serde_json::Map::new();
    for b in Baseline::ALL {
        spinner.set_message(format!("tuning {}", b.as_str()));
        let t0 = Instant::now();
        let r = tune(&plan, &base, b, &settings, &Rayon(&pool)).map_err(|e| match e {
            TuningError::Dimension { .. } => CliError::Input(e.to_string()),
            TuningError::Scenario(e) => CliError::Internal(e.to_string()),
        })?;
        let time_s = t0.elapsed().as_secs_f64();
        tracing::info!(
            baseline = b.as_str(),
            e_max = r.best.e_max,
            evaluations = r.evaluations.len(),
            time_s,
            "tuned"
        );
        let dims: Vec<Value> = settings
            .dimensions(b)
            .iter()
            .map(|d| json!({"name": d.name, "grid": d.grid, "range": d.range, "min_step": d.min_step}))
            .collect();
        out.insert(
            b.as_str().to_string(),
            json!({"dimensions": dims, "best": evaluation_json(b, &settings, &r.best),
                   "grid_best": evaluation_json(b, &settings, &r.grid_best),
                   "evaluations": r.evaluations.len(), "feasible": r.feasible(),
                   "iterations": r.iterations, "time_s": time_s}),
        );
        if let Some(dir) = &a.out {
            super::write_file(dir, &format!("tuning_{}.csv", b.as_str()), |w| {
                let names: Vec<&str> = settings.dimensions(b).iter().map(|d| d.name).collect();
                writeln!(
                    w,
                    "{},e_max,e_mean,goals_reached,collision_free,min_clearance_m",
                    names.join(",")
                )?;
                for e in &r.evaluations {
                    let p: Vec<String> = e.point.iter().map(|x| format!("{x}")).collect();
                    writeln!(
                        w,
                        "{},{},{},{},{},{}",
                        p.join(","),
                        e.e_max,
                        e.e_mean,
                        u8::from(e.goals_reached),
                        u8::from(e.collision_free),
                        e.min_clearance_m
                    )?;
                }
                Ok(())
            })?;
        }
        results.push(r);
    }
    spinner.finish_and_clear();
    let mut tuned = base.baselines;
    for r in &results {
        tuned = r.baseline.apply(&tuned, &r.best.point);
    }
    let toml = format!(
        "# From `agv tune-baselines --scenario {}`.\n{}",
        a.scenario,
        baselines_toml(&tuned)
    );
    if let Some(dir) = &a.out {
        super::write_file(dir, "baselines.toml", |w| w.write_all(toml.as_bytes()))?;
    }
    let report = json!({
        "scenario": scenario.name,
        "seed": scenario.seed(),
        "jobs": jobs,
        "baselines": out,
        "toml": toml,
        "time_s": t_all.elapsed().as_secs_f64(),
    });
    say!("{}", super::output::json_text(&report)?)?;
    Ok(())
}

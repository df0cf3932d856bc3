//! `agv`: the command-line program. Exit codes: 0 done, 2 bad input, 1 internal failure.

use agv::cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Hierarchical MPC + RESO controller for an autonomous ground vehicle.
#[derive(Parser)]
#[command(name = "agv", version, about, long_about = None)]
#[command(
    after_help = "With no subcommand, runs the embedded default scenario (the paper's task on the built-in map:\nplanning, Table I, the hierarchy at 0 and 60 kg and in case 2, RESO against PID) and writes\nreport.md, summary.json, figures and CSV logs into --out.\n\nExamples:\n  agv\n  agv --out results -v\n  agv simulate --scenario scenarios/default.toml --out out/sim"
)]
struct Cli {
    /// Output directory of the default run.
    #[arg(long, default_value = "out", global = false)]
    out: std::path::PathBuf,
    /// MCAP recordings of the default run's hierarchy runs in OUT/mcap/ (Foxglove).
    #[arg(long, value_enum, default_value_t = agv::record::McapSwitch::On)]
    mcap: agv::record::McapSwitch,
    /// Log progress (-v info, -vv debug) to stderr.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Solve one tracking NMPC problem given as JSON.
    Nmpc(cmd::nmpc::Args),
    /// Solve one condensed QP given as JSON with the generated H = 20 solver.
    Qp(cmd::qp::Args),
    /// Plan a trajectory on a map: A*, MPC smoothing with corridors, velocity planning.
    Plan(cmd::plan::Args),
    /// Smooth a given path by MPC (Algorithm 1), with or without a map.
    Smooth(cmd::smooth::Args),
    /// Compare the RESO dynamic controller with the PID baseline (paper Section V).
    Dynamics(cmd::dynamics::Args),
    /// Table I: MPC + PID, A* + MPC and MPC + MPC on the kinematic simulator (paper Section V.A).
    Simulate(cmd::simulate::Args),
    /// Monte-Carlo runs of the hierarchy over payload, disturbance and noise seeds (parallel).
    Sweep(cmd::sweep::Args),
    /// The fault campaign: every fault kind at 0 kg, 60 kg and in case 2, with the supervisor.
    Faults(cmd::faults::Args),
    /// Tune Table I's baselines (the PID tracker's gains, A* + MPC's reference timing) on the
    /// tuning scenario; not part of the default run.
    TuneBaselines(cmd::tune::Args),
}

/// Writes an error to stderr; a stderr that cannot be written to is ignored (there is nowhere
/// left to say it), never a panic.
fn report(e: &dyn std::fmt::Display) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "error: {e}");
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout: a failed write is an error like any other.
            let printed = e.print();
            return match (e.use_stderr(), printed) {
                (false, Ok(())) => ExitCode::SUCCESS,
                (false, Err(io)) => {
                    report(&format!("cannot write to standard output: {io}"));
                    ExitCode::from(2)
                }
                (true, _) => ExitCode::from(2),
            };
        }
    };
    if let Err(e) = cmd::output::install_signal_handlers() {
        report(&e);
        return ExitCode::from(e.exit_code());
    }
    if cli.verbose > 0 {
        let level = if cli.verbose == 1 {
            tracing::Level::INFO
        } else {
            tracing::Level::DEBUG
        };
        tracing_subscriber::fmt()
            .with_max_level(level)
            .with_writer(std::io::stderr)
            .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
            .with_target(false)
            .init();
    }
    let result = match cli.command {
        Some(Command::Nmpc(a)) => cmd::nmpc::run(a),
        Some(Command::Qp(a)) => cmd::qp::run(a),
        Some(Command::Dynamics(a)) => cmd::dynamics::run(a),
        Some(Command::Simulate(a)) => cmd::simulate::run(a),
        Some(Command::Plan(a)) => cmd::plan::run(a),
        Some(Command::Smooth(a)) => cmd::smooth::run(a),
        Some(Command::Sweep(a)) => cmd::sweep::run(a),
        Some(Command::Faults(a)) => cmd::faults::run(a),
        Some(Command::TuneBaselines(a)) => cmd::tune::run(a),
        None => cmd::default_run(&cli.out, cli.mcap),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            report(&e);
            ExitCode::from(e.exit_code())
        }
    }
}

//! `agv`: the command-line program. Exit codes: 0 done, 2 bad input, 1 internal failure.

use agv::cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Hierarchical MPC + RESO controller for an autonomous ground vehicle.
#[derive(Parser)]
#[command(name = "agv", version, about, long_about = None)]
struct Cli {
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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Nmpc(a)) => cmd::nmpc::run(a),
        Some(Command::Qp(a)) => cmd::qp::run(a),
        Some(Command::Dynamics(a)) => cmd::dynamics::run(a),
        Some(Command::Simulate(a)) => cmd::simulate::run(a),
        Some(Command::Plan(a)) => cmd::plan::run(a),
        Some(Command::Smooth(a)) => cmd::smooth::run(a),
        None => cmd::default_run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

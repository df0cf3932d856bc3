//! The work a subcommand may take on, estimated before it starts and refused beyond these
//! caps (exit code 2, naming the cap), so that every subcommand ends in bounded time.
//!
//! - Planning: a route longer than [`agv_controllers::planning::route::MAX_ROUTE_LENGTH_M`]
//!   (its A* legs) is refused before it is smoothed.
//! - One simulated run: the planned reference may last at most [`MAX_ROUTE_DURATION_S`].
//! - A batch of runs (`agv sweep`, `agv faults`, `agv tune-baselines`): runs x the reference's
//!   duration at most [`MAX_SIMULATED_S`] of simulated driving.
//! - `agv qp` and `agv nmpc`: a time cap on the solve, reported as the status `max_time`
//!   ([`super::qp::SOLVE_TIME_CAP_S`], [`super::nmpc::SOLVE_TIME_CAP_S`]).

use super::CliError;

/// The longest planned reference one run simulates (s of driving): 100 minutes, the 2 km of
/// the route cap at the paper's speeds with its corners.
pub const MAX_ROUTE_DURATION_S: f64 = 6000.0;

/// The most driving a batch of runs simulates (runs x the reference's duration, s): 1000
/// runs of the paper's 109 s task fit.
pub const MAX_SIMULATED_S: f64 = 120_000.0;

/// `Err` naming the cap when the reference lasts longer than [`MAX_ROUTE_DURATION_S`].
///
/// # Errors
/// [`CliError::Input`] beyond the cap.
pub fn check_route(what: &str, duration_s: f64) -> Result<(), CliError> {
    if !(duration_s <= MAX_ROUTE_DURATION_S) {
        return Err(CliError::Input(format!(
            "{what}: the planned reference lasts {duration_s:.0} s; at most {MAX_ROUTE_DURATION_S:.0} s of driving are simulated per run (a shorter route)"
        )));
    }
    Ok(())
}

/// `Err` naming the cap when `runs` runs of `duration_s` each exceed [`MAX_SIMULATED_S`]
/// (and when one run exceeds [`MAX_ROUTE_DURATION_S`]).
///
/// # Errors
/// [`CliError::Input`] beyond a cap.
pub fn check_runs(what: &str, runs: usize, duration_s: f64) -> Result<(), CliError> {
    let batch = format!("{runs} runs");
    let hint = "fewer runs or a shorter route";
    check_batch(what, &batch, runs, duration_s, MAX_SIMULATED_S, hint)
}

/// `Err` naming the cap when `runs` runs of `duration_s` each (`batch` says what they are)
/// exceed `cap` seconds of driving, or one run exceeds [`MAX_ROUTE_DURATION_S`].
fn check_batch(
    what: &str,
    batch: &str,
    runs: usize,
    duration_s: f64,
    cap: f64,
    hint: &str,
) -> Result<(), CliError> {
    check_route(what, duration_s)?;
    let total = runs as f64 * duration_s;
    if !(total <= cap) {
        return Err(CliError::Input(format!(
            "{what}: {batch} x {duration_s:.0} s = {total:.0} s of driving; at most {cap:.0} s are simulated ({hint})"
        )));
    }
    Ok(())
}

/// The most driving `agv tune-baselines` simulates (s): at most so many evaluations (the grid
/// and every compass iteration) x the reference's duration. The kinematic runs of the tuning
/// are cheaper than hierarchy runs; the default tuning task's bound is 1245 x 140 s = 174 300 s
/// (it runs 692 of them, 46 s on 2 cores).
pub const MAX_TUNING_S: f64 = 350_000.0;

/// `Err` naming the cap when `evaluations` kinematic runs of `duration_s` each exceed
/// [`MAX_TUNING_S`].
///
/// # Errors
/// [`CliError::Input`] beyond a cap.
pub fn check_tuning(what: &str, evaluations: usize, duration_s: f64) -> Result<(), CliError> {
    let batch = format!("up to {evaluations} tuning runs");
    let hint = "a shorter tuning route";
    check_batch(what, &batch, evaluations, duration_s, MAX_TUNING_S, hint)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_name_themselves() {
        check_runs("--scenario paper", 1000, 109.4).unwrap();
        let e = check_runs("x", 1000, 200.0).unwrap_err().to_string();
        assert!(
            e.contains("1000 runs x 200 s") && e.contains("120000"),
            "{e}"
        );
        let e = check_route("x", 7000.0).unwrap_err().to_string();
        assert!(e.contains("7000 s") && e.contains("6000"), "{e}");
        assert!(check_route("x", f64::NAN).is_err());
    }
}

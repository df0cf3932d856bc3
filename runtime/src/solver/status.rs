//! Solve outcomes.

/// How a solve ended. Not converging is an outcome, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// Converged to the requested tolerances.
    Solved,
    /// The iteration cap was reached first; the iterate is feasible for the input set
    /// (FISTA) or approximately so (ADMM) and may still be used with care.
    MaxIterations,
    /// The time cap was reached first.
    MaxTime,
    /// A non-finite value appeared; the returned inputs are the last finite iterate.
    NumericalError,
    /// `solve` was called before the model (or QP) was loaded.
    NotSetUp,
}

impl SolveStatus {
    /// True when the solution may be applied to the vehicle as it is.
    pub fn is_usable(self) -> bool {
        matches!(self, SolveStatus::Solved)
    }

    /// Lower-case name, as printed in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SolveStatus::Solved => "solved",
            SolveStatus::MaxIterations => "max_iterations",
            SolveStatus::MaxTime => "max_time",
            SolveStatus::NumericalError => "numerical_error",
            SolveStatus::NotSetUp => "not_set_up",
        }
    }
}

/// What a solve reports.
#[must_use]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveInfo {
    /// The outcome.
    pub status: SolveStatus,
    /// Iterations taken.
    pub iterations: usize,
    /// Primal residual: for FISTA the projected-gradient step in input units
    /// (`||U_k - proj(U_k - grad / L)||_inf` mapped back from the scaled space), for ADMM
    /// `||A U - z||_inf`.
    pub primal_residual: f64,
    /// Dual residual: for ADMM `||P U + q + A' y||_inf`; for FISTA the same as the primal one.
    pub dual_residual: f64,
    /// Objective `0.5 U'PU + q'U + c0` at the returned inputs.
    pub objective: f64,
    /// Wall time of the solve in seconds (0 when timing is off).
    pub solve_time_s: f64,
}

impl SolveInfo {
    pub(crate) fn not_set_up() -> Self {
        Self {
            status: SolveStatus::NotSetUp,
            iterations: 0,
            primal_residual: f64::INFINITY,
            dual_residual: f64::INFINITY,
            objective: f64::NAN,
            solve_time_s: 0.0,
        }
    }
}

/// Where a solve starts.
#[derive(Clone, Copy, Debug)]
pub enum WarmStart<'a> {
    /// From the input references `u_ref`, projected onto the input set.
    Cold,
    /// From the previous solution as it is.
    Previous,
    /// From the previous solution shifted by one stage (last stage repeated): the receding-
    /// horizon warm start.
    Shifted,
    /// From the given stacked inputs (length `NU * H`).
    Given(&'a [f64]),
}

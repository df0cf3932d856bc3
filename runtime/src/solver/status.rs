//! Solve outcomes.

use crate::real::Real;

/// How a solve ended. Not converging is an outcome, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// Converged to the requested tolerances.
    Solved,
    /// No point satisfies the constraints (the conflicting rows are reported by the solver
    /// that detects it).
    Infeasible,
    /// The iteration cap was reached first. Through the condensed core the returned inputs
    /// lie in the input set (FISTA's iterates by construction, the active sets' projected onto
    /// it; ADMM's approximately) and may be applied with care, never as an optimum; the
    /// stand-alone dual's raw iterate ([`crate::solver::dual::DualQp::solution`]) does not.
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
    pub const fn is_usable(self) -> bool {
        matches!(self, SolveStatus::Solved)
    }

    /// Lower-case name, as printed in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SolveStatus::Solved => "solved",
            SolveStatus::Infeasible => "infeasible",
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
pub struct SolveInfo<T = f64> {
    /// The outcome.
    pub status: SolveStatus,
    /// Iterations taken.
    pub iterations: usize,
    /// Primal residual: for FISTA the projected-gradient step in input units
    /// (`||U_k - proj(U_k - grad / L)||_inf` mapped back from the scaled space), for ADMM
    /// `||A U - z||_inf`, for the active-set methods the largest constraint violation.
    pub primal_residual: T,
    /// Dual residual: for ADMM `||P U + q + A' y||_inf`; for FISTA the same as the primal one;
    /// for the active-set methods the stationarity residual of the KKT conditions.
    pub dual_residual: T,
    /// Objective `0.5 U'PU + q'U + c0` at the returned inputs.
    pub objective: T,
    /// Wall time of the solve in seconds (0 when timing is off or there is no clock).
    pub solve_time_s: f64,
    /// Size of the final working set (the active-set methods; 0 for FISTA and ADMM).
    pub active: usize,
}

impl<T: Real> SolveInfo<T> {
    pub(crate) fn with_status(status: SolveStatus) -> Self {
        Self {
            status,
            iterations: 0,
            primal_residual: T::INFINITY,
            dual_residual: T::INFINITY,
            objective: T::NAN,
            solve_time_s: 0.0,
            active: 0,
        }
    }

    pub(crate) fn not_set_up() -> Self {
        Self::with_status(SolveStatus::NotSetUp)
    }
}

/// Where a solve starts.
#[derive(Clone, Copy, Debug)]
pub enum WarmStart<'a, T = f64> {
    /// From the input references `u_ref` (zero for a loaded QP), projected onto the input set.
    Cold,
    /// From the previous solution as it is.
    Previous,
    /// From the previous solution shifted by one stage (last stage repeated): the receding-
    /// horizon warm start.
    Shifted,
    /// From the given stacked inputs (length `NU * H`).
    Given(&'a [T]),
}

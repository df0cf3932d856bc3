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
    /// The iteration cap was reached first; the returned inputs are the last iterate, and
    /// [`Iterate`] says whether they lie in the input set (then they may be applied as a
    /// budget-limited answer, never as an optimum).
    MaxIterations(Iterate),
    /// The time cap was reached first; as [`SolveStatus::MaxIterations`].
    MaxTime(Iterate),
    /// A non-finite value appeared; the returned inputs are the last finite iterate.
    NumericalError,
    /// `solve` was called before the model (or QP) was loaded.
    NotSetUp,
}

/// Where the iterate of a solve stopped by a cap lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Iterate {
    /// In the input set (bounds and input rows): FISTA's iterates by construction, the
    /// condensed core's active-set and dual iterates projected onto it.
    InInputSet,
    /// Not in the input set in general: the stand-alone dual's raw primal iterate
    /// ([`crate::solver::dual::DualQp::solution`]), ADMM's (feasible only to its tolerance).
    Raw,
}

impl SolveStatus {
    /// True when the solution is an optimum to the requested tolerances.
    pub const fn is_usable(self) -> bool {
        matches!(self, SolveStatus::Solved)
    }

    /// True when the returned inputs lie in the input set: an optimum, or an iterate stopped
    /// by a cap that lies in it ([`Iterate::InInputSet`]). What a controller may apply.
    pub const fn in_input_set(self) -> bool {
        matches!(
            self,
            SolveStatus::Solved
                | SolveStatus::MaxIterations(Iterate::InInputSet)
                | SolveStatus::MaxTime(Iterate::InInputSet)
        )
    }

    /// True when a cap (iterations or time) stopped the solve.
    pub const fn is_capped(self) -> bool {
        matches!(
            self,
            SolveStatus::MaxIterations(_) | SolveStatus::MaxTime(_)
        )
    }

    /// This status with a capped iterate marked as lying in the input set (after the caller
    /// projected it onto the set).
    pub const fn projected(self) -> Self {
        match self {
            SolveStatus::MaxIterations(_) => SolveStatus::MaxIterations(Iterate::InInputSet),
            SolveStatus::MaxTime(_) => SolveStatus::MaxTime(Iterate::InInputSet),
            other => other,
        }
    }

    /// Lower-case name, as printed in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SolveStatus::Solved => "solved",
            SolveStatus::Infeasible => "infeasible",
            SolveStatus::MaxIterations(_) => "max_iterations",
            SolveStatus::MaxTime(_) => "max_time",
            SolveStatus::NumericalError => "numerical_error",
            SolveStatus::NotSetUp => "not_set_up",
        }
    }
}

/// What a solve reports: the one report shape of the QP solvers and the NMPC.
#[must_use]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveInfo<T = f64> {
    /// The outcome.
    pub status: SolveStatus,
    /// Iterations taken: a QP solver's own; the NMPC's SQP iterations (QP solves).
    pub iterations: usize,
    /// QP iterations in all: `iterations` for a QP solve, their sum over the SQP iterations
    /// for an NMPC solve.
    pub qp_iterations: usize,
    /// Primal residual: for FISTA the projected-gradient step in input units
    /// (`||U_k - proj(U_k - grad / L)||_inf` mapped back from the scaled space), for ADMM
    /// `||A U - z||_inf`, for the active-set methods the largest constraint violation; for
    /// the NMPC the last input step `||U_{k+1} - U_k||_inf`.
    pub primal_residual: T,
    /// Dual residual: for ADMM `||P U + q + A' y||_inf`; for FISTA the same as the primal one;
    /// for the active-set methods the stationarity residual of the KKT conditions; for the
    /// NMPC the last QP's.
    pub dual_residual: T,
    /// Objective `0.5 U'PU + q'U + c0` at the returned inputs; for the NMPC the nonlinear cost
    /// `J` of the returned inputs (rollout of the nonlinear model).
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
            qp_iterations: 0,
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

/// Where a solve starts: the engine's one way to say it, read by every solver and the NMPC.
/// The primal methods (FISTA, ADMM, the primal active set) start from a point; the dual
/// active set from a working set, which a point gives as the constraints active at it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WarmStart<'a, T = f64> {
    /// From the input references `u_ref` (zero for a loaded QP), projected onto the input set;
    /// the dual with an empty working set.
    Cold,
    /// From the previous solution as it is; the dual from the previous working set and its
    /// factor (hot).
    Previous,
    /// From the previous solution shifted by one stage (last stage repeated): the receding-
    /// horizon warm start; the dual from the previous working set shifted by one stage.
    Shifted,
    /// From the given stacked inputs (length `NU * H`); the dual from the constraints active
    /// there (the stand-alone [`crate::solver::dual::DualQp`]: the bounds active there).
    Given(&'a [T]),
    /// The dual from this working set (constraint codes, [`crate::solver::dual::Row`]), added
    /// in order; unknown codes, duplicates, rows with an infinite right-hand side and rows
    /// dependent on those before them are skipped. The primal methods start cold.
    WorkingSet(&'a [u16]),
}

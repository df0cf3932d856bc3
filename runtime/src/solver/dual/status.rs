//! What a solve returns and how constraints are named.

use core::fmt;

use crate::solver::status::SolveInfo;

/// Outcome of a solve: the engine's one status type ([`SolveStatus`]), read the same way
/// from the stand-alone dual and through the condensed core. For the stand-alone dual:
/// [`Status::Solved`] is a KKT point (solution, multipliers and working set usable);
/// [`Status::Infeasible`] comes with
/// [`infeasible_rows`](crate::solver::dual::DualQp::infeasible_rows), a conflicting subset (a
/// Farkas certificate: a nonnegative combination of those rows has a zero left-hand side and
/// a negative right-hand side); after [`Status::MaxIterations`] and [`Status::MaxTime`] the raw
/// iterate is not in the input set in general and not usable (through the core it is
/// projected onto the input set); [`Status::NumericalError`] is NaN or infinity in the data or
/// the iterate, or no Hessian set yet.
pub use crate::solver::status::SolveStatus as Status;

/// How the iteration starts, from a [`WarmStart`](crate::solver::WarmStart) (translated in
/// [`DualQp::solve_timed`](crate::solver::dual::DualQp::solve_timed)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Start<'a> {
    /// Empty working set (DAQP after `update(sense = 0)`).
    Cold,
    /// The working set of the previous solve (or of
    /// [`shift_working_set`](crate::solver::dual::DualQp::shift_working_set)) and its multipliers; its
    /// factor too, unless the Hessian, the rows or the set changed since, in which case the
    /// set is re-added (rows found dependent are dropped).
    Hot,
    /// This working set, added in order (as [`WarmStart::WorkingSet`](crate::solver::WarmStart)).
    Warm(&'a [u16]),
    /// The first `count` codes already written into the pending list.
    Pending(usize),
}

/// Result of a stand-alone dual solve: the engine's one report shape ([`SolveInfo`]). The
/// solution and multipliers are read from the solver. Here `iterations` counts the
/// constraints added or removed plus the final check; `objective` is `0.5 U'PU + q'U` at the
/// solution (NaN unless solved); `primal_residual` the largest normalised violation
/// `(a'U - b) / ||a||` over every constraint, the working set's included (0 when none is
/// violated); `dual_residual` the largest `-lambda` over the working set (0 when all are
/// nonnegative); `active` the size of the final working set; `solve_time_s` 0 (the
/// stand-alone solver reads no clock).
pub type Info<T = f64> = SolveInfo<T>;

/// Bit marking the lower side of a bound in a constraint code.
pub const LOWER: u16 = 0x8000;

/// A constraint in the fixed numbering, decoded from its `u16` code: codes `0..n` are the
/// bounds of variable `j` (the upper side; `j | 0x8000` the lower), then the input rows
/// stage-major, then the dense rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Row {
    /// `U[j] <= ub[j]`.
    Upper(usize),
    /// `U[j] >= lb[j]`.
    Lower(usize),
    /// Input row `row` of stage `stage`: `G_stage[row] u_stage <= h[stage * input_rows + row]`.
    Input {
        /// Stage.
        stage: usize,
        /// Row within the stage.
        row: usize,
    },
    /// Dense row `k`: `A[k] U <= b[k]`.
    Dense(usize),
}

impl Row {
    /// Decodes a code for a problem with `n` variables and `input_rows` rows per stage over
    /// `stages` stages.
    pub fn from_code(code: u16, n: usize, input_rows: usize, stages: usize) -> Self {
        let idx = (code & !LOWER) as usize;
        if idx < n {
            if code & LOWER != 0 {
                Row::Lower(idx)
            } else {
                Row::Upper(idx)
            }
        } else if idx < n + input_rows * stages {
            let r = idx - n;
            Row::Input {
                stage: r / input_rows,
                row: r % input_rows,
            }
        } else {
            Row::Dense(idx - n - input_rows * stages)
        }
    }

    /// The code of this row (the inverse of [`Row::from_code`]).
    pub fn code(self, n: usize, input_rows: usize, stages: usize) -> u16 {
        match self {
            Row::Upper(j) => j as u16,
            Row::Lower(j) => j as u16 | LOWER,
            Row::Input { stage, row } => (n + stage * input_rows + row) as u16,
            Row::Dense(k) => (n + input_rows * stages + k) as u16,
        }
    }
}

impl fmt::Display for Row {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Row::Upper(j) => write!(f, "U[{j}] <= ub"),
            Row::Lower(j) => write!(f, "U[{j}] >= lb"),
            Row::Input { stage, row } => write!(f, "input row {row} of stage {stage}"),
            Row::Dense(k) => write!(f, "dense row {k}"),
        }
    }
}

/// The KKT residuals of a solution (see [`DualQp::kkt_residual`](crate::solver::dual::DualQp::kkt_residual)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kkt<T> {
    /// `||P U + q + A' lambda||_inf` over every constraint.
    pub stationarity: T,
    /// Largest `max(0, a'U - b)` (unnormalised) over every constraint.
    pub primal: T,
    /// Largest `max(0, -lambda)` (for bounds: the wrong-signed part).
    pub dual: T,
    /// Largest `|lambda (a'U - b)|`.
    pub complementarity: T,
    /// `max(1, ||P||_inf ||U||_inf, ||q||_inf)`.
    pub scale: T,
}

impl<T: crate::real::Real> Kkt<T> {
    /// The largest residual divided by [`Kkt::scale`]: the exactness certificate.
    pub fn max_scaled(&self) -> T {
        self.stationarity
            .max(self.primal)
            .max(self.dual)
            .max(self.complementarity)
            / self.scale
    }
}

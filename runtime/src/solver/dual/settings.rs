//! Solver settings.

use crate::real::Real;
use crate::setting::{non_negative, require, BadSetting};

/// Settings of [`DualQp`](crate::solver::dual::DualQp). Tolerances default to powers of the scalar's
/// machine epsilon, so the same defaults suit `f64` and `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualSettings<T> {
    /// Iteration cap (working-set changes). Default 1000.
    pub max_iter: usize,
    /// A constraint counts as violated when `(a'U - b) / ||a||` exceeds this times the KKT
    /// scale `max(1, ||P|| ||U_unc||, ||q||)` (`U_unc = -P^{-1} q`), the scale in which the
    /// rounding of `U` grows. Default `eps^0.75` in `f64` (1.8e-12), `8 eps` in `f32` (9.5e-7).
    pub primal_tol: T,
    /// A multiplier of the working set blocks (is dropped) when below `-dual_tol`. Default
    /// as `primal_tol`.
    pub dual_tol: T,
    /// A new constraint is linearly dependent on the working set when its Gram pivot is not
    /// above `zero_tol ||m||^2`. Default `100 eps` (2.2e-14 in `f64`, 1.2e-5 in `f32`): the
    /// rounding level of the pivot of an exactly dependent row, well below the pivots of
    /// nearly parallel independent rows (which an ill-conditioned `P` produces).
    pub zero_tol: T,
    /// A solve ends [`Solved`](crate::solver::SolveStatus::Solved) only when every bound and
    /// row holds in its own scale: `(a'U - b) / ||a|| <= feasibility_tol max(1, |b| / ||a||,
    /// ||U||_inf)`; otherwise it is a
    /// [`NumericalError`](crate::solver::SolveStatus::NumericalError) (a gradient of 1e20
    /// leaves rounding of the order of the answer, which the KKT scale of `primal_tol`
    /// accepts). Default `sqrt(eps)` (1.5e-8 in `f64`, 3.5e-4 in `f32`).
    pub feasibility_tol: T,
    /// The Hessian is rejected when a Cholesky pivot is not above `pd_tol max_j P[j, j]`.
    /// Default `100 eps`.
    pub pd_tol: T,
    /// Most iterative-refinement steps on the final working set (each `~3 n^2` flops).
    /// Default 1. A step is taken only when the working set's residuals, weighted by
    /// `max(1, |lambda|)`, exceed `refine_tol` times the KKT scale
    /// `max(1, ||P|| ||U||, ||q||)` (an `O(k + n)` test): on well-conditioned problems the
    /// direct answer already passes, on ill-conditioned ones (condition 1e6) one step brings
    /// the certificate back under `1e-10`.
    pub refine_steps: u8,
    /// See [`refine_steps`](Self::refine_steps). Default as `primal_tol`.
    pub refine_tol: T,
    /// Poll the time-limit hook every this many iterations (0: never). Default 4.
    pub time_poll: usize,
    /// Use the AVX2 kernels where the CPU has them (x86-64 with `std` only). Default true.
    pub simd: bool,
    /// Check the dense rows (each costs its span) only in iterations where no bound or
    /// input row is violated: the constraint added is then the most violated of the cheap
    /// ones rather than of all (the dual method converges with any violated choice; the
    /// final check always covers every row). Default false: on the corridor QPs it saved
    /// scans but took more iterations (14 instead of 8 at H = 20).
    pub dense_last: bool,
    /// Time cap in seconds, polled every `time_poll` iterations; 0 disables it (the default,
    /// so that the same inputs give the same iterations: the simulator and the default run
    /// keep it off). Needs a clock (`QpSolver::set_clock`; with `std` the default one).
    pub time_limit: f64,
    /// Measure the wall time of each solve (with a clock). Default true.
    pub measure_time: bool,
}

impl<T: Real> Default for DualSettings<T> {
    fn default() -> Self {
        let eps = T::EPSILON;
        // f64: eps^0.75. f32: 8 eps, because eps^0.75 (6.4e-6) of a KKT scale of 100 already
        // lets U drift by 1e-3 where the gradient is large (tests/engine/f32.rs).
        let tol = if eps.to_f64() > 1e-10 {
            T::from_f64(8.0) * eps
        } else {
            eps.sqrt() * eps.sqrt().sqrt()
        };
        Self {
            max_iter: 1000,
            primal_tol: tol,
            dual_tol: tol,
            feasibility_tol: eps.sqrt(),
            zero_tol: T::from_f64(100.0) * eps,
            pd_tol: T::from_f64(100.0) * eps,
            refine_steps: 1,
            refine_tol: tol,
            time_poll: 4,
            simd: true,
            dense_last: false,
            time_limit: 0.0,
            measure_time: true,
        }
    }
}

impl<T: Real> DualSettings<T> {
    /// Checks every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), BadSetting> {
        require(
            self.max_iter >= 1,
            "max_iter",
            self.max_iter as f64,
            "must be >= 1",
        )?;
        let ok = |x: T| x.is_finite() && x >= T::ZERO;
        for (name, x) in [
            ("primal_tol", self.primal_tol),
            ("dual_tol", self.dual_tol),
            ("refine_tol", self.refine_tol),
            ("feasibility_tol", self.feasibility_tol),
        ] {
            require(ok(x), name, x.to_f64(), "must be finite and >= 0")?;
        }
        for (name, x) in [("zero_tol", self.zero_tol), ("pd_tol", self.pd_tol)] {
            require(ok(x) && x < T::ONE, name, x.to_f64(), "must be in [0, 1)")?;
        }
        non_negative("time_limit", self.time_limit)
    }
}

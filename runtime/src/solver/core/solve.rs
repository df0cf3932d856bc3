//! The solve: preparing the algorithm, solving from a start, finishing the report.

use super::*;

impl<
        A: Algorithm<NX, NU, T>,
        const NX: usize,
        const NU: usize,
        T: Real,
        B: AsRef<[T]> + AsMut<[T]>,
        I: AsRef<[u16]> + AsMut<[u16]>,
    > QpSolver<A, NX, NU, T, B, I>
{
    pub(super) fn prepare(&mut self) -> Result<(), SetupError> {
        let (_, alg, mut ctx) = self.split();
        alg.prepare(&mut ctx)?;
        self.ready = true;
        Ok(())
    }

    /// Builds the gradient for `x0`, references `refs` (`r_1..r_H`), input references and
    /// the input applied last, then iterates from `warm`.
    ///
    /// # Allocation
    /// None.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    pub fn solve_flat(
        &mut self,
        x0: &[T],
        refs: &[T],
        u_ref: &[T],
        u_prev: Option<&[T]>,
        warm: WarmStart<'_, T>,
    ) -> SolveInfo<T> {
        if !self.ready || self.raw_mode {
            return SolveInfo::not_set_up();
        }
        let watch = Stopwatch::start(
            self.clock,
            self.alg.settings().measure_time() || self.alg.settings().time_limit() > 0.0,
        );
        if x0
            .iter()
            .chain(refs)
            .chain(u_ref)
            .chain(u_prev.unwrap_or(&[]))
            .any(|x| !x.is_finite())
        {
            return SolveInfo::with_status(SolveStatus::NumericalError);
        }
        let d = self.dims;
        let (cond, alg, mut ctx) = self.split();
        let c0 = cond.gradient(&mut ctx.cv, x0, refs, u_ref, u_prev, ctx.q);
        // State rows: f_i - F_i xbar_i, a difference that is rounding noise (a state on the
        // boundary of its row) snapped to zero, so that a row of noise coefficients (see
        // `condensed_state_row`) does not read as violated.
        let eps = T::from_f64(64.0) * T::EPSILON;
        for i in 1..=d.horizon {
            let xb = ctx.cv.xbar[i];
            for k in 0..d.state_rows {
                let r = (i - 1) * d.state_rows + k;
                let f = ctx.st_f[r];
                let mut fx = T::ZERO;
                let mut mag = ctx.st_b[r].abs();
                for c in 0..NX {
                    fx += f[c] * xb[c];
                    mag += (f[c] * xb[c]).abs();
                }
                let rhs = ctx.st_b[r] - fx;
                ctx.st_rhs[r] = if rhs.is_finite() && rhs.abs() <= eps * mag {
                    T::ZERO
                } else {
                    rhs
                };
            }
        }
        let info = alg.iterate(&mut ctx, warm, Some(u_ref), &watch);
        self.c0 = c0;
        self.finish(info, &watch)
    }

    /// Solves the QP loaded by [`QpSolver::load_qp`]; `Cold` starts from zero, projected.
    ///
    /// # Allocation
    /// None.
    pub fn solve_qp(&mut self, warm: WarmStart<'_, T>) -> SolveInfo<T> {
        if !self.ready || !self.raw_mode {
            return SolveInfo::not_set_up();
        }
        let watch = Stopwatch::start(
            self.clock,
            self.alg.settings().measure_time() || self.alg.settings().time_limit() > 0.0,
        );
        let (_, alg, mut ctx) = self.split();
        let info = alg.iterate(&mut ctx, warm, None, &watch);
        self.finish(info, &watch)
    }

    pub(super) fn finish(&mut self, mut info: SolveInfo<T>, watch: &Stopwatch) -> SolveInfo<T> {
        info.objective = self.objective_of_solution();
        info.solve_time_s = watch.elapsed();
        info
    }

    /// `0.5 U'PU + q'U + c0` at the solution.
    pub(super) fn objective_of_solution(&mut self) -> T {
        let c0 = self.c0;
        let (_, _, ctx) = self.split();
        symv(ctx.cv.p, ctx.sol, ctx.scratch);
        let mut s = c0;
        for j in 0..ctx.sol.len() {
            s += ctx.sol[j] * (T::HALF * ctx.scratch[j] + ctx.q[j]);
        }
        s
    }
}

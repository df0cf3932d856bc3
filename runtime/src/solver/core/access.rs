//! What a solve leaves to read: the solution, the QP's terms, residuals and violations.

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
    /// The stacked inputs of the last solve.
    pub fn solution_flat(&self) -> &[T] {
        self.part(Part::Sol)
    }

    /// Drops the stored solution (and the algorithm's warm state), so that `Previous` and
    /// `Shifted` start cold.
    pub fn reset_warm_start(&mut self) {
        self.has_solution = false;
        self.alg.reset();
    }

    /// The linear term `q` of the last solve (or of `load_qp`).
    pub fn linear_term(&self) -> &[T] {
        self.part(Part::Q)
    }

    /// The constant `c0` of the last solve (or of `load_qp`).
    pub fn constant_term(&self) -> T {
        self.c0
    }

    /// The Hessian in use (condensed or loaded), column-major.
    pub fn hessian(&self) -> &[T] {
        self.part(Part::P)
    }

    /// `G_{i,k}`, the sensitivity of `x_i` (i = 1..H) to `u_k` (k < i), of the last model.
    pub fn sensitivity(&self, i: usize, k: usize) -> [[T; NU]; NX] {
        sensitivity_in::<NX, NU, T>(self.part(Part::Gamma), self.dims.horizon, i, k)
    }

    /// The free response `xbar_i` (i = 0..H) of the last solve.
    pub fn free_response(&self, i: usize) -> [T; NX] {
        core::array::from_fn(|r| self.part(Part::Xbar)[i * NX + r])
    }

    /// Whether a model or QP is loaded and prepared.
    pub fn is_ready(&self) -> bool {
        self.ready
    }

    /// The natural KKT residual `||U - proj(U - (P U + q))||_inf` of the input set at the
    /// solution (state rows not included).
    ///
    /// # Allocation
    /// None.
    pub fn kkt_residual(&mut self) -> T {
        let (_, _, ctx) = self.split();
        let n = ctx.sol.len();
        symv(ctx.cv.p, ctx.sol, ctx.scratch);
        for j in 0..n {
            ctx.scratch[j] = ctx.sol[j] - (ctx.scratch[j] + ctx.q[j]);
        }
        ctx.inputs.project_all(ctx.scratch);
        let mut r = T::ZERO;
        for j in 0..n {
            r = r.max((ctx.sol[j] - ctx.scratch[j]).abs());
        }
        r
    }

    /// Projects stacked inputs `u` (length `NU H`) onto the input set, in place.
    ///
    /// # Panics
    /// When `u` has another length.
    pub fn project_inputs(&self, u: &mut [T]) {
        assert_eq!(u.len(), self.dims.n());
        for (i, ui) in u.chunks_exact_mut(NU).enumerate() {
            self.input_set(i).project(ui);
        }
    }

    /// Largest violation of the input set by the solution.
    pub fn max_violation(&self) -> T {
        let sol = self.solution_flat();
        (0..self.dims.horizon)
            .map(|i| self.input_set(i).violation(&sol[i * NU..(i + 1) * NU]))
            .fold(T::ZERO, |a, b| a.max(b))
    }

    /// Largest violation of the state rows by the predicted states of the solution
    /// (condensed model), 0 when all hold.
    pub fn max_state_violation(&self) -> T {
        let d = self.dims;
        let sol = self.solution_flat();
        let st_f = self.part(Part::F);
        let st_b = self.part(Part::FRhs);
        let mut worst = T::ZERO;
        for i in 1..=d.horizon {
            let mut x = self.free_response(i);
            for j in 0..i {
                let g = self.sensitivity(i, j);
                for r in 0..NX {
                    for c in 0..NU {
                        x[r] += g[r][c] * sol[j * NU + c];
                    }
                }
            }
            for k in 0..d.state_rows {
                let r = (i - 1) * d.state_rows + k;
                let mut fx = T::ZERO;
                for c in 0..NX {
                    fx += st_f[r * NX + c] * x[c];
                }
                worst = worst.max(fx - st_b[r]);
            }
        }
        worst
    }

    /// `max |v_i|`, for tests.
    #[doc(hidden)]
    pub fn inf_norm(v: &[T]) -> T {
        inf_norm(v)
    }
}

//! The checks of an answer: the KKT residuals of the last solution (the exactness certificate),
//! the bounds and rows in their own scale before a solve is called solved, and the objective
//! evaluated directly where the dual form cancels.

use super::*;

impl<T: Real, B: AsRef<[T]> + AsMut<[T]>, I: AsRef<[u16]> + AsMut<[u16]>> DualQp<T, B, I> {
    /// The KKT residuals of the last solution for the data it was solved with (every
    /// constraint, the true `P`): the exactness certificate. `O(n^2 + rows n)`.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    ///
    /// # Allocation
    /// None.
    pub fn kkt_residual(&mut self, q: &[T], lb: &[T], ub: &[T], h: &[T], b: &[T]) -> Kkt<T> {
        let lay = self.layout;
        let (n, nu, mi) = (lay.n, lay.nu, lay.input_rows);
        let ni = lay.total_input_rows();
        assert!(q.len() == n && lb.len() == n && ub.len() == n);
        assert!(h.len() == ni && b.len() == lay.dense_rows);
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        kernels::symv_lower::<T, false>(w.p, n, w.u, w.tmp);
        let mut primal = T::ZERO;
        let mut dual = T::ZERO;
        let mut comp = T::ZERO;
        for j in 0..n {
            w.tmp[j] += q[j] + w.mult[j];
            let (uj, lj) = (w.u[j], w.mult[j]);
            primal = primal.max(uj - ub[j]).max(lb[j] - uj);
            // The upper bound's multiplier is the positive part, the lower's the negative.
            if lj > T::ZERO {
                comp = comp.max((lj * (uj - ub[j])).abs());
            } else if lj < T::ZERO {
                comp = comp.max((lj * (lb[j] - uj)).abs());
            }
        }
        for s in 0..lay.stages {
            for r in 0..mi {
                let i = s * mi + r;
                let g = &w.gin[i * nu..(i + 1) * nu];
                let li = w.mult[n + i];
                let mut a = T::ZERO;
                for c in 0..nu {
                    a += g[c] * w.u[s * nu + c];
                    w.tmp[s * nu + c] += g[c] * li;
                }
                let v = a - h[i];
                primal = primal.max(v);
                dual = dual.max(-li);
                if li != T::ZERO {
                    comp = comp.max((li * v).abs());
                }
            }
        }
        for k in 0..lay.dense_rows {
            let row = &w.ad[k * n..(k + 1) * n];
            let li = w.mult[n + ni + k];
            let v = dot::<T, false>(row, w.u) - b[k];
            axpy::<T, false>(li, row, w.tmp);
            primal = primal.max(v);
            dual = dual.max(-li);
            if li != T::ZERO {
                comp = comp.max((li * v).abs());
            }
        }
        // ||P||_inf from the lower triangle: row i sums P[i, ..=i] and P[i+1.., i].
        w.y.fill(T::ZERO);
        for j in 0..n {
            for i in j..n {
                let a = w.p[j * n + i].abs();
                w.y[i] += a;
                if i > j {
                    w.y[j] += a;
                }
            }
        }
        let pnorm = kernels::inf_norm(w.y);
        let scale = T::ONE
            .max(pnorm * kernels::inf_norm(w.u))
            .max(kernels::inf_norm(q));
        Kkt {
            stationarity: kernels::inf_norm(w.tmp),
            primal,
            dual,
            complementarity: comp,
            scale,
        }
    }
}

impl<T: Real> Ctx<'_, T> {
    /// After [`most_violated`](Self::most_violated) found nothing to add: whether a bound or
    /// row is broken beyond [`DualSettings::feasibility_tol`] in its own scale, from the
    /// violations it left in the buffer (`(a'U - b) / ||a||`). The KKT scale of `primal_tol`
    /// grows with `||q||`; a row's own scale does not.
    #[inline(always)]
    pub(super) fn breaks_a_row(&self, data: &Data<T>) -> bool {
        let lay = self.lay;
        let n = lay.n;
        let ni = lay.total_input_rows();
        let w = &self.w;
        let tol = self.set.feasibility_tol;
        let unorm = T::ONE.max(kernels::inf_norm(w.u));
        let (vu, rest) = w.viol.split_at(n);
        let (vl, rest) = rest.split_at(n);
        let (vi, vd) = rest.split_at(ni);
        let over = |v: T, rhs: T| v > tol * unorm.max(rhs.abs());
        for j in 0..n {
            if over(vu[j], data.ub[j]) || over(vl[j], data.lb[j]) {
                return true;
            }
        }
        for i in 0..ni {
            if data.h[i].is_finite() && over(vi[i], data.h[i] * w.gin_inv[i]) {
                return true;
            }
        }
        // Called only when that pass's worst violation was within `ptol`, so it did not skip
        // the dense rows (`dense_last`): their violations are in the buffer too.
        for k in 0..lay.dense_rows {
            if data.b[k].is_finite() && over(vd[k], data.b[k] * w.ad_inv[k]) {
                return true;
            }
        }
        false
    }
}

/// `0.5 U'PU + q'U` from the lower triangle of `P` (column-major `n x n`).
pub(super) fn direct_objective<T: Real>(p: &[T], q: &[T], u: &[T]) -> T {
    let n = u.len();
    let mut quad = T::ZERO;
    for j in 0..n {
        let col = &p[j * n..(j + 1) * n];
        let mut off = T::ZERO;
        for i in j + 1..n {
            off += col[i] * u[i];
        }
        quad += u[j] * (T::HALF * col[j] * u[j] + off);
    }
    quad + q.iter().zip(u).fold(T::ZERO, |s, (a, b)| s + *a * *b)
}

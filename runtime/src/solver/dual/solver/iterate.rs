//! One solve's iteration: the multipliers and the primal point, the most violated row, the
//! singular direction, the refinement, the data checks, the run and its end.

use super::*;

impl<'a, T: Real> Ctx<'a, T> {
    /// Index of a code in the fixed numbering (the bound's variable for either side).
    #[inline(always)]
    pub(super) fn idx(code: u16) -> usize {
        (code & !LOWER) as usize
    }

    /// Right-hand side of the (signed) row `code`: `a'U <= b`, lower bounds as `-U[j] <= -lb[j]`.
    #[inline(always)]
    pub(super) fn rhs<const F: bool>(&self, data: &Data<T>, code: u16) -> T {
        let n = self.lay.n;
        let ni = self.lay.total_input_rows();
        let i = Self::idx(code);
        if i < n {
            if code & LOWER != 0 {
                -data.lb[i]
            } else {
                data.ub[i]
            }
        } else if i < n + ni {
            data.h[i - n]
        } else {
            data.b[i - n - ni]
        }
    }

    /// `w0 = -L^{-1} q` and the unconstrained minimiser `L'^{-1} w0`, recomputed only when
    /// `q` differs from the last one. Returns whether it changed.
    #[inline(always)]
    pub(super) fn set_q<const F: bool>(&mut self, q: &[T]) -> bool {
        let w = &mut self.w;
        // q is finite here (check_data), so a branch-free compare is exact.
        if self.st.q_ok && !w.qc.iter().zip(q).fold(false, |d, (a, b)| d | (a != b)) {
            return false;
        }
        w.qc.copy_from_slice(q);
        for (w0, &qi) in w.w0.iter_mut().zip(q) {
            *w0 = -qi;
        }
        kernels::forward::<T, F>(w.l, w.linv, self.lay.n, w.w0, 0);
        w.uunc.copy_from_slice(w.w0);
        kernels::backward::<T, F>(w.lr, w.linv, self.lay.n, w.uunc);
        // Rounding in U grows like eps ||P^{-1}|| ||P|| ||U||: the threshold follows the
        // scale the KKT certificate is measured in.
        let scale = T::ONE
            .max(self.st.pnorm * kernels::inf_norm(w.uunc))
            .max(kernels::inf_norm(q));
        self.st.scale = scale;
        self.st.ptol = self.set.primal_tol * scale;
        self.st.w0sq = dot::<T, F>(w.w0, w.w0);
        self.st.qnorm = kernels::inf_norm(q);
        self.st.q_ok = true;
        true
    }

    /// Empties the working set.
    #[inline(always)]
    pub(super) fn reset<const F: bool>(&mut self) {
        let w = &mut self.w;
        for i in 0..self.st.nact {
            w.state[Self::idx(w.ws[i])] = 0;
        }
        for (i, f) in w.free.iter_mut().enumerate() {
            *f = i as u16;
        }
        self.st.nact = 0;
        self.st.sing = NONE;
        self.st.reuse = 0;
    }

    /// Equality-constrained multipliers of the working set into `lams`.
    #[inline(always)]
    pub(super) fn lambda_star<const F: bool>(&mut self) {
        let k = self.st.nact;
        let w = &mut self.w;
        for i in self.st.reuse..k {
            let s = dot::<T, F>(&w.ldl[ldl::row(i)..ldl::row(i) + i], &w.xl[..i]);
            w.xl[i] = -w.dv[i] - s;
        }
        self.st.reuse = k;
        for i in 0..k {
            w.lams[i] = w.xl[i] / w.d[i];
        }
        ldl::back(w.ldl, k, w.lams);
    }

    /// `U = U_unc - sum_i lambda_i z_i`: `k` axpy sweeps, no triangular solve.
    #[inline(always)]
    pub(super) fn primal<const F: bool>(&mut self) {
        let n = self.lay.n;
        let w = &mut self.w;
        w.u.copy_from_slice(w.uunc);
        for i in 0..self.st.nact {
            let li = w.lam[i];
            if li != T::ZERO {
                let sl = w.slot[i] as usize;
                axpy::<T, F>(-li, &w.z[sl * n..(sl + 1) * n], w.u);
            }
        }
    }

    /// The most violated constraint outside the working set (normalised violation above
    /// the threshold), or `NO_CODE`; and the largest normalised violation of any constraint
    /// (the working set's included).
    ///
    /// A branch-free pass writes every violation to a buffer and finds the largest; only when
    /// it exceeds the threshold does a second pass look, in the buffer, for the worst
    /// constraint outside the working set.
    #[inline(always)]
    pub(super) fn most_violated<const F: bool>(&mut self, data: &Data<T>) -> (u16, T) {
        let lay = self.lay;
        let (n, nu, mi) = (lay.n, lay.nu, lay.input_rows);
        let ni = lay.total_input_rows();
        let w = &mut self.w;
        // The threshold follows the current iterate's scale (as the KKT certificate does):
        // the unconstrained minimiser's, which `set_q` starts from, can be huge when P is
        // nearly singular and would accept a bounded iterate that violates its rows.
        let tol = self.set.primal_tol
            * T::ONE
                .max(self.st.pnorm * kernels::inf_norm(w.u))
                .max(self.st.qnorm);
        self.st.ptol = tol;
        let (vu, rest) = w.viol.split_at_mut(n);
        let (vl, rest) = rest.split_at_mut(n);
        let (vi, vd) = rest.split_at_mut(ni);
        // Elementwise first (no loop-carried dependency), the maximum after.
        for j in 0..n {
            let uj = w.u[j];
            vu[j] = uj - data.ub[j];
            vl[j] = data.lb[j] - uj;
        }
        match nu {
            1 => input_viol::<T, 1>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            2 => input_viol::<T, 2>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            3 => input_viol::<T, 3>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            4 => input_viol::<T, 4>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            _ => input_viol_dyn::<T, F>(w.u, w.gin, w.gin_inv, data.h, nu, mi, vi),
        }
        let mut worst = kernels::max0(vu).max(kernels::max0(vl));
        let wi = kernels::max0(vi);
        if wi > worst {
            worst = wi;
        }
        // Dense rows cost their span each; when a bound or input row is violated already,
        // that one is added and the dense rows wait for an iteration without one.
        let skip_dense = self.set.dense_last && worst > tol;
        let nd = lay.dense_rows;
        if !skip_dense && nd > 0 {
            // A U by column sweeps over the column-major copy (column j is nonzero from row
            // cstart[j] on: the tail of the rows of later stages when A is condensed).
            for (v, &b) in vd.iter_mut().zip(data.b) {
                *v = -b;
            }
            for j in 0..n {
                let uj = w.u[j];
                let s = w.cstart[j] as usize;
                if uj != T::ZERO && s < nd {
                    axpy::<T, F>(uj, &w.at[j * nd + s..(j + 1) * nd], &mut vd[s..]);
                }
            }
            for (v, &inv) in vd.iter_mut().zip(w.ad_inv.iter()) {
                *v *= inv;
            }
            let wd = kernels::max0(vd);
            if wd > worst {
                worst = wd;
            }
        }
        if !(worst > tol) {
            return (NO_CODE, worst);
        }
        // Pass 2: the worst constraint outside the working set, from the buffer.
        let mut best = tol;
        let mut code = NO_CODE;
        let state = &w.state[..n + ni + lay.dense_rows];
        for j in 0..n {
            if vu[j] > best && state[j] == 0 {
                best = vu[j];
                code = j as u16;
            }
            if vl[j] > best && state[j] == 0 {
                best = vl[j];
                code = j as u16 | LOWER;
            }
        }
        let (si, sd) = state[n..].split_at(ni);
        for i in 0..ni {
            if vi[i] > best && si[i] == 0 {
                best = vi[i];
                code = (n + i) as u16;
            }
        }
        if !skip_dense {
            for k in 0..lay.dense_rows {
                if vd[k] > best && sd[k] == 0 {
                    best = vd[k];
                    code = (n + ni + k) as u16;
                }
            }
        }
        (code, worst)
    }

    /// The null-space step of a dependent last row into `lams[..=sing]`.
    #[inline(always)]
    pub(super) fn singular_direction<const F: bool>(&mut self) {
        let s = self.st.sing;
        let w = &mut self.w;
        let base = ldl::row(s);
        for i in 0..s {
            w.lams[i] = -w.ldl[base + i];
        }
        ldl::back(w.ldl, s, w.lams);
        w.lams[s] = T::ONE;
    }

    /// Whether the working set's residuals, weighted by their multipliers, are large enough
    /// against the KKT scale `max(1, ||P|| ||U||, ||q||)` to refine: `O(n + k nu)` (dense
    /// rows: their spans).
    #[inline(always)]
    pub(super) fn needs_refinement<const F: bool>(&self, data: &Data<T>) -> bool {
        let lay = self.lay;
        let (n, nu) = (lay.n, lay.nu);
        let ni = lay.total_input_rows();
        let w = &self.w;
        let scale = T::ONE
            .max(self.st.pnorm * kernels::inf_norm(w.u))
            .max(self.st.qnorm);
        let mut worst = T::ZERO;
        for i in 0..self.st.nact {
            let code = w.ws[i];
            let idx = Self::idx(code);
            let r = if idx < n {
                if code & LOWER != 0 {
                    data.lb[idx] - w.u[idx]
                } else {
                    w.u[idx] - data.ub[idx]
                }
            } else if idx < n + ni {
                let rr = idx - n;
                let s = (rr / lay.input_rows) * nu;
                let g = &w.gin[rr * nu..(rr + 1) * nu];
                let mut a = T::ZERO;
                for c in 0..nu {
                    a += g[c] * w.u[s + c];
                }
                a - data.h[rr]
            } else {
                let k = idx - n - ni;
                let (a0, b0) = (w.span[2 * k] as usize, w.span[2 * k + 1] as usize);
                dot::<T, F>(&w.ad[k * n + a0..k * n + b0], &w.u[a0..b0]) - data.b[k]
            };
            worst = worst.max(r.abs() * T::ONE.max(w.lam[i].abs()));
        }
        !(worst <= self.set.refine_tol * scale)
    }

    /// One step of iterative refinement of the KKT system of the working set.
    #[inline(always)]
    pub(super) fn refine<const F: bool>(&mut self, data: &Data<T>) {
        let lay = self.lay;
        let (n, nu) = (lay.n, lay.nu);
        let ni = lay.total_input_rows();
        let k = self.st.nact;
        let w = &mut self.w;
        // r1 = P U + q + A_W' lambda (into tmp); r2 = A_W U - b_W (into gcol).
        kernels::symv_lower::<T, F>(w.p, n, w.u, w.tmp);
        for j in 0..n {
            w.tmp[j] += data.q[j];
        }
        for i in 0..k {
            let code = w.ws[i];
            let idx = Self::idx(code);
            let li = w.lam[i];
            let (ax, b);
            if idx < n {
                let sgn = if code & LOWER != 0 { -T::ONE } else { T::ONE };
                w.tmp[idx] += sgn * li;
                ax = sgn * w.u[idx];
                b = if code & LOWER != 0 {
                    -data.lb[idx]
                } else {
                    data.ub[idx]
                };
            } else if idx < n + ni {
                let r = idx - n;
                let s = (r / lay.input_rows) * nu;
                let g = &w.gin[r * nu..(r + 1) * nu];
                let mut a = T::ZERO;
                for c in 0..nu {
                    w.tmp[s + c] += g[c] * li;
                    a += g[c] * w.u[s + c];
                }
                ax = a;
                b = data.h[r];
            } else {
                let kk = idx - n - ni;
                let (a0, b0) = (w.span[2 * kk] as usize, w.span[2 * kk + 1] as usize);
                let row = &w.ad[kk * n + a0..kk * n + b0];
                axpy::<T, F>(li, row, &mut w.tmp[a0..b0]);
                ax = dot::<T, F>(row, &w.u[a0..b0]);
                b = data.b[kk];
            }
            w.gcol[i] = ax - b;
        }
        // s = L^{-1} r1; G dlam = r2 - M s; t = s + M' dlam; dU = -L'^{-1} t.
        kernels::forward::<T, F>(w.l, w.linv, n, w.tmp, 0);
        for i in 0..k {
            let s = w.start[i] as usize;
            let sl = w.slot[i] as usize;
            w.gcol[i] -= dot::<T, F>(&w.m[sl * n + s..(sl + 1) * n], &w.tmp[s..n]);
        }
        ldl::solve(w.ldl, w.d, k, w.gcol);
        for i in 0..k {
            let s = w.start[i] as usize;
            let sl = w.slot[i] as usize;
            axpy::<T, F>(w.gcol[i], &w.m[sl * n + s..(sl + 1) * n], &mut w.tmp[s..n]);
            w.lam[i] += w.gcol[i];
        }
        kernels::backward::<T, F>(w.lr, w.linv, n, w.tmp);
        for j in 0..n {
            w.u[j] -= w.tmp[j];
        }
    }

    /// Checks the data of a solve (branch-free first, to locate a problem only when there
    /// is one); `Some(status)` when it cannot go on.
    #[inline(always)]
    pub(super) fn check_data<const F: bool>(&mut self, data: &Data<T>) -> Option<Status> {
        if !self.st.hessian_ok {
            return Some(Status::NumericalError);
        }
        let mut bad = false;
        for &x in data.q {
            bad |= !x.is_finite();
        }
        let mut crossed = false;
        for (&lo, &hi) in data.lb.iter().zip(data.ub) {
            bad |= lo.is_nan() | hi.is_nan() | (lo == T::INFINITY) | (hi == T::NEG_INFINITY);
            crossed |= lo > hi;
        }
        for &x in data.h {
            bad |= x.is_nan() | (x == T::NEG_INFINITY);
        }
        for &x in data.b {
            bad |= x.is_nan() | (x == T::NEG_INFINITY);
        }
        if bad {
            return Some(Status::NumericalError);
        }
        if crossed {
            let j = data
                .lb
                .iter()
                .zip(data.ub)
                .position(|(lo, hi)| lo > hi)
                .unwrap_or(0);
            self.w.infeas[0] = j as u16 | LOWER;
            self.w.infeas[1] = j as u16;
            self.st.ninfeas = 2;
            return Some(Status::Infeasible);
        }
        None
    }

    /// The whole solve.
    #[inline(always)]
    pub(super) fn run<const F: bool>(
        &mut self,
        data: &Data<T>,
        start: Start,
        time_up: &mut dyn FnMut() -> bool,
    ) -> Info<T> {
        let n = self.lay.n;
        self.st.ninfeas = 0;
        if let Some(status) = self.check_data::<F>(data) {
            return self.finish::<F>(status, 0, T::ZERO);
        }
        let q_changed = self.set_q::<F>(data.q);
        match start {
            Start::Cold => self.reset::<F>(),
            Start::Warm(codes) => {
                self.reset::<F>();
                let count = codes.len().min(self.w.pending.len());
                self.w.pending[..count].copy_from_slice(&codes[..count]);
                self.w.lams[..count].fill(T::ZERO);
                self.rebuild::<F>(count, data);
            }
            Start::Pending(count) => {
                self.reset::<F>();
                let count = count.min(self.w.pending.len());
                self.w.lams[..count].fill(T::ZERO);
                self.rebuild::<F>(count, data);
            }
            Start::Hot => {
                let mut rebuild = !self.st.factor_ok;
                if !rebuild {
                    for i in 0..self.st.nact {
                        if q_changed {
                            let s = self.w.start[i] as usize;
                            let sl = self.w.slot[i] as usize;
                            self.w.e[i] =
                                dot::<T, F>(&self.w.m[sl * n + s..(sl + 1) * n], &self.w.w0[s..]);
                        }
                        let b = self.rhs::<F>(data, self.w.ws[i]);
                        self.w.dv[i] = b - self.w.e[i];
                        rebuild |= !b.is_finite();
                    }
                    rebuild |= self.st.sing != NONE;
                }
                if rebuild {
                    let count = self.st.nact;
                    for i in 0..count {
                        self.w.pending[i] = self.w.ws[i];
                        self.w.lams[i] = self.w.lam[i];
                    }
                    self.reset::<F>();
                    self.rebuild::<F>(count, data);
                }
            }
        }
        self.st.factor_ok = true;
        self.st.reuse = 0;

        let set = *self.set;
        let mut refine_left = set.refine_steps;
        let mut iter = 0;
        let mut worst = T::ZERO;
        let status = loop {
            if iter >= set.max_iter {
                break Status::MaxIterations(Iterate::Raw);
            }
            if set.time_poll > 0 && iter > 0 && iter % set.time_poll == 0 && time_up() {
                break Status::MaxTime(Iterate::Raw);
            }
            iter += 1;
            let k = self.st.nact;
            if self.st.sing == NONE {
                self.lambda_star::<F>();
                let w = &mut self.w;
                let mut alpha = T::INFINITY;
                let mut rm = NONE;
                for i in 0..k {
                    let ls = w.lams[i];
                    if ls < -set.dual_tol {
                        let li = w.lam[i].max(T::ZERO);
                        let a = li / (li - ls);
                        if a < alpha {
                            alpha = a;
                            rm = i;
                        }
                    }
                }
                if rm != NONE {
                    for i in 0..k {
                        w.lam[i] += alpha * (w.lams[i] - w.lam[i]);
                    }
                    self.remove::<F>(rm);
                    continue;
                }
                w.lam[..k].copy_from_slice(&w.lams[..k]);
                self.primal::<F>();
                let (mut code, v) = self.most_violated::<F>(data);
                worst = v;
                if code == NO_CODE && refine_left > 0 && self.needs_refinement::<F>(data) {
                    refine_left -= 1;
                    self.refine::<F>(data);
                    (code, worst) = self.most_violated::<F>(data);
                }
                if code == NO_CODE {
                    // No row outside the working set is violated. A violated row inside it
                    // means the working set's factor has lost its accuracy (nearly dependent
                    // rows that the singularity test let through): not a solution.
                    break if worst > self.st.ptol || self.breaks_a_row(data) {
                        Status::NumericalError
                    } else {
                        Status::Solved
                    };
                }
                self.add::<F>(code, T::ZERO, data);
            } else {
                self.singular_direction::<F>();
                let s = self.st.sing;
                let w = &mut self.w;
                let mut alpha = T::INFINITY;
                let mut rm = NONE;
                for i in 0..s {
                    let p = w.lams[i];
                    if p < -set.dual_tol {
                        let a = w.lam[i].max(T::ZERO) / -p;
                        if a < alpha {
                            alpha = a;
                            rm = i;
                        }
                    }
                }
                if rm == NONE {
                    let mut c = 0;
                    for i in 0..s {
                        if w.lams[i] > set.dual_tol {
                            w.infeas[c] = w.ws[i];
                            c += 1;
                        }
                    }
                    w.infeas[c] = w.ws[s];
                    self.st.ninfeas = c + 1;
                    break Status::Infeasible;
                }
                for i in 0..=s {
                    w.lam[i] += alpha * w.lams[i];
                }
                w.lam[rm] = T::ZERO;
                self.remove::<F>(rm);
            }
        };
        self.finish::<F>(status, iter, worst)
    }

    /// Objective, multipliers and the info of a finished solve.
    #[inline(always)]
    pub(super) fn finish<const F: bool>(
        &mut self,
        mut status: Status,
        iterations: usize,
        worst: T,
    ) -> Info<T> {
        let k = self.st.nact;
        let mut objective = T::NAN;
        let mut primal_residual = T::ZERO;
        let mut dual_residual = T::ZERO;
        if status == Status::Solved {
            // At the solution lambda solves G lambda = -d, so 0.5 U'PU + q'U equals the dual
            // objective -0.5 (||w0||^2 + lambda'd): O(k) instead of O(n k).
            let w = &mut self.w;
            let k = self.st.nact;
            let ld = dot::<T, F>(&w.lam[..k], &w.dv[..k]);
            objective = -T::HALF * (self.st.w0sq + ld);
            // The dual form cancels terms of the size of ||w0||^2: where their rounding is
            // not small beside the objective (a gradient of 1e20), evaluate it directly.
            let big = self.st.w0sq.abs().max(ld.abs());
            if T::from_f64(16.0) * T::EPSILON * big
                > T::from_f64(1e-12) * (T::ONE + objective.abs())
            {
                objective = super::kkt::direct_objective(w.p, w.qc, w.u);
            }
            let finite = w.u.iter().fold(true, |f, x| f & x.is_finite());
            if !objective.is_finite() || !finite {
                status = Status::NumericalError;
                objective = T::NAN;
            }
        }
        if status == Status::Solved {
            let w = &mut self.w;
            w.mult.fill(T::ZERO);
            for i in 0..k {
                let code = w.ws[i];
                let li = w.lam[i];
                dual_residual = dual_residual.max(-li);
                let idx = Self::idx(code);
                if code & LOWER != 0 {
                    w.mult[idx] -= li;
                } else {
                    w.mult[idx] += li;
                }
            }
            primal_residual = worst;
        }
        let info = Info {
            status,
            iterations,
            qp_iterations: iterations,
            objective,
            primal_residual,
            dual_residual,
            solve_time_s: 0.0,
            active: k,
        };
        self.st.info = info;
        info
    }
}

/// Normalised violations `(g'u_s - h) / ||g||` of the input rows into `out`, `NU` inputs
/// and `mi` rows per stage (`NU` a constant, so the row products unroll).
#[inline(always)]
pub(super) fn input_viol<T: Real, const NU: usize>(
    u: &[T],
    gin: &[T],
    inv: &[T],
    h: &[T],
    mi: usize,
    out: &mut [T],
) {
    if mi == 0 {
        return;
    }
    let stages = u
        .chunks_exact(NU)
        .zip(gin.chunks_exact(NU * mi))
        .zip(h.chunks_exact(mi).zip(inv.chunks_exact(mi)));
    for (((us, gs), (hs, is)), os) in stages.zip(out.chunks_exact_mut(mi)) {
        for r in 0..mi {
            let g = &gs[r * NU..r * NU + NU];
            let mut a = T::ZERO;
            for c in 0..NU {
                a += g[c] * us[c];
            }
            os[r] = (a - hs[r]) * is[r];
        }
    }
}

/// [`input_viol`] for any `nu`.
#[inline(always)]
pub(super) fn input_viol_dyn<T: Real, const F: bool>(
    u: &[T],
    gin: &[T],
    inv: &[T],
    h: &[T],
    nu: usize,
    mi: usize,
    out: &mut [T],
) {
    for i in 0..h.len() {
        let s = i / mi;
        let a = dot::<T, F>(&gin[i * nu..(i + 1) * nu], &u[s * nu..(s + 1) * nu]);
        out[i] = (a - h[i]) * inv[i];
    }
}

//! The unicycle NMPC of the paper (`equ:MPC` with `equ:model_trajectory`, and `equ:MPC_new`),
//! solved by Gauss-Newton SQP or real-time iteration on a condensed QP solver.
//!
//! Model: `z_{i+1} = z_i + [cos th_i, 0; sin th_i, 0; 0, 1] u_i dt_i`, `z = (x, y, theta)`,
//! `u = (v, w)`. Each SQP iteration linearises about the current input guess and its
//! rollout, `A_i = I + dt_i [0 0 -v sin th; 0 0 v cos th; 0 0 0]`,
//! `B_i = dt_i [cos th 0; sin th 0; 0 1]`, `c_i = f(zbar_i, ubar_i) - A_i zbar_i - B_i ubar_i`,
//! condenses, solves the QP in the absolute inputs, and takes the full step. A fixed point is a
//! KKT point of the NMPC (Gauss-Newton changes only the Hessian).

use crate::solver::{LtvQp, SetupError, SolveStatus, WarmStart};

/// How many SQP iterations to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NmpcMode {
    /// Iterate until the input step is below `step_tol` or `max_sqp_iter` is reached.
    Sqp,
    /// One linearisation, one QP (real-time iteration).
    RealTimeIteration,
}

/// NMPC settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NmpcSettings {
    /// SQP or RTI. Default SQP.
    pub mode: NmpcMode,
    /// SQP iteration cap. Default 20.
    pub max_sqp_iter: usize,
    /// Stop when the full QP step `||U_qp - U_k||_inf <= step_tol`. Default 1e-9.
    pub step_tol: f64,
    /// Also stop when a full step (line-search factor 1) lowered the cost by at most
    /// `obj_tol (1 + J)`: with Newton's quadratic convergence the remaining decrease is
    /// then of the order of its square. 0 (the default) disables it.
    pub obj_tol: f64,
    /// Backtracking on the nonlinear cost: the step `U_k + a (U_qp - U_k)`, `a = 1, 1/2, ...`,
    /// is taken at the first `a` that lowers `J` (every such point is feasible: the input set
    /// is convex). Default true.
    pub line_search: bool,
    /// Add the second-order terms of the model (`lambda' d2f`) to the Gauss-Newton Hessian:
    /// Newton's quadratic convergence where Gauss-Newton crawls (large residuals at sharp
    /// corners). Falls back to Gauss-Newton for an iteration whose Hessian cannot be used (or
    /// whose Newton step the line search rejects); the next iteration tries Newton again.
    /// Default false.
    pub exact_hessian: bool,
}

impl Default for NmpcSettings {
    fn default() -> Self {
        Self {
            mode: NmpcMode::Sqp,
            max_sqp_iter: 20,
            step_tol: 1e-9,
            obj_tol: 0.0,
            line_search: true,
            exact_hessian: false,
        }
    }
}

/// Where the NMPC starts.
#[derive(Clone, Copy, Debug)]
pub enum NmpcStart<'a> {
    /// From the input references.
    Reference,
    /// From the last solution, shifted by one stage (the receding-horizon warm start).
    Shifted,
    /// From the last solution as it is.
    Previous,
    /// From the given stacked inputs.
    Given(&'a [f64]),
}

/// What an NMPC solve reports.
#[must_use]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NmpcInfo {
    /// `Solved` when the SQP converged (or, for RTI, its one QP solved).
    pub status: SolveStatus,
    /// SQP iterations (QP solves).
    pub sqp_iterations: usize,
    /// QP iterations over all SQP iterations.
    pub qp_iterations: usize,
    /// The nonlinear cost `J` of the returned inputs (rollout of the nonlinear model).
    pub objective: f64,
    /// Last input step `||U_{k+1} - U_k||_inf`.
    pub step: f64,
}

/// The unicycle NMPC over a condensed QP solver `S` with 3 states and 2 inputs.
///
/// # Allocation
/// [`Nmpc::new`] allocates; [`Nmpc::solve`] does not.
pub struct Nmpc<S: LtvQp<3, 2>> {
    qp: S,
    settings: NmpcSettings,
    h: usize,
    u: Vec<f64>,
    z: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    extra: Vec<f64>,
    lam: Vec<f64>,
    u_cand: Vec<f64>,
    z_cand: Vec<f64>,
    has_solution: bool,
}

/// One step of the discrete unicycle.
#[inline]
pub fn unicycle_step(z: &[f64; 3], u: &[f64; 2], dt: f64) -> [f64; 3] {
    [
        z[0] + dt * z[2].cos() * u[0],
        z[1] + dt * z[2].sin() * u[0],
        z[2] + dt * u[1],
    ]
}

impl<S: LtvQp<3, 2>> Nmpc<S> {
    /// Wraps a QP solver.
    ///
    /// # Errors
    /// [`SetupError::BadSetting`] for invalid settings.
    pub fn new(qp: S, settings: NmpcSettings) -> Result<Self, SetupError> {
        if settings.max_sqp_iter == 0 {
            return Err(SetupError::BadSetting {
                name: "max_sqp_iter",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if !(settings.obj_tol.is_finite() && settings.obj_tol >= 0.0) {
            return Err(SetupError::BadSetting {
                name: "obj_tol",
                value: settings.obj_tol,
                reason: "must be finite and >= 0",
            });
        }
        if !(settings.step_tol.is_finite() && settings.step_tol >= 0.0) {
            return Err(SetupError::BadSetting {
                name: "step_tol",
                value: settings.step_tol,
                reason: "must be finite and >= 0",
            });
        }
        let h = qp.horizon();
        Ok(Self {
            qp,
            settings,
            h,
            u: vec![0.0; 2 * h],
            z: vec![0.0; 3 * (h + 1)],
            a: vec![0.0; 9 * h],
            b: vec![0.0; 6 * h],
            c: vec![0.0; 3 * h],
            extra: vec![0.0; 4 * h * h],
            lam: vec![0.0; 3 * (h + 1)],
            u_cand: vec![0.0; 2 * h],
            z_cand: vec![0.0; 3 * (h + 1)],
            has_solution: false,
        })
    }

    /// The QP solver.
    pub fn qp(&self) -> &S {
        &self.qp
    }

    /// The QP solver, mutably (e.g. to set stage scales).
    pub fn qp_mut(&mut self) -> &mut S {
        &mut self.qp
    }

    /// The settings.
    pub fn settings(&self) -> &NmpcSettings {
        &self.settings
    }

    /// Replaces the settings.
    pub fn set_settings(&mut self, settings: NmpcSettings) {
        self.settings = settings;
    }

    /// The horizon.
    pub fn horizon(&self) -> usize {
        self.h
    }

    /// The stacked inputs `u_0..u_{H-1}` of the last solve.
    pub fn inputs(&self) -> &[f64] {
        &self.u
    }

    /// The predicted states `z_0..z_H` (nonlinear rollout) of the last solve.
    pub fn states(&self) -> &[f64] {
        &self.z
    }

    fn rollout(&mut self, z0: &[f64; 3], dt: &[f64]) {
        rollout_into(z0, &self.u, dt, &mut self.z);
    }

    /// The nonlinear cost of the current inputs and rollout (weights and stage scales of the
    /// QP's condenser).
    fn cost(&self, refs: &[f64], u_ref: &[f64], u_prev: Option<&[f64]>) -> f64 {
        self.cost_of(&self.z, &self.u, refs, u_ref, u_prev)
    }

    fn cost_of(
        &self,
        z: &[f64],
        u: &[f64],
        refs: &[f64],
        u_ref: &[f64],
        u_prev: Option<&[f64]>,
    ) -> f64 {
        let cd = self.qp.condenser();
        let w = cd.weights();
        let (qs, rs, ss) = cd.stage_scales();
        let h = self.h;
        let mut j = 0.0;
        for i in 1..=h {
            let m = if i == h { &w.qf } else { &w.q };
            let e = [
                z[3 * i] - refs[3 * (i - 1)],
                z[3 * i + 1] - refs[3 * (i - 1) + 1],
                z[3 * i + 2] - refs[3 * (i - 1) + 2],
            ];
            j += qs[i - 1] * quad3(m, &e);
        }
        for i in 0..h {
            let d = [u[2 * i] - u_ref[2 * i], u[2 * i + 1] - u_ref[2 * i + 1]];
            j += rs[i] * quad2(&w.r, &d);
        }
        for i in 0..h.saturating_sub(1) {
            let d = [u[2 * i + 2] - u[2 * i], u[2 * i + 3] - u[2 * i + 1]];
            j += ss[i] * quad2(&w.s, &d);
        }
        if w.rate_from_previous {
            if let Some(up) = u_prev {
                let d = [u[0] - up[0], u[1] - up[1]];
                j += quad2(&w.s, &d);
            }
        }
        j
    }

    /// The Hessian of `lambda' f` over the stacked inputs, into `self.extra`: at stage `i`,
    /// with costate `lambda_{i+1} = dJ/dz_{i+1}` and `theta_i = theta_0 + sum_{j<i} dt_j w_j`
    /// (linear in `U`, gradient `g_i`), `d2/dtheta2 = -dt v (lx cos + ly sin)` and
    /// `d2/dtheta dv = dt (ly cos - lx sin)` give `a_i g_i g_i' + b_i (g_i e_v' + e_v g_i')`.
    fn second_order_terms(&mut self, refs: &[f64], dt: &[f64]) {
        let h = self.h;
        let n = 2 * h;
        let cd = self.qp.condenser();
        let w = cd.weights();
        let (qs, _, _) = cd.stage_scales();
        // Costates of J (no factor 1/2): lambda_i = 2 Q_i e_i + A_i' lambda_{i+1}.
        let mut lam = [0.0; 3];
        for i in (1..=h).rev() {
            let m = if i == h { &w.qf } else { &w.q };
            let e = [
                self.z[3 * i] - refs[3 * (i - 1)],
                self.z[3 * i + 1] - refs[3 * (i - 1) + 1],
                self.z[3 * i + 2] - refs[3 * (i - 1) + 2],
            ];
            let mut next = [0.0; 3];
            for r in 0..3 {
                next[r] = 2.0 * qs[i - 1] * (m[r][0] * e[0] + m[r][1] * e[1] + m[r][2] * e[2]);
            }
            if i < h {
                // A_i' lambda_{i+1}: A = I + [0 0 a02; 0 0 a12; 0 0 0].
                let a = &self.a[9 * i..9 * i + 9];
                next[0] += lam[0];
                next[1] += lam[1];
                next[2] += a[2] * lam[0] + a[5] * lam[1] + lam[2];
            }
            lam = next;
            self.lam[3 * i..3 * i + 3].copy_from_slice(&lam);
        }
        self.extra.fill(0.0);
        // The (w_j, w_k) entry sums a_i dt_j dt_k over the stages i > max(j, k): a suffix sum
        // of a_i, filled at i = max(j, k) + 1 (O(H^2) instead of O(H^3)).
        let mut sum_a = 0.0;
        for i in (1..h).rev() {
            // Stage i (theta_i depends on w_0..w_{i-1}); stage 0's theta is fixed.
            let (th, v, t) = (self.z[3 * i + 2], self.u[2 * i], dt[i]);
            let (s, c) = th.sin_cos();
            let (lx, ly) = (self.lam[3 * (i + 1)], self.lam[3 * (i + 1) + 1]);
            let a_i = -t * v * (lx * c + ly * s);
            let b_i = t * (ly * c - lx * s);
            sum_a += a_i;
            let cm = 2 * (i - 1) + 1;
            let iv = 2 * i;
            for j in 0..i {
                let cj = 2 * j + 1;
                let ww = sum_a * dt[i - 1] * dt[j];
                self.extra[cm * n + cj] = ww;
                self.extra[cj * n + cm] = ww;
                self.extra[iv * n + cj] = b_i * dt[j];
                self.extra[cj * n + iv] = b_i * dt[j];
            }
        }
    }

    /// Solves the NMPC for the initial pose `z0`, state references `refs` (`r_1..r_H`, 3H),
    /// input references `u_ref` (2H), steps `dt` (H; the tracking controller's first step is
    /// `T*_{k+1} - t`) and the input applied last.
    ///
    /// # Allocation
    /// None.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    pub fn solve(
        &mut self,
        z0: &[f64; 3],
        refs: &[f64],
        u_ref: &[f64],
        dt: &[f64],
        u_prev: Option<&[f64]>,
        start: NmpcStart,
    ) -> NmpcInfo {
        let h = self.h;
        assert!(refs.len() == 3 * h && u_ref.len() == 2 * h && dt.len() == h);
        let bad = NmpcInfo {
            status: SolveStatus::NumericalError,
            sqp_iterations: 0,
            qp_iterations: 0,
            objective: f64::NAN,
            step: f64::NAN,
        };
        if z0
            .iter()
            .chain(refs)
            .chain(u_ref)
            .chain(dt)
            .chain(u_prev.unwrap_or(&[]))
            .any(|x| !x.is_finite())
        {
            return bad;
        }
        match start {
            NmpcStart::Shifted if self.has_solution => {
                self.u.copy_within(2.., 0);
            }
            NmpcStart::Previous if self.has_solution => {}
            NmpcStart::Given(u) if u.len() == 2 * h && u.iter().all(|x| x.is_finite()) => {
                self.u.copy_from_slice(u)
            }
            _ => self.u.copy_from_slice(u_ref),
        }
        let max_it = match self.settings.mode {
            NmpcMode::Sqp => self.settings.max_sqp_iter,
            NmpcMode::RealTimeIteration => 1,
        };
        let mut info = NmpcInfo {
            status: SolveStatus::MaxIterations,
            sqp_iterations: 0,
            qp_iterations: 0,
            objective: f64::NAN,
            step: f64::INFINITY,
        };
        let want_exact = self.settings.exact_hessian && self.settings.mode == NmpcMode::Sqp;
        let mut exact = want_exact;
        self.rollout(z0, dt);
        let mut j_cur = self.cost(refs, u_ref, u_prev);
        for it in 0..max_it {
            let j_before = j_cur;
            let mut full_step = true;
            for i in 0..h {
                let (th, v) = (self.z[3 * i + 2], self.u[2 * i]);
                let (s, c) = th.sin_cos();
                let t = dt[i];
                let a = &mut self.a[9 * i..9 * i + 9];
                a.copy_from_slice(&[1.0, 0.0, -t * v * s, 0.0, 1.0, t * v * c, 0.0, 0.0, 1.0]);
                let b = &mut self.b[6 * i..6 * i + 6];
                b.copy_from_slice(&[t * c, 0.0, t * s, 0.0, 0.0, t]);
                // c = f(zbar, ubar) - A zbar - B ubar = dt v th [sin th, -cos th, 0] (the
                // bilinear terms cancel).
                self.c[3 * i] = t * v * th * s;
                self.c[3 * i + 1] = -t * v * th * c;
                self.c[3 * i + 2] = 0.0;
            }
            let mut updated = false;
            if exact {
                self.second_order_terms(refs, dt);
                updated = self
                    .qp
                    .update_model_with_hessian(&self.a, &self.b, &self.c, &self.extra, &self.u)
                    .is_ok();
                if !updated {
                    exact = false;
                }
            }
            if !updated && self.qp.update_model(&self.a, &self.b, &self.c).is_err() {
                info.status = SolveStatus::NumericalError;
                break;
            }
            let qi = self
                .qp
                .solve(z0, refs, u_ref, u_prev, WarmStart::Given(&self.u));
            info.sqp_iterations = it + 1;
            info.qp_iterations += qi.iterations;
            if matches!(
                qi.status,
                SolveStatus::NumericalError | SolveStatus::NotSetUp
            ) {
                if exact {
                    exact = false;
                    continue;
                }
                info.status = qi.status;
                break;
            }
            let qp_ok = qi.status == SolveStatus::Solved;
            let full: f64 = self
                .u
                .iter()
                .zip(self.qp.solution())
                .fold(0.0, |m, (u, s)| m.max((s - u).abs()));
            info.step = full;
            if self.settings.mode == NmpcMode::RealTimeIteration || !self.settings.line_search {
                self.u.copy_from_slice(self.qp.solution());
                self.rollout(z0, dt);
                j_cur = self.cost(refs, u_ref, u_prev);
                if self.settings.mode == NmpcMode::RealTimeIteration {
                    info.status = if qp_ok {
                        SolveStatus::Solved
                    } else {
                        qi.status
                    };
                    break;
                }
            } else {
                let mut alpha = 1.0;
                let mut accepted = false;
                for _ in 0..30 {
                    for ((uc, u), s) in self.u_cand.iter_mut().zip(&self.u).zip(self.qp.solution())
                    {
                        *uc = u + alpha * (s - u);
                    }
                    rollout_into(z0, &self.u_cand, dt, &mut self.z_cand);
                    let jc = self.cost_of(&self.z_cand, &self.u_cand, refs, u_ref, u_prev);
                    if jc <= j_cur {
                        full_step = alpha == 1.0;
                        j_cur = jc;
                        std::mem::swap(&mut self.u, &mut self.u_cand);
                        std::mem::swap(&mut self.z, &mut self.z_cand);
                        accepted = true;
                        break;
                    }
                    alpha *= 0.5;
                }
                if !accepted {
                    if exact {
                        // The Newton model misled; retry this iterate with Gauss-Newton.
                        exact = false;
                        continue;
                    }
                    // No decrease along a descent direction: converged to rounding.
                    info.status = if qp_ok {
                        SolveStatus::Solved
                    } else {
                        qi.status
                    };
                    break;
                }
            }
            // A Gauss-Newton fallback lasts one iteration: near the solution the Newton model
            // is the one that converges quadratically.
            exact = want_exact;
            let small_decrease = full_step
                && self.settings.obj_tol > 0.0
                && j_before - j_cur <= self.settings.obj_tol * (1.0 + j_cur.abs());
            if (full <= self.settings.step_tol || small_decrease) && qp_ok {
                info.status = SolveStatus::Solved;
                break;
            }
            if it + 1 == max_it {
                info.status = if qp_ok {
                    SolveStatus::MaxIterations
                } else {
                    qi.status
                };
            }
        }
        if info.status == SolveStatus::NumericalError || self.u.iter().any(|x| !x.is_finite()) {
            self.u.copy_from_slice(u_ref);
            self.has_solution = false;
            info.status = SolveStatus::NumericalError;
        } else {
            self.has_solution = true;
        }
        self.rollout(z0, dt);
        info.objective = self.cost(refs, u_ref, u_prev);
        info
    }
}

fn rollout_into(z0: &[f64; 3], u: &[f64], dt: &[f64], z: &mut [f64]) {
    z[..3].copy_from_slice(z0);
    for i in 0..dt.len() {
        let zi = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
        let zn = unicycle_step(&zi, &[u[2 * i], u[2 * i + 1]], dt[i]);
        z[3 * (i + 1)..3 * (i + 2)].copy_from_slice(&zn);
    }
}

fn quad3(m: &[[f64; 3]; 3], e: &[f64; 3]) -> f64 {
    let mut s = 0.0;
    for r in 0..3 {
        for c in 0..3 {
            s += e[r] * m[r][c] * e[c];
        }
    }
    s
}

fn quad2(m: &[[f64; 2]; 2], e: &[f64; 2]) -> f64 {
    let mut s = 0.0;
    for r in 0..2 {
        for c in 0..2 {
            s += e[r] * m[r][c] * e[c];
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{FistaQp, FistaSettings, InputSet, Weights};

    /// GN + second-order terms equals the finite-difference Hessian of the nonlinear cost.
    #[test]
    fn exact_hessian_matches_finite_differences() {
        let h = 5;
        let w = Weights::<3, 2>::diagonal([1.0, 1.0, 0.01], [0.5, 0.023], [0.1, 0.05]);
        let set = InputSet::uniform(h, [-10.0, -10.0], [10.0, 10.0], &[], &[]);
        let qp = FistaQp::<3, 2>::new(h, w, &set, FistaSettings::default()).unwrap();
        let mut nm = Nmpc::new(
            qp,
            NmpcSettings {
                exact_hessian: true,
                ..NmpcSettings::default()
            },
        )
        .unwrap();
        let dt = vec![0.2, 0.15, 0.25, 0.2, 0.1];
        let refs: Vec<f64> = (0..h)
            .flat_map(|i| [0.3 * i as f64, 0.5 + 0.2 * i as f64, 1.0])
            .collect();
        let u: Vec<f64> = (0..h)
            .flat_map(|i| [0.3 + 0.05 * i as f64, 0.4 - 0.1 * i as f64])
            .collect();
        let u_ref = vec![0.4, 0.0, 0.4, 0.0, 0.4, 0.0, 0.4, 0.0, 0.4, 0.0];
        let z0 = [0.1, -0.2, 0.3];
        nm.u.copy_from_slice(&u);
        nm.rollout(&z0, &dt);
        // Linearisation as in solve().
        for i in 0..h {
            let (th, v) = (nm.z[3 * i + 2], nm.u[2 * i]);
            let (s, c) = th.sin_cos();
            let t = dt[i];
            nm.a[9 * i..9 * i + 9].copy_from_slice(&[
                1.0,
                0.0,
                -t * v * s,
                0.0,
                1.0,
                t * v * c,
                0.0,
                0.0,
                1.0,
            ]);
            nm.b[6 * i..6 * i + 6].copy_from_slice(&[t * c, 0.0, t * s, 0.0, 0.0, t]);
            nm.c[3 * i] = t * v * th * s;
            nm.c[3 * i + 1] = -t * v * th * c;
            nm.c[3 * i + 2] = 0.0;
        }
        nm.second_order_terms(&refs, &dt);
        let (a, b, c, e) = (nm.a.clone(), nm.b.clone(), nm.c.clone(), nm.extra.clone());
        nm.qp.update_model_with_hessian(&a, &b, &c, &e, &u).unwrap();
        let p = nm.qp.condenser().hessian().to_vec();
        let n = 2 * h;
        let info = nm
            .qp
            .solve(&z0, &refs, &u_ref, None, crate::solver::WarmStart::Cold);
        assert!(info.objective.is_finite());
        let q = nm.qp.linear_term().to_vec();
        let c0 = nm.qp.constant_term();
        let cost = |uu: &[f64]| {
            let mut z = vec![0.0; 3 * (h + 1)];
            rollout_into(&z0, uu, &dt, &mut z);
            nm.cost_of(&z, uu, &refs, &u_ref, None)
        };
        let eps = 1e-4;
        let mut worst: f64 = 0.0;
        for i in 0..n {
            for j in 0..n {
                let mut up = u.clone();
                let f = |di: f64, dj: f64, up: &mut Vec<f64>| {
                    up.copy_from_slice(&u);
                    up[i] += di;
                    up[j] += dj;
                    cost(up)
                };
                let hij = (f(eps, eps, &mut up) - f(eps, -eps, &mut up) - f(-eps, eps, &mut up)
                    + f(-eps, -eps, &mut up))
                    / (4.0 * eps * eps);
                worst = worst.max((hij - p[j * n + i]).abs());
            }
        }
        assert!(
            worst < 1e-5,
            "exact Hessian differs from finite differences by {worst:e}"
        );
        // The model's gradient and value at the linearisation point are the nonlinear
        // cost's: the second-order terms enter as (U - U_k)' E (U - U_k) / 2.
        let mut pu = vec![0.0; n];
        crate::solver::symv(&p, &u, &mut pu);
        let model_at_u: f64 = c0 + (0..n).map(|i| u[i] * (0.5 * pu[i] + q[i])).sum::<f64>();
        assert!(
            (model_at_u - cost(&u)).abs() < 1e-10,
            "model {model_at_u} vs cost {}",
            cost(&u)
        );
        let mut worst_g: f64 = 0.0;
        for i in 0..n {
            let mut up = u.clone();
            up[i] += eps;
            let jp = cost(&up);
            up[i] -= 2.0 * eps;
            let jm = cost(&up);
            worst_g = worst_g.max(((jp - jm) / (2.0 * eps) - (pu[i] + q[i])).abs());
        }
        assert!(
            worst_g < 1e-6,
            "model gradient differs from finite differences by {worst_g:e}"
        );
    }
}

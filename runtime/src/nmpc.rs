//! The unicycle NMPC of the paper (`equ:MPC` with `equ:model_trajectory`, and `equ:MPC_new`),
//! solved by Gauss-Newton SQP or real-time iteration on a condensed QP solver.
//!
//! Model: `z_{i+1} = z_i + [cos th_i, 0; sin th_i, 0; 0, 1] u_i dt_i`, `z = (x, y, theta)`,
//! `u = (v, w)`. Each SQP iteration linearises about the current input guess and its
//! rollout, `A_i = I + dt_i [0 0 -v sin th; 0 0 v cos th; 0 0 0]`,
//! `B_i = dt_i [cos th 0; sin th 0; 0 1]`, `c_i = f(zbar_i, ubar_i) - A_i zbar_i - B_i ubar_i`,
//! condenses, solves the QP in the absolute inputs, and takes the full step. A fixed point is a
//! KKT point of the NMPC (Gauss-Newton changes only the Hessian).

use crate::real::Real;
use crate::setting::{at_least_one, non_negative, BadSetting};
use crate::solver::{DefaultBuffer, Iterate, LtvQp, SetupError, SolveInfo, SolveStatus, WarmStart};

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

impl NmpcSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), BadSetting> {
        at_least_one("max_sqp_iter", self.max_sqp_iter)?;
        non_negative("obj_tol", self.obj_tol)?;
        non_negative("step_tol", self.step_tol)
    }
}

/// The unicycle NMPC over a condensed QP solver `S` with 3 states and 2 inputs, its own
/// storage in `B` (inputs, rollouts, linearisation, second-order terms, line-search
/// candidates: [`Nmpc::storage_len`] scalars).
///
/// # Allocation
/// [`Nmpc::new`] allocates its vector; [`Nmpc::with_buffer`] and [`Nmpc::solve`] do not.
#[derive(Clone, Debug)]
pub struct Nmpc<S: LtvQp<3, 2>, B = DefaultBuffer<<S as LtvQp<3, 2>>::Real>> {
    qp: S,
    settings: NmpcSettings,
    h: usize,
    buf: B,
    has_solution: bool,
}

/// One step of the discrete unicycle.
#[inline]
pub fn unicycle_step<T: Real>(z: &[T; 3], u: &[T; 2], dt: T) -> [T; 3] {
    [
        z[0] + dt * z[2].cos() * u[0],
        z[1] + dt * z[2].sin() * u[0],
        z[2] + dt * u[1],
    ]
}

/// The storage, borrowed.
struct View<'a, T> {
    u: &'a mut [T],
    z: &'a mut [T],
    a: &'a mut [T],
    b: &'a mut [T],
    c: &'a mut [T],
    extra: &'a mut [T],
    lam: &'a mut [T],
    u_cand: &'a mut [T],
    z_cand: &'a mut [T],
}

fn view<T>(h: usize, buf: &mut [T]) -> View<'_, T> {
    let (u, rest) = buf.split_at_mut(2 * h);
    let (z, rest) = rest.split_at_mut(3 * (h + 1));
    let (a, rest) = rest.split_at_mut(9 * h);
    let (b, rest) = rest.split_at_mut(6 * h);
    let (c, rest) = rest.split_at_mut(3 * h);
    let (extra, rest) = rest.split_at_mut(4 * h * h);
    let (lam, rest) = rest.split_at_mut(3 * (h + 1));
    let (u_cand, rest) = rest.split_at_mut(2 * h);
    let (z_cand, _) = rest.split_at_mut(3 * (h + 1));
    View {
        u,
        z,
        a,
        b,
        c,
        extra,
        lam,
        u_cand,
        z_cand,
    }
}

#[cfg(feature = "std")]
impl<S: LtvQp<3, 2>> Nmpc<S, Vec<S::Real>> {
    /// Wraps a QP solver.
    ///
    /// # Errors
    /// [`SetupError::Setting`] for invalid settings.
    ///
    /// # Allocation
    /// One vector of [`Nmpc::storage_len`] scalars.
    pub fn new(qp: S, settings: NmpcSettings) -> Result<Self, SetupError> {
        let len = Self::storage_len(qp.horizon());
        Self::with_buffer(qp, settings, vec![<S::Real as Real>::ZERO; len])
    }
}

impl<S: LtvQp<3, 2>, B: AsRef<[S::Real]> + AsMut<[S::Real]>> Nmpc<S, B> {
    /// Scalars of the storage for horizon `h`.
    pub const fn storage_len(h: usize) -> usize {
        2 * h + 3 * (h + 1) + 9 * h + 6 * h + 3 * h + 4 * h * h + 3 * (h + 1) + 2 * h + 3 * (h + 1)
    }

    /// Wraps a QP solver on the given storage.
    ///
    /// # Errors
    /// [`SetupError::Setting`] for invalid settings; [`SetupError::WrongSize`] for a short
    /// buffer.
    pub fn with_buffer(qp: S, settings: NmpcSettings, buf: B) -> Result<Self, SetupError> {
        settings.validate()?;
        let h = qp.horizon();
        let len = Self::storage_len(h);
        if buf.as_ref().len() < len {
            return Err(SetupError::WrongSize {
                what: "NMPC buffer",
                expected: len,
                found: buf.as_ref().len(),
            });
        }
        Ok(Self {
            qp,
            settings,
            h,
            buf,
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
    ///
    /// # Errors
    /// [`SetupError::Setting`] naming the field out of range (the settings stay as they
    /// were).
    pub fn set_settings(&mut self, settings: NmpcSettings) -> Result<(), SetupError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// The horizon.
    pub fn horizon(&self) -> usize {
        self.h
    }

    /// The stacked inputs `u_0..u_{H-1}` of the last solve.
    pub fn inputs(&self) -> &[S::Real] {
        &self.buf.as_ref()[..2 * self.h]
    }

    /// The predicted states `z_0..z_H` (nonlinear rollout) of the last solve.
    pub fn states(&self) -> &[S::Real] {
        &self.buf.as_ref()[2 * self.h..2 * self.h + 3 * (self.h + 1)]
    }

    /// Forgets the last solution (the next `Shifted` or `Previous` start is from the
    /// references) and the QP solver's warm start.
    pub fn reset(&mut self) {
        self.has_solution = false;
        self.qp.reset_warm_start();
    }
}

/// The nonlinear cost of inputs `u` and their rollout `z` (weights and stage scales of the
/// QP's condenser).
fn cost_of<S: LtvQp<3, 2>>(
    qp: &S,
    h: usize,
    z: &[S::Real],
    u: &[S::Real],
    refs: &[S::Real],
    u_ref: &[S::Real],
    u_prev: Option<&[S::Real]>,
) -> S::Real {
    let w = qp.weights();
    let sc = qp.stage_scales();
    let (qs, rs, ss) = (sc.q, sc.r, sc.s);
    let mut j = <S::Real as Real>::ZERO;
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

/// The Hessian of `lambda' f` over the stacked inputs, into `v.extra`: at stage `i`,
/// with costate `lambda_{i+1} = dJ/dz_{i+1}` and `theta_i = theta_0 + sum_{j<i} dt_j w_j`
/// (linear in `U`, gradient `g_i`), `d2/dtheta2 = -dt v (lx cos + ly sin)` and
/// `d2/dtheta dv = dt (ly cos - lx sin)` give `a_i g_i g_i' + b_i (g_i e_v' + e_v g_i')`.
fn second_order_terms<S: LtvQp<3, 2>>(
    qp: &S,
    h: usize,
    v: &mut View<'_, S::Real>,
    refs: &[S::Real],
    dt: &[S::Real],
) {
    let two = <S::Real as Real>::TWO;
    let zero = <S::Real as Real>::ZERO;
    let n = 2 * h;
    let w = qp.weights();
    let qs = qp.stage_scales().q;
    // Costates of J (no factor 1/2): lambda_i = 2 Q_i e_i + A_i' lambda_{i+1}.
    let mut lam = [zero; 3];
    for i in (1..=h).rev() {
        let m = if i == h { &w.qf } else { &w.q };
        let e = [
            v.z[3 * i] - refs[3 * (i - 1)],
            v.z[3 * i + 1] - refs[3 * (i - 1) + 1],
            v.z[3 * i + 2] - refs[3 * (i - 1) + 2],
        ];
        let mut next = [zero; 3];
        for r in 0..3 {
            next[r] = two * qs[i - 1] * (m[r][0] * e[0] + m[r][1] * e[1] + m[r][2] * e[2]);
        }
        if i < h {
            // A_i' lambda_{i+1}: A = I + [0 0 a02; 0 0 a12; 0 0 0].
            let a = &v.a[9 * i..9 * i + 9];
            next[0] += lam[0];
            next[1] += lam[1];
            next[2] += a[2] * lam[0] + a[5] * lam[1] + lam[2];
        }
        lam = next;
        v.lam[3 * i..3 * i + 3].copy_from_slice(&lam);
    }
    v.extra.fill(zero);
    // The (w_j, w_k) entry sums a_i dt_j dt_k over the stages i > max(j, k): a suffix sum
    // of a_i, filled at i = max(j, k) + 1 (O(H^2) instead of O(H^3)).
    let mut sum_a = zero;
    for i in (1..h).rev() {
        // Stage i (theta_i depends on w_0..w_{i-1}); stage 0's theta is fixed.
        let (th, vel, t) = (v.z[3 * i + 2], v.u[2 * i], dt[i]);
        let (s, c) = th.sin_cos();
        let (lx, ly) = (v.lam[3 * (i + 1)], v.lam[3 * (i + 1) + 1]);
        let a_i = -t * vel * (lx * c + ly * s);
        let b_i = t * (ly * c - lx * s);
        sum_a += a_i;
        let cm = 2 * (i - 1) + 1;
        let iv = 2 * i;
        for j in 0..i {
            let cj = 2 * j + 1;
            let ww = sum_a * dt[i - 1] * dt[j];
            v.extra[cm * n + cj] = ww;
            v.extra[cj * n + cm] = ww;
            v.extra[iv * n + cj] = b_i * dt[j];
            v.extra[cj * n + iv] = b_i * dt[j];
        }
    }
}

/// Linearises the unicycle about `(v.z, v.u)` into `v.a`, `v.b`, `v.c`:
/// `A_i = I + dt_i [0 0 -v sin th; 0 0 v cos th; 0 0 0]`, `B_i = dt_i [cos th 0; sin th 0;
/// 0 1]`, `c = f(zbar, ubar) - A zbar - B ubar = dt v th [sin th, -cos th, 0]` (the bilinear
/// terms cancel).
fn linearise<T: Real>(h: usize, v: &mut View<'_, T>, dt: &[T]) {
    let (one, zero) = (T::ONE, T::ZERO);
    for i in 0..h {
        let (th, vel) = (v.z[3 * i + 2], v.u[2 * i]);
        let (s, c) = th.sin_cos();
        let t = dt[i];
        let a = &mut v.a[9 * i..9 * i + 9];
        a.copy_from_slice(&[
            one,
            zero,
            -t * vel * s,
            zero,
            one,
            t * vel * c,
            zero,
            zero,
            one,
        ]);
        let b = &mut v.b[6 * i..6 * i + 6];
        b.copy_from_slice(&[t * c, zero, t * s, zero, zero, t]);
        v.c[3 * i] = t * vel * th * s;
        v.c[3 * i + 1] = -t * vel * th * c;
        v.c[3 * i + 2] = zero;
    }
}

impl<S: LtvQp<3, 2>, B: AsRef<[S::Real]> + AsMut<[S::Real]>> Nmpc<S, B> {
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
        z0: &[S::Real; 3],
        refs: &[S::Real],
        u_ref: &[S::Real],
        dt: &[S::Real],
        u_prev: Option<&[S::Real]>,
        start: WarmStart<'_, S::Real>,
    ) -> SolveInfo<S::Real> {
        type R<S> = <S as LtvQp<3, 2>>::Real;
        let h = self.h;
        assert!(refs.len() == 3 * h && u_ref.len() == 2 * h && dt.len() == h);
        let bad = SolveInfo {
            objective: R::<S>::NAN,
            primal_residual: R::<S>::NAN,
            ..SolveInfo::with_status(SolveStatus::NumericalError)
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
        let has_solution = self.has_solution;
        let settings = self.settings;
        // The real-time iteration's receding-horizon start goes to the QP as its own shifted
        // start: a solver that keeps a working set (the dual active set) starts from the last
        // one shifted, which a budget-capped solve has carried on.
        let hot = settings.mode == NmpcMode::RealTimeIteration
            && matches!(start, WarmStart::Shifted)
            && has_solution;
        let qp = &mut self.qp;
        let mut v = view(h, self.buf.as_mut());
        match start {
            WarmStart::Shifted if has_solution => {
                v.u.copy_within(2.., 0);
            }
            WarmStart::Previous if has_solution => {}
            WarmStart::Given(u) if u.len() == 2 * h && u.iter().all(|x| x.is_finite()) => {
                v.u.copy_from_slice(u)
            }
            _ => v.u.copy_from_slice(u_ref),
        }
        // Every iterate stays in the (convex) input set: the start is projected onto it, each
        // QP solution lies in it, and the line search moves between the two. A start outside
        // (an infeasible u_ref, say) would otherwise leave the line search's points outside.
        qp.project_inputs(v.u);
        let max_it = match settings.mode {
            NmpcMode::Sqp => settings.max_sqp_iter,
            NmpcMode::RealTimeIteration => 1,
        };
        // Every iterate lies in the input set (see the start above).
        let mut info = SolveInfo::with_status(SolveStatus::MaxIterations(Iterate::InInputSet));
        let want_exact = settings.exact_hessian && settings.mode == NmpcMode::Sqp;
        let mut exact = want_exact;
        rollout_into(z0, v.u, dt, v.z);
        let mut j_cur = cost_of(qp, h, v.z, v.u, refs, u_ref, u_prev);
        let obj_tol = R::<S>::from_f64(settings.obj_tol);
        let step_tol = R::<S>::from_f64(settings.step_tol);
        for it in 0..max_it {
            let j_before = j_cur;
            let mut full_step = true;
            linearise(h, &mut v, dt);
            let mut updated = false;
            if exact {
                second_order_terms(qp, h, &mut v, refs, dt);
                updated = qp
                    .update_model_with_hessian_flat(v.a, v.b, v.c, v.extra, v.u)
                    .is_ok();
                if !updated {
                    exact = false;
                }
            }
            if !updated && qp.update_model_flat(v.a, v.b, v.c).is_err() {
                info.status = SolveStatus::NumericalError;
                break;
            }
            let warm = if hot {
                WarmStart::Shifted
            } else {
                WarmStart::Given(v.u)
            };
            let qi = qp.solve_flat(z0, refs, u_ref, u_prev, warm);
            info.iterations = it + 1;
            info.qp_iterations += qi.iterations;
            info.dual_residual = qi.dual_residual;
            info.active = qi.active;
            // No usable QP step: a non-finite value, no model, or linearised constraints
            // that no input satisfies (the QP's solution is then not of this QP).
            if matches!(
                qi.status,
                SolveStatus::NumericalError | SolveStatus::NotSetUp | SolveStatus::Infeasible
            ) {
                if exact {
                    exact = false;
                    continue;
                }
                info.status = qi.status;
                break;
            }
            let qp_ok = qi.status == SolveStatus::Solved;
            let full =
                v.u.iter()
                    .zip(qp.solution_flat())
                    .fold(R::<S>::ZERO, |m, (u, s)| m.max((*s - *u).abs()));
            info.primal_residual = full;
            if settings.mode == NmpcMode::RealTimeIteration || !settings.line_search {
                // The real-time iteration's one step: a capped QP's iterate that costs more
                // than the start is dropped for the start (in the input set), the better
                // answer of this budget. (Full SQP steps without a line search are kept: their
                // cost may rise where state rows are restored.)
                let guard = !qp_ok && settings.mode == NmpcMode::RealTimeIteration;
                if guard {
                    v.u_cand.copy_from_slice(v.u);
                }
                v.u.copy_from_slice(qp.solution_flat());
                rollout_into(z0, v.u, dt, v.z);
                j_cur = cost_of(qp, h, v.z, v.u, refs, u_ref, u_prev);
                if guard && !(j_cur <= j_before) {
                    v.u.copy_from_slice(v.u_cand);
                    rollout_into(z0, v.u, dt, v.z);
                    j_cur = j_before;
                }
                if settings.mode == NmpcMode::RealTimeIteration {
                    info.status = if qp_ok {
                        SolveStatus::Solved
                    } else {
                        qi.status
                    };
                    break;
                }
            } else {
                let mut alpha = R::<S>::ONE;
                let mut accepted = false;
                for _ in 0..30 {
                    for ((uc, u), s) in v.u_cand.iter_mut().zip(v.u.iter()).zip(qp.solution_flat())
                    {
                        *uc = *u + alpha * (*s - *u);
                    }
                    rollout_into(z0, v.u_cand, dt, v.z_cand);
                    let jc = cost_of(qp, h, v.z_cand, v.u_cand, refs, u_ref, u_prev);
                    if jc <= j_cur {
                        full_step = alpha == R::<S>::ONE;
                        j_cur = jc;
                        v.u.copy_from_slice(v.u_cand);
                        v.z.copy_from_slice(v.z_cand);
                        accepted = true;
                        break;
                    }
                    alpha *= R::<S>::HALF;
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
                && settings.obj_tol > 0.0
                && j_before - j_cur <= obj_tol * (R::<S>::ONE + j_cur.abs());
            if (full <= step_tol || small_decrease) && qp_ok {
                info.status = SolveStatus::Solved;
                break;
            }
            if it + 1 == max_it {
                info.status = if qp_ok {
                    SolveStatus::MaxIterations(Iterate::InInputSet)
                } else {
                    qi.status
                };
            }
        }
        if info.status == SolveStatus::NumericalError || v.u.iter().any(|x| !x.is_finite()) {
            v.u.copy_from_slice(u_ref);
            qp.project_inputs(v.u);
            self.has_solution = false;
            info.status = SolveStatus::NumericalError;
        } else {
            self.has_solution = true;
        }
        rollout_into(z0, v.u, dt, v.z);
        info.objective = cost_of(qp, h, v.z, v.u, refs, u_ref, u_prev);
        // Data far out of range (an input applied last of 1e160) overflow the cost: the
        // inputs still lie in the input set, but no optimum was certified.
        if !info.objective.is_finite() {
            info.status = SolveStatus::NumericalError;
        }
        info
    }
}

fn rollout_into<T: Real>(z0: &[T; 3], u: &[T], dt: &[T], z: &mut [T]) {
    z[..3].copy_from_slice(z0);
    for i in 0..dt.len() {
        let zi = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
        let zn = unicycle_step(&zi, &[u[2 * i], u[2 * i + 1]], dt[i]);
        z[3 * (i + 1)..3 * (i + 2)].copy_from_slice(&zn);
    }
}

fn quad3<T: Real>(m: &[[T; 3]; 3], e: &[T; 3]) -> T {
    let mut s = T::ZERO;
    for r in 0..3 {
        for c in 0..3 {
            s += e[r] * m[r][c] * e[c];
        }
    }
    s
}

fn quad2<T: Real>(m: &[[T; 2]; 2], e: &[T; 2]) -> T {
    let mut s = T::ZERO;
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
        let mut qp = FistaQp::<3, 2>::new(h, w, &set, FistaSettings::default()).unwrap();
        let mut buf = vec![0.0; Nmpc::<FistaQp<3, 2>>::storage_len(h)];
        let dt = vec![0.2, 0.15, 0.25, 0.2, 0.1];
        let refs: Vec<f64> = (0..h)
            .flat_map(|i| [0.3 * i as f64, 0.5 + 0.2 * i as f64, 1.0])
            .collect();
        let u: Vec<f64> = (0..h)
            .flat_map(|i| [0.3 + 0.05 * i as f64, 0.4 - 0.1 * i as f64])
            .collect();
        let u_ref = vec![0.4, 0.0, 0.4, 0.0, 0.4, 0.0, 0.4, 0.0, 0.4, 0.0];
        let z0 = [0.1, -0.2, 0.3];
        let mut v = view(h, &mut buf);
        v.u.copy_from_slice(&u);
        rollout_into(&z0, v.u, &dt, v.z);
        linearise(h, &mut v, &dt);
        second_order_terms(&qp, h, &mut v, &refs, &dt);
        qp.update_model_with_hessian_flat(v.a, v.b, v.c, v.extra, &u)
            .unwrap();
        let p = qp.hessian().to_vec();
        let n = 2 * h;
        let info = qp.solve_flat(&z0, &refs, &u_ref, None, crate::solver::WarmStart::Cold);
        assert!(info.objective.is_finite());
        let q = qp.linear_term().to_vec();
        let c0 = qp.constant_term();
        let cost = |uu: &[f64]| {
            let mut z = vec![0.0; 3 * (h + 1)];
            rollout_into(&z0, uu, &dt, &mut z);
            cost_of(&qp, h, &z, uu, &refs, &u_ref, None)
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

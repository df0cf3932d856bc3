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
    /// Stop when `||U_{k+1} - U_k||_inf <= step_tol`. Default 1e-9.
    pub step_tol: f64,
}

impl Default for NmpcSettings {
    fn default() -> Self {
        Self { mode: NmpcMode::Sqp, max_sqp_iter: 20, step_tol: 1e-9 }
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
    has_solution: bool,
}

/// One step of the discrete unicycle.
#[inline]
pub fn unicycle_step(z: &[f64; 3], u: &[f64; 2], dt: f64) -> [f64; 3] {
    [z[0] + dt * z[2].cos() * u[0], z[1] + dt * z[2].sin() * u[0], z[2] + dt * u[1]]
}

impl<S: LtvQp<3, 2>> Nmpc<S> {
    /// Wraps a QP solver.
    ///
    /// # Errors
    /// [`SetupError::BadSetting`] for invalid settings.
    pub fn new(qp: S, settings: NmpcSettings) -> Result<Self, SetupError> {
        if settings.max_sqp_iter == 0 {
            return Err(SetupError::BadSetting { name: "max_sqp_iter", value: 0.0, reason: "must be >= 1" });
        }
        if !(settings.step_tol.is_finite() && settings.step_tol >= 0.0) {
            return Err(SetupError::BadSetting { name: "step_tol", value: settings.step_tol, reason: "must be finite and >= 0" });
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
        self.z[..3].copy_from_slice(z0);
        for i in 0..self.h {
            let zi = [self.z[3 * i], self.z[3 * i + 1], self.z[3 * i + 2]];
            let ui = [self.u[2 * i], self.u[2 * i + 1]];
            let zn = unicycle_step(&zi, &ui, dt[i]);
            self.z[3 * (i + 1)..3 * (i + 2)].copy_from_slice(&zn);
        }
    }

    /// The nonlinear cost of the current inputs and rollout (weights and stage scales of the
    /// QP's condenser).
    fn cost(&self, refs: &[f64], u_ref: &[f64], u_prev: Option<&[f64]>) -> f64 {
        let cd = self.qp.condenser();
        let w = cd.weights();
        let (qs, rs, ss) = cd.stage_scales();
        let h = self.h;
        let mut j = 0.0;
        for i in 1..=h {
            let m = if i == h { &w.qf } else { &w.q };
            let e = [self.z[3 * i] - refs[3 * (i - 1)], self.z[3 * i + 1] - refs[3 * (i - 1) + 1], self.z[3 * i + 2] - refs[3 * (i - 1) + 2]];
            j += qs[i - 1] * quad3(m, &e);
        }
        for i in 0..h {
            let d = [self.u[2 * i] - u_ref[2 * i], self.u[2 * i + 1] - u_ref[2 * i + 1]];
            j += rs[i] * quad2(&w.r, &d);
        }
        for i in 0..h.saturating_sub(1) {
            let d = [self.u[2 * i + 2] - self.u[2 * i], self.u[2 * i + 3] - self.u[2 * i + 1]];
            j += ss[i] * quad2(&w.s, &d);
        }
        if w.rate_from_previous {
            if let Some(up) = u_prev {
                let d = [self.u[0] - up[0], self.u[1] - up[1]];
                j += quad2(&w.s, &d);
            }
        }
        j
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
    pub fn solve(&mut self, z0: &[f64; 3], refs: &[f64], u_ref: &[f64], dt: &[f64], u_prev: Option<&[f64]>, start: NmpcStart) -> NmpcInfo {
        let h = self.h;
        assert!(refs.len() == 3 * h && u_ref.len() == 2 * h && dt.len() == h);
        let bad = NmpcInfo { status: SolveStatus::NumericalError, sqp_iterations: 0, qp_iterations: 0, objective: f64::NAN, step: f64::NAN };
        if z0.iter().chain(refs).chain(u_ref).chain(dt).chain(u_prev.unwrap_or(&[])).any(|x| !x.is_finite()) {
            return bad;
        }
        match start {
            NmpcStart::Shifted if self.has_solution => {
                self.u.copy_within(2.., 0);
            }
            NmpcStart::Previous if self.has_solution => {}
            NmpcStart::Given(u) if u.len() == 2 * h && u.iter().all(|x| x.is_finite()) => self.u.copy_from_slice(u),
            _ => self.u.copy_from_slice(u_ref),
        }
        let max_it = match self.settings.mode {
            NmpcMode::Sqp => self.settings.max_sqp_iter,
            NmpcMode::RealTimeIteration => 1,
        };
        let mut info = NmpcInfo { status: SolveStatus::MaxIterations, sqp_iterations: 0, qp_iterations: 0, objective: f64::NAN, step: f64::INFINITY };
        for it in 0..max_it {
            self.rollout(z0, dt);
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
            if self.qp.update_model(&self.a, &self.b, &self.c).is_err() {
                info.status = SolveStatus::NumericalError;
                break;
            }
            let qi = self.qp.solve(z0, refs, u_ref, u_prev, WarmStart::Given(&self.u));
            info.sqp_iterations = it + 1;
            info.qp_iterations += qi.iterations;
            if matches!(qi.status, SolveStatus::NumericalError | SolveStatus::NotSetUp) {
                info.status = qi.status;
                break;
            }
            let sol = self.qp.solution();
            let mut step = 0.0_f64;
            for (u, s) in self.u.iter_mut().zip(sol) {
                step = step.max((s - *u).abs());
                *u = *s;
            }
            info.step = step;
            let qp_ok = qi.status == SolveStatus::Solved;
            if self.settings.mode == NmpcMode::RealTimeIteration {
                info.status = if qp_ok { SolveStatus::Solved } else { qi.status };
                break;
            }
            if step <= self.settings.step_tol && qp_ok {
                info.status = SolveStatus::Solved;
                break;
            }
            if it + 1 == max_it {
                info.status = if qp_ok { SolveStatus::MaxIterations } else { qi.status };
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

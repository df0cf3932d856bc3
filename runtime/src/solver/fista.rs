//! FISTA on the condensed QP: projected accelerated gradient in Jacobi-scaled coordinates,
//! with the exact per-stage projection, gradient-based adaptive restart and warm starts.

use super::condense::Condenser;
use super::error::{check_finite, check_len, SetupError};
use super::kernels::{inf_norm, symv};
use super::problem::{InputSet, Weights};
use super::project::StagePolygon;
use super::settings::FistaSettings;
use super::status::{SolveInfo, SolveStatus, WarmStart};
use std::time::Instant;

/// A FISTA solver for the condensed MPC QP of `NX` states, `NU` inputs and a run-time
/// horizon (the generated wrappers fix it at compile time).
///
/// # Allocation
/// [`FistaQp::new`] allocates everything; `update_model`, `load_qp` and `solve` allocate
/// nothing.
#[derive(Clone, Debug)]
pub struct FistaQp<const NX: usize, const NU: usize> {
    settings: FistaSettings,
    cond: Condenser<NX, NU>,
    sets: Vec<StagePolygon<NU>>,
    sets_scaled: Vec<StagePolygon<NU>>,
    /// Raw QP mode (`load_qp`): the Hessian, column-major `n x n`.
    raw_p: Vec<f64>,
    raw_mode: bool,
    ready: bool,
    /// Jacobi scaling, `U = D y`.
    d: Vec<f64>,
    /// `D P D`, column-major.
    ps: Vec<f64>,
    /// Lipschitz constant of the scaled gradient.
    lip: f64,
    power_v: Vec<f64>,
    q: Vec<f64>,
    qs: Vec<f64>,
    c0: f64,
    y: Vec<f64>,
    y_new: Vec<f64>,
    w: Vec<f64>,
    g: Vec<f64>,
    sol: Vec<f64>,
    has_solution: bool,
}

impl<const NX: usize, const NU: usize> FistaQp<NX, NU> {
    /// A solver for `horizon` stages with the given weights and input set.
    ///
    /// # Errors
    /// [`SetupError`] for invalid weights or settings, an input set of the wrong horizon or an
    /// empty input set (naming the stage and the conflicting limits).
    ///
    /// # Allocation
    /// Allocates all storage.
    pub fn new(
        horizon: usize,
        weights: Weights<NX, NU>,
        inputs: &InputSet<NU>,
        settings: FistaSettings,
    ) -> Result<Self, SetupError> {
        settings.validate()?;
        let cond = Condenser::new(horizon, weights)?;
        let sets = build_sets(horizon, inputs)?;
        let n = NU * horizon;
        Ok(Self {
            settings,
            cond,
            sets_scaled: sets.clone(),
            sets,
            raw_p: vec![0.0; n * n],
            raw_mode: false,
            ready: false,
            d: vec![1.0; n],
            ps: vec![0.0; n * n],
            lip: 1.0,
            power_v: (0..n).map(|i| 1.0 + 0.01 * (i % 7) as f64).collect(),
            q: vec![0.0; n],
            qs: vec![0.0; n],
            c0: 0.0,
            y: vec![0.0; n],
            y_new: vec![0.0; n],
            w: vec![0.0; n],
            g: vec![0.0; n],
            sol: vec![0.0; n],
            has_solution: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &FistaSettings {
        &self.settings
    }

    /// Replaces the settings.
    ///
    /// # Errors
    /// [`SetupError::BadSetting`].
    pub fn set_settings(&mut self, settings: FistaSettings) -> Result<(), SetupError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// The condenser (weights, Hessian, sensitivities, free response).
    pub fn condenser(&self) -> &Condenser<NX, NU> {
        &self.cond
    }

    /// Mutable access to the condenser, e.g. for [`Condenser::set_stage_scales`]; call
    /// `update_model` afterwards.
    pub fn condenser_mut(&mut self) -> &mut Condenser<NX, NU> {
        self.ready = false;
        &mut self.cond
    }

    /// Replaces the input set.
    ///
    /// # Errors
    /// As [`FistaQp::new`].
    pub fn set_input_set(&mut self, inputs: &InputSet<NU>) -> Result<(), SetupError> {
        let sets = build_sets(self.cond.horizon(), inputs)?;
        for (dst, src) in self.sets.iter_mut().zip(sets) {
            *dst = src;
        }
        self.ready = false;
        Ok(())
    }

    /// The per-stage input sets.
    pub fn input_sets(&self) -> &[StagePolygon<NU>] {
        &self.sets
    }

    /// Loads the model (see [`Condenser::update_model`]), condenses the Hessian and prepares
    /// scaling and step size.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes or non-finite data.
    ///
    /// # Allocation
    /// None.
    pub fn update_model(&mut self, a: &[f64], b: &[f64], c: &[f64]) -> Result<(), SetupError> {
        self.ready = false;
        self.cond.update_model(a, b, c)?;
        self.raw_mode = false;
        self.prepare()
    }

    /// As `update_model`, with `extra` added to the condensed Hessian (see
    /// [`Condenser::update_model_with_hessian`]).
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data, or a Hessian that is not positive
    /// definite enough to set up.
    pub fn update_model_with_hessian(
        &mut self,
        a: &[f64],
        b: &[f64],
        c: &[f64],
        extra: &[f64],
        u_lin: &[f64],
    ) -> Result<(), SetupError> {
        self.ready = false;
        self.cond.update_model_with_hessian(a, b, c, extra, u_lin)?;
        self.raw_mode = false;
        self.prepare()
    }

    /// Loads a condensed QP `min 0.5 U'PU + q'U + c0` directly (`p` column-major `n x n`,
    /// symmetric positive definite), bypassing the model; the input set stays.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data, asymmetry or a non-positive diagonal.
    ///
    /// # Allocation
    /// None.
    pub fn load_qp(&mut self, p: &[f64], q: &[f64], c0: f64) -> Result<(), SetupError> {
        self.ready = false;
        check_qp(p, q, c0, self.q.len())?;
        self.raw_p.copy_from_slice(p);
        self.q.copy_from_slice(q);
        self.c0 = c0;
        self.raw_mode = true;
        self.prepare()
    }

    fn hessian(&self) -> &[f64] {
        if self.raw_mode {
            &self.raw_p
        } else {
            self.cond.hessian()
        }
    }

    fn prepare(&mut self) -> Result<(), SetupError> {
        let n = self.q.len();
        for j in 0..n {
            let pjj = if self.raw_mode {
                self.raw_p[j * n + j]
            } else {
                self.cond.hessian()[j * n + j]
            };
            if pjj.is_nan() || pjj <= 0.0 {
                return Err(SetupError::NotPositiveDefinite {
                    detail: format!("diagonal entry {j} is {pjj}"),
                });
            }
            self.d[j] = if self.settings.scaling {
                1.0 / pjj.sqrt()
            } else {
                1.0
            };
        }
        let p = if self.raw_mode {
            &self.raw_p
        } else {
            self.cond.hessian()
        };
        for j in 0..n {
            for i in 0..n {
                self.ps[j * n + i] = self.d[i] * p[j * n + i] * self.d[j];
            }
        }
        for (k, (dst, src)) in self.sets_scaled.iter_mut().zip(&self.sets).enumerate() {
            dst.assign_scaled(src, &self.d[k * NU..(k + 1) * NU]);
        }
        // Step size: power iteration (warm-started from the last eigenvector), capped by the
        // Gershgorin bound, which is always safe.
        let mut gersh = 0.0_f64;
        for j in 0..n {
            let s: f64 = self.ps[j * n..(j + 1) * n].iter().map(|x| x.abs()).sum();
            gersh = gersh.max(s);
        }
        let mut lam = 0.0;
        let nv = self.power_v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(nv.is_finite() && nv > 0.0) {
            self.power_v.fill(1.0);
        }
        for _ in 0..self.settings.power_iter {
            let nv = self.power_v.iter().map(|x| x * x).sum::<f64>().sqrt();
            for v in self.power_v.iter_mut() {
                *v /= nv;
            }
            symv(&self.ps, &self.power_v, &mut self.g);
            lam = self
                .power_v
                .iter()
                .zip(&self.g)
                .map(|(a, b)| a * b)
                .sum::<f64>();
            std::mem::swap(&mut self.power_v, &mut self.g);
        }
        if !(lam.is_finite() && lam > 0.0) {
            return Err(SetupError::NotPositiveDefinite {
                detail: format!("power iteration gave {lam}"),
            });
        }
        self.lip = (lam * self.settings.step_safety).min(gersh);
        self.ready = true;
        Ok(())
    }

    /// The step-size constant `L` (largest eigenvalue of the scaled Hessian, estimated).
    pub fn lipschitz(&self) -> f64 {
        self.lip
    }

    /// Builds the gradient for `x0`, references `refs` (`r_1..r_H`), input references and
    /// the input applied last, then iterates from `warm`.
    ///
    /// # Allocation
    /// None.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    pub fn solve(
        &mut self,
        x0: &[f64],
        refs: &[f64],
        u_ref: &[f64],
        u_prev: Option<&[f64]>,
        warm: WarmStart,
    ) -> SolveInfo {
        if !self.ready || self.raw_mode {
            return SolveInfo::not_set_up();
        }
        let t0 = self.settings.measure_time.then(Instant::now);
        if x0
            .iter()
            .chain(refs)
            .chain(u_ref)
            .chain(u_prev.unwrap_or(&[]))
            .any(|x| !x.is_finite())
        {
            let mut info = SolveInfo::not_set_up();
            info.status = SolveStatus::NumericalError;
            return info;
        }
        self.c0 = self.cond.gradient(x0, refs, u_ref, u_prev, &mut self.q);
        self.iterate(warm, Some(u_ref), t0)
    }

    /// Solves the QP loaded by [`FistaQp::load_qp`]; `Cold` starts from zero, projected.
    ///
    /// # Allocation
    /// None.
    pub fn solve_qp(&mut self, warm: WarmStart) -> SolveInfo {
        if !self.ready || !self.raw_mode {
            return SolveInfo::not_set_up();
        }
        let t0 = self.settings.measure_time.then(Instant::now);
        self.iterate(warm, None, t0)
    }

    fn iterate(
        &mut self,
        warm: WarmStart,
        u_ref: Option<&[f64]>,
        t0: Option<Instant>,
    ) -> SolveInfo {
        let n = self.q.len();
        for j in 0..n {
            self.qs[j] = self.d[j] * self.q[j];
        }
        // Starting point, in scaled coordinates.
        start_point::<NU>(
            warm,
            &self.sol,
            self.has_solution,
            u_ref,
            &self.d,
            &mut self.y,
        );
        project_all(&self.sets_scaled, &mut self.y);
        self.w.copy_from_slice(&self.y);
        let inv_l = 1.0 / self.lip;
        let mut t = 1.0_f64;
        let mut status = SolveStatus::MaxIterations;
        let mut res = f64::INFINITY;
        let mut iters = 0;
        let limit = self.settings.time_limit;
        for k in 0..self.settings.max_iter {
            iters = k + 1;
            symv(&self.ps, &self.w, &mut self.g);
            for j in 0..n {
                self.y_new[j] = self.w[j] - inv_l * (self.g[j] + self.qs[j]);
            }
            project_all(&self.sets_scaled, &mut self.y_new);
            let mut r = 0.0_f64;
            let mut restart_dot = 0.0;
            for j in 0..n {
                r = r.max((self.d[j] * (self.y_new[j] - self.w[j])).abs());
                restart_dot += (self.w[j] - self.y_new[j]) * (self.y_new[j] - self.y[j]);
            }
            res = r;
            if !r.is_finite() {
                status = SolveStatus::NumericalError;
                break;
            }
            if r <= self.settings.eps_abs {
                std::mem::swap(&mut self.y, &mut self.y_new);
                status = SolveStatus::Solved;
                break;
            }
            if self.settings.adaptive_restart && restart_dot > 0.0 {
                t = 1.0;
                self.w.copy_from_slice(&self.y_new);
            } else {
                let t_new = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
                let beta = (t - 1.0) / t_new;
                for j in 0..n {
                    self.w[j] = self.y_new[j] + beta * (self.y_new[j] - self.y[j]);
                }
                t = t_new;
            }
            std::mem::swap(&mut self.y, &mut self.y_new);
            if limit > 0.0 && k % 16 == 15 {
                if let Some(t0) = t0 {
                    if t0.elapsed().as_secs_f64() > limit {
                        status = SolveStatus::MaxTime;
                        break;
                    }
                }
            }
        }
        if status == SolveStatus::NumericalError || self.y.iter().any(|x| !x.is_finite()) {
            status = SolveStatus::NumericalError;
            // Keep the last finite solution (or the start) as the returned inputs.
            if !self.has_solution {
                self.sol.fill(0.0);
                project_all(&self.sets, &mut self.sol);
            }
        } else {
            for j in 0..n {
                self.sol[j] = self.d[j] * self.y[j];
            }
            self.has_solution = true;
        }
        let objective = self.objective_of_solution();
        SolveInfo {
            status,
            iterations: iters,
            primal_residual: res,
            dual_residual: res,
            objective,
            solve_time_s: t0.map_or(0.0, |t| t.elapsed().as_secs_f64()),
        }
    }

    fn objective_of_solution(&mut self) -> f64 {
        let p = if self.raw_mode {
            &self.raw_p
        } else {
            self.cond.hessian()
        };
        symv(p, &self.sol, &mut self.g);
        let mut s = self.c0;
        for j in 0..self.sol.len() {
            s += self.sol[j] * (0.5 * self.g[j] + self.q[j]);
        }
        s
    }

    /// The stacked inputs of the last solve.
    pub fn solution(&self) -> &[f64] {
        &self.sol
    }

    /// The linear term `q` of the last solve (or of `load_qp`).
    pub fn linear_term(&self) -> &[f64] {
        &self.q
    }

    /// The constant `c0` of the last solve (or of `load_qp`).
    pub fn constant_term(&self) -> f64 {
        self.c0
    }

    /// The Hessian in use (condensed or loaded).
    pub fn hessian_in_use(&self) -> &[f64] {
        self.hessian()
    }

    /// The natural KKT residual `||U - proj(U - (P U + q))||_inf` at the solution.
    ///
    /// # Allocation
    /// None.
    pub fn kkt_residual(&mut self) -> f64 {
        let p = if self.raw_mode {
            &self.raw_p
        } else {
            self.cond.hessian()
        };
        symv(p, &self.sol, &mut self.g);
        for j in 0..self.sol.len() {
            self.w[j] = self.sol[j] - (self.g[j] + self.q[j]);
        }
        project_all(&self.sets, &mut self.w);
        let mut r = 0.0_f64;
        for j in 0..self.sol.len() {
            r = r.max((self.sol[j] - self.w[j]).abs());
        }
        r
    }

    /// Largest violation of the input set by the solution.
    pub fn max_violation(&self) -> f64 {
        self.sets
            .iter()
            .enumerate()
            .map(|(k, s)| s.violation(&self.sol[k * NU..(k + 1) * NU]))
            .fold(0.0, f64::max)
    }

    /// Drops the stored solution, so that `Previous` and `Shifted` start cold.
    pub fn reset_warm_start(&mut self) {
        self.has_solution = false;
    }

    /// Residual helper for tests: the infinity norm of `v`.
    #[doc(hidden)]
    pub fn inf_norm(v: &[f64]) -> f64 {
        inf_norm(v)
    }
}

#[inline]
fn project_all<const NU: usize>(sets: &[StagePolygon<NU>], y: &mut [f64]) {
    for (set, u) in sets.iter().zip(y.chunks_exact_mut(NU)) {
        set.project(u);
    }
}

pub(crate) fn build_sets<const NU: usize>(
    horizon: usize,
    inputs: &InputSet<NU>,
) -> Result<Vec<StagePolygon<NU>>, SetupError> {
    if inputs.lb.len() != horizon || inputs.ub.len() != horizon {
        return Err(SetupError::WrongSize {
            what: "input bounds (stages)",
            expected: horizon,
            found: inputs.lb.len().min(inputs.ub.len()),
        });
    }
    let m = inputs.rows_per_stage;
    if inputs.g.len() != m * horizon || inputs.h.len() != m * horizon {
        return Err(SetupError::WrongSize {
            what: "input rows",
            expected: m * horizon,
            found: inputs.g.len(),
        });
    }
    (0..horizon)
        .map(|i| {
            StagePolygon::new(
                i,
                inputs.lb[i],
                inputs.ub[i],
                &inputs.g[i * m..(i + 1) * m],
                &inputs.h[i * m..(i + 1) * m],
            )
        })
        .collect()
}

/// Writes the scaled starting point `y = U / d` for `warm` into `y`; returns whether it came
/// from the stored solution (`Previous` or `Shifted`). `Cold`, and a warm start that is not
/// available or not finite, start from `u_ref` (zero without one).
pub(crate) fn start_point<const NU: usize>(
    warm: WarmStart,
    sol: &[f64],
    has_solution: bool,
    u_ref: Option<&[f64]>,
    d: &[f64],
    y: &mut [f64],
) -> bool {
    let n = y.len();
    match warm {
        WarmStart::Previous if has_solution => {
            for j in 0..n {
                y[j] = sol[j] / d[j];
            }
            true
        }
        WarmStart::Shifted if has_solution => {
            for j in 0..n {
                let src = if j + NU < n { j + NU } else { j };
                y[j] = sol[src] / d[j];
            }
            true
        }
        WarmStart::Given(u) if u.len() == n && u.iter().all(|x| x.is_finite()) => {
            for j in 0..n {
                y[j] = u[j] / d[j];
            }
            false
        }
        _ => {
            for j in 0..n {
                y[j] = u_ref.map_or(0.0, |u| u[j]) / d[j];
            }
            false
        }
    }
}

/// Checks a condensed QP given directly: sizes, finiteness, symmetry.
pub(crate) fn check_qp(p: &[f64], q: &[f64], c0: f64, n: usize) -> Result<(), SetupError> {
    check_len("P", p, n * n)?;
    check_len("q", q, n)?;
    check_finite("P", p)?;
    check_finite("q", q)?;
    check_finite("c0", &[c0])?;
    check_symmetric(p, n)
}

pub(crate) fn check_symmetric(p: &[f64], n: usize) -> Result<(), SetupError> {
    let scale = inf_norm(p).max(1e-300);
    for j in 0..n {
        for i in 0..j {
            if (p[j * n + i] - p[i * n + j]).abs() > 1e-9 * scale {
                return Err(SetupError::NotPositiveDefinite {
                    detail: format!(
                        "P is not symmetric: P[{i}][{j}] = {} but P[{j}][{i}] = {}",
                        p[j * n + i],
                        p[i * n + j]
                    ),
                });
            }
        }
    }
    Ok(())
}

//! ADMM (OSQP's splitting) on the condensed QP with general inequalities:
//! `min 0.5 U'PU + q'U  s.t.  lb <= U <= ub,  G_i u_i <= h_i,  F_i x_i <= f_i`.
//!
//! Variables are Jacobi-scaled (`U = D y`), general rows normalised. The matrix
//! `K = P + sigma I + rho_box I + A_g' diag(rho) A_g` is factored by faer's Cholesky into
//! preallocated storage at each model update and, when `rho` adapts, again in place.

use super::condense::Condenser;
use super::error::{check_finite, check_len, SetupError};
use super::fista::{build_sets, check_qp, start_point};
use super::kernels::{inf_norm, symv};
use super::problem::{InputSet, Weights};
use super::project::StagePolygon;
use super::settings::AdmmSettings;
use super::status::{SolveInfo, SolveStatus, WarmStart};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    cholesky_in_place, cholesky_in_place_scratch, LltRegularization,
};
use faer::linalg::cholesky::llt::solve::solve_in_place_with_conj;
use faer::{Conj, MatMut, MatRef, Par};
use std::time::Instant;

/// An ADMM solver for the condensed MPC QP with per-stage input rows and optional per-stage
/// state rows `F_i x_i <= f_i` (`mx` rows per stage, i = 1..H).
///
/// # Allocation
/// [`AdmmQp::new`] allocates everything, including faer's factorisation workspace; nothing
/// else allocates.
pub struct AdmmQp<const NX: usize, const NU: usize> {
    settings: AdmmSettings,
    cond: Condenser<NX, NU>,
    sets: Vec<StagePolygon<NU>>,
    horizon: usize,
    mu: usize,
    mx: usize,
    /// Input-row data per stage (unscaled): `g` rows and `h`.
    in_g: Vec<[f64; NU]>,
    in_h: Vec<f64>,
    in_lb: Vec<f64>,
    in_ub: Vec<f64>,
    /// State rows `F_i` (H * mx rows of NX) and bounds `f_i`.
    st_f: Vec<[f64; NX]>,
    st_b: Vec<f64>,
    raw_p: Vec<f64>,
    raw_mode: bool,
    ready: bool,
    d: Vec<f64>,
    ps: Vec<f64>,
    /// General rows in scaled variables, row-major `mg x n`, normalised.
    ag: Vec<f64>,
    /// Row norms used to normalise the general rows.
    row_scale: Vec<f64>,
    /// Upper bounds of the general rows (scaled): input rows fixed, state rows per solve.
    ug: Vec<f64>,
    lo_box: Vec<f64>,
    hi_box: Vec<f64>,
    rho: f64,
    kfac: Vec<f64>,
    mem: MemBuffer,
    q: Vec<f64>,
    qs: Vec<f64>,
    c0: f64,
    x: Vec<f64>,
    xt: Vec<f64>,
    z: Vec<f64>,
    zt: Vec<f64>,
    y: Vec<f64>,
    tmp: Vec<f64>,
    tmp_m: Vec<f64>,
    sol: Vec<f64>,
    y_sol: Vec<f64>,
    has_solution: bool,
}

impl<const NX: usize, const NU: usize> AdmmQp<NX, NU> {
    /// A solver for `horizon` stages, the input set, and `state_rows` rows per stage.
    ///
    /// # Errors
    /// As [`super::FistaQp::new`].
    ///
    /// # Allocation
    /// Allocates all storage.
    pub fn new(
        horizon: usize,
        weights: Weights<NX, NU>,
        inputs: &InputSet<NU>,
        state_rows: usize,
        settings: AdmmSettings,
    ) -> Result<Self, SetupError> {
        settings.validate()?;
        let cond = Condenser::new(horizon, weights)?;
        let sets = build_sets(horizon, inputs)?;
        let n = NU * horizon;
        let mu = inputs.rows_per_stage;
        let mg = horizon * (mu + state_rows);
        let req = cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default());
        let mut s = Self {
            settings,
            cond,
            sets,
            horizon,
            mu,
            mx: state_rows,
            in_g: inputs.g.clone(),
            in_h: inputs.h.clone(),
            in_lb: inputs.lb.iter().flatten().copied().collect(),
            in_ub: inputs.ub.iter().flatten().copied().collect(),
            st_f: vec![[0.0; NX]; horizon * state_rows],
            st_b: vec![f64::INFINITY; horizon * state_rows],
            raw_p: vec![0.0; n * n],
            raw_mode: false,
            ready: false,
            d: vec![1.0; n],
            ps: vec![0.0; n * n],
            ag: vec![0.0; mg * n],
            row_scale: vec![1.0; mg],
            ug: vec![f64::INFINITY; mg],
            lo_box: vec![0.0; n],
            hi_box: vec![0.0; n],
            rho: settings.rho,
            kfac: vec![0.0; n * n],
            mem: MemBuffer::new(req),
            q: vec![0.0; n],
            qs: vec![0.0; n],
            c0: 0.0,
            x: vec![0.0; n],
            xt: vec![0.0; n],
            z: vec![0.0; n + mg],
            zt: vec![0.0; n + mg],
            y: vec![0.0; n + mg],
            tmp: vec![0.0; n],
            tmp_m: vec![0.0; n + mg],
            sol: vec![0.0; n],
            y_sol: vec![0.0; n + mg],
            has_solution: false,
        };
        s.in_lb.truncate(n);
        s.in_ub.truncate(n);
        Ok(s)
    }

    /// The condenser.
    pub fn condenser(&self) -> &Condenser<NX, NU> {
        &self.cond
    }

    /// Mutable access to the condenser; call `update_model` afterwards.
    pub fn condenser_mut(&mut self) -> &mut Condenser<NX, NU> {
        self.ready = false;
        &mut self.cond
    }

    /// The per-stage input sets.
    pub fn input_sets(&self) -> &[StagePolygon<NU>] {
        &self.sets
    }

    /// Sets the state rows `F_i` (`H * mx` rows of `NX`, stage i = 1..H after stage) and their
    /// bounds `f_i` (`H * mx`, may be `+inf`). Takes effect at the next `update_model`.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes or non-finite rows.
    ///
    /// # Allocation
    /// None.
    pub fn set_state_rows(&mut self, f: &[f64], bounds: &[f64]) -> Result<(), SetupError> {
        let m = self.horizon * self.mx;
        check_len("state rows F", f, m * NX)?;
        check_len("state bounds f", bounds, m)?;
        check_finite("state rows F", f)?;
        if let Some(i) = bounds
            .iter()
            .position(|b| b.is_nan() || *b == f64::NEG_INFINITY)
        {
            return Err(SetupError::NonFinite {
                what: "state bounds f",
                index: i,
            });
        }
        for (r, row) in self.st_f.iter_mut().enumerate() {
            row.copy_from_slice(&f[r * NX..(r + 1) * NX]);
        }
        self.st_b.copy_from_slice(bounds);
        self.ready = false;
        Ok(())
    }

    /// Changes only the state-row bounds `f_i` (no refactorisation).
    ///
    /// # Errors
    /// [`SetupError`] for a wrong size or NaN.
    pub fn set_state_bounds(&mut self, bounds: &[f64]) -> Result<(), SetupError> {
        check_len("state bounds f", bounds, self.horizon * self.mx)?;
        if let Some(i) = bounds
            .iter()
            .position(|b| b.is_nan() || *b == f64::NEG_INFINITY)
        {
            return Err(SetupError::NonFinite {
                what: "state bounds f",
                index: i,
            });
        }
        self.st_b.copy_from_slice(bounds);
        Ok(())
    }

    /// Loads the model, condenses, builds the constraint rows and factors `K`.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data or a failed factorisation.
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

    /// Loads a condensed QP directly (see [`super::FistaQp::load_qp`]); state rows are ignored.
    ///
    /// # Errors
    /// As [`super::FistaQp::load_qp`].
    pub fn load_qp(&mut self, p: &[f64], q: &[f64], c0: f64) -> Result<(), SetupError> {
        self.ready = false;
        check_qp(p, q, c0, self.q.len())?;
        self.raw_p.copy_from_slice(p);
        self.q.copy_from_slice(q);
        self.c0 = c0;
        self.raw_mode = true;
        self.prepare()
    }

    fn prepare(&mut self) -> Result<(), SetupError> {
        let n = self.q.len();
        let h = self.horizon;
        {
            let p = if self.raw_mode {
                &self.raw_p
            } else {
                self.cond.hessian()
            };
            for j in 0..n {
                let pjj = p[j * n + j];
                if pjj.is_nan() || pjj <= 0.0 {
                    return Err(SetupError::NotPositiveDefinite {
                        detail: format!("diagonal entry {j} is {pjj}"),
                    });
                }
                self.d[j] = 1.0 / pjj.sqrt();
            }
            for j in 0..n {
                for i in 0..n {
                    self.ps[j * n + i] = self.d[i] * p[j * n + i] * self.d[j];
                }
            }
        }
        for j in 0..n {
            self.lo_box[j] = self.in_lb[j] / self.d[j];
            self.hi_box[j] = self.in_ub[j] / self.d[j];
        }
        // General rows: input rows (block diagonal), then state rows F_i G_{i,.} (if not raw).
        self.ag.fill(0.0);
        let mut row = 0;
        for i in 0..h {
            for k in 0..self.mu {
                let g = self.in_g[i * self.mu + k];
                for c in 0..NU {
                    self.ag[row * n + i * NU + c] = g[c] * self.d[i * NU + c];
                }
                row += 1;
            }
        }
        let state_start = row;
        if !self.raw_mode {
            for i in 1..=h {
                for k in 0..self.mx {
                    let f = self.st_f[(i - 1) * self.mx + k];
                    for j in 0..i {
                        let gm = self.cond.sensitivity(i, j);
                        for c in 0..NU {
                            let mut s = 0.0;
                            for r in 0..NX {
                                s += f[r] * gm[r][c];
                            }
                            self.ag[row * n + j * NU + c] = s * self.d[j * NU + c];
                        }
                    }
                    row += 1;
                }
            }
        }
        debug_assert!(row <= self.row_scale.len());
        for r in 0..self.row_scale.len() {
            let nr = self.ag[r * n..(r + 1) * n]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
            let s = if nr > 1e-12 { 1.0 / nr } else { 1.0 };
            self.row_scale[r] = s;
            for v in &mut self.ag[r * n..(r + 1) * n] {
                *v *= s;
            }
        }
        for r in 0..state_start {
            self.ug[r] = self.in_h[r] * self.row_scale[r];
        }
        self.rho = self.settings.rho;
        self.factor()?;
        self.ready = true;
        Ok(())
    }

    /// `K = Ps + (sigma + rho) I + rho Ag'Ag`, factored in place.
    fn factor(&mut self) -> Result<(), SetupError> {
        let n = self.q.len();
        let mg = self.row_scale.len();
        self.kfac.copy_from_slice(&self.ps);
        for j in 0..n {
            self.kfac[j * n + j] += self.settings.sigma + self.rho;
        }
        for r in 0..mg {
            let a = &self.ag[r * n..(r + 1) * n];
            if a.iter().all(|&x| x == 0.0) {
                continue;
            }
            for j in 0..n {
                let aj = a[j];
                if aj == 0.0 {
                    continue;
                }
                for i in 0..n {
                    self.kfac[j * n + i] += self.rho * a[i] * aj;
                }
            }
        }
        let mat = MatMut::from_column_major_slice_mut(&mut self.kfac, n, n);
        let stack = MemStack::new(&mut self.mem);
        cholesky_in_place(
            mat,
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .map_err(|e| SetupError::NotPositiveDefinite {
            detail: format!("Cholesky of the ADMM matrix failed: {e:?}"),
        })?;
        Ok(())
    }

    /// Builds the gradient and the state-row bounds for `x0`, then iterates from `warm`.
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
        let base = self.horizon * self.mu;
        for i in 1..=self.horizon {
            let xb = *self.cond.free_response(i);
            for k in 0..self.mx {
                let r = (i - 1) * self.mx + k;
                let f = self.st_f[r];
                let fx: f64 = (0..NX).map(|c| f[c] * xb[c]).sum();
                self.ug[base + r] = (self.st_b[r] - fx) * self.row_scale[base + r];
            }
        }
        self.iterate(warm, Some(u_ref), t0)
    }

    /// Solves the QP loaded by [`AdmmQp::load_qp`].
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

    /// `out = [x; Ag x]`.
    fn apply_a(ag: &[f64], n: usize, x: &[f64], out: &mut [f64]) {
        out[..n].copy_from_slice(x);
        for (r, o) in out[n..].iter_mut().enumerate() {
            let a = &ag[r * n..(r + 1) * n];
            let mut s = 0.0;
            for j in 0..n {
                s += a[j] * x[j];
            }
            *o = s;
        }
    }

    /// `out = [I, Ag'] v`.
    fn apply_at(ag: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&v[..n]);
        for (r, &vr) in v[n..].iter().enumerate() {
            if vr == 0.0 {
                continue;
            }
            let a = &ag[r * n..(r + 1) * n];
            for j in 0..n {
                out[j] += a[j] * vr;
            }
        }
    }

    fn clamp_z(&self, z: &mut [f64]) {
        let n = self.q.len();
        for j in 0..n {
            z[j] = z[j].clamp(self.lo_box[j], self.hi_box[j]);
        }
        for (r, zr) in z[n..].iter_mut().enumerate() {
            *zr = zr.min(self.ug[r]);
        }
    }

    fn iterate(
        &mut self,
        warm: WarmStart,
        u_ref: Option<&[f64]>,
        t0: Option<Instant>,
    ) -> SolveInfo {
        let n = self.q.len();
        let m = n + self.row_scale.len();
        for j in 0..n {
            self.qs[j] = self.d[j] * self.q[j];
        }
        let keep_dual = start_point::<NU>(
            warm,
            &self.sol,
            self.has_solution,
            u_ref,
            &self.d,
            &mut self.x,
        );
        if keep_dual {
            self.y.copy_from_slice(&self.y_sol);
        } else {
            self.y.fill(0.0);
        }
        Self::apply_a(&self.ag, n, &self.x, &mut self.z);
        let mut z = std::mem::take(&mut self.z);
        self.clamp_z(&mut z);
        self.z = z;

        let (alpha, sigma) = (self.settings.alpha, self.settings.sigma);
        let mut status = SolveStatus::MaxIterations;
        let (mut rp, mut rd) = (f64::INFINITY, f64::INFINITY);
        let mut iters = 0;
        let limit = self.settings.time_limit;
        for k in 0..self.settings.max_iter {
            iters = k + 1;
            // rhs = sigma x - q + A'(rho z - y)
            for i in 0..m {
                self.tmp_m[i] = self.rho * self.z[i] - self.y[i];
            }
            Self::apply_at(&self.ag, n, &self.tmp_m, &mut self.xt);
            for j in 0..n {
                self.xt[j] += sigma * self.x[j] - self.qs[j];
            }
            {
                let l = MatRef::from_column_major_slice(&self.kfac, n, n);
                let rhs = MatMut::from_column_major_slice_mut(&mut self.xt, n, 1);
                let stack = MemStack::new(&mut self.mem);
                solve_in_place_with_conj(l, Conj::No, rhs, Par::Seq, stack);
            }
            Self::apply_a(&self.ag, n, &self.xt, &mut self.zt);
            for j in 0..n {
                self.x[j] = alpha * self.xt[j] + (1.0 - alpha) * self.x[j];
            }
            for i in 0..m {
                let zh = alpha * self.zt[i] + (1.0 - alpha) * self.z[i];
                self.zt[i] = zh; // keep z-hat
                self.z[i] = zh + self.y[i] / self.rho;
            }
            let mut z = std::mem::take(&mut self.z);
            self.clamp_z(&mut z);
            self.z = z;
            for i in 0..m {
                self.y[i] += self.rho * (self.zt[i] - self.z[i]);
            }
            let check = k % 5 == 4 || k + 1 == self.settings.max_iter;
            let adapt = self.settings.adaptive_rho_interval > 0
                && k % self.settings.adaptive_rho_interval
                    == self.settings.adaptive_rho_interval - 1;
            if check || adapt {
                // Residuals in scaled space.
                Self::apply_a(&self.ag, n, &self.x, &mut self.tmp_m);
                let mut rpk = 0.0_f64;
                for i in 0..m {
                    rpk = rpk.max((self.tmp_m[i] - self.z[i]).abs());
                }
                let ax = inf_norm(&self.tmp_m);
                let zn = inf_norm(&self.z);
                symv(&self.ps, &self.x, &mut self.tmp);
                let px = inf_norm(&self.tmp);
                Self::apply_at(&self.ag, n, &self.y, &mut self.xt);
                let aty = inf_norm(&self.xt);
                let mut rdk = 0.0_f64;
                for j in 0..n {
                    rdk = rdk.max((self.tmp[j] + self.qs[j] + self.xt[j]).abs());
                }
                rp = rpk;
                rd = rdk;
                if !(rp.is_finite() && rd.is_finite()) {
                    status = SolveStatus::NumericalError;
                    break;
                }
                let (ea, er) = (self.settings.eps_abs, self.settings.eps_rel);
                let pscale = ax.max(zn);
                let dscale = px.max(aty).max(inf_norm(&self.qs));
                if rp <= ea + er * pscale && rd <= ea + er * dscale {
                    status = SolveStatus::Solved;
                    break;
                }
                if adapt && rp > 0.0 && rd > 0.0 {
                    let ratio = ((rp / pscale.max(1e-30)) / (rd / dscale.max(1e-30))).sqrt();
                    let new_rho = (self.rho * ratio).clamp(1e-6, 1e6);
                    let tol = self.settings.adaptive_rho_tolerance;
                    if new_rho > self.rho * tol || new_rho < self.rho / tol {
                        self.rho = new_rho;
                        if self.factor().is_err() {
                            status = SolveStatus::NumericalError;
                            break;
                        }
                    }
                }
            }
            if limit > 0.0 && k % 16 == 15 {
                if let Some(t0) = t0 {
                    if t0.elapsed().as_secs_f64() > limit {
                        status = SolveStatus::MaxTime;
                        break;
                    }
                }
            }
        }
        if status == SolveStatus::NumericalError || self.x.iter().any(|v| !v.is_finite()) {
            status = SolveStatus::NumericalError;
            if !self.has_solution {
                self.sol.fill(0.0);
                for (set, u) in self.sets.iter().zip(self.sol.chunks_exact_mut(NU)) {
                    set.project(u);
                }
            }
        } else {
            for j in 0..n {
                self.sol[j] = self.d[j] * self.x[j];
            }
            // ADMM's x is feasible only to its tolerance; the inputs a vehicle receives must
            // satisfy the limits exactly, so project them (a change of the order of the residual).
            for (set, u) in self.sets.iter().zip(self.sol.chunks_exact_mut(NU)) {
                set.project(u);
            }
            self.y_sol.copy_from_slice(&self.y);
            self.has_solution = true;
        }
        let p = if self.raw_mode {
            &self.raw_p
        } else {
            self.cond.hessian()
        };
        symv(p, &self.sol, &mut self.tmp);
        let mut obj = self.c0;
        for j in 0..n {
            obj += self.sol[j] * (0.5 * self.tmp[j] + self.q[j]);
        }
        SolveInfo {
            status,
            iterations: iters,
            primal_residual: rp,
            dual_residual: rd,
            objective: obj,
            solve_time_s: t0.map_or(0.0, |t| t.elapsed().as_secs_f64()),
        }
    }

    /// The stacked inputs of the last solve.
    pub fn solution(&self) -> &[f64] {
        &self.sol
    }

    /// The linear term `q` of the last solve.
    pub fn linear_term(&self) -> &[f64] {
        &self.q
    }

    /// The constant `c0` of the last solve.
    pub fn constant_term(&self) -> f64 {
        self.c0
    }

    /// The Hessian in use.
    pub fn hessian_in_use(&self) -> &[f64] {
        if self.raw_mode {
            &self.raw_p
        } else {
            self.cond.hessian()
        }
    }

    /// The current penalty `rho`.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// Largest violation of the state rows by the predicted states of the solution
    /// (condensed model), 0 when all hold.
    pub fn max_state_violation(&self) -> f64 {
        let mut worst = 0.0_f64;
        for i in 1..=self.horizon {
            let mut x = *self.cond.free_response(i);
            for j in 0..i {
                let g = self.cond.sensitivity(i, j);
                for r in 0..NX {
                    for c in 0..NU {
                        x[r] += g[r][c] * self.sol[j * NU + c];
                    }
                }
            }
            for k in 0..self.mx {
                let r = (i - 1) * self.mx + k;
                let fx: f64 = (0..NX).map(|c| self.st_f[r][c] * x[c]).sum();
                worst = worst.max(fx - self.st_b[r]);
            }
        }
        worst
    }

    /// Drops the stored solution, so that `Previous` and `Shifted` start cold.
    pub fn reset_warm_start(&mut self) {
        self.has_solution = false;
    }
}

//! ADMM (OSQP's splitting) on the condensed QP with general inequalities:
//! `min 0.5 U'PU + q'U  s.t.  lb <= U <= ub,  G_i u_i <= h_i,  F_i x_i <= f_i`.
//!
//! Variables are Jacobi-scaled (`U = D y`), general rows normalised. The matrix
//! `K = P + sigma I + rho_box I + A_g' diag(rho) A_g` is factored by faer's Cholesky into
//! preallocated storage at each model update and, when `rho` adapts, again in place. Host
//! only (`std`, `f64`): faer does the factorisation.

use super::core::{start_point, Algorithm, Ctx, QpSolver};
use super::dims::{Carver, Dims};
use super::error::{HessianDefect, SetupError};
use super::kernels::{inf_norm, symv};
use super::settings::AdmmSettings;
use super::status::{Iterate, SolveInfo, SolveStatus, WarmStart};
use crate::clock::Stopwatch;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    cholesky_in_place, cholesky_in_place_scratch, LltRegularization,
};
use faer::linalg::cholesky::llt::solve::solve_in_place_with_conj;
use faer::{Conj, MatMut, MatRef, Par};

/// ADMM (see the [module docs](self)): the algorithm of a [`QpSolver`], with per-stage input
/// rows and optional per-stage state rows.
pub struct Admm {
    settings: AdmmSettings,
    rho: f64,
    /// faer's factorisation workspace, allocated once.
    mem: MemBuffer,
}

impl core::fmt::Debug for Admm {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Admm")
            .field("settings", &self.settings)
            .field("rho", &self.rho)
            .finish_non_exhaustive()
    }
}

impl Admm {
    /// The current penalty `rho`.
    pub fn rho(&self) -> f64 {
        self.rho
    }
}

/// An ADMM solver for the condensed MPC QP, on vectors.
pub type AdmmQp<const NX: usize, const NU: usize> = QpSolver<Admm, NX, NU, f64>;

/// General rows: the input rows and the state rows of every stage.
const fn general_rows(d: &Dims) -> usize {
    d.horizon * (d.input_rows + d.state_rows)
}

/// Scalars of ADMM's own storage.
pub const fn storage_len(d: &Dims) -> usize {
    let (n, mg) = (d.n(), general_rows(d));
    let m = n + mg;
    n + n * n + mg * n + mg + mg + n + n + n * n + n + n + n + 3 * m + n + 2 * m
}

struct View<'a> {
    d: &'a mut [f64],
    ps: &'a mut [f64],
    /// General rows in scaled variables, row-major `mg x n`, normalised.
    ag: &'a mut [f64],
    /// Row norms used to normalise the general rows.
    row_scale: &'a mut [f64],
    /// Upper bounds of the general rows (scaled): input rows fixed, state rows per solve.
    ug: &'a mut [f64],
    lo_box: &'a mut [f64],
    hi_box: &'a mut [f64],
    kfac: &'a mut [f64],
    qs: &'a mut [f64],
    x: &'a mut [f64],
    xt: &'a mut [f64],
    z: &'a mut [f64],
    zt: &'a mut [f64],
    y: &'a mut [f64],
    tmp: &'a mut [f64],
    tmp_m: &'a mut [f64],
    y_sol: &'a mut [f64],
}

fn view<'a>(d: &Dims, buf: &'a mut [f64]) -> View<'a> {
    let (n, mg) = (d.n(), general_rows(d));
    let m = n + mg;
    let mut c = Carver::new(buf);
    View {
        d: c.take(n),
        ps: c.take(n * n),
        ag: c.take(mg * n),
        row_scale: c.take(mg),
        ug: c.take(mg),
        lo_box: c.take(n),
        hi_box: c.take(n),
        kfac: c.take(n * n),
        qs: c.take(n),
        x: c.take(n),
        xt: c.take(n),
        z: c.take(m),
        zt: c.take(m),
        y: c.take(m),
        tmp: c.take(n),
        tmp_m: c.take(m),
        y_sol: c.take(m),
    }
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

fn clamp_z(lo_box: &[f64], hi_box: &[f64], ug: &[f64], z: &mut [f64]) {
    let n = lo_box.len();
    for j in 0..n {
        z[j] = z[j].clamp(lo_box[j], hi_box[j]);
    }
    for (r, zr) in z[n..].iter_mut().enumerate() {
        *zr = zr.min(ug[r]);
    }
}

impl Admm {
    /// `K = Ps + (sigma + rho) I + rho Ag'Ag`, factored in place.
    fn factor(&mut self, v: &mut View<'_>, n: usize) -> Result<(), SetupError> {
        let mg = v.row_scale.len();
        v.kfac.copy_from_slice(v.ps);
        for j in 0..n {
            v.kfac[j * n + j] += self.settings.sigma + self.rho;
        }
        for r in 0..mg {
            let a = &v.ag[r * n..(r + 1) * n];
            if a.iter().all(|&x| x == 0.0) {
                continue;
            }
            for j in 0..n {
                let aj = a[j];
                if aj == 0.0 {
                    continue;
                }
                for i in 0..n {
                    v.kfac[j * n + i] += self.rho * a[i] * aj;
                }
            }
        }
        let mat = MatMut::from_column_major_slice_mut(v.kfac, n, n);
        let stack = MemStack::new(&mut self.mem);
        cholesky_in_place(
            mat,
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .map_err(|e| {
            let faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } = e;
            SetupError::NotPositiveDefinite {
                defect: HessianDefect::Pivot {
                    pivot: index,
                    value: f64::NAN,
                },
            }
        })?;
        Ok(())
    }
}

impl<const NX: usize, const NU: usize> Algorithm<NX, NU, f64> for Admm {
    type Settings = AdmmSettings;
    const NAME: &'static str = "admm";
    const STATE_ROWS: bool = true;

    fn storage_len(dims: &Dims) -> (usize, usize) {
        (storage_len(dims), 0)
    }

    fn new(settings: AdmmSettings, dims: &Dims) -> Result<Self, SetupError> {
        let req = cholesky_in_place_scratch::<f64>(dims.n(), Par::Seq, Default::default());
        Ok(Self {
            settings,
            rho: settings.rho,
            mem: MemBuffer::new(req),
        })
    }

    fn settings(&self) -> &AdmmSettings {
        &self.settings
    }

    fn settings_mut(&mut self) -> &mut AdmmSettings {
        &mut self.settings
    }

    fn init(&mut self, ctx: &mut Ctx<'_, NX, NU, f64>) {
        let dims = ctx.dims;
        let v = view(&dims, ctx.alg);
        v.d.fill(1.0);
        v.row_scale.fill(1.0);
        v.ug.fill(f64::INFINITY);
    }

    fn prepare(&mut self, ctx: &mut Ctx<'_, NX, NU, f64>) -> Result<(), SetupError> {
        let dims = ctx.dims;
        let (n, h) = (dims.n(), dims.horizon);
        let (mu, mx) = (dims.input_rows, dims.state_rows);
        let mut v = view(&dims, ctx.alg);
        {
            let p = &*ctx.cv.p;
            for j in 0..n {
                let pjj = p[j * n + j];
                if pjj.is_nan() || pjj <= 0.0 {
                    return Err(SetupError::NotPositiveDefinite {
                        defect: HessianDefect::Diagonal {
                            index: j,
                            value: pjj,
                        },
                    });
                }
                v.d[j] = 1.0 / pjj.sqrt();
            }
            for j in 0..n {
                for i in 0..n {
                    v.ps[j * n + i] = v.d[i] * p[j * n + i] * v.d[j];
                }
            }
        }
        let lb = ctx.inputs.lb.as_flattened();
        let ub = ctx.inputs.ub.as_flattened();
        for j in 0..n {
            v.lo_box[j] = lb[j] / v.d[j];
            v.hi_box[j] = ub[j] / v.d[j];
        }
        // General rows: input rows (block diagonal), then state rows F_i G_{i,.} (if not raw).
        v.ag.fill(0.0);
        let mut row = 0;
        for i in 0..h {
            for k in 0..mu {
                let g = ctx.inputs.g[i * mu + k];
                for c in 0..NU {
                    v.ag[row * n + i * NU + c] = g[c] * v.d[i * NU + c];
                }
                row += 1;
            }
        }
        let state_start = row;
        if !ctx.raw {
            for i in 1..=h {
                for k in 0..mx {
                    let f = ctx.st_f[(i - 1) * mx + k];
                    for j in 0..i {
                        let gm = super::condense::sensitivity_in::<NX, NU, f64>(
                            ctx.cv.gamma.as_flattened().as_flattened(),
                            h,
                            i,
                            j,
                        );
                        for c in 0..NU {
                            let mut s = 0.0;
                            for r in 0..NX {
                                s += f[r] * gm[r][c];
                            }
                            v.ag[row * n + j * NU + c] = s * v.d[j * NU + c];
                        }
                    }
                    row += 1;
                }
            }
        }
        for r in 0..v.row_scale.len() {
            let nr = v.ag[r * n..(r + 1) * n]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
            let s = if nr > 1e-12 { 1.0 / nr } else { 1.0 };
            v.row_scale[r] = s;
            for x in &mut v.ag[r * n..(r + 1) * n] {
                *x *= s;
            }
        }
        for r in 0..state_start {
            v.ug[r] = ctx.inputs.h[r] * v.row_scale[r];
        }
        if ctx.raw {
            v.ug[state_start..].fill(f64::INFINITY);
        }
        self.rho = self.settings.rho;
        self.factor(&mut v, n)
    }

    fn iterate(
        &mut self,
        ctx: &mut Ctx<'_, NX, NU, f64>,
        warm: WarmStart<'_, f64>,
        u_ref: Option<&[f64]>,
        watch: &Stopwatch,
    ) -> SolveInfo<f64> {
        let dims = ctx.dims;
        let n = dims.n();
        let mut v = view(&dims, ctx.alg);
        let m = n + v.row_scale.len();
        if !ctx.raw {
            let base = dims.horizon * dims.input_rows;
            for (r, rhs) in ctx.st_rhs.iter().enumerate() {
                v.ug[base + r] = rhs * v.row_scale[base + r];
            }
        }
        for j in 0..n {
            v.qs[j] = v.d[j] * ctx.q[j];
        }
        let keep_dual = start_point::<NU, f64>(warm, ctx.sol, *ctx.has_solution, u_ref, v.x);
        for j in 0..n {
            v.x[j] /= v.d[j];
        }
        if keep_dual {
            v.y.copy_from_slice(v.y_sol);
        } else {
            v.y.fill(0.0);
        }
        apply_a(v.ag, n, v.x, v.z);
        clamp_z(v.lo_box, v.hi_box, v.ug, v.z);

        let (alpha, sigma) = (self.settings.alpha, self.settings.sigma);
        let mut status = SolveStatus::MaxIterations(Iterate::InInputSet);
        let (mut rp, mut rd) = (f64::INFINITY, f64::INFINITY);
        let mut iters = 0;
        let limit = self.settings.time_limit;
        for k in 0..self.settings.max_iter {
            iters = k + 1;
            // rhs = sigma x - q + A'(rho z - y)
            for i in 0..m {
                v.tmp_m[i] = self.rho * v.z[i] - v.y[i];
            }
            apply_at(v.ag, n, v.tmp_m, v.xt);
            for j in 0..n {
                v.xt[j] += sigma * v.x[j] - v.qs[j];
            }
            {
                let l = MatRef::from_column_major_slice(v.kfac, n, n);
                let rhs = MatMut::from_column_major_slice_mut(v.xt, n, 1);
                let stack = MemStack::new(&mut self.mem);
                solve_in_place_with_conj(l, Conj::No, rhs, Par::Seq, stack);
            }
            apply_a(v.ag, n, v.xt, v.zt);
            for j in 0..n {
                v.x[j] = alpha * v.xt[j] + (1.0 - alpha) * v.x[j];
            }
            for i in 0..m {
                let zh = alpha * v.zt[i] + (1.0 - alpha) * v.z[i];
                v.zt[i] = zh; // keep z-hat
                v.z[i] = zh + v.y[i] / self.rho;
            }
            clamp_z(v.lo_box, v.hi_box, v.ug, v.z);
            for i in 0..m {
                v.y[i] += self.rho * (v.zt[i] - v.z[i]);
            }
            let check = k % 5 == 4 || k + 1 == self.settings.max_iter;
            let adapt = self.settings.adaptive_rho_interval > 0
                && k % self.settings.adaptive_rho_interval
                    == self.settings.adaptive_rho_interval - 1;
            if check || adapt {
                // Residuals in scaled space.
                apply_a(v.ag, n, v.x, v.tmp_m);
                let mut rpk = 0.0_f64;
                for i in 0..m {
                    rpk = rpk.max((v.tmp_m[i] - v.z[i]).abs());
                }
                let ax = inf_norm(v.tmp_m);
                let zn = inf_norm(v.z);
                symv(v.ps, v.x, v.tmp);
                let px = inf_norm(v.tmp);
                apply_at(v.ag, n, v.y, v.xt);
                let aty = inf_norm(v.xt);
                let mut rdk = 0.0_f64;
                for j in 0..n {
                    rdk = rdk.max((v.tmp[j] + v.qs[j] + v.xt[j]).abs());
                }
                rp = rpk;
                rd = rdk;
                if !(rp.is_finite() && rd.is_finite()) {
                    status = SolveStatus::NumericalError;
                    break;
                }
                let (ea, er) = (self.settings.eps_abs, self.settings.eps_rel);
                let pscale = ax.max(zn);
                let dscale = px.max(aty).max(inf_norm(v.qs));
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
                        if self.factor(&mut v, n).is_err() {
                            status = SolveStatus::NumericalError;
                            break;
                        }
                    }
                }
            }
            if k % 16 == 15 && watch.over(limit) {
                status = SolveStatus::MaxTime(Iterate::InInputSet);
                break;
            }
        }
        if status == SolveStatus::NumericalError || v.x.iter().any(|x| !x.is_finite()) {
            status = SolveStatus::NumericalError;
            if !*ctx.has_solution {
                ctx.sol.fill(0.0);
                ctx.inputs.project_all(ctx.sol);
            }
        } else {
            for j in 0..n {
                ctx.sol[j] = v.d[j] * v.x[j];
            }
            // ADMM's x is feasible only to its tolerance; the inputs a vehicle receives must
            // satisfy the limits exactly, so project them (a change of the order of the residual).
            ctx.inputs.project_all(ctx.sol);
            v.y_sol.copy_from_slice(v.y);
            *ctx.has_solution = true;
        }
        SolveInfo {
            status,
            iterations: iters,
            qp_iterations: iters,
            primal_residual: rp,
            dual_residual: rd,
            objective: f64::NAN,
            solve_time_s: 0.0,
            active: 0,
        }
    }
}

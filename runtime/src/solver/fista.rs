//! FISTA on the condensed QP: projected accelerated gradient in Jacobi-scaled coordinates,
//! with the exact per-stage projection, gradient-based adaptive restart and warm starts.

use super::core::{start_point, Algorithm, Ctx, QpSolver};
use super::dims::{Carver, Dims};
use super::error::{HessianDefect, SetupError};
use super::kernels::symv;
use super::project::{build_polygon, StageSet};
use super::settings::FistaSettings;
use super::status::{Iterate, SolveInfo, SolveStatus, WarmStart};
use crate::clock::Stopwatch;
use crate::real::Real;

/// FISTA (see the [module docs](self)): the algorithm of a [`QpSolver`].
#[derive(Clone, Copy, Debug)]
pub struct Fista<T> {
    settings: FistaSettings,
    /// Lipschitz constant of the scaled gradient.
    lip: T,
}

/// A FISTA solver for the condensed MPC QP of `NX` states, `NU` inputs and a run-time
/// horizon, on vectors (the generated wrappers fix the horizon at compile time).
pub type FistaQp<const NX: usize, const NU: usize, T = f64> = QpSolver<Fista<T>, NX, NU, T>;

impl<T: Real> Fista<T> {
    /// The step-size constant `L` (largest eigenvalue of the scaled Hessian, estimated).
    pub fn lipschitz(&self) -> T {
        self.lip
    }
}

/// Scalars of FISTA's own storage.
pub const fn storage_len(d: &Dims) -> usize {
    let parts = parts(d);
    let mut s = 0;
    let mut i = 0;
    while i < parts.len() {
        s += parts[i];
        i += 1;
    }
    s
}

/// FISTA's parts, in carving order.
const fn parts(d: &Dims) -> [usize; 12] {
    let n = d.n();
    let h = d.horizon;
    [
        n,                        // D
        n * n,                    // D P D
        n,                        // scaled lb
        n,                        // scaled ub
        h * d.input_rows * d.nu,  // scaled rows
        h * d.polygon_len(),      // scaled polygons
        4 * d.polygon_capacity(), // their clipping scratch
        n,                        // power-iteration vector
        n,                        // scaled q
        n,                        // y
        n,                        // y_new
        2 * n,                    // w, g
    ]
}

struct View<'a, const NU: usize, T> {
    d: &'a mut [T],
    ps: &'a mut [T],
    slo: &'a mut [[T; NU]],
    shi: &'a mut [[T; NU]],
    sg: &'a mut [[T; NU]],
    spoly: &'a mut [T],
    sscratch: &'a mut [T],
    power_v: &'a mut [T],
    qs: &'a mut [T],
    y: &'a mut [T],
    y_new: &'a mut [T],
    w: &'a mut [T],
    g: &'a mut [T],
}

fn view<'a, const NU: usize, T: Real>(dims: &Dims, buf: &'a mut [T]) -> View<'a, NU, T> {
    let p = parts(dims);
    let n = dims.n();
    let mut c = Carver::new(buf);
    View {
        d: c.take(p[0]),
        ps: c.take(p[1]),
        slo: c.arrays::<NU>(dims.horizon),
        shi: c.arrays::<NU>(dims.horizon),
        sg: c.arrays::<NU>(dims.horizon * dims.input_rows),
        spoly: c.take(p[5]),
        sscratch: c.take(p[6]),
        power_v: c.take(p[7]),
        qs: c.take(p[8]),
        y: c.take(p[9]),
        y_new: c.take(p[10]),
        w: c.take(n),
        g: c.take(n),
    }
}

/// Projects `y` onto the scaled sets (whose right-hand sides are `h`).
fn project_scaled<const NU: usize, T: Real>(
    dims: &Dims,
    slo: &[[T; NU]],
    shi: &[[T; NU]],
    sg: &[[T; NU]],
    h: &[T],
    spoly: &[T],
    y: &mut [T],
) {
    let m = dims.input_rows;
    let pl = dims.polygon_len();
    for (i, yi) in y.chunks_exact_mut(NU).enumerate() {
        StageSet {
            lo: &slo[i],
            hi: &shi[i],
            g: &sg[i * m..(i + 1) * m],
            h: &h[i * m..(i + 1) * m],
            poly: &spoly[i * pl..(i + 1) * pl],
        }
        .project(yi);
    }
}

impl<const NX: usize, const NU: usize, T: Real> Algorithm<NX, NU, T> for Fista<T> {
    type Settings = FistaSettings;
    const NAME: &'static str = "fista";
    const STATE_ROWS: bool = false;

    fn storage_len(dims: &Dims) -> (usize, usize) {
        (storage_len(dims), 0)
    }

    fn new(settings: FistaSettings, _dims: &Dims) -> Result<Self, SetupError> {
        Ok(Self {
            settings,
            lip: T::ONE,
        })
    }

    fn settings(&self) -> &FistaSettings {
        &self.settings
    }

    fn settings_mut(&mut self) -> &mut FistaSettings {
        &mut self.settings
    }

    fn init(&mut self, ctx: &mut Ctx<'_, NX, NU, T>) {
        let dims = ctx.dims;
        let v = view::<NU, T>(&dims, ctx.alg);
        v.d.fill(T::ONE);
        for (i, x) in v.power_v.iter_mut().enumerate() {
            *x = T::ONE + T::from_f64(0.01) * T::from_usize(i % 7);
        }
    }

    fn prepare(&mut self, ctx: &mut Ctx<'_, NX, NU, T>) -> Result<(), SetupError> {
        let dims = ctx.dims;
        let n = dims.n();
        let m = dims.input_rows;
        let pl = dims.polygon_len();
        let v = view::<NU, T>(&dims, ctx.alg);
        let p = &*ctx.cv.p;
        for j in 0..n {
            let pjj = p[j * n + j];
            if pjj.is_nan() || pjj <= T::ZERO {
                return Err(SetupError::NotPositiveDefinite {
                    defect: HessianDefect::Diagonal {
                        index: j,
                        value: pjj.to_f64(),
                    },
                });
            }
            v.d[j] = if self.settings.scaling {
                T::ONE / pjj.sqrt()
            } else {
                T::ONE
            };
        }
        for j in 0..n {
            for i in 0..n {
                v.ps[j * n + i] = v.d[i] * p[j * n + i] * v.d[j];
            }
        }
        // The scaled sets: bounds over d, row coefficients times d, right-hand sides kept.
        for i in 0..dims.horizon {
            let di = &v.d[i * NU..(i + 1) * NU];
            for k in 0..NU {
                v.slo[i][k] = ctx.inputs.lb[i][k] / di[k];
                v.shi[i][k] = ctx.inputs.ub[i][k] / di[k];
            }
            for r in 0..m {
                let a = ctx.inputs.g[i * m + r];
                v.sg[i * m + r] = core::array::from_fn(|k| a[k] * di[k]);
            }
            build_polygon(
                &v.slo[i],
                &v.shi[i],
                &v.sg[i * m..(i + 1) * m],
                &ctx.inputs.h[i * m..(i + 1) * m],
                &mut v.spoly[i * pl..(i + 1) * pl],
                v.sscratch,
            );
        }
        // Step size: power iteration (warm-started from the last eigenvector), capped by the
        // Gershgorin bound, which is always safe.
        let mut gersh = T::ZERO;
        for j in 0..n {
            let mut s = T::ZERO;
            for x in &v.ps[j * n..(j + 1) * n] {
                s += x.abs();
            }
            gersh = gersh.max(s);
        }
        let mut lam = T::ZERO;
        let nv = norm2(v.power_v);
        if !(nv.is_finite() && nv > T::ZERO) {
            v.power_v.fill(T::ONE);
        }
        for _ in 0..self.settings.power_iter {
            let nv = norm2(v.power_v);
            for x in v.power_v.iter_mut() {
                *x /= nv;
            }
            symv(v.ps, v.power_v, v.g);
            lam = T::ZERO;
            for (a, b) in v.power_v.iter().zip(v.g.iter()) {
                lam += *a * *b;
            }
            v.power_v.copy_from_slice(v.g);
        }
        if !(lam.is_finite() && lam > T::ZERO) {
            return Err(SetupError::NotPositiveDefinite {
                defect: HessianDefect::PowerIteration {
                    value: lam.to_f64(),
                },
            });
        }
        self.lip = (lam * T::from_f64(self.settings.step_safety)).min(gersh);
        Ok(())
    }

    fn iterate(
        &mut self,
        ctx: &mut Ctx<'_, NX, NU, T>,
        warm: WarmStart<'_, T>,
        u_ref: Option<&[T]>,
        watch: &Stopwatch,
    ) -> SolveInfo<T> {
        let dims = ctx.dims;
        let n = dims.n();
        let v = view::<NU, T>(&dims, ctx.alg);
        let h = &*ctx.inputs.h;
        for j in 0..n {
            v.qs[j] = v.d[j] * ctx.q[j];
        }
        let (mut y, mut y_new) = (v.y, v.y_new);
        // Starting point, in scaled coordinates.
        start_point::<NU, T>(warm, ctx.sol, *ctx.has_solution, u_ref, y);
        for j in 0..n {
            y[j] /= v.d[j];
        }
        project_scaled(&dims, v.slo, v.shi, v.sg, h, v.spoly, y);
        v.w.copy_from_slice(y);
        let inv_l = T::ONE / self.lip;
        let mut t = T::ONE;
        let mut status = SolveStatus::MaxIterations(Iterate::InInputSet);
        let mut res = T::INFINITY;
        let mut iters = 0;
        let eps = T::from_f64(self.settings.eps_abs);
        let limit = self.settings.time_limit;
        for k in 0..self.settings.max_iter {
            iters = k + 1;
            symv(v.ps, v.w, v.g);
            for j in 0..n {
                y_new[j] = v.w[j] - inv_l * (v.g[j] + v.qs[j]);
            }
            project_scaled(&dims, v.slo, v.shi, v.sg, h, v.spoly, y_new);
            let mut r = T::ZERO;
            let mut restart_dot = T::ZERO;
            for j in 0..n {
                r = r.max((v.d[j] * (y_new[j] - v.w[j])).abs());
                restart_dot += (v.w[j] - y_new[j]) * (y_new[j] - y[j]);
            }
            res = r;
            if !r.is_finite() {
                status = SolveStatus::NumericalError;
                break;
            }
            if r <= eps {
                core::mem::swap(&mut y, &mut y_new);
                status = SolveStatus::Solved;
                break;
            }
            if self.settings.adaptive_restart && restart_dot > T::ZERO {
                t = T::ONE;
                v.w.copy_from_slice(y_new);
            } else {
                let t_new = T::HALF * (T::ONE + (T::ONE + T::from_f64(4.0) * t * t).sqrt());
                let beta = (t - T::ONE) / t_new;
                for j in 0..n {
                    v.w[j] = y_new[j] + beta * (y_new[j] - y[j]);
                }
                t = t_new;
            }
            core::mem::swap(&mut y, &mut y_new);
            if k % 16 == 15 && watch.over(limit) {
                status = SolveStatus::MaxTime(Iterate::InInputSet);
                break;
            }
        }
        if status == SolveStatus::NumericalError || y.iter().any(|x| !x.is_finite()) {
            status = SolveStatus::NumericalError;
            // Keep the last finite solution (or the start) as the returned inputs.
            if !*ctx.has_solution {
                ctx.sol.fill(T::ZERO);
                ctx.inputs.project_all(ctx.sol);
            }
        } else {
            for j in 0..n {
                ctx.sol[j] = v.d[j] * y[j];
            }
            *ctx.has_solution = true;
        }
        SolveInfo {
            status,
            iterations: iters,
            qp_iterations: iters,
            primal_residual: res,
            dual_residual: res,
            objective: T::NAN,
            solve_time_s: 0.0,
            active: 0,
        }
    }
}

fn norm2<T: Real>(v: &[T]) -> T {
    let mut s = T::ZERO;
    for x in v {
        s += *x * *x;
    }
    s.sqrt()
}

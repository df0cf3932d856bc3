//! The dual active-set solver (`solver = dual`, the engine's default): Goldfarb and Idnani's
//! method in the least-distance form of DAQP (Arnström, Bemporad and Axehill 2022) for
//!
//! ```text
//! min_U  0.5 U'PU + q'U
//! s.t.   lb <= U <= ub              (simple bounds, +-inf allowed, lb = ub allowed)
//!        G_i u_i <= h_i             (input rows: each touches one stage's inputs)
//!        A U <= b                   (dense rows: the condensed state rows F_i x_i <= f_i)
//! ```
//!
//! The answer is exact (a KKT point of the final working set to rounding), not an
//! approximation to a tolerance. [`DualQp`] is the solver on its own (any dense rows, caller
//! storage); [`Dual`] is the same solver as the [`Algorithm`] of a [`QpSolver`], where the
//! dense rows are the model's condensed state rows.
//!
//! - Set-up (once per model update): the Cholesky factor of `P` alone; rows are transformed
//!   lazily when they enter the working set.
//! - The working set's Gram matrix has an `L D L'` factor updated by one row per added
//!   constraint and downdated on removal; a constraint dependent on the working set is
//!   resolved by a null-space step, and when nothing limits that step the QP is infeasible
//!   (the conflicting rows are reported: [`DualQp::infeasible_rows`]).
//! - Starts: cold (empty working set), hot (the previous working set and its factor), warm
//!   (a given working set; from a primal point, the constraints active at it), shifted by one
//!   stage along a receding horizon ([`DualQp::shift_working_set`]).
//! - Generic over the scalar, `no_std`, no allocation after construction.

mod error;
mod kernels;
mod layout;
mod ldl;
mod settings;
mod solver;
mod status;

pub use error::DualError;
pub use layout::{DualLayout, MAX_CONSTRAINTS};
pub use settings::DualSettings;
pub use solver::{Data, DualQp};
pub use status::{Info, Kkt, Row, Status, LOWER};

use super::core::{Algorithm, Ctx, QpSolver};
use super::dims::{Carver, Dims};
use super::error::SetupError;
use super::settings::SolverSettings;
use super::status::{SolveInfo, SolveStatus, WarmStart};
use crate::clock::Stopwatch;
use crate::real::Real;
use crate::setting::BadSetting;
use layout::Offsets;
use solver::State;

/// The dual active set as the [`Algorithm`] of a [`QpSolver`] (see the [module docs](self)).
#[derive(Clone, Copy, Debug)]
pub struct Dual<T: Real> {
    layout: DualLayout,
    off: Offsets,
    settings: DualSettings<T>,
    st: State<T>,
    /// `reset_warm_start` was called: the next hot start is cold.
    forget: bool,
}

/// A dual active-set solver for the condensed MPC QP, on vectors.
pub type DualQpSolver<const NX: usize, const NU: usize, T = f64> = QpSolver<Dual<T>, NX, NU, T>;

/// The layout of the QP of `dims`: the state rows of every stage are its dense rows.
pub const fn layout(d: &Dims) -> DualLayout {
    DualLayout::new(d.nu, d.horizon, d.input_rows, d.horizon * d.state_rows)
}

/// Scalars of the dual's own storage: the solver's, the condensed state rows
/// (`H mx x n`, row-major) and their right-hand sides in raw-QP mode.
pub const fn storage_len(d: &Dims) -> usize {
    let l = layout(d);
    l.real_len() + l.dense_rows * l.n + l.dense_rows
}

/// Indices of the dual's own storage: the solver's and a working set built from a point.
pub const fn index_len(d: &Dims) -> usize {
    let l = layout(d);
    l.index_len() + l.constraints()
}

impl<T: Real> SolverSettings for DualSettings<T> {
    fn validate(&self) -> Result<(), BadSetting> {
        DualSettings::validate(self)
    }
    fn measure_time(&self) -> bool {
        self.measure_time
    }
    fn time_limit(&self) -> f64 {
        self.time_limit
    }
}

/// The dual's storage, borrowed: the solver's buffers, the condensed state rows and the
/// raw-mode right-hand sides; a working-set scratch.
struct View<'a, T> {
    reals: &'a mut [T],
    rows: &'a mut [T],
    b_raw: &'a mut [T],
    idx: &'a mut [u16],
    codes: &'a mut [u16],
}

impl<T: Real> Dual<T> {
    fn view<'a>(&self, alg: &'a mut [T], idx: &'a mut [u16]) -> View<'a, T> {
        let l = &self.layout;
        let mut c = Carver::new(alg);
        let reals = c.take(l.real_len());
        let rows = c.take(l.dense_rows * l.n);
        let b_raw = c.take(l.dense_rows);
        let (idx, rest) = idx.split_at_mut(l.index_len());
        View {
            reals,
            rows,
            b_raw,
            idx,
            codes: &mut rest[..l.constraints()],
        }
    }

    /// Runs `f` on the solver over the given buffers, keeping its state.
    fn with<'a, R>(
        &mut self,
        reals: &'a mut [T],
        idx: &'a mut [u16],
        f: impl FnOnce(&mut DualQp<T, &'a mut [T], &'a mut [u16]>) -> R,
    ) -> R {
        let mut qp = DualQp {
            layout: self.layout,
            off: self.off,
            settings: self.settings,
            reals,
            indices: idx,
            st: self.st,
        };
        let r = f(&mut qp);
        self.st = qp.st;
        r
    }
}

impl<const NX: usize, const NU: usize, T: Real> Algorithm<NX, NU, T> for Dual<T> {
    type Settings = DualSettings<T>;
    const NAME: &'static str = "dual";
    const STATE_ROWS: bool = true;

    fn storage_len(dims: &Dims) -> (usize, usize) {
        (storage_len(dims), index_len(dims))
    }

    fn new(settings: DualSettings<T>, dims: &Dims) -> Result<Self, SetupError> {
        let layout = layout(dims);
        layout.validate()?;
        Ok(Self {
            layout,
            off: layout.offsets(),
            settings,
            st: State::initial(&settings),
            forget: false,
        })
    }

    fn settings(&self) -> &DualSettings<T> {
        &self.settings
    }

    fn settings_mut(&mut self) -> &mut DualSettings<T> {
        // The SIMD choice follows the setting at the next set-up.
        &mut self.settings
    }

    fn init(&mut self, ctx: &mut Ctx<'_, NX, NU, T>) {
        let v = self.view(ctx.alg, ctx.idx);
        solver::init_buffers(v.reals, v.idx, &self.off);
        v.b_raw.fill(T::INFINITY);
    }

    fn inputs_changed(&mut self, ctx: &mut Ctx<'_, NX, NU, T>) {
        let v = self.view(ctx.alg, ctx.idx);
        let g = ctx.inputs.g.as_flattened();
        // The core checked the rows (finite); the solver cannot refuse them.
        let _ = self.with(v.reals, v.idx, |qp| qp.set_input_rows(g));
    }

    fn prepare(&mut self, ctx: &mut Ctx<'_, NX, NU, T>) -> Result<(), SetupError> {
        self.st.simd = solver::detect_simd(self.settings.simd);
        let d = ctx.dims;
        let (n, h, mx) = (d.n(), d.horizon, d.state_rows);
        let v = self.view(ctx.alg, ctx.idx);
        if mx > 0 {
            // The condensed state rows F_i G_{i,j} (zero in raw-QP mode: no model).
            v.rows.fill(T::ZERO);
            if !ctx.raw {
                let gamma = ctx.cv.gamma.as_flattened().as_flattened();
                for i in 1..=h {
                    for k in 0..mx {
                        let r = (i - 1) * mx + k;
                        let f = ctx.st_f[r];
                        let row = &mut v.rows[r * n..(r + 1) * n];
                        super::core::condensed_state_row::<NX, NU, T>(gamma, h, i, &f, row);
                    }
                }
            }
        }
        let p = &*ctx.cv.p;
        let rows = &*v.rows;
        self.with(v.reals, v.idx, |qp| {
            qp.set_hessian(p)?;
            if mx > 0 {
                qp.set_dense_rows(rows)?;
            }
            Ok::<(), DualError>(())
        })?;
        Ok(())
    }

    fn iterate(
        &mut self,
        ctx: &mut Ctx<'_, NX, NU, T>,
        warm: WarmStart<'_, T>,
        u_ref: Option<&[T]>,
        watch: &Stopwatch,
    ) -> SolveInfo<T> {
        let d = ctx.dims;
        let n = d.n();
        let has = *ctx.has_solution && !self.forget;
        self.forget = false;
        let v = self.view(ctx.alg, ctx.idx);
        let lb = ctx.inputs.lb.as_flattened();
        let ub = ctx.inputs.ub.as_flattened();
        let h = &*ctx.inputs.h;
        let b: &[T] = if ctx.raw { v.b_raw } else { ctx.st_rhs };
        // A given point: the working set of the constraints active at it.
        let mut ncodes = 0;
        if let WarmStart::Given(u) = warm {
            if u.len() == n && u.iter().all(|x| x.is_finite()) {
                let rows = Constraints {
                    lb,
                    ub,
                    g: ctx.inputs.g.as_flattened(),
                    h,
                    rows: v.rows,
                    b,
                    nu: NU,
                    m: d.input_rows,
                };
                ncodes = active_at(u, &rows, v.codes);
            }
        }
        let codes = &v.codes[..ncodes];
        let limit = self.settings.time_limit;
        let q = &*ctx.q;
        let info = self.with(v.reals, v.idx, |qp| {
            let start = match warm {
                WarmStart::Previous | WarmStart::Shifted if has => warm,
                WarmStart::Given(_) => WarmStart::WorkingSet(codes),
                WarmStart::WorkingSet(_) => warm,
                _ => WarmStart::Cold,
            };
            let info = qp.solve_timed(solver::Data { q, lb, ub, h, b }, start, &mut || {
                watch.over(limit)
            });
            // Solved: the answer. Stopped by a cap: the last iterate (projected onto the
            // input set below, and reported as not usable). Infeasible or non-finite: nothing.
            let capped = info.status.is_capped();
            if info.status == Status::Solved
                || (capped && qp.solution().iter().all(|x| x.is_finite()))
            {
                ctx.sol.copy_from_slice(qp.solution());
            }
            info
        });
        // A capped iterate is projected onto the input set below.
        let status = info.status.projected();
        if status == SolveStatus::Solved {
            // A KKT point to rounding; the inputs a vehicle receives satisfy the limits
            // exactly (a change of the order of the primal tolerance).
            ctx.inputs.project_all(ctx.sol);
            *ctx.has_solution = true;
        } else if status.is_capped() {
            ctx.inputs.project_all(ctx.sol);
        } else if !*ctx.has_solution {
            match u_ref {
                Some(u) => ctx.sol.copy_from_slice(u),
                None => ctx.sol.fill(T::ZERO),
            }
            ctx.inputs.project_all(ctx.sol);
        }
        SolveInfo {
            status,
            iterations: info.iterations,
            qp_iterations: info.iterations,
            primal_residual: info.primal_residual,
            dual_residual: info.dual_residual,
            objective: T::NAN,
            solve_time_s: 0.0,
            active: info.active,
        }
    }

    fn reset(&mut self) {
        self.forget = true;
    }
}

/// A QP's constraints as the core holds them: the bounds, `m` input rows of `nu` inputs per
/// stage (`g`, `h`) and the dense rows (`rows`, `b`).
struct Constraints<'a, T> {
    lb: &'a [T],
    ub: &'a [T],
    g: &'a [T],
    h: &'a [T],
    rows: &'a [T],
    b: &'a [T],
    nu: usize,
    m: usize,
}

/// Writes into `codes` the constraints active at `u` (slack within `1e-9 (1 + |b|)`, at
/// least 64 ulp): bounds, input rows, dense rows; returns how many.
fn active_at<T: Real>(u: &[T], c: &Constraints<'_, T>, codes: &mut [u16]) -> usize {
    let Constraints {
        lb,
        ub,
        g,
        h,
        rows,
        b,
        nu,
        m,
    } = *c;
    let n = u.len();
    let tol = T::from_f64(1e-9).max(T::from_f64(64.0) * T::EPSILON);
    let near = |slack: T, bound: T| slack <= tol * (T::ONE + bound.abs());
    let mut k = 0;
    let mut push = |c: usize, k: &mut usize| {
        if *k < codes.len() {
            codes[*k] = c as u16;
            *k += 1;
        }
    };
    for j in 0..n {
        if ub[j].is_finite() && near(ub[j] - u[j], ub[j]) {
            push(j, &mut k);
        } else if lb[j].is_finite() && near(u[j] - lb[j], lb[j]) {
            push(j | LOWER as usize, &mut k);
        }
    }
    for (r, hr) in h.iter().enumerate() {
        if !hr.is_finite() {
            continue;
        }
        let stage = r / m;
        let a = &g[r * nu..(r + 1) * nu];
        let mut s = T::ZERO;
        for c in 0..nu {
            s += a[c] * u[stage * nu + c];
        }
        if near(*hr - s, *hr) {
            push(n + r, &mut k);
        }
    }
    for (r, br) in b.iter().enumerate() {
        if !br.is_finite() {
            continue;
        }
        let a = &rows[r * n..(r + 1) * n];
        let mut s = T::ZERO;
        for c in 0..n {
            s += a[c] * u[c];
        }
        if near(*br - s, *br) {
            push(n + h.len() + r, &mut k);
        }
    }
    k
}

impl<const NX: usize, const NU: usize, T, B, I> QpSolver<Dual<T>, NX, NU, T, B, I>
where
    T: Real,
    B: AsRef<[T]> + AsMut<[T]>,
    I: AsRef<[u16]> + AsMut<[u16]>,
{
    /// After [`SolveStatus::Infeasible`]: the codes of a conflicting set of rows (a
    /// nonnegative combination of them has a zero left-hand side and a negative right-hand
    /// side), in the numbering of [`Row`]: `0..n` the bounds (with [`LOWER`] for the lower
    /// side), then the input rows stage-major, then the state rows stage-major. Empty
    /// otherwise.
    pub fn infeasible_rows(&self) -> &[u16] {
        let (alg, _, idx) = self.algorithm_storage();
        let o = alg.off.indices[layout::X::Infeas as usize];
        &idx[o..o + alg.st.ninfeas.min(alg.layout.constraints())]
    }

    /// The working set of the last solve (codes as in [`QpSolver::infeasible_rows`]).
    pub fn working_set(&self) -> &[u16] {
        let (alg, _, idx) = self.algorithm_storage();
        let o = alg.off.indices[layout::X::Ws as usize];
        &idx[o..o + alg.st.nact]
    }

    /// Cholesky factorisations of the Hessian so far (one per model update or loaded QP).
    pub fn refactorizations(&self) -> u64 {
        self.algorithm().st.refactorizations
    }

    /// The KKT residuals of the last solution for the data it was solved with (every
    /// constraint, the true `P`): the exactness certificate, `max_scaled()` of which is the
    /// largest residual over `max(1, ||P|| ||U||, ||q||)`.
    ///
    /// # Allocation
    /// None.
    pub fn kkt_certificate(&mut self) -> Kkt<T> {
        self.with_algorithm(|alg, ctx| {
            let v = alg.view(ctx.alg, ctx.idx);
            let lb = ctx.inputs.lb.as_flattened();
            let ub = ctx.inputs.ub.as_flattened();
            let h = &*ctx.inputs.h;
            let b: &[T] = if ctx.raw { v.b_raw } else { ctx.st_rhs };
            let q = &*ctx.q;
            alg.with(v.reals, v.idx, |qp| qp.kkt_residual(q, lb, ub, h, b))
        })
    }

    /// What the dual solver reported on its last solve.
    pub fn dual_info(&self) -> Info<T> {
        self.algorithm().st.info
    }
}

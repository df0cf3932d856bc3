//! The condensed problem, written once: the condenser, the input sets, the state rows, the
//! raw-QP mode, the linear and constant terms, the solution, the warm-start point, the solve
//! prelude and the objective. Each algorithm ([`Algorithm`]: FISTA, ADMM, the active sets)
//! adds only its own state and iteration.
//!
//! # Storage
//! A [`QpSolver`] owns one buffer of scalars `B` and one of indices `I`, laid out by
//! [`Dims::core_parts`] followed by the algorithm's own part ([`Algorithm::storage_len`]).
//! On the host both are vectors; a solver generated for a fixed horizon without `std` holds
//! arrays sized at compile time ([`Buffer`](super::Buffer)). Nothing is allocated after
//! construction.

use super::condense::{sensitivity_in, CondState, CondView};
use super::dims::{Carver, CoreParts, DefaultBuffer, Dims, Part};
use super::error::{check_finite, check_len, HessianDefect, SetupError};
use super::kernels::{inf_norm, symv};
use super::problem::{InputLimits, StageScales, Weights};
use super::project::{build_polygon, validate_stage, StageSet};
use super::settings::SolverSettings;
use super::status::{SolveInfo, SolveStatus, WarmStart};
use crate::clock::{default_clock, ClockFn, Stopwatch};
use crate::real::Real;

// The solver by role: this file holds the storage, its parts and construction; `setup` the
// settings, weights, input sets, state rows and model updates; `solve` the solve; `access`
// what a solve leaves to read (solution, terms, residuals). The std-only export of the loaded
// QP as dense data (for other solvers and the anchors) is `dense`.
mod access;
#[cfg(feature = "std")]
mod dense;
mod setup;
mod solve;
#[cfg(feature = "std")]
pub use dense::DenseQp;

/// The input sets of every stage, borrowed from the solver's storage.
pub struct Inputs<'a, const NU: usize, T> {
    /// Lower bounds, per stage.
    pub lb: &'a mut [[T; NU]],
    /// Upper bounds, per stage.
    pub ub: &'a mut [[T; NU]],
    /// Row coefficients, `m` per stage.
    pub g: &'a mut [[T; NU]],
    /// Right-hand sides, `m` per stage.
    pub h: &'a mut [T],
    /// Polygons, `poly_len` per stage.
    pub(crate) poly: &'a mut [T],
    /// Rows per stage.
    pub m: usize,
    pub(crate) poly_len: usize,
}

impl<const NU: usize, T: Real> Inputs<'_, NU, T> {
    /// Stage `i`'s set.
    #[inline]
    pub fn stage(&self, i: usize) -> StageSet<'_, NU, T> {
        let m = self.m;
        StageSet {
            lo: &self.lb[i],
            hi: &self.ub[i],
            g: &self.g[i * m..(i + 1) * m],
            h: &self.h[i * m..(i + 1) * m],
            poly: &self.poly[i * self.poly_len..(i + 1) * self.poly_len],
        }
    }

    /// Projects the stacked inputs `u` onto every stage's set.
    #[inline]
    pub fn project_all(&self, u: &mut [T]) {
        for (i, ui) in u.chunks_exact_mut(NU).enumerate() {
            self.stage(i).project(ui);
        }
    }

    /// Largest violation of the input sets at `u`.
    pub fn max_violation(&self, u: &[T]) -> T {
        u.chunks_exact(NU)
            .enumerate()
            .map(|(i, ui)| self.stage(i).violation(ui))
            .fold(T::ZERO, |a, b| a.max(b))
    }
}

/// Everything an algorithm sees of the problem during `prepare` and `iterate`.
pub struct Ctx<'a, const NX: usize, const NU: usize, T> {
    /// Sizes.
    pub dims: Dims,
    /// The condenser's storage (the Hessian `cv.p` holds the loaded `P` in raw mode).
    pub(crate) cv: CondView<'a, NX, NU, T>,
    /// A QP was loaded directly (`load_qp`): no model, no state rows.
    pub raw: bool,
    /// The linear term `q`.
    pub q: &'a mut [T],
    /// The solution (stacked inputs).
    pub sol: &'a mut [T],
    /// Whether `sol` holds the last solve's answer (the algorithm sets it).
    pub has_solution: &'a mut bool,
    /// The input sets.
    pub inputs: Inputs<'a, NU, T>,
    /// State rows `F` (`H mx` rows of `NX`, stage 1 first).
    pub st_f: &'a mut [[T; NX]],
    /// Their bounds `f`.
    pub st_b: &'a mut [T],
    /// `f_i - F_i xbar_i` for the current initial state (set before `iterate`).
    pub st_rhs: &'a mut [T],
    /// The algorithm's scalars.
    pub alg: &'a mut [T],
    /// The algorithm's indices.
    pub idx: &'a mut [u16],
    /// A clock for time caps.
    pub clock: Option<ClockFn>,
    /// The polygons' clipping scratch.
    poly_scratch: &'a mut [T],
    /// A scratch vector of `n` (the core's: `P U` for the objective).
    scratch: &'a mut [T],
}

impl<const NX: usize, const NU: usize, T: Real> Ctx<'_, NX, NU, T> {
    /// The Hessian `P` in use (condensed or loaded), column-major.
    #[inline]
    pub fn hessian(&self) -> &[T] {
        self.cv.p
    }

    /// `G_{i,k}`, the sensitivity of `x_i` to `u_k` (k < i).
    #[inline]
    pub fn sensitivity(&self, i: usize, k: usize) -> [[T; NU]; NX] {
        sensitivity_in::<NX, NU, T>(
            self.cv.gamma.as_flattened().as_flattened(),
            self.dims.horizon,
            i,
            k,
        )
    }

    /// The free response `xbar_i` of the last gradient.
    #[inline]
    pub fn free_response(&self, i: usize) -> [T; NX] {
        self.cv.xbar[i]
    }
}

/// Writes the unscaled starting point for `warm` into `out` (length `n`); returns whether it
/// came from the stored solution (`Previous` or `Shifted`). `Cold`, and a warm start that is
/// not available or not finite, start from `u_ref` (zero without one). One rule for every
/// algorithm.
pub fn start_point<const NU: usize, T: Real>(
    warm: WarmStart<'_, T>,
    sol: &[T],
    has_solution: bool,
    u_ref: Option<&[T]>,
    out: &mut [T],
) -> bool {
    let n = out.len();
    match warm {
        WarmStart::Previous if has_solution => {
            out.copy_from_slice(sol);
            true
        }
        WarmStart::Shifted if has_solution => {
            for j in 0..n {
                out[j] = sol[if j + NU < n { j + NU } else { j }];
            }
            true
        }
        WarmStart::Given(u) if u.len() == n && u.iter().all(|x| x.is_finite()) => {
            out.copy_from_slice(u);
            false
        }
        _ => {
            match u_ref {
                Some(u) => out.copy_from_slice(u),
                None => out.fill(T::ZERO),
            }
            false
        }
    }
}

/// One algorithm on the condensed problem: its settings, its storage, its set-up after each
/// new Hessian, and its iteration.
pub trait Algorithm<const NX: usize, const NU: usize, T: Real>: Sized {
    /// Its settings.
    type Settings: SolverSettings;
    /// Its name, as the macro and the CLI spell it.
    const NAME: &'static str;
    /// Whether it handles state rows.
    const STATE_ROWS: bool;

    /// Scalars and indices of its own storage.
    fn storage_len(dims: &Dims) -> (usize, usize);
    /// A new instance (no storage yet: that comes through the [`Ctx`]).
    ///
    /// # Errors
    /// Invalid settings.
    fn new(settings: Self::Settings, dims: &Dims) -> Result<Self, SetupError>;
    /// Its settings.
    fn settings(&self) -> &Self::Settings;
    /// Its settings, to replace them (the core validates them first).
    fn settings_mut(&mut self) -> &mut Self::Settings;
    /// Initialises its storage once, after construction.
    fn init(&mut self, _ctx: &mut Ctx<'_, NX, NU, T>) {}
    /// The input sets changed (called after construction too).
    fn inputs_changed(&mut self, _ctx: &mut Ctx<'_, NX, NU, T>) {}
    /// Prepares for solves after a new Hessian (a model update or a loaded QP).
    ///
    /// # Errors
    /// A Hessian it cannot use.
    fn prepare(&mut self, ctx: &mut Ctx<'_, NX, NU, T>) -> Result<(), SetupError>;
    /// Iterates from `warm` (`u_ref` given when a model is loaded) and writes `ctx.sol`.
    /// Returns the status, iterations and residuals; the core fills in the objective and
    /// the time.
    fn iterate(
        &mut self,
        ctx: &mut Ctx<'_, NX, NU, T>,
        warm: WarmStart<'_, T>,
        u_ref: Option<&[T]>,
        watch: &Stopwatch,
    ) -> SolveInfo<T>;
    /// Forgets what it keeps between solves beyond the solution (working sets, duals).
    fn reset(&mut self) {}
}

/// A condensed MPC QP solver: the condensed problem, written once (the condenser, the input
/// sets, the state rows, the raw-QP mode, the linear and constant terms, the solution, the
/// warm-start point, the solve prelude and the objective), and algorithm `A`, which adds only
/// its own state and iteration.
///
/// # Storage
/// One buffer of scalars `B` and one of indices `I`, laid out by the problem's parts followed
/// by the algorithm's ([`Algorithm::storage_len`], total [`storage_len`]): vectors on the
/// host, arrays sized at compile time in a generated solver without `std`
/// ([`Buffer`](super::Buffer)).
///
/// # Allocation
/// [`QpSolver::new`] allocates its two vectors (with vector storage); `update_model`,
/// `load_qp`, `solve` and the setters allocate nothing.
#[derive(Clone, Debug)]
pub struct QpSolver<
    A,
    const NX: usize,
    const NU: usize,
    T = f64,
    B = DefaultBuffer<T>,
    I = DefaultBuffer<u16>,
> {
    dims: Dims,
    cond: CondState<NX, NU, T>,
    alg: A,
    buf: B,
    idx: I,
    parts: CoreParts,
    c0: T,
    raw_mode: bool,
    ready: bool,
    has_solution: bool,
    clock: Option<ClockFn>,
}

/// Scalars and indices a solver with algorithm `A` needs for `dims`.
pub fn storage_len<A: Algorithm<NX, NU, T>, const NX: usize, const NU: usize, T: Real>(
    dims: &Dims,
) -> (usize, usize) {
    let (a, i) = A::storage_len(dims);
    (dims.core_len() + a, i)
}

#[cfg(feature = "std")]
impl<A: Algorithm<NX, NU, T>, const NX: usize, const NU: usize, T: Real>
    QpSolver<A, NX, NU, T, Vec<T>, Vec<u16>>
{
    /// A solver for `horizon` stages, the given weights and settings, on vectors; the
    /// input set of [`crate::solver::InputSet`] `inputs` (its rows per stage fix the
    /// problem's), no state rows.
    ///
    /// # Errors
    /// [`SetupError`] for invalid weights or settings, an input set of the wrong horizon or an
    /// empty input set (naming the stage and the conflicting limits).
    ///
    /// # Allocation
    /// Allocates all storage.
    pub fn new(
        horizon: usize,
        weights: Weights<NX, NU, T>,
        inputs: &super::InputSet<NU, T>,
        settings: A::Settings,
    ) -> Result<Self, SetupError> {
        Self::with_state_rows(horizon, weights, inputs, 0, settings)
    }

    /// As [`QpSolver::new`], with `state_rows` rows per stage on the states (inactive until
    /// [`QpSolver::set_state_rows`]); only for algorithms that handle them.
    ///
    /// # Errors
    /// As [`QpSolver::new`]; state rows for an algorithm without them.
    ///
    /// # Allocation
    /// Allocates all storage.
    pub fn with_state_rows(
        horizon: usize,
        weights: Weights<NX, NU, T>,
        inputs: &super::InputSet<NU, T>,
        state_rows: usize,
        settings: A::Settings,
    ) -> Result<Self, SetupError> {
        let dims = Dims::new(NX, NU, horizon, inputs.rows_per_stage, state_rows);
        let (len, ilen) = storage_len::<A, NX, NU, T>(&dims);
        let mut s = Self::with_buffers(
            dims,
            weights,
            settings,
            vec![T::ZERO; len],
            vec![0u16; ilen],
        )?;
        s.set_inputs(inputs.into())?;
        Ok(s)
    }
}

impl<
        A: Algorithm<NX, NU, T>,
        const NX: usize,
        const NU: usize,
        T: Real,
        B: AsRef<[T]> + AsMut<[T]>,
        I: AsRef<[u16]> + AsMut<[u16]>,
    > QpSolver<A, NX, NU, T, B, I>
{
    /// A solver on the given storage (at least [`storage_len`] scalars and indices), with
    /// unbounded inputs until [`QpSolver::set_input_limits`].
    ///
    /// # Errors
    /// [`SetupError`] for invalid weights or settings, dimensions that disagree with `NX`,
    /// `NU`, state rows the algorithm cannot handle, or short buffers.
    pub fn with_buffers(
        dims: Dims,
        weights: Weights<NX, NU, T>,
        settings: A::Settings,
        buf: B,
        idx: I,
    ) -> Result<Self, SetupError> {
        if dims.nx != NX || dims.nu != NU {
            return Err(SetupError::WrongSize {
                what: "dimensions (nx, nu)",
                expected: NX * 1000 + NU,
                found: dims.nx * 1000 + dims.nu,
            });
        }
        if dims.state_rows > 0 && !A::STATE_ROWS {
            return Err(SetupError::Setting(crate::setting::BadSetting::new(
                "state_rows",
                dims.state_rows as f64,
                "state rows need the admm or dual solver",
            )));
        }
        settings.validate()?;
        // Indices are 16 bits: every constraint (both bounds, input and state rows) of every
        // stage must be numbered by one.
        let rows = dims.horizon * (2 * dims.nu + dims.input_rows + dims.state_rows);
        if rows > u16::MAX as usize {
            return Err(SetupError::Setting(crate::setting::BadSetting::new(
                "horizon",
                dims.horizon as f64,
                "too many constraints for 16-bit indices (at most 65535 over the horizon)",
            )));
        }
        let cond = CondState::new(dims.horizon, weights)?;
        let alg = A::new(settings, &dims)?;
        let (len, ilen) = storage_len::<A, NX, NU, T>(&dims);
        check_len(
            "solver buffer",
            &buf.as_ref()[..len.min(buf.as_ref().len())],
            len,
        )?;
        check_len(
            "solver index buffer",
            &idx.as_ref()[..ilen.min(idx.as_ref().len())],
            ilen,
        )?;
        let parts = dims.core_parts();
        let mut s = Self {
            dims,
            cond,
            alg,
            buf,
            idx,
            parts,
            c0: T::ZERO,
            raw_mode: false,
            ready: false,
            has_solution: false,
            clock: default_clock(),
        };
        let n = dims.n();
        {
            let (cond, alg, mut ctx) = s.split();
            cond.init(&mut ctx.cv);
            ctx.inputs.lb.as_flattened_mut().fill(T::NEG_INFINITY);
            ctx.inputs.ub.as_flattened_mut().fill(T::INFINITY);
            ctx.inputs.h.fill(T::INFINITY);
            ctx.st_b.fill(T::INFINITY);
            debug_assert_eq!(ctx.q.len(), n);
            alg.init(&mut ctx);
            alg.inputs_changed(&mut ctx);
        }
        Ok(s)
    }

    /// Carves the storage.
    fn split(&mut self) -> (&mut CondState<NX, NU, T>, &mut A, Ctx<'_, NX, NU, T>) {
        let d = self.dims;
        let parts = d.core_parts();
        let mut c = Carver::new(self.buf.as_mut());
        let cv = CondView::carve(&d, &mut c);
        let q = c.take(parts.len(Part::Q));
        let sol = c.take(parts.len(Part::Sol));
        let lb = c.arrays::<NU>(d.horizon);
        let ub = c.arrays::<NU>(d.horizon);
        let g = c.arrays::<NU>(d.horizon * d.input_rows);
        let h = c.take(parts.len(Part::H));
        let st_f = c.arrays::<NX>(d.horizon * d.state_rows);
        let st_b = c.take(parts.len(Part::FRhs));
        let poly = c.take(parts.len(Part::Poly));
        let poly_scratch = c.take(parts.len(Part::PolyScratch));
        let st_rhs = c.take(parts.len(Part::StRhs));
        let scratch = c.take(parts.len(Part::Scratch));
        let alg_buf = c.rest();
        let ctx = Ctx {
            dims: d,
            cv,
            raw: self.raw_mode,
            q,
            sol,
            has_solution: &mut self.has_solution,
            inputs: Inputs {
                lb,
                ub,
                g,
                h,
                poly,
                m: d.input_rows,
                poly_len: d.polygon_len(),
            },
            st_f,
            st_b,
            st_rhs,
            alg: alg_buf,
            idx: self.idx.as_mut(),
            clock: self.clock,
            poly_scratch,
            scratch,
        };
        (&mut self.cond, &mut self.alg, ctx)
    }

    fn part(&self, p: Part) -> &[T] {
        &self.buf.as_ref()[self.parts.range(p)]
    }

    fn part_mut(&mut self, p: Part) -> &mut [T] {
        let r = self.parts.range(p);
        &mut self.buf.as_mut()[r]
    }
}

/// The condensed state row `r` of stage `i` (`F_r G_{i,j}` for `j < i`) into `row` (length
/// `NU H`, zero beyond the stages before `i`). An entry that is rounding noise relative to
/// its column of `G_{i,j}` (a heading of exactly pi gives `dt sin(pi) = 1e-17`) is set to
/// zero: it would make a row of noise that the solvers normalise into a constraint.
pub(crate) fn condensed_state_row<const NX: usize, const NU: usize, T: Real>(
    gamma: &[T],
    h: usize,
    i: usize,
    f: &[T; NX],
    row: &mut [T],
) {
    let eps = T::from_f64(16.0) * T::EPSILON;
    row.fill(T::ZERO);
    for j in 0..i {
        let gm = sensitivity_in::<NX, NU, T>(gamma, h, i, j);
        for c in 0..NU {
            let mut s = T::ZERO;
            let mut fmag = T::ZERO;
            let mut gmag = T::ZERO;
            for x in 0..NX {
                s += f[x] * gm[x][c];
                fmag += f[x].abs();
                gmag = gmag.max(gm[x][c].abs());
            }
            row[j * NU + c] = if s.abs() <= eps * fmag * gmag {
                T::ZERO
            } else {
                s
            };
        }
    }
}

fn check_bounds<T: Real>(bounds: &[T]) -> Result<(), SetupError> {
    if let Some(i) = bounds
        .iter()
        .position(|b| b.is_nan() || *b == T::NEG_INFINITY)
    {
        return Err(SetupError::NonFinite {
            what: "state bounds f",
            index: i,
        });
    }
    Ok(())
}

/// `Err` naming the first pair unless `p` (column-major `n x n`) is symmetric to `1e-9` of its
/// largest entry: the test every solver's loaded Hessian passes (the dual reads only the lower
/// triangle, so a caller of [`crate::solver::dual::DualQp`] checks with this first).
pub fn check_symmetric<T: Real>(p: &[T], n: usize) -> Result<(), SetupError> {
    let scale = inf_norm(p).max(T::MIN_POSITIVE);
    let tol = T::from_f64(1e-9) * scale;
    for j in 0..n {
        for i in 0..j {
            if (p[j * n + i] - p[i * n + j]).abs() > tol {
                return Err(SetupError::NotPositiveDefinite {
                    defect: HessianDefect::NotSymmetric {
                        i,
                        j,
                        ij: p[j * n + i].to_f64(),
                        ji: p[i * n + j].to_f64(),
                    },
                });
            }
        }
    }
    Ok(())
}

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
use super::dims::{Carver, DefaultBuffer, Dims, CORE_PARTS};
use super::error::{check_finite, check_len, HessianDefect, SetupError};
use super::kernels::{inf_norm, symv};
use super::problem::{InputLimits, StageScales, Weights};
use super::project::{build_polygon, validate_stage, StageSet};
use super::settings::SolverSettings;
use super::status::{SolveInfo, SolveStatus, WarmStart};
use crate::clock::{default_clock, ClockFn, Stopwatch};
use crate::real::Real;

// The std-only export of the loaded QP as dense data (for other solvers and the anchors).
#[cfg(feature = "std")]
mod dense;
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
    starts: [usize; CORE_PARTS + 1],
    c0: T,
    raw_mode: bool,
    ready: bool,
    has_solution: bool,
    clock: Option<ClockFn>,
}

/// Index of each part in [`Dims::core_parts`].
mod part {
    pub const Q_SCALE: usize = 0;
    pub const R_SCALE: usize = 1;
    pub const S_SCALE: usize = 2;
    pub const GAMMA: usize = 6;
    pub const P: usize = 7;
    pub const XBAR: usize = 8;
    pub const Q: usize = 11;
    pub const SOL: usize = 12;
    pub const LB: usize = 13;
    pub const UB: usize = 14;
    pub const G: usize = 15;
    pub const H: usize = 16;
    pub const POLY: usize = 19;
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
        let mut starts = [0; CORE_PARTS + 1];
        for k in 0..CORE_PARTS {
            starts[k + 1] = starts[k] + parts[k];
        }
        let mut s = Self {
            dims,
            cond,
            alg,
            buf,
            idx,
            starts,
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
        let q = c.take(parts[11]);
        let sol = c.take(parts[12]);
        let lb = c.arrays::<NU>(d.horizon);
        let ub = c.arrays::<NU>(d.horizon);
        let g = c.arrays::<NU>(d.horizon * d.input_rows);
        let h = c.take(parts[16]);
        let st_f = c.arrays::<NX>(d.horizon * d.state_rows);
        let st_b = c.take(parts[18]);
        let poly = c.take(parts[19]);
        let poly_scratch = c.take(parts[20]);
        let st_rhs = c.take(parts[21]);
        let scratch = c.take(parts[22]);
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

    fn part(&self, k: usize) -> &[T] {
        &self.buf.as_ref()[self.starts[k]..self.starts[k + 1]]
    }

    fn part_mut(&mut self, k: usize) -> &mut [T] {
        let (a, b) = (self.starts[k], self.starts[k + 1]);
        &mut self.buf.as_mut()[a..b]
    }

    /// The sizes.
    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// The horizon `H`.
    pub fn horizon(&self) -> usize {
        self.dims.horizon
    }

    /// The algorithm's settings.
    pub fn settings(&self) -> &A::Settings {
        self.alg.settings()
    }

    /// Replaces the algorithm's settings; takes effect at the next `update_model` (or
    /// `load_qp`) for what is prepared there.
    ///
    /// # Errors
    /// [`SetupError::Setting`] naming the field out of range (the settings stay as they
    /// were).
    pub fn set_settings(&mut self, settings: A::Settings) -> Result<(), SetupError> {
        settings.validate()?;
        *self.alg.settings_mut() = settings;
        self.ready = false;
        Ok(())
    }

    /// The algorithm.
    pub fn algorithm(&self) -> &A {
        &self.alg
    }

    /// The algorithm with its own storage (scalars, indices), for its read-only queries.
    pub fn algorithm_storage(&self) -> (&A, &[T], &[u16]) {
        (
            &self.alg,
            &self.buf.as_ref()[self.starts[CORE_PARTS]..],
            self.idx.as_ref(),
        )
    }

    /// Runs `f` on the algorithm and the problem's storage, for queries that need both.
    pub fn with_algorithm<R>(&mut self, f: impl FnOnce(&mut A, &mut Ctx<'_, NX, NU, T>) -> R) -> R {
        let (_, alg, mut ctx) = self.split();
        f(alg, &mut ctx)
    }

    /// Replaces the clock of the time caps and solve timings (`None`: no timing).
    pub fn set_clock(&mut self, clock: Option<ClockFn>) {
        self.clock = clock;
    }

    /// The weights.
    pub fn weights(&self) -> &Weights<NX, NU, T> {
        &self.cond.weights
    }

    /// Replaces the weights; takes effect at the next `update_model`.
    ///
    /// # Errors
    /// [`SetupError::BadWeight`] or [`SetupError::NonFinite`].
    pub fn set_weights(&mut self, weights: Weights<NX, NU, T>) -> Result<(), SetupError> {
        weights.validate()?;
        self.cond.weights = weights;
        self.ready = false;
        Ok(())
    }

    /// Per-stage multipliers of the weights (all 1 by default): `q` (H, states 1..H), `r` (H),
    /// `s` (H-1, increments). Zeros pad a shorter problem into this horizon. Takes effect at
    /// the next `update_model`.
    ///
    /// # Errors
    /// [`SetupError`] for a wrong length, a non-finite or negative multiplier, or `r <= 0`.
    pub fn set_stage_scales(&mut self, q: &[T], r: &[T], s: &[T]) -> Result<(), SetupError> {
        self.ready = false;
        let (cond, _, mut ctx) = self.split();
        cond.set_stage_scales(&mut ctx.cv, q, r, s)
    }

    /// The per-stage multipliers `(q, r, s)`.
    pub fn stage_scales(&self) -> StageScales<'_, T> {
        let h = self.dims.horizon;
        StageScales {
            q: self.part(part::Q_SCALE),
            r: self.part(part::R_SCALE),
            s: &self.part(part::S_SCALE)[..h - 1],
        }
    }

    /// Replaces the input set: per stage `lb_i <= u_i <= ub_i` and `G_i u_i <= h_i` (`m`
    /// rows, the problem's rows per stage), given per stage or the same for all
    /// ([`InputLimits`]).
    ///
    /// # Errors
    /// [`SetupError::WrongSize`] for other lengths; [`SetupError::EmptyInputSet`] naming the
    /// stage whose limits conflict (the set stays as it was).
    ///
    /// # Allocation
    /// None.
    pub fn set_inputs(&mut self, limits: InputLimits<'_, NU, T>) -> Result<(), SetupError> {
        let d = self.dims;
        let m = d.input_rows;
        let stages = if limits.uniform { 1 } else { d.horizon };
        if limits.lb.len() != stages || limits.ub.len() != stages {
            return Err(SetupError::WrongSize {
                what: "input bounds (stages)",
                expected: stages,
                found: limits.lb.len().min(limits.ub.len()),
            });
        }
        if limits.g.len() != m * stages || limits.h.len() != m * stages {
            return Err(SetupError::WrongSize {
                what: "input rows",
                expected: m * stages,
                found: limits.g.len(),
            });
        }
        let stage = |i: usize| {
            let k = if limits.uniform { 0 } else { i };
            (
                &limits.lb[k],
                &limits.ub[k],
                &limits.g[k * m..(k + 1) * m],
                &limits.h[k * m..(k + 1) * m],
            )
        };
        for i in 0..stages {
            let (lb, ub, g, h) = stage(i);
            validate_stage(i, lb, ub, g, h)?;
        }
        self.ready = false;
        let poly_len = d.polygon_len();
        let (_, alg, mut ctx) = self.split();
        for i in 0..d.horizon {
            let (lb, ub, g, h) = stage(i);
            ctx.inputs.lb[i] = *lb;
            ctx.inputs.ub[i] = *ub;
            ctx.inputs.g[i * m..(i + 1) * m].copy_from_slice(g);
            ctx.inputs.h[i * m..(i + 1) * m].copy_from_slice(h);
            build_polygon(
                lb,
                ub,
                g,
                h,
                &mut ctx.inputs.poly[i * poly_len..(i + 1) * poly_len],
                ctx.poly_scratch,
            );
        }
        alg.inputs_changed(&mut ctx);
        Ok(())
    }

    /// [`QpSolver::set_inputs`] with limits per stage: `lb`, `ub` (`H` arrays), `g` (`H m`
    /// rows), `h` (`H m`).
    ///
    /// # Errors
    /// As [`QpSolver::set_inputs`].
    pub fn set_input_limits(
        &mut self,
        lb: &[[T; NU]],
        ub: &[[T; NU]],
        g: &[[T; NU]],
        h: &[T],
    ) -> Result<(), SetupError> {
        self.set_inputs(InputLimits::per_stage(lb, ub, g, h))
    }

    /// Stage `i`'s input set.
    pub fn input_set(&self, i: usize) -> StageSet<'_, NU, T> {
        let d = self.dims;
        let m = d.input_rows;
        let pl = d.polygon_len();
        let lb = self.part(part::LB);
        let ub = self.part(part::UB);
        StageSet {
            lo: lb[i * NU..(i + 1) * NU].try_into().expect("NU bounds"),
            hi: ub[i * NU..(i + 1) * NU].try_into().expect("NU bounds"),
            g: self.part(part::G)[i * m * NU..(i + 1) * m * NU]
                .as_chunks::<NU>()
                .0,
            h: &self.part(part::H)[i * m..(i + 1) * m],
            poly: &self.part(part::POLY)[i * pl..(i + 1) * pl],
        }
    }

    /// Sets the state rows `F_i x_i <= f_i` for `i = 1..H` (`f`: `H mx` rows of `NX`, stage
    /// 1 first; `bounds`: `H mx`, `+inf` for an inactive row); takes effect at the next
    /// `update_model`.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite rows or NaN / `-inf` bounds.
    ///
    /// # Allocation
    /// None.
    pub fn set_state_rows(&mut self, f: &[T], bounds: &[T]) -> Result<(), SetupError> {
        let m = self.dims.horizon * self.dims.state_rows;
        check_len("state rows F", f, m * NX)?;
        check_len("state bounds f", bounds, m)?;
        check_finite("state rows F", f)?;
        check_bounds(bounds)?;
        self.ready = false;
        let (_, _, ctx) = self.split();
        ctx.st_f.as_flattened_mut().copy_from_slice(f);
        ctx.st_b.copy_from_slice(bounds);
        Ok(())
    }

    /// Changes only the state-row bounds `f_i` (no new set-up).
    ///
    /// # Errors
    /// [`SetupError`] for a wrong size or NaN / `-inf`.
    pub fn set_state_bounds(&mut self, bounds: &[T]) -> Result<(), SetupError> {
        check_len(
            "state bounds f",
            bounds,
            self.dims.horizon * self.dims.state_rows,
        )?;
        check_bounds(bounds)?;
        let (_, _, ctx) = self.split();
        ctx.st_b.copy_from_slice(bounds);
        Ok(())
    }

    /// Loads `A_i`, `B_i`, `c_i` (row-major blocks, stage after stage), condenses the Hessian
    /// and prepares the algorithm.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data or a Hessian the algorithm cannot use.
    ///
    /// # Allocation
    /// None.
    pub fn update_model_flat(&mut self, a: &[T], b: &[T], c: &[T]) -> Result<(), SetupError> {
        self.ready = false;
        self.raw_mode = false;
        {
            let (cond, _, mut ctx) = self.split();
            cond.update_model(&mut ctx.cv, a, b, c)?;
        }
        self.prepare()
    }

    /// As [`QpSolver::update_model_flat`], then adds `extra` (column-major `n x n`,
    /// symmetric) to the Hessian: the second-order terms `E` of an exact-Hessian SQP about the
    /// linearisation point `u_lin` (`U_k`). The QP is then the GN model plus
    /// `(U - U_k)' E (U - U_k) / 2`: the gradient subtracts `E U_k` from `q` and adds
    /// `U_k' E U_k / 2` to `c0`, so that the model's gradient and value at `U_k` stay those of
    /// the nonlinear cost (adding `U' E U / 2` alone would shift the gradient by `E U_k`).
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data or a Hessian the algorithm cannot use.
    ///
    /// # Allocation
    /// None.
    pub fn update_model_with_hessian_flat(
        &mut self,
        a: &[T],
        b: &[T],
        c: &[T],
        extra: &[T],
        u_lin: &[T],
    ) -> Result<(), SetupError> {
        self.ready = false;
        self.raw_mode = false;
        {
            let (cond, _, mut ctx) = self.split();
            cond.update_model_with_hessian(&mut ctx.cv, a, b, c, extra, u_lin)?;
        }
        self.prepare()
    }

    /// Loads a condensed QP `min 0.5 U'PU + q'U + c0` directly (`p` column-major `n x n`,
    /// symmetric positive definite), bypassing the model; the input set stays, the state
    /// rows are not used.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data, asymmetry or a Hessian the algorithm
    /// cannot use.
    ///
    /// # Allocation
    /// None.
    pub fn load_qp(&mut self, p: &[T], q: &[T], c0: T) -> Result<(), SetupError> {
        self.ready = false;
        let n = self.dims.n();
        check_len("P", p, n * n)?;
        check_len("q", q, n)?;
        check_finite("P", p)?;
        check_finite("q", q)?;
        check_finite("c0", &[c0])?;
        check_symmetric(p, n)?;
        self.part_mut(part::P).copy_from_slice(p);
        self.part_mut(part::Q).copy_from_slice(q);
        self.c0 = c0;
        self.raw_mode = true;
        self.cond.model_set = false;
        self.prepare()
    }

    fn prepare(&mut self) -> Result<(), SetupError> {
        let (_, alg, mut ctx) = self.split();
        alg.prepare(&mut ctx)?;
        self.ready = true;
        Ok(())
    }

    /// Builds the gradient for `x0`, references `refs` (`r_1..r_H`), input references and
    /// the input applied last, then iterates from `warm`.
    ///
    /// # Allocation
    /// None.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    pub fn solve_flat(
        &mut self,
        x0: &[T],
        refs: &[T],
        u_ref: &[T],
        u_prev: Option<&[T]>,
        warm: WarmStart<'_, T>,
    ) -> SolveInfo<T> {
        if !self.ready || self.raw_mode {
            return SolveInfo::not_set_up();
        }
        let watch = Stopwatch::start(
            self.clock,
            self.alg.settings().measure_time() || self.alg.settings().time_limit() > 0.0,
        );
        if x0
            .iter()
            .chain(refs)
            .chain(u_ref)
            .chain(u_prev.unwrap_or(&[]))
            .any(|x| !x.is_finite())
        {
            return SolveInfo::with_status(SolveStatus::NumericalError);
        }
        let d = self.dims;
        let (cond, alg, mut ctx) = self.split();
        let c0 = cond.gradient(&mut ctx.cv, x0, refs, u_ref, u_prev, ctx.q);
        // State rows: f_i - F_i xbar_i, a difference that is rounding noise (a state on the
        // boundary of its row) snapped to zero, so that a row of noise coefficients (see
        // `condensed_state_row`) does not read as violated.
        let eps = T::from_f64(64.0) * T::EPSILON;
        for i in 1..=d.horizon {
            let xb = ctx.cv.xbar[i];
            for k in 0..d.state_rows {
                let r = (i - 1) * d.state_rows + k;
                let f = ctx.st_f[r];
                let mut fx = T::ZERO;
                let mut mag = ctx.st_b[r].abs();
                for c in 0..NX {
                    fx += f[c] * xb[c];
                    mag += (f[c] * xb[c]).abs();
                }
                let rhs = ctx.st_b[r] - fx;
                ctx.st_rhs[r] = if rhs.is_finite() && rhs.abs() <= eps * mag {
                    T::ZERO
                } else {
                    rhs
                };
            }
        }
        let info = alg.iterate(&mut ctx, warm, Some(u_ref), &watch);
        self.c0 = c0;
        self.finish(info, &watch)
    }

    /// Solves the QP loaded by [`QpSolver::load_qp`]; `Cold` starts from zero, projected.
    ///
    /// # Allocation
    /// None.
    pub fn solve_qp(&mut self, warm: WarmStart<'_, T>) -> SolveInfo<T> {
        if !self.ready || !self.raw_mode {
            return SolveInfo::not_set_up();
        }
        let watch = Stopwatch::start(
            self.clock,
            self.alg.settings().measure_time() || self.alg.settings().time_limit() > 0.0,
        );
        let (_, alg, mut ctx) = self.split();
        let info = alg.iterate(&mut ctx, warm, None, &watch);
        self.finish(info, &watch)
    }

    fn finish(&mut self, mut info: SolveInfo<T>, watch: &Stopwatch) -> SolveInfo<T> {
        info.objective = self.objective_of_solution();
        info.solve_time_s = watch.elapsed();
        info
    }

    /// `0.5 U'PU + q'U + c0` at the solution.
    fn objective_of_solution(&mut self) -> T {
        let c0 = self.c0;
        let (_, _, ctx) = self.split();
        symv(ctx.cv.p, ctx.sol, ctx.scratch);
        let mut s = c0;
        for j in 0..ctx.sol.len() {
            s += ctx.sol[j] * (T::HALF * ctx.scratch[j] + ctx.q[j]);
        }
        s
    }

    /// The stacked inputs of the last solve.
    pub fn solution_flat(&self) -> &[T] {
        self.part(part::SOL)
    }

    /// Drops the stored solution (and the algorithm's warm state), so that `Previous` and
    /// `Shifted` start cold.
    pub fn reset_warm_start(&mut self) {
        self.has_solution = false;
        self.alg.reset();
    }

    /// The linear term `q` of the last solve (or of `load_qp`).
    pub fn linear_term(&self) -> &[T] {
        self.part(part::Q)
    }

    /// The constant `c0` of the last solve (or of `load_qp`).
    pub fn constant_term(&self) -> T {
        self.c0
    }

    /// The Hessian in use (condensed or loaded), column-major.
    pub fn hessian(&self) -> &[T] {
        self.part(part::P)
    }

    /// `G_{i,k}`, the sensitivity of `x_i` (i = 1..H) to `u_k` (k < i), of the last model.
    pub fn sensitivity(&self, i: usize, k: usize) -> [[T; NU]; NX] {
        sensitivity_in::<NX, NU, T>(self.part(part::GAMMA), self.dims.horizon, i, k)
    }

    /// The free response `xbar_i` (i = 0..H) of the last solve.
    pub fn free_response(&self, i: usize) -> [T; NX] {
        core::array::from_fn(|r| self.part(part::XBAR)[i * NX + r])
    }

    /// Whether a model or QP is loaded and prepared.
    pub fn is_ready(&self) -> bool {
        self.ready
    }

    /// The natural KKT residual `||U - proj(U - (P U + q))||_inf` of the input set at the
    /// solution (state rows not included).
    ///
    /// # Allocation
    /// None.
    pub fn kkt_residual(&mut self) -> T {
        let (_, _, ctx) = self.split();
        let n = ctx.sol.len();
        symv(ctx.cv.p, ctx.sol, ctx.scratch);
        for j in 0..n {
            ctx.scratch[j] = ctx.sol[j] - (ctx.scratch[j] + ctx.q[j]);
        }
        ctx.inputs.project_all(ctx.scratch);
        let mut r = T::ZERO;
        for j in 0..n {
            r = r.max((ctx.sol[j] - ctx.scratch[j]).abs());
        }
        r
    }

    /// Projects stacked inputs `u` (length `NU H`) onto the input set, in place.
    ///
    /// # Panics
    /// When `u` has another length.
    pub fn project_inputs(&self, u: &mut [T]) {
        assert_eq!(u.len(), self.dims.n());
        for (i, ui) in u.chunks_exact_mut(NU).enumerate() {
            self.input_set(i).project(ui);
        }
    }

    /// Largest violation of the input set by the solution.
    pub fn max_violation(&self) -> T {
        let sol = self.solution_flat();
        (0..self.dims.horizon)
            .map(|i| self.input_set(i).violation(&sol[i * NU..(i + 1) * NU]))
            .fold(T::ZERO, |a, b| a.max(b))
    }

    /// Largest violation of the state rows by the predicted states of the solution
    /// (condensed model), 0 when all hold.
    pub fn max_state_violation(&self) -> T {
        let d = self.dims;
        let sol = self.solution_flat();
        let st_f = self.part(17);
        let st_b = self.part(18);
        let mut worst = T::ZERO;
        for i in 1..=d.horizon {
            let mut x = self.free_response(i);
            for j in 0..i {
                let g = self.sensitivity(i, j);
                for r in 0..NX {
                    for c in 0..NU {
                        x[r] += g[r][c] * sol[j * NU + c];
                    }
                }
            }
            for k in 0..d.state_rows {
                let r = (i - 1) * d.state_rows + k;
                let mut fx = T::ZERO;
                for c in 0..NX {
                    fx += st_f[r * NX + c] * x[c];
                }
                worst = worst.max(fx - st_b[r]);
            }
        }
        worst
    }

    /// `max |v_i|`, for tests.
    #[doc(hidden)]
    pub fn inf_norm(v: &[T]) -> T {
        inf_norm(v)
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

/// `Err` unless `p` (column-major `n x n`) is symmetric to `1e-9` of its largest entry.
pub(crate) fn check_symmetric<T: Real>(p: &[T], n: usize) -> Result<(), SetupError> {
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

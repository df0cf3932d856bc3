//! The dual active-set method (Goldfarb and Idnani 1983, in the least-distance form of
//! DAQP, Arnström, Bemporad and Axehill 2022).
//!
//! With `P = L L'` (Cholesky) and `y = L' U`, the QP becomes the least-distance problem
//! `min 0.5 ||y - w0||^2` over rows `m_i' y <= b_i` with `w0 = -L^{-1} q` and
//! `m_i = L^{-1} a_i`. Its dual is a nonnegativity-constrained QP in the multipliers, solved
//! by an active set `W`: the multipliers of `W` solve `(M_W M_W') lambda = -(b_W - M_W w0)`
//! through an `L D L'` factor of the Gram matrix that is updated by one row per added
//! constraint and downdated on removal; the primal point is `U = L'^{-1}(w0 - M_W' lambda)`.
//! Each iteration either drops a constraint whose multiplier would turn negative (a partial
//! dual step) or adds the most violated constraint; a constraint dependent on `W` is
//! resolved by a step along the null-space direction of the Gram matrix, and when no
//! multiplier limits that step the QP is infeasible (the direction is a Farkas certificate).
//!
//! What differs from DAQP, and why:
//! - Rows are transformed lazily, only when they enter `W` (a forward substitution from the
//!   first nonzero of the row, so bounds and input rows of late stages are cheap), and the
//!   set-up is the Cholesky factor alone; DAQP forms `L^{-1}` and every transformed row up
//!   front, which is most of its set-up time.
//! - Primal feasibility is checked on `U` in the original rows: a bound costs a compare, an
//!   input row `nu` multiply-adds, a dense row its nonzero span. DAQP checks `M y` for all
//!   rows, an `n`-long product per row.

use super::error::DualError;
use super::kernels::{self, axpy, dot};
use super::layout::{DualLayout, Offsets, INDICES, R, REALS, X};
use super::ldl;
use super::settings::DualSettings;
use super::status::{Info, Kkt, Start, Status, LOWER};
use crate::real::Real;
use crate::solver::status::{Iterate, WarmStart};

// The solver by role: the iteration (search, step, refinement, the run and its end) in
// `iterate`, the working set's factor updates in `working_set`, the receding-horizon shift in
// `shift`, the KKT certificate in `kkt`, the SIMD dispatch in `dispatch`; this file holds the
// storage, the state and the public set-up and solve.
mod dispatch;
mod iterate;
mod kkt;
mod shift;
mod working_set;

pub(crate) use dispatch::detect_simd;
use dispatch::{factor, run_dispatch};

const NONE: usize = usize::MAX;
const NO_CODE: u16 = u16::MAX;

/// The dual active-set QP solver over caller-provided storage.
///
/// Solves `min 0.5 U'PU + q'U  s.t.  lb <= U <= ub,  G_i u_i <= h_i,  A U <= b` (see
/// [`DualLayout`]), `P` symmetric positive definite.
///
/// # Allocation
/// None, ever: every array lives in the two buffers given to [`DualQp::new`] (`Vec` on a
/// host, arrays or `Box<[T]>` elsewhere). Construction, the model updates and the solves
/// only write into them.
///
/// # Example
/// ```
/// use agv_runtime::solver::dual::{DualLayout, DualQp, DualSettings, Status};
/// use agv_runtime::solver::WarmStart;
/// // Two stages of one input: min 0.5 |U|^2 - U0 - U1, U <= 0.5, U0 + U1 <= 0.8.
/// let layout = DualLayout::new(1, 2, 0, 1);
/// let mut qp = DualQp::new(
///     layout,
///     DualSettings::default(),
///     vec![0.0f64; layout.real_len()],
///     vec![0u16; layout.index_len()],
/// )
/// .unwrap();
/// qp.set_hessian(&[1.0, 0.0, 0.0, 1.0]).unwrap();
/// qp.set_dense_rows(&[1.0, 1.0]).unwrap();
/// let inf = f64::INFINITY;
/// let info = qp.solve(&[-1.0, -1.0], &[-inf, -inf], &[0.5, 0.5], &[], &[0.8], WarmStart::Cold);
/// assert_eq!(info.status, Status::Solved);
/// assert!((qp.solution()[0] - 0.4).abs() < 1e-12);
/// ```
pub struct DualQp<T: Real, B, I> {
    pub(super) layout: DualLayout,
    pub(super) off: Offsets,
    pub(super) settings: DualSettings<T>,
    pub(super) reals: B,
    pub(super) indices: I,
    pub(super) st: State<T>,
}

/// Scalars of the solver's state.
#[derive(Clone, Copy, Debug)]
pub(super) struct State<T> {
    /// Size of the working set.
    pub(super) nact: usize,
    /// Position of a working-set row dependent on those before it (always the last), or NONE.
    pub(super) sing: usize,
    /// Rows of the forward substitution for the multipliers still valid.
    pub(super) reuse: usize,
    pub(super) hessian_ok: bool,
    /// The transformed rows and the Gram factor match the Hessian and rows.
    pub(super) factor_ok: bool,
    /// `w0` matches the cached `q`.
    pub(super) q_ok: bool,
    pub(super) refactorizations: u64,
    /// `||P||_inf`, for the residual scale.
    pub(super) pnorm: T,
    /// The KKT scale estimate of this `q`: `max(1, ||P|| ||U_unc||, ||q||)`.
    pub(super) scale: T,
    /// The violation threshold of this `q`: `primal_tol * scale`.
    pub(super) ptol: T,
    /// `||w0||^2 = q' P^{-1} q`.
    pub(super) w0sq: T,
    /// `||q||_inf`.
    pub(super) qnorm: T,
    pub(super) ninfeas: usize,
    pub(super) simd: bool,
    pub(super) info: Info<T>,
}

impl<T: Real> State<T> {
    /// No Hessian, an empty working set.
    pub(super) fn initial(settings: &DualSettings<T>) -> Self {
        State {
            nact: 0,
            sing: NONE,
            reuse: 0,
            hessian_ok: false,
            factor_ok: false,
            q_ok: false,
            refactorizations: 0,
            pnorm: T::ZERO,
            scale: T::ONE,
            ptol: T::ZERO,
            w0sq: T::ZERO,
            qnorm: T::ZERO,
            ninfeas: 0,
            simd: detect_simd(settings.simd),
            info: Info {
                status: Status::NumericalError,
                iterations: 0,
                qp_iterations: 0,
                objective: T::NAN,
                primal_residual: T::ZERO,
                dual_residual: T::ZERO,
                solve_time_s: 0.0,
                active: 0,
            },
        }
    }
}

/// Zeroes the two buffers and sets the arrays whose start is not zero.
pub(super) fn init_buffers<T: Real>(reals: &mut [T], indices: &mut [u16], off: &Offsets) {
    reals.fill(T::ZERO);
    indices.fill(0);
    let w = Work::carve(reals, indices, off);
    w.gin_inv.fill(T::ONE);
    w.ad_inv.fill(T::ONE);
    for (i, f) in w.free.iter_mut().enumerate() {
        *f = i as u16;
    }
}

/// The problem vectors of one solve ([`DualQp::solve_timed`]).
#[derive(Clone, Copy, Debug)]
pub struct Data<'a, T> {
    /// The gradient `q` (length `n`).
    pub q: &'a [T],
    /// The lower bounds (length `n`).
    pub lb: &'a [T],
    /// The upper bounds (length `n`).
    pub ub: &'a [T],
    /// The input rows' right-hand sides (every stage's rows).
    pub h: &'a [T],
    /// The dense rows' right-hand sides.
    pub b: &'a [T],
}

/// The arrays of the two buffers, carved once per call.
struct Work<'a, T> {
    p: &'a mut [T],
    l: &'a mut [T],
    lr: &'a mut [T],
    linv: &'a mut [T],
    gin: &'a mut [T],
    gin_inv: &'a mut [T],
    ad: &'a mut [T],
    ad_inv: &'a mut [T],
    qc: &'a mut [T],
    w0: &'a mut [T],
    uunc: &'a mut [T],
    u: &'a mut [T],
    y: &'a mut [T],
    tmp: &'a mut [T],
    m: &'a mut [T],
    z: &'a mut [T],
    ldl: &'a mut [T],
    d: &'a mut [T],
    lam: &'a mut [T],
    lams: &'a mut [T],
    e: &'a mut [T],
    dv: &'a mut [T],
    xl: &'a mut [T],
    gcol: &'a mut [T],
    gdiag: &'a mut [T],
    mult: &'a mut [T],
    viol: &'a mut [T],
    at: &'a mut [T],
    ws: &'a mut [u16],
    slot: &'a mut [u16],
    start: &'a mut [u16],
    free: &'a mut [u16],
    state: &'a mut [u16],
    infeas: &'a mut [u16],
    span: &'a mut [u16],
    pending: &'a mut [u16],
    cstart: &'a mut [u16],
}

/// Writes into `codes` the bounds active at `u` (slack within `1e-9 (1 + |bound|)`, at least
/// 64 ulp; the upper side first); returns how many. A point of the wrong length or with a
/// non-finite entry gives none.
fn bounds_active_at<T: Real>(u: &[T], lb: &[T], ub: &[T], codes: &mut [u16]) -> usize {
    if u.len() != lb.len() || !u.iter().all(|x| x.is_finite()) {
        return 0;
    }
    let tol = T::from_f64(1e-9).max(T::from_f64(64.0) * T::EPSILON);
    let near = |slack: T, bound: T| slack <= tol * (T::ONE + bound.abs());
    let mut k = 0;
    for j in 0..u.len() {
        let code = if ub[j].is_finite() && near(ub[j] - u[j], ub[j]) {
            j as u16
        } else if lb[j].is_finite() && near(u[j] - lb[j], lb[j]) {
            j as u16 | LOWER
        } else {
            continue;
        };
        if k < codes.len() {
            codes[k] = code;
            k += 1;
        }
    }
    k
}

#[inline(always)]
fn split<'a, X>(buf: &mut &'a mut [X], len: usize) -> &'a mut [X] {
    let b = core::mem::take(buf);
    let (a, rest) = b.split_at_mut(len);
    *buf = rest;
    a
}

impl<'a, T: Real> Work<'a, T> {
    #[inline(always)]
    fn carve(reals: &'a mut [T], indices: &'a mut [u16], off: &Offsets) -> Self {
        let lr = |a: R| off.reals[a as usize + 1] - off.reals[a as usize];
        let li = |a: X| off.indices[a as usize + 1] - off.indices[a as usize];
        let mut r = &mut reals[..off.reals[REALS]];
        let mut x = &mut indices[..off.indices[INDICES]];
        Work {
            p: split(&mut r, lr(R::P)),
            l: split(&mut r, lr(R::L)),
            lr: split(&mut r, lr(R::Lr)),
            linv: split(&mut r, lr(R::LInv)),
            gin: split(&mut r, lr(R::Gin)),
            gin_inv: split(&mut r, lr(R::GinInv)),
            ad: split(&mut r, lr(R::Ad)),
            ad_inv: split(&mut r, lr(R::AdInv)),
            qc: split(&mut r, lr(R::Qc)),
            w0: split(&mut r, lr(R::W0)),
            uunc: split(&mut r, lr(R::Uunc)),
            u: split(&mut r, lr(R::U)),
            y: split(&mut r, lr(R::Y)),
            tmp: split(&mut r, lr(R::Tmp)),
            m: split(&mut r, lr(R::M)),
            z: split(&mut r, lr(R::Z)),
            ldl: split(&mut r, lr(R::Ldl)),
            d: split(&mut r, lr(R::D)),
            lam: split(&mut r, lr(R::Lam)),
            lams: split(&mut r, lr(R::LamStar)),
            e: split(&mut r, lr(R::E)),
            dv: split(&mut r, lr(R::Dv)),
            xl: split(&mut r, lr(R::Xl)),
            gcol: split(&mut r, lr(R::Gcol)),
            gdiag: split(&mut r, lr(R::Gdiag)),
            mult: split(&mut r, lr(R::Mult)),
            viol: split(&mut r, lr(R::Viol)),
            at: split(&mut r, lr(R::At)),
            ws: split(&mut x, li(X::Ws)),
            slot: split(&mut x, li(X::Slot)),
            start: split(&mut x, li(X::Start)),
            free: split(&mut x, li(X::Free)),
            state: split(&mut x, li(X::State)),
            infeas: split(&mut x, li(X::Infeas)),
            span: split(&mut x, li(X::Span)),
            pending: split(&mut x, li(X::Pending)),
            cstart: split(&mut x, li(X::Cstart)),
        }
    }
}

/// One call's view of the solver: the carved arrays plus the scalars.
struct Ctx<'a, T> {
    w: Work<'a, T>,
    st: &'a mut State<T>,
    lay: &'a DualLayout,
    set: &'a DualSettings<T>,
}

impl<T: Real, B: AsRef<[T]> + AsMut<[T]>, I: AsRef<[u16]> + AsMut<[u16]>> DualQp<T, B, I> {
    /// A solver for `layout` over the buffers `reals` (at least
    /// [`DualLayout::real_len`] entries) and `indices` (at least [`DualLayout::index_len`]),
    /// which it zeroes. Input and dense rows are zero until set; a Hessian must be set before
    /// the first solve.
    ///
    /// # Errors
    /// [`DualError::BadLayout`], [`DualError::BadSetting`] or [`DualError::BufferTooSmall`].
    ///
    /// # Allocation
    /// None: the buffers are the solver's only storage.
    pub fn new(
        layout: DualLayout,
        settings: DualSettings<T>,
        mut reals: B,
        mut indices: I,
    ) -> Result<Self, DualError> {
        layout.validate()?;
        settings.validate()?;
        let (nr, ni) = (layout.real_len(), layout.index_len());
        if reals.as_ref().len() < nr {
            return Err(DualError::BufferTooSmall {
                what: "reals",
                needed: nr,
                found: reals.as_ref().len(),
            });
        }
        if indices.as_ref().len() < ni {
            return Err(DualError::BufferTooSmall {
                what: "indices",
                needed: ni,
                found: indices.as_ref().len(),
            });
        }
        let off = layout.offsets();
        init_buffers(&mut reals.as_mut()[..nr], &mut indices.as_mut()[..ni], &off);
        Ok(Self {
            layout,
            off,
            settings,
            reals,
            indices,
            st: State::initial(&settings),
        })
    }

    /// The dimensions.
    pub fn layout(&self) -> &DualLayout {
        &self.layout
    }

    /// The settings.
    pub fn settings(&self) -> &DualSettings<T> {
        &self.settings
    }

    /// Replaces the settings (the working set and factors are kept).
    ///
    /// # Errors
    /// [`DualError::BadSetting`] (the old settings stay).
    pub fn set_settings(&mut self, settings: DualSettings<T>) -> Result<(), DualError> {
        settings.validate()?;
        self.settings = settings;
        self.st.simd = detect_simd(settings.simd);
        Ok(())
    }

    /// Sets the Hessian `P` (`n x n`, column-major, symmetric: only its lower triangle is
    /// read) and factors it, `P = L L'` (`n^3 / 6`
    /// multiply-adds). The set-up paid once per model update. The working set is kept (a
    /// [`WarmStart::Previous`] solve re-adds it under the new factor).
    ///
    /// # Errors
    /// [`DualError::DimensionMismatch`] for a wrong length, [`DualError::NonFinite`] for a
    /// NaN or infinite entry of the lower triangle, [`DualError::NotPositiveDefinite`] naming the column whose
    /// pivot failed. After an error no solve runs until a valid Hessian is set.
    ///
    /// # Allocation
    /// None.
    pub fn set_hessian(&mut self, p: &[T]) -> Result<(), DualError> {
        let n = self.layout.n;
        self.st.hessian_ok = false;
        self.st.factor_ok = false;
        self.st.q_ok = false;
        if p.len() != n * n {
            return Err(DualError::DimensionMismatch {
                what: "p",
                expected: n * n,
                found: p.len(),
            });
        }
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        // Only the lower triangle is read and kept. A NaN or infinity there reaches a pivot
        // (the Schur complement of its row), so a factor that succeeds proves it finite and
        // no separate scan is paid; after a failure the scan names the cause.
        let mut dmax = T::ZERO;
        let mut pnorm = T::ZERO;
        for j in 0..n {
            let col = &p[j * n + j..(j + 1) * n];
            w.p[j * n + j..(j + 1) * n].copy_from_slice(col);
            dmax = dmax.max(col[0]);
            // Column sums of the lower triangle: within a factor 2 of ||P||_inf, enough for
            // the tolerance scale (kkt_residual computes the norm exactly).
            pnorm = pnorm.max(kernels::abs_sum(col));
        }
        self.st.pnorm = pnorm;
        // Relative to the diagonal, and not below sqrt(MIN_POSITIVE), where P^{-1} overflows.
        let rel = self.settings.pd_tol * dmax;
        let tol = rel.max(T::MIN_POSITIVE.sqrt());
        self.st.refactorizations += 1;
        let r = factor(self.st.simd, w.p, w.l, w.lr, w.linv, n, tol);
        if let Err((column, pivot)) = r {
            for j in 0..n {
                for i in j..n {
                    if !p[j * n + i].is_finite() {
                        return Err(DualError::NonFinite {
                            what: "p",
                            index: j * n + i,
                        });
                    }
                }
            }
            if pivot > rel {
                return Err(DualError::TooSmall {
                    column,
                    pivot: pivot.to_f64(),
                });
            }
            return Err(DualError::NotPositiveDefinite {
                column,
                pivot: pivot.to_f64(),
            });
        }
        self.st.hessian_ok = true;
        Ok(())
    }

    /// Sets the input rows: `g[(i * input_rows + r) * nu + c]` is entry `c` of row `r` of
    /// stage `i` (stage-major, each row `nu` long). Invalidates the factor of the working set.
    ///
    /// # Errors
    /// [`DualError::DimensionMismatch`] or [`DualError::NonFinite`] (the old rows stay).
    ///
    /// # Allocation
    /// None.
    pub fn set_input_rows(&mut self, g: &[T]) -> Result<(), DualError> {
        let (nu, ni) = (self.layout.nu, self.layout.total_input_rows());
        if g.len() != ni * nu {
            return Err(DualError::DimensionMismatch {
                what: "g",
                expected: ni * nu,
                found: g.len(),
            });
        }
        if let Some(index) = g.iter().position(|x| !x.is_finite()) {
            return Err(DualError::NonFinite { what: "g", index });
        }
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        w.gin.copy_from_slice(g);
        for r in 0..ni {
            let row = &g[r * nu..(r + 1) * nu];
            let norm = dot::<T, false>(row, row).sqrt();
            w.gin_inv[r] = if norm > T::ZERO {
                T::ONE / norm
            } else {
                T::ONE
            };
        }
        self.st.factor_ok = false;
        Ok(())
    }

    /// Sets the dense rows `A` (`dense_rows x n`, row-major): part of a model update. The
    /// nonzero span of each row is recorded, so rows of a lower block-triangular `A` (the
    /// condensed state rows) cost their span only. Invalidates the factor of the working set.
    ///
    /// # Errors
    /// [`DualError::DimensionMismatch`] or [`DualError::NonFinite`] (the old rows stay).
    ///
    /// # Allocation
    /// None.
    pub fn set_dense_rows(&mut self, a: &[T]) -> Result<(), DualError> {
        let (n, nd) = (self.layout.n, self.layout.dense_rows);
        if a.len() != nd * n {
            return Err(DualError::DimensionMismatch {
                what: "a",
                expected: nd * n,
                found: a.len(),
            });
        }
        if let Some(index) = a.iter().position(|x| !x.is_finite()) {
            return Err(DualError::NonFinite { what: "a", index });
        }
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        w.ad.copy_from_slice(a);
        // The column-major copy is written row by row over each row's nonzero span (reads
        // contiguous, writes strided), and cstart[j] is the first row with a nonzero in column j.
        w.at.fill(T::ZERO);
        w.cstart.fill(nd as u16);
        for k in 0..nd {
            let row = &a[k * n..(k + 1) * n];
            let first = row.iter().position(|&x| x != T::ZERO).unwrap_or(0);
            let last = row
                .iter()
                .rposition(|&x| x != T::ZERO)
                .map_or(0, |p| p + 1)
                .max(first);
            w.span[2 * k] = first as u16;
            w.span[2 * k + 1] = last as u16;
            for j in first..last {
                let x = row[j];
                if x != T::ZERO {
                    w.at[j * nd + k] = x;
                    if w.cstart[j] as usize == nd {
                        w.cstart[j] = k as u16;
                    }
                }
            }
            let norm = dot::<T, false>(&row[first..last], &row[first..last]).sqrt();
            w.ad_inv[k] = if norm > T::ZERO {
                T::ONE / norm
            } else {
                T::ONE
            };
        }
        self.st.factor_ok = false;
        Ok(())
    }

    /// Solves the QP with gradient `q` (`n`), bounds `lb`, `ub` (`n`; `-inf`/`+inf` for
    /// none; `lb[j] == ub[j]` fixes `U[j]`), input-row right-hand sides `h`
    /// (`stages * input_rows`) and dense ones `b` (`dense_rows`; `+inf` disables a row).
    ///
    /// `Info::status` says whether [`solution`](Self::solution) is usable. Data with NaN,
    /// an infinite `q`, `lb = +inf`, `ub = -inf` or `h`, `b = -inf` give
    /// [`Status::NumericalError`]; `lb > ub` gives [`Status::Infeasible`] at once.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    ///
    /// # Allocation
    /// None.
    pub fn solve(
        &mut self,
        q: &[T],
        lb: &[T],
        ub: &[T],
        h: &[T],
        b: &[T],
        start: WarmStart<'_, T>,
    ) -> Info<T> {
        self.solve_timed(Data { q, lb, ub, h, b }, start, &mut || false)
    }

    /// [`solve`](Self::solve) with a time limit: `time_up` is polled every
    /// [`DualSettings::time_poll`] iterations and a `true` stops the solve with
    /// [`Status::MaxTime`]. Works without `std` (the caller reads its own clock).
    ///
    /// # Panics
    /// When a slice has the wrong length.
    ///
    /// # Allocation
    /// None.
    pub fn solve_timed(
        &mut self,
        data: Data<'_, T>,
        start: WarmStart<'_, T>,
        time_up: &mut dyn FnMut() -> bool,
    ) -> Info<T> {
        let Data { q, lb, ub, h, b } = data;
        let lay = self.layout;
        assert_eq!(q.len(), lay.n, "q has the wrong length");
        assert_eq!(lb.len(), lay.n, "lb has the wrong length");
        assert_eq!(ub.len(), lay.n, "ub has the wrong length");
        assert_eq!(h.len(), lay.total_input_rows(), "h has the wrong length");
        assert_eq!(b.len(), lay.dense_rows, "b has the wrong length");
        if matches!(start, WarmStart::Shifted) {
            self.shift_working_set(true);
        }
        let simd = self.st.simd;
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        let start = match start {
            WarmStart::Cold => Start::Cold,
            WarmStart::Previous | WarmStart::Shifted => Start::Hot,
            WarmStart::WorkingSet(codes) => Start::Warm(codes),
            WarmStart::Given(u) => Start::Pending(bounds_active_at(u, lb, ub, w.pending)),
        };
        let mut ctx = Ctx {
            w,
            st: &mut self.st,
            lay: &self.layout,
            set: &self.settings,
        };
        run_dispatch(simd, &mut ctx, &data, start, time_up)
    }

    /// The solution `U` of the last solve (usable when its status was [`Status::Solved`]).
    pub fn solution(&self) -> &[T] {
        let o = &self.off.reals;
        &self.reals.as_ref()[o[R::U as usize]..o[R::U as usize + 1]]
    }

    /// Multipliers of the last solved QP in the fixed numbering: entry `j < n` is
    /// `lambda_upper - lambda_lower` of variable `j` (so `P U + q + mult` plus the rows' terms
    /// vanish), then the input rows, then the dense rows (all `>= 0`).
    pub fn multipliers(&self) -> &[T] {
        let o = &self.off.reals;
        &self.reals.as_ref()[o[R::Mult as usize]..o[R::Mult as usize + 1]]
    }

    /// The working set (constraint codes, see [`Row`](super::Row)) in the order of the factor.
    pub fn working_set(&self) -> &[u16] {
        let o = self.off.indices[X::Ws as usize];
        &self.indices.as_ref()[o..o + self.st.nact]
    }

    /// Multipliers of the working set, in the order of [`working_set`](Self::working_set).
    pub fn working_multipliers(&self) -> &[T] {
        let o = self.off.reals[R::Lam as usize];
        &self.reals.as_ref()[o..o + self.st.nact]
    }

    /// After [`Status::Infeasible`]: the codes of a conflicting set of rows (a nonnegative
    /// combination of them has zero left-hand side and negative right-hand side). Empty
    /// otherwise.
    pub fn infeasible_rows(&self) -> &[u16] {
        let o = self.off.indices[X::Infeas as usize];
        &self.indices.as_ref()[o..o + self.st.ninfeas]
    }

    /// The info of the last solve.
    pub fn info(&self) -> Info<T> {
        self.st.info
    }

    /// Number of Cholesky factorisations of the Hessian so far.
    pub fn refactorizations(&self) -> u64 {
        self.st.refactorizations
    }

    /// Whether the AVX2 kernels are in use.
    pub fn uses_simd(&self) -> bool {
        self.st.simd
    }

    /// The buffers back.
    pub fn into_buffers(self) -> (B, I) {
        (self.reals, self.indices)
    }
}

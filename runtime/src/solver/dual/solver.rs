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
/// use agv_runtime::solver::dual::{DualLayout, DualQp, DualSettings, Start, Status};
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
/// let info = qp.solve(&[-1.0, -1.0], &[-inf, -inf], &[0.5, 0.5], &[], &[0.8], Start::Cold);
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
                objective: T::NAN,
                primal_residual: T::ZERO,
                dual_residual: T::ZERO,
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

impl<'a, T: Real> Ctx<'a, T> {
    /// Index of a code in the fixed numbering (the bound's variable for either side).
    #[inline(always)]
    fn idx(code: u16) -> usize {
        (code & !LOWER) as usize
    }

    /// Right-hand side of the (signed) row `code`: `a'U <= b`, lower bounds as `-U[j] <= -lb[j]`.
    #[inline(always)]
    fn rhs<const F: bool>(&self, data: &Data<T>, code: u16) -> T {
        let n = self.lay.n;
        let ni = self.lay.total_input_rows();
        let i = Self::idx(code);
        if i < n {
            if code & LOWER != 0 {
                -data.lb[i]
            } else {
                data.ub[i]
            }
        } else if i < n + ni {
            data.h[i - n]
        } else {
            data.b[i - n - ni]
        }
    }

    /// `w0 = -L^{-1} q` and the unconstrained minimiser `L'^{-1} w0`, recomputed only when
    /// `q` differs from the last one. Returns whether it changed.
    #[inline(always)]
    fn set_q<const F: bool>(&mut self, q: &[T]) -> bool {
        let w = &mut self.w;
        // q is finite here (check_data), so a branch-free compare is exact.
        if self.st.q_ok && !w.qc.iter().zip(q).fold(false, |d, (a, b)| d | (a != b)) {
            return false;
        }
        w.qc.copy_from_slice(q);
        for (w0, &qi) in w.w0.iter_mut().zip(q) {
            *w0 = -qi;
        }
        kernels::forward::<T, F>(w.l, w.linv, self.lay.n, w.w0, 0);
        w.uunc.copy_from_slice(w.w0);
        kernels::backward::<T, F>(w.lr, w.linv, self.lay.n, w.uunc);
        // Rounding in U grows like eps ||P^{-1}|| ||P|| ||U||: the threshold follows the
        // scale the KKT certificate is measured in.
        let scale = T::ONE
            .max(self.st.pnorm * kernels::inf_norm(w.uunc))
            .max(kernels::inf_norm(q));
        self.st.scale = scale;
        self.st.ptol = self.set.primal_tol * scale;
        self.st.w0sq = dot::<T, F>(w.w0, w.w0);
        self.st.qnorm = kernels::inf_norm(q);
        self.st.q_ok = true;
        true
    }

    /// Empties the working set.
    #[inline(always)]
    fn reset<const F: bool>(&mut self) {
        let w = &mut self.w;
        for i in 0..self.st.nact {
            w.state[Self::idx(w.ws[i])] = 0;
        }
        for (i, f) in w.free.iter_mut().enumerate() {
            *f = i as u16;
        }
        self.st.nact = 0;
        self.st.sing = NONE;
        self.st.reuse = 0;
    }

    /// Writes `m = L^{-1} a` of row `code` into `slot` (entries before the returned start,
    /// zero, are neither written nor read) and its primal direction `z = L'^{-1} m = P^{-1} a`.
    #[inline(always)]
    fn transform<const F: bool>(&mut self, code: u16, slot: usize) -> usize {
        let (n, nu) = (self.lay.n, self.lay.nu);
        let ni = self.lay.total_input_rows();
        let w = &mut self.w;
        let row = &mut w.m[slot * n..(slot + 1) * n];
        let i = Self::idx(code);
        let s;
        if i < n {
            s = i;
            row[s..].fill(T::ZERO);
            row[s] = if code & LOWER != 0 { -T::ONE } else { T::ONE };
        } else if i < n + ni {
            let r = i - n;
            s = (r / self.lay.input_rows) * nu;
            row[s..].fill(T::ZERO);
            row[s..s + nu].copy_from_slice(&w.gin[r * nu..(r + 1) * nu]);
        } else {
            let k = i - n - ni;
            let (a, b) = (w.span[2 * k] as usize, w.span[2 * k + 1] as usize);
            s = a;
            row[a..b].copy_from_slice(&w.ad[k * n + a..k * n + b]);
            row[b..].fill(T::ZERO);
        }
        kernels::forward::<T, F>(w.l, w.linv, n, row, s);
        let z = &mut w.z[slot * n..(slot + 1) * n];
        z[..s].fill(T::ZERO);
        z[s..].copy_from_slice(&row[s..]);
        kernels::backward::<T, F>(w.lr, w.linv, n, z);
        s
    }

    /// Appends `code` to the working set with multiplier `lam0`; marks it singular when it
    /// depends on the rows before it.
    #[inline(always)]
    fn add<const F: bool>(&mut self, code: u16, lam0: T, data: &Data<T>) {
        let n = self.lay.n;
        let k = self.st.nact;
        let kmax = self.lay.max_active();
        let slot = self.w.free[kmax - k - 1] as usize;
        let s = self.transform::<F>(code, slot);
        let b = self.rhs::<F>(data, code);
        let w = &mut self.w;
        let mrow = &w.m[slot * n + s..(slot + 1) * n];
        let e = dot::<T, F>(mrow, &w.w0[s..n]);
        let gkk = dot::<T, F>(mrow, mrow);
        for i in 0..k {
            let si = w.start[i] as usize;
            let lo = s.max(si);
            let mi = &w.m[w.slot[i] as usize * n..(w.slot[i] as usize + 1) * n];
            w.gcol[i] = dot::<T, F>(&mi[lo..], &w.m[slot * n + lo..(slot + 1) * n]);
        }
        let dk = ldl::add(w.ldl, w.d, k, w.gcol, gkk);
        w.ws[k] = code;
        w.slot[k] = slot as u16;
        w.start[k] = s as u16;
        w.gdiag[k] = gkk;
        w.lam[k] = lam0;
        w.e[k] = e;
        w.dv[k] = b - e;
        w.state[Self::idx(code)] = 1;
        self.st.nact = k + 1;
        if !(dk > self.set.zero_tol * gkk) || k == n {
            w.d[k] = T::ZERO;
            self.st.sing = k;
        }
    }

    /// Removes working-set entry `r` (its multiplier is dropped).
    #[inline(always)]
    fn remove<const F: bool>(&mut self, r: usize) {
        let k = self.st.nact;
        let kmax = self.lay.max_active();
        let w = &mut self.w;
        w.state[Self::idx(w.ws[r])] = 0;
        w.free[kmax - k] = w.slot[r];
        ldl::remove(w.ldl, w.d, k, r, w.gcol);
        for i in r..k - 1 {
            w.ws[i] = w.ws[i + 1];
            w.slot[i] = w.slot[i + 1];
            w.start[i] = w.start[i + 1];
            w.lam[i] = w.lam[i + 1];
            w.e[i] = w.e[i + 1];
            w.dv[i] = w.dv[i + 1];
            w.gdiag[i] = w.gdiag[i + 1];
        }
        self.st.nact = k - 1;
        self.st.reuse = self.st.reuse.min(r);
        if self.st.sing != NONE {
            // The dependent row was last; removing a row of its combination frees it.
            let s = k - 2;
            if w.d[s] > self.set.zero_tol * w.gdiag[s] && s < self.lay.n {
                self.st.sing = NONE;
            } else {
                w.d[s] = T::ZERO;
                self.st.sing = s;
            }
        }
    }

    /// Pops the last entry without touching the factor of the others (it is the last row).
    #[inline(always)]
    fn pop<const F: bool>(&mut self) {
        let k = self.st.nact;
        let kmax = self.lay.max_active();
        let w = &mut self.w;
        w.state[Self::idx(w.ws[k - 1])] = 0;
        w.free[kmax - k] = w.slot[k - 1];
        self.st.nact = k - 1;
        self.st.sing = NONE;
        self.st.reuse = self.st.reuse.min(k - 1);
    }

    /// Re-adds `pending[..count]` with the multipliers `lams[..count]`, skipping unknown
    /// codes, duplicates, rows with an infinite right-hand side and dependent rows.
    #[inline(always)]
    fn rebuild<const F: bool>(&mut self, count: usize, data: &Data<T>) {
        let n = self.lay.n;
        let total = self.lay.constraints();
        for t in 0..count {
            let code = self.w.pending[t];
            let i = Self::idx(code);
            if i >= total || (code & LOWER != 0 && i >= n) || self.w.state[i] != 0 {
                continue;
            }
            if self.st.nact >= n || !self.rhs::<F>(data, code).is_finite() {
                continue;
            }
            let lam0 = self.w.lams[t].max(T::ZERO);
            self.add::<F>(code, lam0, data);
            if self.st.sing != NONE {
                self.pop::<F>();
            }
        }
    }

    /// Equality-constrained multipliers of the working set into `lams`.
    #[inline(always)]
    fn lambda_star<const F: bool>(&mut self) {
        let k = self.st.nact;
        let w = &mut self.w;
        for i in self.st.reuse..k {
            let s = dot::<T, F>(&w.ldl[ldl::row(i)..ldl::row(i) + i], &w.xl[..i]);
            w.xl[i] = -w.dv[i] - s;
        }
        self.st.reuse = k;
        for i in 0..k {
            w.lams[i] = w.xl[i] / w.d[i];
        }
        ldl::back(w.ldl, k, w.lams);
    }

    /// `U = U_unc - sum_i lambda_i z_i`: `k` axpy sweeps, no triangular solve.
    #[inline(always)]
    fn primal<const F: bool>(&mut self) {
        let n = self.lay.n;
        let w = &mut self.w;
        w.u.copy_from_slice(w.uunc);
        for i in 0..self.st.nact {
            let li = w.lam[i];
            if li != T::ZERO {
                let sl = w.slot[i] as usize;
                axpy::<T, F>(-li, &w.z[sl * n..(sl + 1) * n], w.u);
            }
        }
    }

    /// The most violated constraint outside the working set (normalised violation above
    /// the threshold), or `NO_CODE`; and the largest normalised violation of any constraint
    /// (the working set's included).
    ///
    /// A branch-free pass writes every violation to a buffer and finds the largest; only when
    /// it exceeds the threshold does a second pass look, in the buffer, for the worst
    /// constraint outside the working set.
    #[inline(always)]
    fn most_violated<const F: bool>(&mut self, data: &Data<T>) -> (u16, T) {
        let lay = self.lay;
        let (n, nu, mi) = (lay.n, lay.nu, lay.input_rows);
        let ni = lay.total_input_rows();
        let w = &mut self.w;
        // The threshold follows the current iterate's scale (as the KKT certificate does):
        // the unconstrained minimiser's, which `set_q` starts from, can be huge when P is
        // nearly singular and would accept a bounded iterate that violates its rows.
        let tol = self.set.primal_tol
            * T::ONE
                .max(self.st.pnorm * kernels::inf_norm(w.u))
                .max(self.st.qnorm);
        self.st.ptol = tol;
        let (vu, rest) = w.viol.split_at_mut(n);
        let (vl, rest) = rest.split_at_mut(n);
        let (vi, vd) = rest.split_at_mut(ni);
        // Elementwise first (no loop-carried dependency), the maximum after.
        for j in 0..n {
            let uj = w.u[j];
            vu[j] = uj - data.ub[j];
            vl[j] = data.lb[j] - uj;
        }
        match nu {
            1 => input_viol::<T, 1>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            2 => input_viol::<T, 2>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            3 => input_viol::<T, 3>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            4 => input_viol::<T, 4>(w.u, w.gin, w.gin_inv, data.h, mi, vi),
            _ => input_viol_dyn::<T, F>(w.u, w.gin, w.gin_inv, data.h, nu, mi, vi),
        }
        let mut worst = kernels::max0(vu).max(kernels::max0(vl));
        let wi = kernels::max0(vi);
        if wi > worst {
            worst = wi;
        }
        // Dense rows cost their span each; when a bound or input row is violated already,
        // that one is added and the dense rows wait for an iteration without one.
        let skip_dense = self.set.dense_last && worst > tol;
        let nd = lay.dense_rows;
        if !skip_dense && nd > 0 {
            // A U by column sweeps over the column-major copy (column j is nonzero from row
            // cstart[j] on: the tail of the rows of later stages when A is condensed).
            for (v, &b) in vd.iter_mut().zip(data.b) {
                *v = -b;
            }
            for j in 0..n {
                let uj = w.u[j];
                let s = w.cstart[j] as usize;
                if uj != T::ZERO && s < nd {
                    axpy::<T, F>(uj, &w.at[j * nd + s..(j + 1) * nd], &mut vd[s..]);
                }
            }
            for (v, &inv) in vd.iter_mut().zip(w.ad_inv.iter()) {
                *v *= inv;
            }
            let wd = kernels::max0(vd);
            if wd > worst {
                worst = wd;
            }
        }
        if !(worst > tol) {
            return (NO_CODE, worst);
        }
        // Pass 2: the worst constraint outside the working set, from the buffer.
        let mut best = tol;
        let mut code = NO_CODE;
        let state = &w.state[..n + ni + lay.dense_rows];
        for j in 0..n {
            if vu[j] > best && state[j] == 0 {
                best = vu[j];
                code = j as u16;
            }
            if vl[j] > best && state[j] == 0 {
                best = vl[j];
                code = j as u16 | LOWER;
            }
        }
        let (si, sd) = state[n..].split_at(ni);
        for i in 0..ni {
            if vi[i] > best && si[i] == 0 {
                best = vi[i];
                code = (n + i) as u16;
            }
        }
        if !skip_dense {
            for k in 0..lay.dense_rows {
                if vd[k] > best && sd[k] == 0 {
                    best = vd[k];
                    code = (n + ni + k) as u16;
                }
            }
        }
        (code, worst)
    }

    /// The null-space step of a dependent last row into `lams[..=sing]`.
    #[inline(always)]
    fn singular_direction<const F: bool>(&mut self) {
        let s = self.st.sing;
        let w = &mut self.w;
        let base = ldl::row(s);
        for i in 0..s {
            w.lams[i] = -w.ldl[base + i];
        }
        ldl::back(w.ldl, s, w.lams);
        w.lams[s] = T::ONE;
    }

    /// Whether the working set's residuals, weighted by their multipliers, are large enough
    /// against the KKT scale `max(1, ||P|| ||U||, ||q||)` to refine: `O(n + k nu)` (dense
    /// rows: their spans).
    #[inline(always)]
    fn needs_refinement<const F: bool>(&self, data: &Data<T>) -> bool {
        let lay = self.lay;
        let (n, nu) = (lay.n, lay.nu);
        let ni = lay.total_input_rows();
        let w = &self.w;
        let scale = T::ONE
            .max(self.st.pnorm * kernels::inf_norm(w.u))
            .max(self.st.qnorm);
        let mut worst = T::ZERO;
        for i in 0..self.st.nact {
            let code = w.ws[i];
            let idx = Self::idx(code);
            let r = if idx < n {
                if code & LOWER != 0 {
                    data.lb[idx] - w.u[idx]
                } else {
                    w.u[idx] - data.ub[idx]
                }
            } else if idx < n + ni {
                let rr = idx - n;
                let s = (rr / lay.input_rows) * nu;
                let g = &w.gin[rr * nu..(rr + 1) * nu];
                let mut a = T::ZERO;
                for c in 0..nu {
                    a += g[c] * w.u[s + c];
                }
                a - data.h[rr]
            } else {
                let k = idx - n - ni;
                let (a0, b0) = (w.span[2 * k] as usize, w.span[2 * k + 1] as usize);
                dot::<T, F>(&w.ad[k * n + a0..k * n + b0], &w.u[a0..b0]) - data.b[k]
            };
            worst = worst.max(r.abs() * T::ONE.max(w.lam[i].abs()));
        }
        !(worst <= self.set.refine_tol * scale)
    }

    /// One step of iterative refinement of the KKT system of the working set.
    #[inline(always)]
    fn refine<const F: bool>(&mut self, data: &Data<T>) {
        let lay = self.lay;
        let (n, nu) = (lay.n, lay.nu);
        let ni = lay.total_input_rows();
        let k = self.st.nact;
        let w = &mut self.w;
        // r1 = P U + q + A_W' lambda (into tmp); r2 = A_W U - b_W (into gcol).
        kernels::symv_lower::<T, F>(w.p, n, w.u, w.tmp);
        for j in 0..n {
            w.tmp[j] += data.q[j];
        }
        for i in 0..k {
            let code = w.ws[i];
            let idx = Self::idx(code);
            let li = w.lam[i];
            let (ax, b);
            if idx < n {
                let sgn = if code & LOWER != 0 { -T::ONE } else { T::ONE };
                w.tmp[idx] += sgn * li;
                ax = sgn * w.u[idx];
                b = if code & LOWER != 0 {
                    -data.lb[idx]
                } else {
                    data.ub[idx]
                };
            } else if idx < n + ni {
                let r = idx - n;
                let s = (r / lay.input_rows) * nu;
                let g = &w.gin[r * nu..(r + 1) * nu];
                let mut a = T::ZERO;
                for c in 0..nu {
                    w.tmp[s + c] += g[c] * li;
                    a += g[c] * w.u[s + c];
                }
                ax = a;
                b = data.h[r];
            } else {
                let kk = idx - n - ni;
                let (a0, b0) = (w.span[2 * kk] as usize, w.span[2 * kk + 1] as usize);
                let row = &w.ad[kk * n + a0..kk * n + b0];
                axpy::<T, F>(li, row, &mut w.tmp[a0..b0]);
                ax = dot::<T, F>(row, &w.u[a0..b0]);
                b = data.b[kk];
            }
            w.gcol[i] = ax - b;
        }
        // s = L^{-1} r1; G dlam = r2 - M s; t = s + M' dlam; dU = -L'^{-1} t.
        kernels::forward::<T, F>(w.l, w.linv, n, w.tmp, 0);
        for i in 0..k {
            let s = w.start[i] as usize;
            let sl = w.slot[i] as usize;
            w.gcol[i] -= dot::<T, F>(&w.m[sl * n + s..(sl + 1) * n], &w.tmp[s..n]);
        }
        ldl::solve(w.ldl, w.d, k, w.gcol);
        for i in 0..k {
            let s = w.start[i] as usize;
            let sl = w.slot[i] as usize;
            axpy::<T, F>(w.gcol[i], &w.m[sl * n + s..(sl + 1) * n], &mut w.tmp[s..n]);
            w.lam[i] += w.gcol[i];
        }
        kernels::backward::<T, F>(w.lr, w.linv, n, w.tmp);
        for j in 0..n {
            w.u[j] -= w.tmp[j];
        }
    }

    /// Checks the data of a solve (branch-free first, to locate a problem only when there
    /// is one); `Some(status)` when it cannot go on.
    #[inline(always)]
    fn check_data<const F: bool>(&mut self, data: &Data<T>) -> Option<Status> {
        if !self.st.hessian_ok {
            return Some(Status::NumericalError);
        }
        let mut bad = false;
        for &x in data.q {
            bad |= !x.is_finite();
        }
        let mut crossed = false;
        for (&lo, &hi) in data.lb.iter().zip(data.ub) {
            bad |= lo.is_nan() | hi.is_nan() | (lo == T::INFINITY) | (hi == T::NEG_INFINITY);
            crossed |= lo > hi;
        }
        for &x in data.h {
            bad |= x.is_nan() | (x == T::NEG_INFINITY);
        }
        for &x in data.b {
            bad |= x.is_nan() | (x == T::NEG_INFINITY);
        }
        if bad {
            return Some(Status::NumericalError);
        }
        if crossed {
            let j = data
                .lb
                .iter()
                .zip(data.ub)
                .position(|(lo, hi)| lo > hi)
                .unwrap_or(0);
            self.w.infeas[0] = j as u16 | LOWER;
            self.w.infeas[1] = j as u16;
            self.st.ninfeas = 2;
            return Some(Status::Infeasible);
        }
        None
    }

    /// The whole solve.
    #[inline(always)]
    fn run<const F: bool>(
        &mut self,
        data: &Data<T>,
        start: Start,
        time_up: &mut dyn FnMut() -> bool,
    ) -> Info<T> {
        let n = self.lay.n;
        self.st.ninfeas = 0;
        if let Some(status) = self.check_data::<F>(data) {
            return self.finish::<F>(status, 0, T::ZERO);
        }
        let q_changed = self.set_q::<F>(data.q);
        match start {
            Start::Cold => self.reset::<F>(),
            Start::Warm(codes) => {
                self.reset::<F>();
                let count = codes.len().min(self.w.pending.len());
                self.w.pending[..count].copy_from_slice(&codes[..count]);
                self.w.lams[..count].fill(T::ZERO);
                self.rebuild::<F>(count, data);
            }
            Start::Hot => {
                let mut rebuild = !self.st.factor_ok;
                if !rebuild {
                    for i in 0..self.st.nact {
                        if q_changed {
                            let s = self.w.start[i] as usize;
                            let sl = self.w.slot[i] as usize;
                            self.w.e[i] =
                                dot::<T, F>(&self.w.m[sl * n + s..(sl + 1) * n], &self.w.w0[s..]);
                        }
                        let b = self.rhs::<F>(data, self.w.ws[i]);
                        self.w.dv[i] = b - self.w.e[i];
                        rebuild |= !b.is_finite();
                    }
                    rebuild |= self.st.sing != NONE;
                }
                if rebuild {
                    let count = self.st.nact;
                    for i in 0..count {
                        self.w.pending[i] = self.w.ws[i];
                        self.w.lams[i] = self.w.lam[i];
                    }
                    self.reset::<F>();
                    self.rebuild::<F>(count, data);
                }
            }
        }
        self.st.factor_ok = true;
        self.st.reuse = 0;

        let set = *self.set;
        let mut refine_left = set.refine_steps;
        let mut iter = 0;
        let mut worst = T::ZERO;
        let status = loop {
            if iter >= set.max_iter {
                break Status::MaxIterations;
            }
            if set.time_poll > 0 && iter > 0 && iter % set.time_poll == 0 && time_up() {
                break Status::MaxTime;
            }
            iter += 1;
            let k = self.st.nact;
            if self.st.sing == NONE {
                self.lambda_star::<F>();
                let w = &mut self.w;
                let mut alpha = T::INFINITY;
                let mut rm = NONE;
                for i in 0..k {
                    let ls = w.lams[i];
                    if ls < -set.dual_tol {
                        let li = w.lam[i].max(T::ZERO);
                        let a = li / (li - ls);
                        if a < alpha {
                            alpha = a;
                            rm = i;
                        }
                    }
                }
                if rm != NONE {
                    for i in 0..k {
                        w.lam[i] += alpha * (w.lams[i] - w.lam[i]);
                    }
                    self.remove::<F>(rm);
                    continue;
                }
                w.lam[..k].copy_from_slice(&w.lams[..k]);
                self.primal::<F>();
                let (mut code, v) = self.most_violated::<F>(data);
                worst = v;
                if code == NO_CODE && refine_left > 0 && self.needs_refinement::<F>(data) {
                    refine_left -= 1;
                    self.refine::<F>(data);
                    (code, worst) = self.most_violated::<F>(data);
                }
                if code == NO_CODE {
                    // No row outside the working set is violated. A violated row inside it
                    // means the working set's factor has lost its accuracy (nearly dependent
                    // rows that the singularity test let through): not a solution.
                    break if worst > self.st.ptol {
                        Status::NumericalError
                    } else {
                        Status::Solved
                    };
                }
                self.add::<F>(code, T::ZERO, data);
            } else {
                self.singular_direction::<F>();
                let s = self.st.sing;
                let w = &mut self.w;
                let mut alpha = T::INFINITY;
                let mut rm = NONE;
                for i in 0..s {
                    let p = w.lams[i];
                    if p < -set.dual_tol {
                        let a = w.lam[i].max(T::ZERO) / -p;
                        if a < alpha {
                            alpha = a;
                            rm = i;
                        }
                    }
                }
                if rm == NONE {
                    let mut c = 0;
                    for i in 0..s {
                        if w.lams[i] > set.dual_tol {
                            w.infeas[c] = w.ws[i];
                            c += 1;
                        }
                    }
                    w.infeas[c] = w.ws[s];
                    self.st.ninfeas = c + 1;
                    break Status::Infeasible;
                }
                for i in 0..=s {
                    w.lam[i] += alpha * w.lams[i];
                }
                w.lam[rm] = T::ZERO;
                self.remove::<F>(rm);
            }
        };
        self.finish::<F>(status, iter, worst)
    }

    /// Objective, multipliers and the info of a finished solve.
    #[inline(always)]
    fn finish<const F: bool>(
        &mut self,
        mut status: Status,
        iterations: usize,
        worst: T,
    ) -> Info<T> {
        let k = self.st.nact;
        let mut objective = T::NAN;
        let mut primal_residual = T::ZERO;
        let mut dual_residual = T::ZERO;
        if status == Status::Solved {
            // At the solution lambda solves G lambda = -d, so 0.5 U'PU + q'U equals the dual
            // objective -0.5 (||w0||^2 + lambda'd): O(k) instead of O(n k).
            let w = &mut self.w;
            let k = self.st.nact;
            objective = -T::HALF * (self.st.w0sq + dot::<T, F>(&w.lam[..k], &w.dv[..k]));
            let finite = w.u.iter().fold(true, |f, x| f & x.is_finite());
            if !objective.is_finite() || !finite {
                status = Status::NumericalError;
                objective = T::NAN;
            }
        }
        if status == Status::Solved {
            let w = &mut self.w;
            w.mult.fill(T::ZERO);
            for i in 0..k {
                let code = w.ws[i];
                let li = w.lam[i];
                dual_residual = dual_residual.max(-li);
                let idx = Self::idx(code);
                if code & LOWER != 0 {
                    w.mult[idx] -= li;
                } else {
                    w.mult[idx] += li;
                }
            }
            primal_residual = worst;
        }
        let info = Info {
            status,
            iterations,
            objective,
            primal_residual,
            dual_residual,
            active: k,
        };
        self.st.info = info;
        info
    }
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
    /// [`Start::Hot`] solve re-adds it under the new factor).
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
        let tol = self.settings.pd_tol * dmax;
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
        start: Start,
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
        start: Start,
        time_up: &mut dyn FnMut() -> bool,
    ) -> Info<T> {
        let Data { q, lb, ub, h, b } = data;
        let lay = self.layout;
        assert_eq!(q.len(), lay.n, "q has the wrong length");
        assert_eq!(lb.len(), lay.n, "lb has the wrong length");
        assert_eq!(ub.len(), lay.n, "ub has the wrong length");
        assert_eq!(h.len(), lay.total_input_rows(), "h has the wrong length");
        assert_eq!(b.len(), lay.dense_rows, "b has the wrong length");
        let simd = self.st.simd;
        let mut ctx = Ctx {
            w: Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off),
            st: &mut self.st,
            lay: &self.layout,
            set: &self.settings,
        };
        run_dispatch(simd, &mut ctx, &data, start, time_up)
    }

    /// Moves every stage's working-set rows one stage earlier for the next tick of a
    /// receding horizon: stage 0's rows leave; the last stage's rows stay there too when
    /// `repeat_last` (else the last stage starts empty). Dense rows shift by
    /// `dense_rows / stages` when that divides evenly, else they leave. Multipliers move with
    /// their rows. The next [`Start::Hot`] solve re-adds the shifted set.
    ///
    /// # Allocation
    /// None.
    pub fn shift_working_set(&mut self, repeat_last: bool) {
        let lay = self.layout;
        let (n, nu, mi, stages) = (lay.n, lay.nu, lay.input_rows, lay.stages);
        let ni = lay.total_input_rows();
        let per_dense = if lay.dense_rows.is_multiple_of(stages) {
            lay.dense_rows / stages
        } else {
            0
        };
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        let k = self.st.nact;
        // Shifted entries first, then the repeated last-stage ones.
        let mut c = 0;
        for pass in 0..2 {
            for i in 0..k {
                let code = w.ws[i];
                let idx = Ctx::<T>::idx(code);
                let (stage, width) = if idx < n {
                    (idx / nu, nu)
                } else if idx < n + ni {
                    ((idx - n) / mi, mi)
                } else if let Some(stage) = (idx - n - ni).checked_div(per_dense) {
                    (stage, per_dense)
                } else {
                    continue;
                };
                let new = if pass == 0 {
                    if stage == 0 {
                        continue;
                    }
                    code - width as u16
                } else {
                    if !(repeat_last && stage == stages - 1) {
                        continue;
                    }
                    code
                };
                if c < w.pending.len() {
                    w.pending[c] = new;
                    w.lams[c] = w.lam[i];
                    c += 1;
                }
            }
        }
        for i in 0..k {
            w.state[Ctx::<T>::idx(w.ws[i])] = 0;
        }
        for i in 0..c {
            w.ws[i] = w.pending[i];
            w.lam[i] = w.lams[i];
            w.state[Ctx::<T>::idx(w.ws[i])] = 1;
        }
        self.st.nact = c;
        self.st.sing = NONE;
        self.st.factor_ok = false;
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

    /// The KKT residuals of the last solution for the data it was solved with (every
    /// constraint, the true `P`): the exactness certificate. `O(n^2 + rows n)`.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    ///
    /// # Allocation
    /// None.
    pub fn kkt_residual(&mut self, q: &[T], lb: &[T], ub: &[T], h: &[T], b: &[T]) -> Kkt<T> {
        let lay = self.layout;
        let (n, nu, mi) = (lay.n, lay.nu, lay.input_rows);
        let ni = lay.total_input_rows();
        assert!(q.len() == n && lb.len() == n && ub.len() == n);
        assert!(h.len() == ni && b.len() == lay.dense_rows);
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        kernels::symv_lower::<T, false>(w.p, n, w.u, w.tmp);
        let mut primal = T::ZERO;
        let mut dual = T::ZERO;
        let mut comp = T::ZERO;
        for j in 0..n {
            w.tmp[j] += q[j] + w.mult[j];
            let (uj, lj) = (w.u[j], w.mult[j]);
            primal = primal.max(uj - ub[j]).max(lb[j] - uj);
            // The upper bound's multiplier is the positive part, the lower's the negative.
            if lj > T::ZERO {
                comp = comp.max((lj * (uj - ub[j])).abs());
            } else if lj < T::ZERO {
                comp = comp.max((lj * (lb[j] - uj)).abs());
            }
        }
        for s in 0..lay.stages {
            for r in 0..mi {
                let i = s * mi + r;
                let g = &w.gin[i * nu..(i + 1) * nu];
                let li = w.mult[n + i];
                let mut a = T::ZERO;
                for c in 0..nu {
                    a += g[c] * w.u[s * nu + c];
                    w.tmp[s * nu + c] += g[c] * li;
                }
                let v = a - h[i];
                primal = primal.max(v);
                dual = dual.max(-li);
                if li != T::ZERO {
                    comp = comp.max((li * v).abs());
                }
            }
        }
        for k in 0..lay.dense_rows {
            let row = &w.ad[k * n..(k + 1) * n];
            let li = w.mult[n + ni + k];
            let v = dot::<T, false>(row, w.u) - b[k];
            axpy::<T, false>(li, row, w.tmp);
            primal = primal.max(v);
            dual = dual.max(-li);
            if li != T::ZERO {
                comp = comp.max((li * v).abs());
            }
        }
        // ||P||_inf from the lower triangle: row i sums P[i, ..=i] and P[i+1.., i].
        w.y.fill(T::ZERO);
        for j in 0..n {
            for i in j..n {
                let a = w.p[j * n + i].abs();
                w.y[i] += a;
                if i > j {
                    w.y[j] += a;
                }
            }
        }
        let pnorm = kernels::inf_norm(w.y);
        let scale = T::ONE
            .max(pnorm * kernels::inf_norm(w.u))
            .max(kernels::inf_norm(q));
        Kkt {
            stationarity: kernels::inf_norm(w.tmp),
            primal,
            dual,
            complementarity: comp,
            scale,
        }
    }
}

/// Normalised violations `(g'u_s - h) / ||g||` of the input rows into `out`, `NU` inputs
/// and `mi` rows per stage (`NU` a constant, so the row products unroll).
#[inline(always)]
fn input_viol<T: Real, const NU: usize>(
    u: &[T],
    gin: &[T],
    inv: &[T],
    h: &[T],
    mi: usize,
    out: &mut [T],
) {
    if mi == 0 {
        return;
    }
    let stages = u
        .chunks_exact(NU)
        .zip(gin.chunks_exact(NU * mi))
        .zip(h.chunks_exact(mi).zip(inv.chunks_exact(mi)));
    for (((us, gs), (hs, is)), os) in stages.zip(out.chunks_exact_mut(mi)) {
        for r in 0..mi {
            let g = &gs[r * NU..r * NU + NU];
            let mut a = T::ZERO;
            for c in 0..NU {
                a += g[c] * us[c];
            }
            os[r] = (a - hs[r]) * is[r];
        }
    }
}

/// [`input_viol`] for any `nu`.
#[inline(always)]
fn input_viol_dyn<T: Real, const F: bool>(
    u: &[T],
    gin: &[T],
    inv: &[T],
    h: &[T],
    nu: usize,
    mi: usize,
    out: &mut [T],
) {
    for i in 0..h.len() {
        let s = i / mi;
        let a = dot::<T, F>(&gin[i * nu..(i + 1) * nu], &u[s * nu..(s + 1) * nu]);
        out[i] = (a - h[i]) * inv[i];
    }
}

/// Whether to use the AVX2 kernels: asked for, on x86-64 with `std`, and the CPU has them.
pub(super) fn detect_simd(wanted: bool) -> bool {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        wanted && std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    {
        let _ = wanted;
        false
    }
}

fn factor<T: Real>(
    simd: bool,
    p: &[T],
    l: &mut [T],
    lr: &mut [T],
    linv: &mut [T],
    n: usize,
    tol: T,
) -> Result<(), (usize, T)> {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        if simd {
            // SAFETY: `simd` is only true when the CPU has AVX2 and FMA (detect_simd).
            return unsafe { factor_avx2(p, l, lr, linv, n, tol) };
        }
    }
    let _ = simd;
    kernels::cholesky::<T, false>(p, l, lr, linv, n, tol)
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
unsafe fn factor_avx2<T: Real>(
    p: &[T],
    l: &mut [T],
    lr: &mut [T],
    linv: &mut [T],
    n: usize,
    tol: T,
) -> Result<(), (usize, T)> {
    kernels::cholesky::<T, true>(p, l, lr, linv, n, tol)
}

fn run_dispatch<T: Real>(
    simd: bool,
    ctx: &mut Ctx<'_, T>,
    data: &Data<T>,
    start: Start,
    time_up: &mut dyn FnMut() -> bool,
) -> Info<T> {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        if simd {
            // SAFETY: `simd` is only true when the CPU has AVX2 and FMA (detect_simd).
            return unsafe { run_avx2(ctx, data, start, time_up) };
        }
    }
    let _ = simd;
    ctx.run::<false>(data, start, time_up)
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<T: Real>(
    ctx: &mut Ctx<'_, T>,
    data: &Data<T>,
    start: Start,
    time_up: &mut dyn FnMut() -> bool,
) -> Info<T> {
    ctx.run::<true>(data, start, time_up)
}

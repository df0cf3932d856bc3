//! A primal active-set method on the condensed QP (Nocedal and Wright, Algorithm 16.3) for
//! input sets that are a box plus linear rows per stage.
//!
//! Every constraint involves one stage's inputs only, so the working set splits by stage: a
//! stage with `m` independent active rows keeps `NU - m` free directions (an orthonormal basis
//! `Z_i` of the complement of its active normals), the equality-constrained step is
//! `p = Z y`, `(Z'PZ) y = -Z'(PU + q)` with `Z` block diagonal, and the multipliers of a stage
//! come from that stage's 2x2 (at most `NU x NU`) normal equations alone. Each iteration forms
//! the reduced Hessian and factors it (Cholesky, at most `NU H` square), then either takes the
//! full step, stops at the first blocking constraint (and adds it), or, at the minimiser of
//! the working set, drops the constraint of the most negative multiplier. The answer is a KKT
//! point to rounding: no tolerance on the optimality beyond `mult_tol`.
//!
//! Warm starts matter more here than for a first-order method: the working set is rebuilt
//! from the constraints active at the starting point, so starting from the previous SQP
//! iterate (which lies on the same faces) typically needs one or two iterations.
//!
//! The Hessian need only be positive definite on the free directions of the working sets
//! visited (the exact-Hessian SQP's `P` may be indefinite elsewhere); where it is not, the
//! solve reports [`SolveStatus::NumericalError`] and the SQP falls back to Gauss-Newton.

use super::core::{start_point, Algorithm, Ctx, QpSolver};
use super::dims::{Carver, Dims};
use super::error::SetupError;
use super::kernels::symv;
use super::settings::ActiveSetSettings;
use super::status::{Iterate, SolveInfo, SolveStatus, WarmStart};
use crate::clock::Stopwatch;
use crate::real::Real;

/// The primal active-set method (see the [module docs](self)): the algorithm of a
/// [`QpSolver`].
#[derive(Clone, Copy, Debug)]
pub struct ActiveSet {
    settings: ActiveSetSettings,
}

/// The active-set solver for the condensed MPC QP of `NX` states and `NU` inputs, on vectors.
pub type ActiveSetQp<const NX: usize, const NU: usize, T = f64> = QpSolver<ActiveSet, NX, NU, T>;

/// Constraints per stage: the finite and infinite bounds as `+-e_k`, then the rows.
const fn per_stage(d: &Dims) -> usize {
    2 * d.nu + d.input_rows
}

/// Scalars of the active set's own storage.
pub const fn storage_len(d: &Dims) -> usize {
    let n = d.n();
    let h = d.horizon;
    h * per_stage(d) * (d.nu + 1) + h * d.nu * d.nu + n * n + 4 * n
}

/// Indices of the active set's own storage.
pub const fn index_len(d: &Dims) -> usize {
    let h = d.horizon;
    h * per_stage(d) + h + h + 1
}

/// The storage, borrowed.
struct View<'a, const NU: usize, T> {
    m: usize,
    /// `(a, b)` of every constraint `a' u_i <= b`, stage `i` at `i m .. (i + 1) m`.
    cons_a: &'a mut [[T; NU]],
    cons_b: &'a mut [T],
    /// Per stage: the orthonormal basis of the free directions (rows).
    basis: &'a mut [[[T; NU]; NU]],
    hr: &'a mut [T],
    x: &'a mut [T],
    g: &'a mut [T],
    p: &'a mut [T],
    y: &'a mut [T],
    /// Working-set membership (0 / 1), per constraint.
    active: &'a mut [u16],
    /// Per stage: number of free directions.
    nfree: &'a mut [u16],
    /// Column offset of each stage in the reduced space.
    offs: &'a mut [u16],
}

fn view<'a, const NU: usize, T: Real>(
    d: &Dims,
    buf: &'a mut [T],
    idx: &'a mut [u16],
) -> View<'a, NU, T> {
    let (h, n, m) = (d.horizon, d.n(), per_stage(d));
    let mut c = Carver::new(buf);
    let mut ci = Carver::new(idx);
    View {
        m,
        cons_a: c.arrays::<NU>(h * m),
        cons_b: c.take(h * m),
        basis: c.matrices::<NU, NU>(h),
        hr: c.take(n * n),
        x: c.take(n),
        g: c.take(n),
        p: c.take(n),
        y: c.take(n),
        active: ci.take(h * m),
        nfree: ci.take(h),
        offs: ci.take(h + 1),
    }
}

#[inline]
fn dot<const N: usize, T: Real>(a: &[T; N], b: &[T]) -> T {
    let mut s = T::ZERO;
    for k in 0..N {
        s += a[k] * b[k];
    }
    s
}

impl<const NU: usize, T: Real> View<'_, NU, T> {
    /// Rebuilds the free-direction basis of stage `i` from its working set. Returns false
    /// when the active normals are dependent (the last one added is then dropped).
    fn stage_basis(&mut self, i: usize) -> bool {
        let m = self.m;
        // Orthonormalise the active normals, then complete with the unit vectors.
        let mut qa = [[T::ZERO; NU]; NU];
        let mut na = 0;
        for k in 0..m {
            if self.active[i * m + k] == 0 {
                continue;
            }
            let a0 = self.cons_a[i * m + k];
            let mut v = a0;
            for r in 0..na {
                let d = dot(&qa[r], &v);
                for c in 0..NU {
                    v[c] -= d * qa[r][c];
                }
            }
            let nv = dot(&v, &v).sqrt();
            if na == NU || nv <= T::from_f64(1e-9) * dot(&a0, &a0).sqrt() {
                self.active[i * m + k] = 0;
                return false;
            }
            for c in 0..NU {
                qa[na][c] = v[c] / nv;
            }
            na += 1;
        }
        let mut nb = 0;
        let mut basis = [[T::ZERO; NU]; NU];
        for e in 0..NU {
            if na + nb == NU {
                break;
            }
            let mut v = [T::ZERO; NU];
            v[e] = T::ONE;
            for r in 0..na {
                let d = qa[r][e];
                for c in 0..NU {
                    v[c] -= d * qa[r][c];
                }
            }
            for r in 0..nb {
                let d = dot(&basis[r], &v);
                for c in 0..NU {
                    v[c] -= d * basis[r][c];
                }
            }
            let nv = dot(&v, &v).sqrt();
            if nv > T::from_f64(1e-6) {
                for c in 0..NU {
                    basis[nb][c] = v[c] / nv;
                }
                nb += 1;
            }
        }
        self.nfree[i] = nb as u16;
        self.basis[i] = basis;
        true
    }

    /// At a minimiser of the working set (gradient in `self.g`): drops the constraint of the
    /// most negative multiplier (with `drop_per_stage`, that of every stage that has one);
    /// false when all are non-negative (a KKT point).
    fn drop_negative_multipliers(&mut self, h: usize, s: &ActiveSetSettings) -> bool {
        let m = self.m;
        let mut dropped = false;
        let gmax = self.g.iter().fold(T::ZERO, |a, v| a.max(v.abs()));
        let tol = T::from_f64(s.mult_tol) * (T::ONE + gmax);
        if s.drop_per_stage {
            for i in 0..h {
                if let Some(j) = self.most_negative_multiplier(i, i + 1, tol) {
                    self.active[j] = 0;
                    self.stage_basis(i);
                    dropped = true;
                }
            }
        } else if let Some(j) = self.most_negative_multiplier(0, h, tol) {
            self.active[j] = 0;
            self.stage_basis(j / m);
            dropped = true;
        }
        dropped
    }

    /// The constraint of the most negative multiplier (below `-tol`) among stages `from..to`.
    fn most_negative_multiplier(&self, from: usize, to: usize, tol: T) -> Option<usize> {
        let m = self.m;
        let mut worst = (-tol, None);
        for i in from..to {
            // Active rows of the stage, and the normal equations (A A') lam = -A g_i.
            let mut idx = [0usize; NU];
            let mut na = 0;
            for k in 0..m {
                if self.active[i * m + k] != 0 && na < NU {
                    idx[na] = i * m + k;
                    na += 1;
                }
            }
            if na == 0 {
                continue;
            }
            let gi = &self.g[i * NU..(i + 1) * NU];
            let mut mat = [[T::ZERO; NU]; NU];
            let mut rhs = [T::ZERO; NU];
            for r in 0..na {
                let ar = &self.cons_a[idx[r]];
                rhs[r] = -dot(ar, gi);
                for c in 0..na {
                    mat[r][c] = dot(ar, &self.cons_a[idx[c]]);
                }
            }
            let lam = solve_small(&mut mat, &mut rhs, na);
            for r in 0..na {
                let a = &self.cons_a[idx[r]];
                let nrm = dot(a, a).sqrt();
                let l = lam[r] * nrm;
                if l < worst.0 {
                    worst = (l, Some(idx[r]));
                }
            }
        }
        worst.1
    }
}

impl<const NX: usize, const NU: usize, T: Real> Algorithm<NX, NU, T> for ActiveSet {
    type Settings = ActiveSetSettings;
    const NAME: &'static str = "active_set";
    const STATE_ROWS: bool = false;

    fn storage_len(dims: &Dims) -> (usize, usize) {
        (storage_len(dims), index_len(dims))
    }

    fn new(settings: ActiveSetSettings, _dims: &Dims) -> Result<Self, SetupError> {
        Ok(Self { settings })
    }

    fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    fn settings_mut(&mut self) -> &mut ActiveSetSettings {
        &mut self.settings
    }

    fn inputs_changed(&mut self, ctx: &mut Ctx<'_, NX, NU, T>) {
        let dims = ctx.dims;
        let v = view::<NU, T>(&dims, ctx.alg, ctx.idx);
        let (m, mu) = (v.m, dims.input_rows);
        for i in 0..dims.horizon {
            let mut j = i * m;
            for k in 0..NU {
                let mut e = [T::ZERO; NU];
                e[k] = T::ONE;
                v.cons_a[j] = e;
                v.cons_b[j] = ctx.inputs.ub[i][k];
                e[k] = -T::ONE;
                v.cons_a[j + 1] = e;
                v.cons_b[j + 1] = -ctx.inputs.lb[i][k];
                j += 2;
            }
            for r in 0..mu {
                v.cons_a[j] = ctx.inputs.g[i * mu + r];
                v.cons_b[j] = ctx.inputs.h[i * mu + r];
                j += 1;
            }
        }
        v.nfree.fill(NU as u16);
    }

    fn prepare(&mut self, _ctx: &mut Ctx<'_, NX, NU, T>) -> Result<(), SetupError> {
        Ok(())
    }

    fn iterate(
        &mut self,
        ctx: &mut Ctx<'_, NX, NU, T>,
        warm: WarmStart<'_, T>,
        u_ref: Option<&[T]>,
        _watch: &Stopwatch,
    ) -> SolveInfo<T> {
        let dims = ctx.dims;
        let (n, h) = (dims.n(), dims.horizon);
        let mut v = view::<NU, T>(&dims, ctx.alg, ctx.idx);
        let m = v.m;
        let s = self.settings;
        start_point::<NU, T>(warm, ctx.sol, *ctx.has_solution, u_ref, v.x);
        ctx.inputs.project_all(v.x);
        // Working set: the constraints active at the start, independent per stage.
        let active_tol = T::from_f64(s.active_tol);
        for i in 0..h {
            for k in 0..m {
                let (a, b) = (v.cons_a[i * m + k], v.cons_b[i * m + k]);
                let on = b.is_finite()
                    && b - dot(&a, &v.x[i * NU..(i + 1) * NU]) <= active_tol * (T::ONE + b.abs());
                v.active[i * m + k] = u16::from(on);
            }
            // Drop dependent rows (a vertex where more than NU constraints meet).
            while !v.stage_basis(i) {}
        }
        let mut status = SolveStatus::MaxIterations(Iterate::InInputSet);
        let mut iters = 0;
        let mut at_min = false;
        let p = &*ctx.cv.p;
        for it in 0..s.max_iter {
            iters = it + 1;
            symv(p, v.x, v.g);
            for j in 0..n {
                v.g[j] += ctx.q[j];
            }
            if at_min {
                // x minimises the QP on the working set: check the multipliers.
                if !v.drop_negative_multipliers(h, &s) {
                    status = SolveStatus::Solved;
                    break;
                }
            }
            // Reduced Hessian Z'PZ and gradient Z'g.
            let mut nf = 0;
            for i in 0..h {
                v.offs[i] = nf as u16;
                nf += v.nfree[i] as usize;
            }
            v.offs[h] = nf as u16;
            if nf == 0 {
                // Every stage at a vertex: the working set fixes U.
                at_min = true;
                continue;
            }
            // Upper triangle, row-major: row offs[j] + b, column offs[i] + a for j <= i.
            for i in 0..h {
                let nfi = v.nfree[i] as usize;
                if nfi == 0 {
                    continue;
                }
                let zi = v.basis[i];
                let oi = v.offs[i] as usize;
                for a in 0..nfi {
                    v.y[oi + a] = -dot(&zi[a], &v.g[i * NU..(i + 1) * NU]);
                }
                for j in 0..=i {
                    let nfj = v.nfree[j] as usize;
                    if nfj == 0 {
                        continue;
                    }
                    // T = P_ij Z_j' (NU x nfj), P_ij the block of rows i, columns j.
                    let zj = &v.basis[j];
                    let mut t = [[T::ZERO; NU]; NU];
                    for c in 0..NU {
                        let col = &p[(j * NU + c) * n + i * NU..(j * NU + c) * n + (i + 1) * NU];
                        for b in 0..nfj {
                            let zc = zj[b][c];
                            for r in 0..NU {
                                t[b][r] += col[r] * zc;
                            }
                        }
                    }
                    let oj = v.offs[j] as usize;
                    for b in 0..nfj {
                        for a in 0..nfi {
                            let (row, colx) = (oj + b, oi + a);
                            if row <= colx {
                                v.hr[row * nf + colx] = dot(&zi[a], &t[b]);
                            }
                        }
                    }
                }
            }
            if !cholesky(&mut v.hr[..nf * nf], nf) {
                status = SolveStatus::NumericalError;
                break;
            }
            chol_solve(&v.hr[..nf * nf], nf, &mut v.y[..nf]);
            // p = Z y; ratio test.
            let mut alpha = T::ONE;
            let mut block = None;
            let mut pmax = T::ZERO;
            for i in 0..h {
                let mut pi = [T::ZERO; NU];
                let nfi = v.nfree[i] as usize;
                for a in 0..nfi {
                    let ya = v.y[v.offs[i] as usize + a];
                    for c in 0..NU {
                        pi[c] += ya * v.basis[i][a][c];
                    }
                }
                v.p[i * NU..(i + 1) * NU].copy_from_slice(&pi);
                if nfi == 0 {
                    continue;
                }
                for c in 0..NU {
                    pmax = pmax.max(pi[c].abs());
                }
                for k in 0..m {
                    let j = i * m + k;
                    if v.active[j] != 0 {
                        continue;
                    }
                    let (a, b) = (v.cons_a[j], v.cons_b[j]);
                    let ap = dot(&a, &pi);
                    if ap <= T::from_f64(1e-15) {
                        continue;
                    }
                    let slack = (b - dot(&a, &v.x[i * NU..(i + 1) * NU])).max(T::ZERO);
                    let t = slack / ap;
                    if t < alpha {
                        alpha = t;
                        block = Some(j);
                    }
                }
            }
            if !pmax.is_finite() {
                status = SolveStatus::NumericalError;
                break;
            }
            for j in 0..n {
                v.x[j] += alpha * v.p[j];
            }
            match block {
                Some(j) => {
                    v.active[j] = 1;
                    if !v.stage_basis(j / m) {
                        // Dependent on the stage's working set: cannot block (rounding).
                        v.stage_basis(j / m);
                    }
                    at_min = false;
                }
                None => at_min = true,
            }
        }
        if status == SolveStatus::NumericalError || v.x.iter().any(|x| !x.is_finite()) {
            status = SolveStatus::NumericalError;
            if !*ctx.has_solution {
                match u_ref {
                    Some(u) => ctx.sol.copy_from_slice(u),
                    None => ctx.sol.fill(T::ZERO),
                }
                ctx.inputs.project_all(ctx.sol);
            }
        } else {
            // Rounding may leave a blocking constraint violated by an ulp: project.
            ctx.inputs.project_all(v.x);
            ctx.sol.copy_from_slice(v.x);
            *ctx.has_solution = true;
        }
        SolveInfo {
            status,
            iterations: iters,
            qp_iterations: iters,
            primal_residual: T::ZERO,
            dual_residual: T::ZERO,
            objective: T::NAN,
            solve_time_s: 0.0,
            active: 0,
        }
    }
}

/// In-place Cholesky `A = U'U` of the upper triangle of a row-major `n x n` matrix
/// (right-looking: the trailing updates are contiguous row sweeps); false when not positive
/// definite (a pivot below `1e-12` of the largest diagonal entry).
pub(crate) fn cholesky<T: Real>(a: &mut [T], n: usize) -> bool {
    let mut dmax = T::ZERO;
    for j in 0..n {
        dmax = dmax.max(a[j * n + j]);
    }
    let floor = T::from_f64(1e-12) * dmax;
    for j in 0..n {
        let d = a[j * n + j];
        if !(d > floor) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        let inv = T::ONE / d;
        for k in j + 1..n {
            a[j * n + k] *= inv;
        }
        let (top, bottom) = a.split_at_mut((j + 1) * n);
        let uj = &top[j * n..(j + 1) * n];
        for i in j + 1..n {
            let f = uj[i];
            let row = &mut bottom[(i - j - 1) * n + i..(i - j) * n];
            for (x, u) in row.iter_mut().zip(&uj[i..n]) {
                *x -= f * *u;
            }
        }
    }
    true
}

/// Solves `U'U x = b` in place with the factor of [`cholesky`].
pub(crate) fn chol_solve<T: Real>(u: &[T], n: usize, b: &mut [T]) {
    // U' y = b, column sweeps.
    for i in 0..n {
        let yi = b[i] / u[i * n + i];
        b[i] = yi;
        let row = &u[i * n + i + 1..(i + 1) * n];
        for (bk, r) in b[i + 1..n].iter_mut().zip(row) {
            *bk -= *r * yi;
        }
    }
    // U x = y.
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= u[i * n + k] * b[k];
        }
        b[i] = s / u[i * n + i];
    }
}

/// Gaussian elimination with partial pivoting on the leading `n x n` block.
fn solve_small<const N: usize, T: Real>(a: &mut [[T; N]; N], b: &mut [T; N], n: usize) -> [T; N] {
    for c in 0..n {
        let mut piv = c;
        for r in c + 1..n {
            if a[r][c].abs() > a[piv][c].abs() {
                piv = r;
            }
        }
        a.swap(c, piv);
        b.swap(c, piv);
        let d = a[c][c];
        if d == T::ZERO {
            continue;
        }
        for r in c + 1..n {
            let f = a[r][c] / d;
            for k in c..n {
                let ack = a[c][k];
                a[r][k] -= f * ack;
            }
            let bc = b[c];
            b[r] -= f * bc;
        }
    }
    let mut x = [T::ZERO; N];
    for r in (0..n).rev() {
        let mut s = b[r];
        for k in r + 1..n {
            s -= a[r][k] * x[k];
        }
        x[r] = if a[r][r] != T::ZERO {
            s / a[r][r]
        } else {
            T::ZERO
        };
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::KinematicLimits;
    use crate::solver::{FistaQp, FistaSettings, InputSet, Weights};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Same optimum as FISTA at a tight tolerance, on random linearised unicycle QPs whose
    /// optima sit on the box and diamond faces.
    #[test]
    fn matches_fista_on_random_unicycle_qps() {
        let h = 20;
        let w = Weights::<3, 2>::diagonal([1.0, 1.0, 0.01], [0.5, 0.023], [0.1, 0.05]);
        let set = InputSet::from_limits(h, &KinematicLimits::default());
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut asq = ActiveSetQp::<3, 2>::new(h, w, &set, ActiveSetSettings::default()).unwrap();
        let mut fq = FistaQp::<3, 2>::new(
            h,
            w,
            &set,
            FistaSettings {
                eps_abs: 1e-13,
                max_iter: 200_000,
                ..FistaSettings::default()
            },
        )
        .unwrap();
        for trial in 0..30 {
            let (mut a, mut b, mut c) = (vec![], vec![], vec![]);
            let (v, t) = (0.4, 0.125);
            let mut th: f64 = 0.0;
            let mut refs = vec![];
            let (mut x, mut y) = (0.0, 0.0);
            for _ in 0..h {
                let (s, co) = th.sin_cos();
                a.extend_from_slice(&[1.0, 0.0, -t * v * s, 0.0, 1.0, t * v * co, 0.0, 0.0, 1.0]);
                b.extend_from_slice(&[t * co, 0.0, t * s, 0.0, 0.0, t]);
                c.extend_from_slice(&[t * v * th * s, -t * v * th * co, 0.0]);
                th += rng.random_range(-0.3..0.3);
                x += 0.05 * th.cos() * rng.random_range(0.5..1.6);
                y += 0.05 * th.sin() * rng.random_range(0.5..1.6);
                refs.extend_from_slice(&[x, y, th]);
            }
            let ur: Vec<f64> = (0..h).flat_map(|_| [0.4, 0.0]).collect();
            let x0 = [
                0.0,
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.3..0.3),
            ];
            asq.update_model_flat(&a, &b, &c).unwrap();
            fq.update_model_flat(&a, &b, &c).unwrap();
            let ia = asq.solve_flat(&x0, &refs, &ur, None, WarmStart::Cold);
            let ifi = fq.solve_flat(&x0, &refs, &ur, None, WarmStart::Cold);
            assert_eq!(ia.status, SolveStatus::Solved, "trial {trial}");
            let err = asq
                .solution_flat()
                .iter()
                .zip(fq.solution_flat())
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-7, "trial {trial}: inputs differ by {err:e}");
            assert!(ia.objective <= ifi.objective + 1e-12, "trial {trial}");
            // Warm from its own solution: no working-set change.
            let again = asq.solve_flat(&x0, &refs, &ur, None, WarmStart::Previous);
            assert_eq!(again.status, SolveStatus::Solved);
            assert!(
                again.iterations <= 2,
                "{} iterations warm",
                again.iterations
            );
        }
    }
}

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

use super::condense::Condenser;
use super::error::SetupError;
use super::fista::build_sets;
use super::kernels::symv;
use super::problem::{InputSet, Weights};
use super::project::StagePolygon;
use super::status::{SolveInfo, SolveStatus, WarmStart};

/// Settings of the active-set solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveSetSettings {
    /// Iteration cap (working-set changes). Default 400.
    pub max_iter: usize,
    /// A constraint counts as active at the starting point when its slack is below this
    /// (relative to `1 + |b|`). Default 1e-10.
    pub active_tol: f64,
    /// Multipliers above `-mult_tol (1 + ||grad||_inf)` count as non-negative. Default 1e-12.
    pub mult_tol: f64,
    /// At a minimiser of the working set, drop the most negative multiplier of every stage
    /// instead of only the most negative overall: fewer iterations when many stages leave
    /// their bounds at once (each drop still gives a descent direction). Default true.
    pub drop_per_stage: bool,
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        Self {
            max_iter: 400,
            active_tol: 1e-10,
            mult_tol: 1e-12,
            drop_per_stage: true,
        }
    }
}

impl ActiveSetSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SetupError::BadSetting`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), SetupError> {
        let bad = |name, value, reason| {
            Err(SetupError::BadSetting {
                name,
                value,
                reason,
            })
        };
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be >= 1");
        }
        if !(self.active_tol.is_finite() && self.active_tol >= 0.0) {
            return bad("active_tol", self.active_tol, "must be finite and >= 0");
        }
        if !(self.mult_tol.is_finite() && self.mult_tol >= 0.0) {
            return bad("mult_tol", self.mult_tol, "must be finite and >= 0");
        }
        Ok(())
    }
}

/// The active-set solver for the condensed MPC QP of `NX` states and `NU` inputs.
///
/// # Allocation
/// [`ActiveSetQp::new`] allocates everything; `update_model` and `solve` allocate nothing.
#[derive(Clone, Debug)]
pub struct ActiveSetQp<const NX: usize, const NU: usize> {
    settings: ActiveSetSettings,
    cond: Condenser<NX, NU>,
    sets: Vec<StagePolygon<NU>>,
    /// Rows per stage (`m`): finite bounds as `+-e_k`, then the linear rows; infinite ones
    /// are kept with `b = inf` (never active).
    m: usize,
    /// `(a, b)` of every constraint `a' u_i <= b`, stage `i` at `i m .. (i + 1) m`.
    cons: Vec<([f64; NU], f64)>,
    /// Working set membership, per constraint.
    active: Vec<bool>,
    /// Per stage: number of free directions and their orthonormal basis (rows).
    nfree: Vec<usize>,
    basis: Vec<[[f64; NU]; NU]>,
    /// Column offset of each stage in the reduced space.
    offs: Vec<usize>,
    ready: bool,
    q: Vec<f64>,
    c0: f64,
    x: Vec<f64>,
    g: Vec<f64>,
    p: Vec<f64>,
    hr: Vec<f64>,
    y: Vec<f64>,
    sol: Vec<f64>,
    has_solution: bool,
}

impl<const NX: usize, const NU: usize> ActiveSetQp<NX, NU> {
    /// A solver for `horizon` stages with the given weights and input set.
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
        settings: ActiveSetSettings,
    ) -> Result<Self, SetupError> {
        settings.validate()?;
        let cond = Condenser::new(horizon, weights)?;
        let sets = build_sets(horizon, inputs)?;
        let m = 2 * NU + inputs.rows_per_stage;
        let mut cons = Vec::with_capacity(m * horizon);
        for i in 0..horizon {
            for k in 0..NU {
                let mut e = [0.0; NU];
                e[k] = 1.0;
                cons.push((e, inputs.ub[i][k]));
                e[k] = -1.0;
                cons.push((e, -inputs.lb[i][k]));
            }
            for r in 0..inputs.rows_per_stage {
                cons.push((
                    inputs.g[i * inputs.rows_per_stage + r],
                    inputs.h[i * inputs.rows_per_stage + r],
                ));
            }
        }
        let n = NU * horizon;
        Ok(Self {
            settings,
            cond,
            sets,
            m,
            cons,
            active: vec![false; m * horizon],
            nfree: vec![NU; horizon],
            basis: vec![[[0.0; NU]; NU]; horizon],
            offs: vec![0; horizon + 1],
            ready: false,
            q: vec![0.0; n],
            c0: 0.0,
            x: vec![0.0; n],
            g: vec![0.0; n],
            p: vec![0.0; n],
            hr: vec![0.0; n * n],
            y: vec![0.0; n],
            sol: vec![0.0; n],
            has_solution: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// The condenser (weights, Hessian, sensitivities, free response).
    pub fn condenser(&self) -> &Condenser<NX, NU> {
        &self.cond
    }

    /// Mutable access to the condenser; call `update_model` afterwards.
    pub fn condenser_mut(&mut self) -> &mut Condenser<NX, NU> {
        self.ready = false;
        &mut self.cond
    }

    /// Loads the model and condenses the Hessian.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes or non-finite data.
    ///
    /// # Allocation
    /// None.
    pub fn update_model(&mut self, a: &[f64], b: &[f64], c: &[f64]) -> Result<(), SetupError> {
        self.ready = false;
        self.cond.update_model(a, b, c)?;
        self.ready = true;
        Ok(())
    }

    /// As `update_model`, with `extra` added to the condensed Hessian.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes or non-finite data.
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
        self.ready = true;
        Ok(())
    }

    /// The stacked inputs of the last solve.
    pub fn solution(&self) -> &[f64] {
        &self.sol
    }

    /// Drops the stored solution, so that `Previous` and `Shifted` start cold.
    pub fn reset_warm_start(&mut self) {
        self.has_solution = false;
    }

    /// Rebuilds the free-direction basis of stage `i` from its working set. Returns false
    /// when the active normals are dependent (the last one added is then dropped).
    fn stage_basis(&mut self, i: usize) -> bool {
        let m = self.m;
        // Orthonormalise the active normals, then complete with the unit vectors.
        let mut qa = [[0.0; NU]; NU];
        let mut na = 0;
        for k in 0..m {
            if !self.active[i * m + k] {
                continue;
            }
            let mut v = self.cons[i * m + k].0;
            for r in 0..na {
                let d = dot(&qa[r], &v);
                for c in 0..NU {
                    v[c] -= d * qa[r][c];
                }
            }
            let nv = dot(&v, &v).sqrt();
            if na == NU || nv <= 1e-9 * dot(&self.cons[i * m + k].0, &self.cons[i * m + k].0).sqrt()
            {
                self.active[i * m + k] = false;
                return false;
            }
            for c in 0..NU {
                qa[na][c] = v[c] / nv;
            }
            na += 1;
        }
        let mut nb = 0;
        let mut basis = [[0.0; NU]; NU];
        for e in 0..NU {
            if na + nb == NU {
                break;
            }
            let mut v = [0.0; NU];
            v[e] = 1.0;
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
            if nv > 1e-6 {
                for c in 0..NU {
                    basis[nb][c] = v[c] / nv;
                }
                nb += 1;
            }
        }
        self.nfree[i] = nb;
        self.basis[i] = basis;
        true
    }

    /// Solves for `x0`, references, input references and the input applied last, from
    /// `warm` (projected onto the input set).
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
        if !self.ready {
            return SolveInfo::not_set_up();
        }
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
        let n = self.q.len();
        let h = self.cond.horizon();
        let m = self.m;
        match warm {
            WarmStart::Previous if self.has_solution => self.x.copy_from_slice(&self.sol),
            WarmStart::Shifted if self.has_solution => {
                for j in 0..n {
                    self.x[j] = self.sol[if j + NU < n { j + NU } else { j }];
                }
            }
            WarmStart::Given(u) if u.len() == n && u.iter().all(|v| v.is_finite()) => {
                self.x.copy_from_slice(u)
            }
            _ => self.x.copy_from_slice(u_ref),
        }
        for (set, u) in self.sets.iter().zip(self.x.chunks_exact_mut(NU)) {
            set.project(u);
        }
        // Working set: the constraints active at the start, independent per stage.
        for i in 0..h {
            for k in 0..m {
                let (a, b) = self.cons[i * m + k];
                self.active[i * m + k] = b.is_finite()
                    && b - dot(&a, &self.x[i * NU..(i + 1) * NU])
                        <= self.settings.active_tol * (1.0 + b.abs());
            }
            // Drop dependent rows (a vertex where more than NU constraints meet).
            while !self.stage_basis(i) {}
        }
        let mut status = SolveStatus::MaxIterations;
        let mut iters = 0;
        let mut at_min = false;
        for it in 0..self.settings.max_iter {
            iters = it + 1;
            symv(self.cond.hessian(), &self.x, &mut self.g);
            for j in 0..n {
                self.g[j] += self.q[j];
            }
            if at_min {
                // x minimises the QP on the working set: check the multipliers.
                if !self.drop_negative_multipliers() {
                    status = SolveStatus::Solved;
                    break;
                }
            }
            // Reduced Hessian Z'PZ and gradient Z'g.
            let mut nf = 0;
            for i in 0..h {
                self.offs[i] = nf;
                nf += self.nfree[i];
            }
            self.offs[h] = nf;
            if nf == 0 {
                // Every stage at a vertex: the working set fixes U.
                at_min = true;
                continue;
            }
            // Upper triangle, row-major: row offs[j] + b, column offs[i] + a for j <= i.
            let p = self.cond.hessian();
            for i in 0..h {
                let nfi = self.nfree[i];
                if nfi == 0 {
                    continue;
                }
                let zi = self.basis[i];
                let oi = self.offs[i];
                for a in 0..nfi {
                    self.y[oi + a] = -dot(&zi[a], &self.g[i * NU..(i + 1) * NU]);
                }
                for j in 0..=i {
                    let nfj = self.nfree[j];
                    if nfj == 0 {
                        continue;
                    }
                    // T = P_ij Z_j' (NU x nfj), P_ij the block of rows i, columns j.
                    let zj = &self.basis[j];
                    let mut t = [[0.0; NU]; NU];
                    for c in 0..NU {
                        let col = &p[(j * NU + c) * n + i * NU..(j * NU + c) * n + (i + 1) * NU];
                        for b in 0..nfj {
                            let zc = zj[b][c];
                            for r in 0..NU {
                                t[b][r] += col[r] * zc;
                            }
                        }
                    }
                    let oj = self.offs[j];
                    for b in 0..nfj {
                        for a in 0..nfi {
                            let (row, colx) = (oj + b, oi + a);
                            if row <= colx {
                                self.hr[row * nf + colx] = dot(&zi[a], &t[b]);
                            }
                        }
                    }
                }
            }
            if !cholesky(&mut self.hr[..nf * nf], nf) {
                status = SolveStatus::NumericalError;
                break;
            }
            chol_solve(&self.hr[..nf * nf], nf, &mut self.y[..nf]);
            // p = Z y; ratio test.
            let mut alpha = 1.0_f64;
            let mut block = None;
            let mut pmax = 0.0_f64;
            for i in 0..h {
                let mut pi = [0.0; NU];
                for a in 0..self.nfree[i] {
                    let ya = self.y[self.offs[i] + a];
                    for c in 0..NU {
                        pi[c] += ya * self.basis[i][a][c];
                    }
                }
                self.p[i * NU..(i + 1) * NU].copy_from_slice(&pi);
                if self.nfree[i] == 0 {
                    continue;
                }
                for c in 0..NU {
                    pmax = pmax.max(pi[c].abs());
                }
                for k in 0..m {
                    let j = i * m + k;
                    if self.active[j] {
                        continue;
                    }
                    let (a, b) = self.cons[j];
                    let ap = dot(&a, &pi);
                    if ap <= 1e-15 {
                        continue;
                    }
                    let slack = (b - dot(&a, &self.x[i * NU..(i + 1) * NU])).max(0.0);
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
                self.x[j] += alpha * self.p[j];
            }
            match block {
                Some(j) => {
                    self.active[j] = true;
                    if !self.stage_basis(j / m) {
                        // Dependent on the stage's working set: cannot block (rounding).
                        self.stage_basis(j / m);
                    }
                    at_min = false;
                }
                None => at_min = true,
            }
        }
        if status == SolveStatus::NumericalError || self.x.iter().any(|v| !v.is_finite()) {
            status = SolveStatus::NumericalError;
            if !self.has_solution {
                self.sol.copy_from_slice(u_ref);
                for (set, u) in self.sets.iter().zip(self.sol.chunks_exact_mut(NU)) {
                    set.project(u);
                }
            }
        } else {
            // Rounding may leave a blocking constraint violated by an ulp: project.
            for (set, u) in self.sets.iter().zip(self.x.chunks_exact_mut(NU)) {
                set.project(u);
            }
            self.sol.copy_from_slice(&self.x);
            self.has_solution = true;
        }
        symv(self.cond.hessian(), &self.sol, &mut self.g);
        let mut obj = self.c0;
        for j in 0..n {
            obj += self.sol[j] * (0.5 * self.g[j] + self.q[j]);
        }
        SolveInfo {
            status,
            iterations: iters,
            primal_residual: 0.0,
            dual_residual: 0.0,
            objective: obj,
            solve_time_s: 0.0,
        }
    }

    /// At a minimiser of the working set (gradient in `self.g`): drops the constraint of the
    /// most negative multiplier (with `drop_per_stage`, that of every stage that has one);
    /// false when all are non-negative (a KKT point).
    fn drop_negative_multipliers(&mut self) -> bool {
        let h = self.cond.horizon();
        let m = self.m;
        let mut dropped = false;
        let gmax = self.g.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let tol = self.settings.mult_tol * (1.0 + gmax);
        if self.settings.drop_per_stage {
            for i in 0..h {
                if let Some(j) = self.most_negative_multiplier(i, i + 1, tol) {
                    self.active[j] = false;
                    self.stage_basis(i);
                    dropped = true;
                }
            }
        } else if let Some(j) = self.most_negative_multiplier(0, h, tol) {
            self.active[j] = false;
            self.stage_basis(j / m);
            dropped = true;
        }
        dropped
    }

    /// The constraint of the most negative multiplier (below `-tol`) among stages `from..to`.
    fn most_negative_multiplier(&self, from: usize, to: usize, tol: f64) -> Option<usize> {
        let m = self.m;
        let mut worst = (-tol, None);
        for i in from..to {
            // Active rows of the stage, and the normal equations (A A') lam = -A g_i.
            let mut idx = [0usize; NU];
            let mut na = 0;
            for k in 0..m {
                if self.active[i * m + k] && na < NU {
                    idx[na] = i * m + k;
                    na += 1;
                }
            }
            if na == 0 {
                continue;
            }
            let gi = &self.g[i * NU..(i + 1) * NU];
            let mut mat = [[0.0; NU]; NU];
            let mut rhs = [0.0; NU];
            for r in 0..na {
                let ar = &self.cons[idx[r]].0;
                rhs[r] = -dot(ar, gi);
                for c in 0..na {
                    mat[r][c] = dot(ar, &self.cons[idx[c]].0);
                }
            }
            let lam = solve_small(&mut mat, &mut rhs, na);
            for r in 0..na {
                let nrm = dot(&self.cons[idx[r]].0, &self.cons[idx[r]].0).sqrt();
                let l = lam[r] * nrm;
                if l < worst.0 {
                    worst = (l, Some(idx[r]));
                }
            }
        }
        worst.1
    }
}

#[inline]
fn dot<const N: usize>(a: &[f64; N], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for k in 0..N {
        s += a[k] * b[k];
    }
    s
}

/// In-place Cholesky `A = U'U` of the upper triangle of a row-major `n x n` matrix
/// (right-looking: the trailing updates are contiguous row sweeps); false when not positive
/// definite (a pivot below `1e-12` of the largest diagonal entry).
fn cholesky(a: &mut [f64], n: usize) -> bool {
    let mut dmax = 0.0_f64;
    for j in 0..n {
        dmax = dmax.max(a[j * n + j]);
    }
    let floor = 1e-12 * dmax;
    for j in 0..n {
        let d = a[j * n + j];
        if !(d > floor) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        let inv = 1.0 / d;
        for k in j + 1..n {
            a[j * n + k] *= inv;
        }
        let (top, bottom) = a.split_at_mut((j + 1) * n);
        let uj = &top[j * n..(j + 1) * n];
        for i in j + 1..n {
            let f = uj[i];
            let row = &mut bottom[(i - j - 1) * n + i..(i - j) * n];
            for (x, u) in row.iter_mut().zip(&uj[i..n]) {
                *x -= f * u;
            }
        }
    }
    true
}

/// Solves `U'U x = b` in place with the factor of [`cholesky`].
fn chol_solve(u: &[f64], n: usize, b: &mut [f64]) {
    // U' y = b, column sweeps.
    for i in 0..n {
        let yi = b[i] / u[i * n + i];
        b[i] = yi;
        let row = &u[i * n + i + 1..(i + 1) * n];
        for (bk, r) in b[i + 1..n].iter_mut().zip(row) {
            *bk -= r * yi;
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
fn solve_small<const N: usize>(a: &mut [[f64; N]; N], b: &mut [f64; N], n: usize) -> [f64; N] {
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
        if d == 0.0 {
            continue;
        }
        for r in c + 1..n {
            let f = a[r][c] / d;
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for r in (0..n).rev() {
        let mut s = b[r];
        for k in r + 1..n {
            s -= a[r][k] * x[k];
        }
        x[r] = if a[r][r] != 0.0 { s / a[r][r] } else { 0.0 };
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::KinematicLimits;
    use crate::solver::{FistaQp, FistaSettings};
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
            asq.update_model(&a, &b, &c).unwrap();
            fq.update_model(&a, &b, &c).unwrap();
            let ia = asq.solve(&x0, &refs, &ur, None, WarmStart::Cold);
            let ifi = fq.solve(&x0, &refs, &ur, None, WarmStart::Cold);
            assert_eq!(ia.status, SolveStatus::Solved, "trial {trial}");
            let err = asq
                .solution()
                .iter()
                .zip(fq.solution())
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-7, "trial {trial}: inputs differ by {err:e}");
            assert!(ia.objective <= ifi.objective + 1e-12, "trial {trial}");
            // Warm from its own solution: no working-set change.
            let again = asq.solve(&x0, &refs, &ur, None, WarmStart::Previous);
            assert_eq!(again.status, SolveStatus::Solved);
            assert!(
                again.iterations <= 2,
                "{} iterations warm",
                again.iterations
            );
        }
    }
}

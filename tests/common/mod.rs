//! Shared fixtures of the integration tests: `../shared` or a skip ([`shared_dir_or_skip`]),
//! and for the engine's tests random LTV problems and the reference QP solver (Clarabel on the
//! sparse, multiple-shooting formulation).
#![allow(dead_code, clippy::needless_range_loop)]

pub mod clarabel_dense;

use agv_runtime::solver::{InputSet, Weights};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// `../shared` beside the workspace, or `None` when it is absent: the test `test` then skips,
/// and this says so on stderr. Under `AGV_REQUIRE_SHARED=1` (CI, `.ci/run`) an absent
/// `../shared` panics instead, so that a clone without it cannot pass by skipping.
pub fn shared_dir_or_skip(test: &str) -> Option<PathBuf> {
    let require = std::env::var("AGV_REQUIRE_SHARED").as_deref() == Ok("1");
    dir_or_skip(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"),
        test,
        require,
    )
}

/// `dir` if it is a directory; else a panic when `require`d, `None` (saying so) otherwise.
pub fn dir_or_skip(dir: PathBuf, test: &str, require: bool) -> Option<PathBuf> {
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        !require,
        "{test}: {} is absent and AGV_REQUIRE_SHARED=1",
        dir.display()
    );
    eprintln!("SKIP {test}: {} is absent", dir.display());
    None
}

/// A random LTV MPC problem with `NX` states, `NU = 2` inputs.
#[derive(Clone, Debug)]
pub struct LtvProblem<const NX: usize> {
    pub h: usize,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub x0: [f64; NX],
    pub refs: Vec<f64>,
    pub u_ref: Vec<f64>,
    pub u_prev: [f64; 2],
    pub weights: Weights<NX, 2>,
    pub inputs: InputSet<2>,
    /// State rows F (h * mx rows of NX) and bounds.
    pub f: Vec<f64>,
    pub fb: Vec<f64>,
    pub mx: usize,
    /// Clarabel's residual (primal, dual: the larger) of its last solve.
    pub last_residual: std::cell::Cell<f64>,
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller.
    let u1: f64 = rng.random_range(1e-12..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A random problem. `badly_scaled` spreads the weights over several decades; `rows` adds two
/// random input rows per stage; `mx` state rows per stage are placed so that they bind.
pub fn random_problem<const NX: usize>(
    seed: u64,
    h: usize,
    badly_scaled: bool,
    anchored: bool,
    mx: usize,
) -> LtvProblem<NX> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut a = vec![0.0; h * NX * NX];
    let mut b = vec![0.0; h * NX * 2];
    let mut c = vec![0.0; h * NX];
    for i in 0..h {
        for r in 0..NX {
            for k in 0..NX {
                a[(i * NX + r) * NX + k] = f64::from(u8::from(r == k)) + 0.15 * normal(&mut rng);
            }
            for k in 0..2 {
                b[(i * NX + r) * 2 + k] = 0.5 * normal(&mut rng);
            }
            c[i * NX + r] = 0.1 * normal(&mut rng);
        }
    }
    let spread = if badly_scaled { 2.5 } else { 0.5 };
    let mut w = Weights::<NX, 2>::diagonal([0.0; NX], [0.0; 2], [0.0; 2]);
    for r in 0..NX {
        w.q[r][r] = 10f64.powf(rng.random_range(-spread..spread));
        w.qf[r][r] = w.q[r][r] * rng.random_range(1.0..5.0);
    }
    for r in 0..2 {
        w.r[r][r] = 10f64.powf(rng.random_range(-spread..spread)) * 0.1;
        w.s[r][r] = rng.random_range(0.0..0.5);
    }
    // A symmetric coupling keeps the full-matrix paths honest.
    let off = 0.3 * (w.q[0][0] * w.q[1][1]).sqrt() * rng.random_range(-1.0..1.0);
    w.q[0][1] = off;
    w.q[1][0] = off;
    w.qf[0][1] = off;
    w.qf[1][0] = off;
    w.rate_from_previous = anchored;
    let lb = [-rng.random_range(0.1..1.0), -rng.random_range(0.1..1.0)];
    let ub = [rng.random_range(0.1..1.0), rng.random_range(0.1..1.0)];
    let g = [
        [normal(&mut rng), normal(&mut rng)],
        [normal(&mut rng), normal(&mut rng)],
    ];
    let hh = [rng.random_range(0.05..0.8), rng.random_range(0.05..0.8)];
    let inputs = InputSet::uniform(h, lb, ub, &g, &hh);
    let x0 = std::array::from_fn(|_| normal(&mut rng));
    let refs = (0..h * NX).map(|_| 2.0 * normal(&mut rng)).collect();
    let u_ref = (0..h * 2).map(|_| normal(&mut rng)).collect();
    let u_prev = [0.3 * normal(&mut rng), 0.3 * normal(&mut rng)];
    // State rows: feasible at U = 0 (which the input set contains) with a small margin.
    let mut f = vec![0.0; h * mx * NX];
    let mut fb = vec![0.0; h * mx];
    let mut xb = x0;
    for i in 0..h {
        let mut xn = [0.0; NX];
        for r in 0..NX {
            xn[r] = (0..NX)
                .map(|k| a[(i * NX + r) * NX + k] * xb[k])
                .sum::<f64>()
                + c[i * NX + r];
        }
        xb = xn;
        for k in 0..mx {
            let row: Vec<f64> = (0..NX).map(|_| normal(&mut rng)).collect();
            let fx: f64 = row.iter().zip(&xb).map(|(p, q)| p * q).sum();
            f[(i * mx + k) * NX..(i * mx + k + 1) * NX].copy_from_slice(&row);
            fb[i * mx + k] = fx + rng.random_range(0.05..0.5);
        }
    }
    LtvProblem {
        h,
        a,
        b,
        c,
        x0,
        refs,
        u_ref,
        u_prev,
        weights: w,
        inputs,
        f,
        fb,
        mx,
        last_residual: std::cell::Cell::new(f64::NAN),
    }
}

impl<const NX: usize> LtvProblem<NX> {
    /// Simulates the model and evaluates the cost directly (the sparse view of the objective).
    pub fn cost(&self, u: &[f64]) -> f64 {
        let (h, w) = (self.h, &self.weights);
        let mut x = self.x0;
        let mut j = 0.0;
        for i in 0..h {
            let mut xn = [0.0; NX];
            for r in 0..NX {
                xn[r] = (0..NX)
                    .map(|k| self.a[(i * NX + r) * NX + k] * x[k])
                    .sum::<f64>()
                    + (0..2)
                        .map(|k| self.b[(i * NX + r) * 2 + k] * u[2 * i + k])
                        .sum::<f64>()
                    + self.c[i * NX + r];
            }
            x = xn;
            let m = if i == h - 1 { &w.qf } else { &w.q };
            let e: Vec<f64> = (0..NX).map(|r| x[r] - self.refs[i * NX + r]).collect();
            for r in 0..NX {
                for k in 0..NX {
                    j += e[r] * m[r][k] * e[k];
                }
            }
            let d = [
                u[2 * i] - self.u_ref[2 * i],
                u[2 * i + 1] - self.u_ref[2 * i + 1],
            ];
            j += quad2(&w.r, &d);
            if i + 1 < h {
                j += quad2(
                    &w.s,
                    &[u[2 * i + 2] - u[2 * i], u[2 * i + 3] - u[2 * i + 1]],
                );
            }
        }
        if w.rate_from_previous {
            j += quad2(&w.s, &[u[0] - self.u_prev[0], u[1] - self.u_prev[1]]);
        }
        j
    }

    /// Clarabel on the sparse formulation: variables (U, x_1..x_H), dynamics as equalities.
    /// Returns (status, J, U).
    pub fn clarabel(&self, with_state_rows: bool) -> (SolverStatus, f64, Vec<f64>) {
        let (h, w) = (self.h, &self.weights);
        let nu = 2 * h;
        let nv = nu + NX * h;
        let xi = |i: usize, r: usize| nu + (i - 1) * NX + r; // x_i, i = 1..H
        let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
        let mut push_p = |i: usize, j: usize, v: f64| {
            if i <= j && v != 0.0 {
                pi.push(i);
                pj.push(j);
                pv.push(v);
            }
        };
        let mut q = vec![0.0; nv];
        let mut c0 = 0.0;
        for i in 1..=h {
            let m = if i == h { &w.qf } else { &w.q };
            for r in 0..NX {
                for k in 0..NX {
                    push_p(xi(i, r), xi(i, k), 2.0 * m[r][k]);
                    q[xi(i, r)] -= 2.0 * m[r][k] * self.refs[(i - 1) * NX + k];
                    c0 += self.refs[(i - 1) * NX + r] * m[r][k] * self.refs[(i - 1) * NX + k];
                }
            }
        }
        // Input and increment weights on the U block, assembled densely then pushed.
        let mut pu = vec![vec![0.0; nu]; nu];
        for i in 0..h {
            for r in 0..2 {
                for k in 0..2 {
                    pu[2 * i + r][2 * i + k] += 2.0 * w.r[r][k];
                    q[2 * i + r] -= 2.0 * w.r[r][k] * self.u_ref[2 * i + k];
                    c0 += self.u_ref[2 * i + r] * w.r[r][k] * self.u_ref[2 * i + k];
                }
            }
        }
        for i in 0..h.saturating_sub(1) {
            for r in 0..2 {
                for k in 0..2 {
                    let s = 2.0 * w.s[r][k];
                    pu[2 * i + r][2 * i + k] += s;
                    pu[2 * i + 2 + r][2 * i + 2 + k] += s;
                    pu[2 * i + r][2 * i + 2 + k] -= s;
                    pu[2 * i + 2 + r][2 * i + k] -= s;
                }
            }
        }
        if w.rate_from_previous {
            for r in 0..2 {
                for k in 0..2 {
                    pu[r][k] += 2.0 * w.s[r][k];
                    q[r] -= 2.0 * w.s[r][k] * self.u_prev[k];
                    c0 += self.u_prev[r] * w.s[r][k] * self.u_prev[k];
                }
            }
        }
        for r in 0..nu {
            for k in r..nu {
                push_p(r, k, pu[r][k]);
            }
        }
        let p = CscMatrix::new_from_triplets(nv, nv, pi, pj, pv);
        // Constraints.
        let (mut ai, mut aj, mut av, mut bb) = (vec![], vec![], vec![], vec![]);
        let mut row = 0;
        for i in 0..h {
            for r in 0..NX {
                // x_{i+1} - A_i x_i - B_i u_i = c_i
                ai.push(row);
                aj.push(xi(i + 1, r));
                av.push(1.0);
                let mut rhs = self.c[i * NX + r];
                for k in 0..NX {
                    let aik = self.a[(i * NX + r) * NX + k];
                    if i == 0 {
                        rhs += aik * self.x0[k];
                    } else {
                        ai.push(row);
                        aj.push(xi(i, k));
                        av.push(-aik);
                    }
                }
                for k in 0..2 {
                    ai.push(row);
                    aj.push(2 * i + k);
                    av.push(-self.b[(i * NX + r) * 2 + k]);
                }
                bb.push(rhs);
                row += 1;
            }
        }
        let neq = row;
        for i in 0..h {
            for k in 0..2 {
                if self.inputs.ub[i][k].is_finite() {
                    ai.push(row);
                    aj.push(2 * i + k);
                    av.push(1.0);
                    bb.push(self.inputs.ub[i][k]);
                    row += 1;
                }
                if self.inputs.lb[i][k].is_finite() {
                    ai.push(row);
                    aj.push(2 * i + k);
                    av.push(-1.0);
                    bb.push(-self.inputs.lb[i][k]);
                    row += 1;
                }
            }
            let m = self.inputs.rows_per_stage;
            for k in 0..m {
                let g = self.inputs.g[i * m + k];
                for c in 0..2 {
                    ai.push(row);
                    aj.push(2 * i + c);
                    av.push(g[c]);
                }
                bb.push(self.inputs.h[i * m + k]);
                row += 1;
            }
            if with_state_rows {
                for k in 0..self.mx {
                    for r in 0..NX {
                        ai.push(row);
                        aj.push(xi(i + 1, r));
                        av.push(self.f[(i * self.mx + k) * NX + r]);
                    }
                    bb.push(self.fb[i * self.mx + k]);
                    row += 1;
                }
            }
        }
        let am = CscMatrix::new_from_triplets(row, nv, ai, aj, av);
        let cones = [
            SupportedConeT::ZeroConeT(neq),
            SupportedConeT::NonnegativeConeT(row - neq),
        ];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-9)
            .tol_gap_rel(1e-9)
            .tol_feas(1e-9)
            .max_iter(200)
            .build()
            .unwrap();
        let mut solver =
            DefaultSolver::new(&p, &q, &am, &bb, &cones, settings).expect("clarabel setup");
        solver.solve();
        self.last_residual
            .set(solver.info.res_primal.max(solver.info.res_dual));
        let s = &solver.solution;
        (s.status, s.obj_val + c0, s.x[..nu].to_vec())
    }

    /// [`LtvProblem::clarabel`] and Clarabel's own residuals: the larger of its primal and
    /// dual residuals.
    pub fn clarabel_with_residual(
        &self,
        with_state_rows: bool,
    ) -> (SolverStatus, f64, Vec<f64>, f64) {
        let (st, j, u) = self.clarabel(with_state_rows);
        (st, j, u, self.last_residual.get())
    }
}

fn quad2(m: &[[f64; 2]; 2], d: &[f64; 2]) -> f64 {
    let mut s = 0.0;
    for r in 0..2 {
        for k in 0..2 {
            s += d[r] * m[r][k] * d[k];
        }
    }
    s
}

/// Condition number of a column-major SPD matrix (faer eigenvalues).
pub fn condition_number(p: &[f64], n: usize) -> f64 {
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| p[j * n + i]);
    let ev = m
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .expect("eigenvalues");
    let (lo, hi) = ev.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &e| {
        (lo.min(e), hi.max(e))
    });
    if lo <= 0.0 {
        f64::INFINITY
    } else {
        hi / lo
    }
}

/// Clarabel (tolerances 1e-9) on a dense QP `min 0.5 U'PU + q'U + c0, lb <= U <= ub,
/// G U <= h`: the status, the objective (with `c0`) and `U`.
pub fn clarabel_dense(d: &agv_runtime::solver::DenseQp) -> (SolverStatus, f64, Vec<f64>) {
    let mut solver = clarabel_dense::clarabel_solver(d, 200);
    solver.solve();
    let s = &solver.solution;
    (s.status, s.obj_val + d.c0, s.x.clone())
}

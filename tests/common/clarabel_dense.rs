//! Clarabel (tolerances 1e-9) set up on a dense QP `min 0.5 U'PU + q'U, lb <= U <= ub,
//! G U <= h`: the one conversion the tests and the benchmarks share (`benches/solvers.rs`
//! includes this file). Rows whose right-hand side is `+inf` and infinite bounds are left out
//! (a row at `-inf` stays: it makes the QP infeasible, as it should).

use agv_runtime::solver::DenseQp;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, SupportedConeT};

/// The solver, set up, at most `max_iter` interior-point iterations.
pub fn clarabel_solver(d: &DenseQp, max_iter: u32) -> DefaultSolver<f64> {
    let n = d.n;
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    for j in 0..n {
        for i in 0..=j {
            let v = d.p[j * n + i];
            if v != 0.0 {
                pi.push(i);
                pj.push(j);
                pv.push(v);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    let (mut ai, mut aj, mut av, mut b) = (vec![], vec![], vec![], vec![]);
    let mut row = 0;
    for (g, &h) in d.g.iter().zip(&d.h).filter(|(_, h)| **h != f64::INFINITY) {
        for (j, &x) in g.iter().enumerate() {
            if x != 0.0 {
                ai.push(row);
                aj.push(j);
                av.push(x);
            }
        }
        b.push(h);
        row += 1;
    }
    for j in 0..n {
        for (sign, bound) in [(1.0, d.ub[j]), (-1.0, -d.lb[j])] {
            if bound.is_finite() {
                ai.push(row);
                aj.push(j);
                av.push(sign);
                b.push(bound);
                row += 1;
            }
        }
    }
    let a = CscMatrix::new_from_triplets(row, n, ai, aj, av);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-9)
        .tol_feas(1e-9)
        .max_iter(max_iter)
        .build()
        .expect("valid Clarabel settings");
    let cones = [SupportedConeT::NonnegativeConeT(row)];
    DefaultSolver::new(&p, &d.q, &a, &b, &cones, settings).expect("clarabel setup")
}

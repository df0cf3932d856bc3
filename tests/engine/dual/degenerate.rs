//! Degenerate working sets (duplicated and parallel rows, more active rows than variables at
//! a vertex, fixed variables), infeasible sets with their conflicting rows, bad data and the
//! iteration and time caps.
use super::fixtures::{gen, Qp};
use agv_runtime::solver::dual::{DualError, DualLayout, DualQp, DualSettings, Row, Status};
use agv_runtime::solver::{Iterate, WarmStart};

fn solved(qp: &Qp) -> (super::fixtures::Solver, f64) {
    let mut s = qp.solver();
    let info = qp.solve(&mut s, WarmStart::Cold);
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let kkt = qp.kkt(&mut s);
    assert!(kkt.max_scaled() <= 1e-10, "{kkt:?}");
    assert!(qp.max_violation(s.solution()) <= 1e-12);
    (s, info.objective)
}

/// The anchor's structure, generated here so these tests never skip: H stages of the
/// unicycle-like QP with the diamond rows.
fn base() -> Qp {
    Qp::anchor().unwrap_or_else(|| {
        let mut qp = gen::ltv(7);
        qp.dense_rows = 0;
        qp.a.clear();
        qp.b.clear();
        qp
    })
}

#[test]
fn duplicated_and_parallel_rows_give_the_same_optimum() {
    let qp = base();
    let (_, obj) = solved(&qp);
    // Every input row twice (the second scaled by 3: parallel), and every input row again as
    // a dense row (a third copy, in the other storage).
    let mut dup = qp.clone();
    dup.input_rows = 2 * qp.input_rows;
    dup.g.clear();
    dup.h.clear();
    let nu = qp.nu;
    for s in 0..qp.stages {
        for r in 0..qp.input_rows {
            let i = s * qp.input_rows + r;
            dup.g.extend_from_slice(&qp.g[i * nu..(i + 1) * nu]);
            dup.h.push(qp.h[i]);
        }
        for r in 0..qp.input_rows {
            let i = s * qp.input_rows + r;
            dup.g
                .extend(qp.g[i * nu..(i + 1) * nu].iter().map(|x| 3.0 * x));
            dup.h.push(3.0 * qp.h[i]);
        }
    }
    let n = qp.n();
    dup.dense_rows = qp.stages * qp.input_rows + qp.dense_rows;
    dup.a.clear();
    dup.b.clear();
    for i in 0..qp.stages * qp.input_rows {
        let s = i / qp.input_rows;
        let mut row = vec![0.0; n];
        row[s * nu..(s + 1) * nu].copy_from_slice(&qp.g[i * nu..(i + 1) * nu]);
        dup.a.extend(row);
        dup.b.push(qp.h[i]);
    }
    dup.a.extend_from_slice(&qp.a);
    dup.b.extend_from_slice(&qp.b);
    let (_, obj2) = solved(&dup);
    assert!(
        (obj - obj2).abs() <= 1e-12 * obj.abs().max(1.0),
        "{obj} vs {obj2}"
    );
}

#[test]
fn more_active_rows_than_variables_at_a_vertex() {
    // Pushed hard into the corner v = 0.4, w = 0.4 of every stage, where the bound rows and
    // a diamond-like row v + 0.8 w <= 0.72 all pass through the same point.
    let mut qp = base();
    let n = qp.n();
    for j in 0..n {
        qp.q[j] = -1e3;
        qp.lb[j] = -0.4;
        qp.ub[j] = 0.4;
    }
    for s in 0..qp.stages {
        qp.g[(s * 2) * 2..(s * 2) * 2 + 2].copy_from_slice(&[1.0, 0.8]);
        qp.h[s * 2] = 0.72;
        qp.g[(s * 2 + 1) * 2..(s * 2 + 1) * 2 + 2].copy_from_slice(&[0.8, 1.0]);
        qp.h[s * 2 + 1] = 0.72;
    }
    let (s, _) = solved(&qp);
    assert!(s.solution().iter().all(|&u| (u - 0.4).abs() < 1e-12));
    assert!(s.working_set().len() <= n);
}

#[test]
fn fixed_variables() {
    let mut qp = base();
    let n = qp.n();
    // Every other variable fixed (lb = ub), then all of them.
    for j in (0..n).step_by(2) {
        qp.lb[j] = 0.2;
        qp.ub[j] = 0.2;
    }
    let (s, _) = solved(&qp);
    for j in (0..n).step_by(2) {
        assert!((s.solution()[j] - 0.2).abs() < 1e-14);
    }
    let (ok, _, obj) = qp.clarabel();
    assert!(ok);
    let mut s2 = qp.solver();
    let info = qp.solve(&mut s2, WarmStart::Cold);
    assert!((info.objective - obj).abs() <= 1e-7 * obj.abs().max(1.0));
    for j in 0..n {
        qp.lb[j] = 0.1;
        qp.ub[j] = 0.1;
    }
    let (s, _) = solved(&qp);
    assert!(s.solution().iter().all(|&u| (u - 0.1).abs() < 1e-14));
}

#[test]
fn fixed_variables_in_random_qps() {
    for seed in 0..50 {
        let mut qp = gen::ltv(500 + seed);
        for j in (seed as usize % 3..qp.n()).step_by(3) {
            let v = 0.5 * (qp.lb[j].max(-1.0) + qp.ub[j].min(1.0));
            qp.lb[j] = v;
            qp.ub[j] = v;
        }
        // Keep it feasible: relax the rows at the new point.
        let n = qp.n();
        let mut u0: Vec<f64> = (0..n)
            .map(|j| qp.lb[j].max(-1.0).min(qp.ub[j].min(1.0)))
            .collect();
        for j in 0..n {
            u0[j] = u0[j].clamp(qp.lb[j], qp.ub[j]);
        }
        for i in 0..qp.stages * qp.input_rows {
            let s = i / qp.input_rows;
            let a: f64 = (0..qp.nu)
                .map(|c| qp.g[i * qp.nu + c] * u0[s * qp.nu + c])
                .sum();
            qp.h[i] = qp.h[i].max(a);
        }
        for k in 0..qp.dense_rows {
            let a: f64 = (0..n).map(|j| qp.a[k * n + j] * u0[j]).sum();
            qp.b[k] = qp.b[k].max(a);
        }
        let (_, obj) = solved(&qp);
        let (ok, _, cobj) = qp.clarabel();
        assert!(ok);
        assert!(
            (obj - cobj).abs() <= 1e-7 * cobj.abs().max(1.0),
            "seed {seed}: {obj} vs {cobj}"
        );
    }
}

fn rows_of(s: &super::fixtures::Solver, qp: &Qp) -> Vec<Row> {
    let mut v: Vec<Row> = s
        .infeasible_rows()
        .iter()
        .map(|&c| Row::from_code(c, qp.n(), qp.input_rows, qp.stages))
        .collect();
    v.sort_by_key(|r| format!("{r:?}"));
    v
}

#[test]
fn conflicting_dense_rows_are_infeasible_with_those_rows() {
    let mut qp = base();
    let n = qp.n();
    let mut a = vec![0.0; 2 * n];
    for j in 0..6 {
        a[j] = 1.0 + j as f64 * 0.1;
        a[n + j] = -(1.0 + j as f64 * 0.1);
    }
    qp.dense_rows = 2;
    qp.a = a;
    qp.b = vec![0.3, -0.5]; // a'U <= 0.3 and a'U >= 0.5
    let mut s = qp.solver();
    let info = qp.solve(&mut s, WarmStart::Cold);
    assert_eq!(info.status, Status::Infeasible);
    assert_eq!(rows_of(&s, &qp), vec![Row::Dense(0), Row::Dense(1)]);
}

#[test]
fn dense_row_conflicting_with_bounds_is_infeasible() {
    let mut qp = base();
    let n = qp.n();
    let mut a = vec![0.0; n];
    a[0] = 1.0;
    a[2] = 1.0;
    qp.dense_rows = 1;
    qp.a = a;
    qp.lb[0] = 0.0;
    qp.lb[2] = 0.0;
    qp.b = vec![-0.1]; // U0 + U2 <= -0.1 with U0, U2 >= 0
    let mut s = qp.solver();
    let info = qp.solve(&mut s, WarmStart::Cold);
    assert_eq!(info.status, Status::Infeasible);
    let mut want = vec![Row::Dense(0), Row::Lower(0), Row::Lower(2)];
    want.sort_by_key(|r| format!("{r:?}"));
    assert_eq!(rows_of(&s, &qp), want);
    // Crossed bounds are reported at once.
    let mut qp2 = base();
    qp2.lb[5] = 0.5;
    qp2.ub[5] = 0.4;
    let mut s2 = qp2.solver();
    assert_eq!(
        qp2.solve(&mut s2, WarmStart::Cold).status,
        Status::Infeasible
    );
    assert_eq!(rows_of(&s2, &qp2), vec![Row::Lower(5), Row::Upper(5)]);
}

#[test]
fn random_infeasible_sets_are_never_solved() {
    for seed in 0..50 {
        let mut qp = gen::ltv(900 + seed);
        let n = qp.n();
        // Copy a random dense row negated with a right-hand side that excludes it.
        let k = seed as usize % qp.dense_rows;
        let row: Vec<f64> = qp.a[k * n..(k + 1) * n].iter().map(|x| -x).collect();
        qp.a.extend(row);
        qp.b.push(-qp.b[k] - 0.05);
        qp.dense_rows += 1;
        let mut s = qp.solver();
        let info = qp.solve(&mut s, WarmStart::Cold);
        assert_eq!(info.status, Status::Infeasible, "seed {seed}");
        // The certificate: some nonnegative combination of the reported rows has a zero
        // left-hand side; at least the two conflicting rows are named.
        let rows = rows_of(&s, &qp);
        assert!(
            rows.contains(&Row::Dense(k)) || rows.len() >= 2,
            "seed {seed}: {rows:?}"
        );
        assert!(rows.contains(&Row::Dense(qp.dense_rows - 1)) || rows.len() >= 2);
    }
}

#[test]
fn bad_data_is_reported() {
    let qp = base();
    let lay = qp.layout();
    let mut s = DualQp::new(
        lay,
        DualSettings::default(),
        vec![0.0; lay.real_len()],
        vec![0; lay.index_len()],
    )
    .unwrap();
    // No Hessian yet.
    assert_eq!(
        qp.solve(&mut s, WarmStart::Cold).status,
        Status::NumericalError
    );
    assert!(matches!(
        s.set_hessian(&qp.p[1..]),
        Err(DualError::DimensionMismatch { what: "p", .. })
    ));
    let mut p = qp.p.clone();
    p[3] = f64::NAN;
    assert_eq!(
        s.set_hessian(&p),
        Err(DualError::NonFinite {
            what: "p",
            index: 3
        })
    );
    let mut p = qp.p.clone();
    let n = qp.n();
    p[7 * n + 7] = -1.0;
    assert!(matches!(
        s.set_hessian(&p),
        Err(DualError::NotPositiveDefinite { column: 7, .. })
    ));
    assert_eq!(
        qp.solve(&mut s, WarmStart::Cold).status,
        Status::NumericalError
    );
    s.set_hessian(&qp.p).unwrap();
    s.set_input_rows(&qp.g).unwrap();
    let mut q = qp.q.clone();
    q[0] = f64::NAN;
    assert_eq!(
        s.solve(&q, &qp.lb, &qp.ub, &qp.h, &qp.b, WarmStart::Cold)
            .status,
        Status::NumericalError
    );
    let mut lb = qp.lb.clone();
    lb[1] = f64::INFINITY;
    assert_eq!(
        s.solve(&qp.q, &lb, &qp.ub, &qp.h, &qp.b, WarmStart::Cold)
            .status,
        Status::NumericalError
    );
    let mut h = qp.h.clone();
    h[2] = f64::NAN;
    assert_eq!(
        s.solve(&qp.q, &qp.lb, &qp.ub, &h, &qp.b, WarmStart::Cold)
            .status,
        Status::NumericalError
    );
    assert!(s.solution().iter().all(|x| x.is_finite()));
    // And it recovers.
    assert_eq!(qp.solve(&mut s, WarmStart::Cold).status, Status::Solved);
    assert!(matches!(
        DualQp::<f64, _, _>::new(
            DualLayout {
                n: 5,
                nu: 2,
                stages: 2,
                input_rows: 0,
                dense_rows: 0
            },
            DualSettings::default(),
            vec![0.0; 1000],
            vec![0; 1000]
        ),
        Err(DualError::BadLayout { .. })
    ));
    let bad = DualSettings {
        max_iter: 0,
        ..DualSettings::<f64>::default()
    };
    assert!(matches!(
        DualQp::new(lay, bad, vec![0.0; lay.real_len()], vec![0; lay.index_len()]),
        Err(DualError::BadSetting(b)) if b.name == "max_iter"
    ));
}

#[test]
fn iteration_and_time_caps() {
    let qp = base();
    let mut s = qp.solver_with(DualSettings {
        max_iter: 1,
        ..DualSettings::default()
    });
    assert_eq!(
        qp.solve(&mut s, WarmStart::Cold).status,
        Status::MaxIterations(Iterate::Raw)
    );
    let mut s = qp.solver_with(DualSettings {
        time_poll: 1,
        ..DualSettings::default()
    });
    let mut polls = 0;
    let info = s.solve_timed(qp.data(), WarmStart::Cold, &mut || {
        polls += 1;
        true
    });
    assert_eq!(info.status, Status::MaxTime(Iterate::Raw));
    assert_eq!(polls, 1);
    assert!(!info.status.is_usable());
    // A hook that never fires changes nothing.
    let info = s.solve_timed(qp.data(), WarmStart::Cold, &mut || false);
    assert_eq!(info.status, Status::Solved);
}

/// Issue 22, item 2: a huge gradient leaves rounding of the order of the answer. `Solved` is
/// never reported for a point that breaks a bound or row beyond `feasibility_tol` in the
/// row's own scale, and a solved objective is the direct `0.5 U'PU + q'U`.
#[test]
fn huge_gradients_are_never_solved_with_rows_broken() {
    let tol = DualSettings::<f64>::default().feasibility_tol;
    let (mut solved, mut refused) = (0, 0);
    for seed in 0..12 {
        for scale in [1e3, -1e8, 1e20, -1e20, 1e50, 1e150, -1e150] {
            let mut qp = gen::ltv(5000 + seed);
            for (i, x) in qp.q.iter_mut().enumerate() {
                *x = if i % 3 == 0 {
                    scale
                } else {
                    scale * 0.5 * x.signum()
                };
            }
            let mut s = qp.solver();
            let info = qp.solve(&mut s, WarmStart::Cold);
            if info.status != Status::Solved {
                assert_eq!(
                    info.status,
                    Status::NumericalError,
                    "seed {seed} q {scale:e}"
                );
                refused += 1;
                continue;
            }
            solved += 1;
            let u = s.solution();
            let unorm = u.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            let n = qp.n();
            for j in 0..n {
                for (v, b) in [(u[j] - qp.ub[j], qp.ub[j]), (qp.lb[j] - u[j], qp.lb[j])] {
                    assert!(
                        v <= tol * unorm.max(b.abs()),
                        "seed {seed} q {scale:e}: bound {j} by {v:e}"
                    );
                }
            }
            for (k, &b) in qp.b.iter().enumerate() {
                let a = &qp.a[k * n..(k + 1) * n];
                let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
                let v = (a.iter().zip(u).map(|(x, y)| x * y).sum::<f64>() - b) / norm;
                assert!(
                    v <= tol * unorm.max(b.abs() / norm),
                    "seed {seed} q {scale:e}: row {k} by {v:e}"
                );
            }
            let direct = qp.objective(u);
            assert!(
                (info.objective - direct).abs() <= 1e-9 * direct.abs().max(1.0),
                "seed {seed} q {scale:e}: objective {} vs {direct}",
                info.objective
            );
        }
    }
    // Both answers occur: the test sees each side of the check.
    assert!(
        solved > 0 && refused > 0,
        "solved {solved}, refused {refused}"
    );
}

/// Issue 22, item 12: `P = 1e-300 I` is positive definite, but its inverse overflows; it is
/// refused naming the pivot instead of being solved into `infeasible`.
#[test]
fn a_hessian_too_small_for_the_precision_is_refused() {
    let qp = base();
    let mut s = qp.solver();
    let n = qp.n();
    let mut p = vec![0.0; n * n];
    for j in 0..n {
        p[j * n + j] = 1e-300;
    }
    match s.set_hessian(&p) {
        Err(DualError::TooSmall { column: 0, pivot }) => assert_eq!(pivot, 1e-300),
        other => panic!("{other:?}"),
    }
    // Small but representable: accepted.
    for x in p.iter_mut() {
        *x *= 1e200;
    }
    s.set_hessian(&p).unwrap();
}

//! The anchor QP (../shared/anchors/reference/qp_data.json): DAQP's optimum to 1e-10.
use super::fixtures::Qp;
use agv_runtime::solver::dual::{DualLayout, DualQp, DualSettings, Row, Status};
use agv_runtime::solver::WarmStart;

#[test]
fn anchor_cold_matches_daqp_optimum() {
    let Some(qp) = Qp::anchor() else { return };
    let mut s = qp.solver();
    let info = qp.solve(&mut s, WarmStart::Cold);
    assert_eq!(info.status, Status::Solved);
    let j = info.objective + qp.c0;
    let j_ref = qp.j_ref.unwrap();
    let u_ref = qp.u_ref.as_ref().unwrap();
    let du = s
        .solution()
        .iter()
        .zip(u_ref)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let kkt = qp.kkt(&mut s);
    let ws: Vec<Row> = s
        .working_set()
        .iter()
        .map(|&c| Row::from_code(c, 40, 2, 20))
        .collect();
    eprintln!(
        "iterations {}, J {j:.15} (ref {j_ref:.15}), max|dU| {du:e}, kkt {kkt:?}, ws {ws:?}",
        info.iterations
    );
    assert!((j - j_ref).abs() <= 1e-10, "J {j} vs {j_ref}");
    assert!(du <= 1e-8, "max |U - U*| = {du}");
    assert!((qp.objective(s.solution()) - info.objective).abs() <= 1e-12);
    assert!(kkt.max_scaled() <= 1e-10, "{kkt:?}");
}

#[test]
fn anchor_hot_and_warm_reproduce_the_cold_solution() {
    let Some(qp) = Qp::anchor() else { return };
    let mut s = qp.solver();
    let cold = qp.solve(&mut s, WarmStart::Cold);
    let u0 = s.solution().to_vec();
    let ws = s.working_set().to_vec();
    let hot = qp.solve(&mut s, WarmStart::Previous);
    assert_eq!(hot.status, Status::Solved);
    assert_eq!(
        hot.iterations, 1,
        "the previous working set is optimal: one check"
    );
    assert_eq!(s.solution(), &u0[..]);
    let mut s2 = qp.solver();
    let warm = qp.solve(&mut s2, WarmStart::WorkingSet(&ws));
    assert_eq!(warm.status, Status::Solved);
    assert_eq!(warm.iterations, 1);
    assert!((warm.objective - cold.objective).abs() < 1e-14);
    // A new Hessian (the same one) keeps the working set: the hot start re-adds it.
    s.set_hessian(&qp.p).unwrap();
    let again = qp.solve(&mut s, WarmStart::Previous);
    assert_eq!(again.iterations, 1);
    assert_eq!(s.refactorizations(), 2);
    assert!(s
        .solution()
        .iter()
        .zip(&u0)
        .all(|(a, b)| (a - b).abs() < 1e-14));
}

#[test]
fn anchor_in_f32() {
    let Some(qp) = Qp::anchor() else { return };
    let lay = qp.layout();
    let f = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let mut s: DualQp<f32, Vec<f32>, Vec<u16>> = DualQp::new(
        lay,
        DualSettings::default(),
        vec![0.0; lay.real_len()],
        vec![0; lay.index_len()],
    )
    .unwrap();
    s.set_hessian(&f(&qp.p)).unwrap();
    s.set_input_rows(&f(&qp.g)).unwrap();
    let info = s.solve(
        &f(&qp.q),
        &f(&qp.lb),
        &f(&qp.ub),
        &f(&qp.h),
        &[],
        WarmStart::Cold,
    );
    assert_eq!(info.status, Status::Solved);
    let u_ref = qp.u_ref.as_ref().unwrap();
    let du = s
        .solution()
        .iter()
        .zip(u_ref)
        .map(|(&a, b)| (a as f64 - b).abs())
        .fold(0.0, f64::max);
    let j = info.objective as f64 + qp.c0;
    eprintln!(
        "f32: iterations {}, max|dU| {du:e}, J {j} vs {}",
        info.iterations,
        qp.j_ref.unwrap()
    );
    assert!(du < 1e-4, "max |U - U*| = {du}");
    assert!((j - qp.j_ref.unwrap()).abs() < 1e-4);
}

#[test]
fn layout_buffers_are_checked() {
    let lay = DualLayout::new(2, 20, 2, 0);
    let r = DualQp::<f64, _, _>::new(
        lay,
        DualSettings::default(),
        vec![0.0; 10],
        vec![0u16; lay.index_len()],
    );
    assert!(r.is_err());
}

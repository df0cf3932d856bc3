//! Random QPs against Clarabel (tolerances 1e-9): the objective to 1e-7 relative and our own
//! KKT certificate to 1e-10.
use super::fixtures::{gen, Qp};
use agv_runtime::solver::dual::Status;
use agv_runtime::solver::WarmStart;

fn check(qp: &Qp, what: &str) -> usize {
    let mut s = qp.solver();
    let info = qp.solve(&mut s, WarmStart::Cold);
    assert_eq!(info.status, Status::Solved, "{what}: {info:?}");
    let kkt = qp.kkt(&mut s);
    assert!(kkt.max_scaled() <= 1e-10, "{what}: KKT {kkt:?}");
    assert!(
        (qp.objective(s.solution()) - info.objective).abs() <= 1e-10 * kkt.scale,
        "{what}: objective"
    );
    let (ok, x, obj) = qp.clarabel();
    assert!(ok, "{what}: Clarabel did not solve");
    let rel = (info.objective - obj).abs() / obj.abs().max(1.0);
    assert!(
        rel <= 1e-7,
        "{what}: objective {} vs Clarabel {obj} (rel {rel:e})",
        info.objective
    );
    let _ = x;
    info.active
}

#[test]
fn random_ltv_condensed_qps_match_clarabel() {
    let mut active = 0;
    for seed in 0..200 {
        active += check(&gen::ltv(seed), &format!("ltv seed {seed}"));
    }
    assert!(
        active > 200 * 3,
        "constraints should bind: {active} active over 200 QPs"
    );
}

#[test]
fn random_spd_qps_up_to_condition_1e6_match_clarabel() {
    for seed in 0..200 {
        let cond = [1.0, 1e2, 1e4, 1e6][seed as usize % 4];
        check(
            &gen::spd(1000 + seed, cond),
            &format!("spd seed {seed} cond {cond:e}"),
        );
    }
}

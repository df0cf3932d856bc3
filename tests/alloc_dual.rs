//! No heap allocation after construction: a counting global allocator over 1000 cycles of
//! set_hessian + set_dense_rows + solve (cold, hot, warm, shifted, infeasible, timed).
#[path = "common/mod.rs"]
mod common;
#[path = "common/counting.rs"]
mod counting;
#[path = "engine/dual/fixtures.rs"]
mod fixtures;
use agv_runtime::solver::WarmStart;
use counting::allocations;
use fixtures::{gen, Qp};

#[test]
fn a_thousand_setup_and_solve_cycles_allocate_nothing() {
    let qps: Vec<Qp> = vec![
        Qp::anchor().unwrap_or_else(|| gen::ltv(1)),
        gen::ltv(2),
        gen::spd(3, 1e4),
    ];
    let mut solvers: Vec<_> = qps.iter().map(|q| q.solver()).collect();
    let mut infeasible = qps[1].clone();
    infeasible.lb[0] = 1.0;
    infeasible.ub[0] = 0.0;
    let warm: Vec<u16> = vec![0, 1, 2, 3];
    let before = allocations();
    let mut solved = 0;
    for cycle in 0..1000 {
        let k = cycle % 3;
        let (qp, s) = (&qps[k], &mut solvers[k]);
        s.set_hessian(&qp.p).unwrap();
        s.set_dense_rows(&qp.a).unwrap();
        let start = match cycle % 4 {
            0 => WarmStart::Cold,
            1 => WarmStart::Previous,
            2 => WarmStart::WorkingSet(&warm),
            _ => {
                s.shift_working_set(true);
                WarmStart::Previous
            }
        };
        solved += qp.solve(s, start).is_usable_count();
        let _ = s.solve_timed(qp.data(), WarmStart::Previous, &mut || false);
        let _ = qp.kkt(s);
        if k == 1 {
            let _ = infeasible.solve(s, WarmStart::Cold);
        }
    }
    let after = allocations();
    assert_eq!(after - before, 0, "allocations during the cycles");
    assert_eq!(solved, 1000);
}

trait Usable {
    fn is_usable_count(&self) -> usize;
}
impl Usable for agv_runtime::solver::dual::Info<f64> {
    fn is_usable_count(&self) -> usize {
        self.status.is_usable() as usize
    }
}

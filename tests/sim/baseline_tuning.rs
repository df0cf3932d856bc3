//! The baselines' tuning search (`agv_experiments::baseline_tuning`) on small
//! grids of the tuning scenario: the point it returns satisfies its constraints and is the
//! best it evaluated, the search is deterministic, and bad dimensions are refused.

use agv_controllers::planning::route::PlannedRoute;
use agv_experiments::baseline_tuning::{
    tune, tuning_scenario, Baseline, Sequential, TuningError, TuningSettings,
};
use std::sync::OnceLock;

fn plan() -> &'static PlannedRoute {
    static P: OnceLock<PlannedRoute> = OnceLock::new();
    P.get_or_init(|| tuning_scenario().plan().expect("the tuning scenario plans"))
}

/// Two grid points per baseline (one of them the paper's, infeasible), one compass iteration.
fn small() -> TuningSettings {
    let mut s = TuningSettings::default();
    for (d, grid) in s.pid.iter_mut().zip([
        vec![0.065, 1.84375],
        vec![0.265625],
        vec![0.13],
        vec![1.25],
        vec![0.171875],
        vec![0.38125],
    ]) {
        d.grid = grid;
    }
    for (d, grid) in s
        .astar
        .iter_mut()
        .zip([vec![0.4], vec![0.4], vec![0.2], vec![0.5, 3.2]])
    {
        d.grid = grid;
    }
    s.max_iterations = 1;
    s
}

#[test]
fn the_search_returns_a_feasible_best_point() {
    let base = tuning_scenario().kinematic;
    let s = small();
    for b in Baseline::ALL {
        let r = tune(plan(), &base, b, &s, &Sequential).unwrap();
        for e in &r.evaluations {
            println!(
                "{} {:?} e_max {:.4} goals {} collision-free {}",
                b.as_str(),
                e.point,
                e.e_max,
                e.goals_reached,
                e.collision_free
            );
        }
        assert!(r.best.feasible(), "{b:?}: {:?}", r.best);
        assert!(r.best.goals_reached && r.best.collision_free);
        // The best of everything evaluated, and inside the ranges.
        for e in r.evaluations.iter().filter(|e| e.feasible()) {
            assert!(r.best.e_max <= e.e_max, "{b:?}: {:?} beats {:?}", e, r.best);
        }
        for (x, d) in r.best.point.iter().zip(s.dimensions(b)) {
            assert!(*x >= d.range[0] && *x <= d.range[1], "{}: {x}", d.name);
        }
        assert!(!r.best.better_than(&r.best));
        // 2 grid points and one iteration of at most 2 per dimension.
        assert!(r.evaluations.len() <= 2 + 2 * s.dimensions(b).len());
        assert!(r.feasible() >= 1 && r.feasible() < r.evaluations.len() + 1);
    }
}

#[test]
fn the_grid_stage_keeps_the_lower_e_max_and_is_deterministic() {
    // The paper's speed-loop k_P (0.065) against the tuned one, the rest tuned: both feasible,
    // the tuned one lower.
    let base = tuning_scenario().kinematic;
    let mut s = small();
    s.max_iterations = 0;
    let r = tune(plan(), &base, Baseline::MpcPid, &s, &Sequential).unwrap();
    assert_eq!(r.evaluations.len(), 2);
    assert!(
        r.evaluations.iter().all(|e| e.feasible()),
        "{:?}",
        r.evaluations
    );
    assert!(r.evaluations[1].e_max < r.evaluations[0].e_max);
    assert_eq!(r.best, r.evaluations[1]);
    assert_eq!(r.grid_best, r.best);
    // Deterministic.
    let again = tune(plan(), &base, Baseline::MpcPid, &s, &Sequential).unwrap();
    assert_eq!(again, r);
}

#[test]
fn bad_dimensions_are_refused() {
    let base = tuning_scenario().kinematic;
    let mut s = small();
    s.pid[0].grid = vec![];
    let e = tune(plan(), &base, Baseline::MpcPid, &s, &Sequential).unwrap_err();
    assert!(matches!(e, TuningError::Dimension { .. }), "{e}");
    assert!(e.to_string().contains("v_kp"), "{e}");
    let mut s = small();
    s.astar[0].range = [0.4, 0.1];
    assert!(tune(plan(), &base, Baseline::AstarMpc, &s, &Sequential).is_err());
    let mut s = small();
    s.astar.pop();
    assert!(s.validate().is_err());
}

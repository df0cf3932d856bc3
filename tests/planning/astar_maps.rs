//! A* on real maps: 20 seeded random start/goal pairs per map (the built-in warehouse and the
//! three shared Nav2 maps) give paths that are collision-free against the inflated grid,
//! checked densely (at most half a cell apart) along the whole polyline; and the typed errors.

use crate::common;
use std::path::PathBuf;

use agv_controllers::geometry::Pose;
use agv_controllers::planning::astar::{self, PlanError, Planner};
use agv_controllers::planning::map::{InflatedGrid, OccupancyGrid};
use agv_controllers::planning::warehouse;
use agv_experiments::testing::random_pairs;

fn shared_maps(test: &str) -> Option<PathBuf> {
    common::shared_dir_or_skip(test).map(|s| s.join("maps"))
}

/// Robot radius 0.25 m plus 0.05 m for the shared maps.
const SHARED_INFLATION_M: f64 = 0.3;

fn maps(test: &str) -> Vec<(String, InflatedGrid)> {
    let mut out = vec![(
        "paper (built-in)".to_string(),
        warehouse::paper_map()
            .inflate(warehouse::PAPER_INFLATION_M)
            .unwrap(),
    )];
    if let Some(dir) = shared_maps(test) {
        for name in ["warehouse", "depot", "tb3_sandbox"] {
            let g = OccupancyGrid::load(dir.join(format!("{name}.yaml"))).unwrap();
            out.push((name.to_string(), g.inflate(SHARED_INFLATION_M).unwrap()));
        }
    }
    out
}

#[test]
fn random_pairs_give_collision_free_paths() {
    for (name, grid) in maps("random_pairs_give_collision_free_paths") {
        let pairs = random_pairs(&grid, 20, 2024, 1.0);
        assert_eq!(pairs.len(), 20, "{name}");
        let mut planner = Planner::new();
        let t = std::time::Instant::now();
        let (mut total_len, mut min_clear, mut samples, mut expanded) = (0.0, f64::INFINITY, 0, 0);
        for (i, &(start, goal)) in pairs.iter().enumerate() {
            let path = planner
                .plan(&grid, start, goal)
                .unwrap_or_else(|e| panic!("{name} pair {i}: {e}"));
            let check = grid.check_polyline(&path.points);
            assert!(
                check.is_collision_free(),
                "{name} pair {i}: {:?}",
                check.first_collision
            );
            assert!(check.min_clearance_m > grid.radius_m(), "{name} pair {i}");
            // Never shorter than the straight line, never much longer than the octile cost.
            let straight = (goal.x - start.x).hypot(goal.y - start.y);
            assert!(
                path.length_m >= straight - 1e-9
                    && path.length_m <= path.cost_m + 2.0 * grid.resolution_m()
            );
            total_len += path.length_m;
            min_clear = f64::min(min_clear, check.min_clearance_m);
            samples += check.samples;
            expanded += path.expanded;
        }
        println!(
            "{name}: 20 paths, {total_len:.1} m in all, {samples} dense samples, min clearance {min_clear:.3} m \
             (inflation {:.2} m), {expanded} cells expanded, {:?} for the 20 searches",
            grid.radius_m(),
            t.elapsed()
        );
    }
}

#[test]
fn typed_errors_on_the_paper_map() {
    let g = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .unwrap();
    let ok = warehouse::paper_poses().a;
    let e = astar::plan(&g, Pose::new(-0.5, 1.0, 0.0), ok).unwrap_err();
    assert!(matches!(e, PlanError::StartOutsideMap { .. }), "{e}");
    let e = astar::plan(&g, ok, Pose::new(5.0, 12.5, 0.0)).unwrap_err();
    assert!(matches!(e, PlanError::GoalOutsideMap { .. }), "{e}");
    // Inside a shelf, and within the inflation radius of one.
    let e = astar::plan(&g, Pose::new(6.0, 2.2, 0.0), ok).unwrap_err();
    assert!(
        matches!(e, PlanError::StartInObstacle { clearance_m, .. } if clearance_m == 0.0),
        "{e}"
    );
    let e = astar::plan(&g, ok, Pose::new(6.0, 2.9, 0.0)).unwrap_err();
    assert!(
        matches!(e, PlanError::GoalInObstacle { clearance_m, .. } if clearance_m > 0.0),
        "{e}"
    );
    // A free pocket walled in: unreachable.
    let mut m = warehouse::paper_map();
    m.fill_box(14.0, 10.0, 17.0, 10.2, OccupancyGrid::OCCUPIED);
    m.fill_box(14.0, 10.0, 14.2, 11.9, OccupancyGrid::OCCUPIED);
    m.fill_box(16.8, 10.0, 17.0, 11.9, OccupancyGrid::OCCUPIED);
    let g = m.inflate(0.1).unwrap();
    let e = astar::plan(&g, ok, Pose::new(15.5, 11.0, 0.0)).unwrap_err();
    assert!(
        matches!(e, PlanError::Unreachable { expanded } if expanded > 1000),
        "{e}"
    );
    println!("{e}");
}

#[test]
fn paper_scenario_legs() {
    let g = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .unwrap();
    let p = warehouse::paper_poses();
    let ab = astar::plan(&g, p.a, p.b).unwrap();
    let bc = astar::plan(&g, p.b, p.c).unwrap();
    // Several turns on each leg: count heading changes along the grid path.
    let turns = |path: &astar::Path| {
        path.cells
            .windows(3)
            .filter(|w| {
                let d1 = (
                    w[1].col as i64 - w[0].col as i64,
                    w[1].row as i64 - w[0].row as i64,
                );
                let d2 = (
                    w[2].col as i64 - w[1].col as i64,
                    w[2].row as i64 - w[1].row as i64,
                );
                d1 != d2
            })
            .count()
    };
    println!(
        "paper map: A->B {:.2} m ({} turns), B->C {:.2} m ({} turns)",
        ab.length_m,
        turns(&ab),
        bc.length_m,
        turns(&bc)
    );
    assert!(turns(&ab) >= 3 && turns(&bc) >= 3);
    assert!(g.check_polyline(&ab.points).is_collision_free());
    assert!(g.check_polyline(&bc.points).is_collision_free());
}

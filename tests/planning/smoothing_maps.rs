//! Every smoothed path is collision-free against the inflated grid (unknown cells count as
//! occupied), checked densely along the path, on the project's own map and on the three shared
//! maps, for 20 seeded random start and goal pairs per map; the kinematic limits hold on the
//! inputs of every window.

use crate::common;
use agv_controllers::planning::astar;
use agv_controllers::planning::map::{InflatedGrid, OccupancyGrid};
use agv_controllers::planning::smoothing::{smooth_on_map, SmoothStatus, SmoothingSettings};
use agv_controllers::planning::warehouse;
use agv_experiments::testing::random_pairs;
use agv_runtime::limits::KinematicLimits;

/// `min_smoothed`: how many of the pairs must smooth (the rest keep the A* path).
fn check_map(name: &str, grid: &InflatedGrid, pairs: usize, seed: u64, min_smoothed: usize) {
    let lim = KinematicLimits::default();
    let (mut smoothed, mut kept) = (0, 0);
    let mut worst_clearance = f64::INFINITY;
    for (start, goal) in random_pairs(grid, pairs, seed, 1.0) {
        let path = astar::plan(grid, start, goal).expect("random_pairs gives reachable pairs");
        if path.points.len() < 2 {
            continue;
        }
        let s = smooth_on_map(&path.points, grid, &SmoothingSettings::default())
            .expect("smoothing runs");
        let xy: Vec<[f64; 2]> = s.states.iter().map(|q| [q[0], q[1]]).collect();
        let check = grid.check_polyline(&xy);
        assert!(
            check.is_collision_free(),
            "{name}: smoothed path collides at {:?}",
            check.first_collision
        );
        worst_clearance = worst_clearance.min(check.min_clearance_m);
        if s.status == SmoothStatus::OriginalKept {
            kept += 1;
        } else {
            smoothed += 1;
            for u in &s.inputs {
                assert!(
                    lim.contains(u[0], u[1], 1e-6),
                    "{name}: input {u:?} outside the limits"
                );
            }
        }
    }
    eprintln!("{name}: {smoothed} smoothed, {kept} kept the original (no collision-free smoothing); smallest clearance {worst_clearance:.3} m");
    assert!(
        smoothed >= min_smoothed,
        "{name}: only {smoothed} of {pairs} paths smoothed"
    );
}

#[test]
fn smoothed_paths_are_collision_free_on_the_builtin_map() {
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .unwrap();
    check_map("paper map", &grid, 20, 11, 18);
}

#[test]
fn smoothed_paths_are_collision_free_on_the_shared_maps() {
    let Some(shared) =
        common::shared_dir_or_skip("smoothed_paths_are_collision_free_on_the_shared_maps")
    else {
        return;
    };
    // Measured: depot 20, tb3_sandbox 19, warehouse 20 of 20 smoothed (the rest keep the A*
    // path); tb3_sandbox is a small robot's SLAM map, 2.7 % free after a 0.3 m inflation.
    for (name, seed, min_smoothed) in [
        ("depot", 3, 18),
        ("tb3_sandbox", 5, 16),
        ("warehouse", 7, 18),
    ] {
        let grid = OccupancyGrid::load(shared.join(format!("maps/{name}.yaml")))
            .unwrap()
            .inflate(0.3)
            .unwrap();
        check_map(name, &grid, 20, seed, min_smoothed);
    }
}

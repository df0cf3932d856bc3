//! Planning benchmarks.
//!
//! * `astar/warehouse`: one A* search on the Nav2 warehouse map of `../shared/maps` (1006 x 1674
//!   cells at 0.03 m, inflated by 0.3 m), corner to corner, (-13, -23) to (13, 23): a 61 m path
//!   around the shelving, about 470 000 cells expanded. The planner's buffers are reused, as a
//!   long-running planner would. Where `../shared` is absent this benchmark is skipped, saying
//!   so, and `astar/paper_map` below stands in.
//! * `astar/paper_map`: A to B of the paper's scenario on the built-in warehouse (400 x 240).
//! * `plan/scaling/N`: A* from corner to corner of the synthetic shelf floor
//!   `agv_experiments::testing::shelf_map(N)` (N x N cells at 0.03 m, 3 m tiles with one shelf
//!   each, inflated by 0.3 m) for N = 400, 1000, 2200: 30x the area, 27x the cells expanded,
//!   the same aisles and shelves at every size. Throughput is in expanded cells, so criterion's
//!   `thrpt` is the cost per expanded cell (the flatness test).
//! * `map/inflate/warehouse` (or `map/inflate/paper_map`): the exact distance transform and
//!   inflation of the whole map.
//! * `velocity/paper_scenario`: the reference velocity planner on A -> B -> C (A* poses, about
//!   37 m with five in-place turns).

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use agv_controllers::geometry::Pose;
use agv_controllers::planning::astar::{self, Planner};
use agv_controllers::planning::map::OccupancyGrid;
use agv_controllers::planning::velocity::{self, VelocitySettings};
use agv_controllers::planning::warehouse;
use agv_runtime::limits::KinematicLimits;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn shared_warehouse() -> Option<OccupancyGrid> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/maps/warehouse.yaml");
    match OccupancyGrid::load(&path) {
        Ok(g) => Some(g),
        Err(e) => {
            eprintln!(
                "astar/warehouse skipped: {} not loaded ({e}); benchmarking the built-in paper map \
                 (astar/paper_map) instead",
                path.display()
            );
            None
        }
    }
}

fn bench_astar(c: &mut Criterion) {
    let mut group = c.benchmark_group("astar");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    if let Some(map) = shared_warehouse() {
        let grid = map.inflate(0.3).expect("radius is valid");
        let (start, goal) = (Pose::new(-13.0, -23.0, 0.0), Pose::new(13.0, 23.0, 0.0));
        let mut planner = Planner::new();
        let path = planner
            .plan(&grid, start, goal)
            .expect("corner-to-corner path exists");
        eprintln!(
            "astar/warehouse: {:.1} m path, {} cells, {} expanded",
            path.length_m,
            path.cells.len(),
            path.expanded
        );
        group.bench_function("warehouse", |b| {
            b.iter(|| {
                planner
                    .plan(black_box(&grid), black_box(start), black_box(goal))
                    .map(|p| p.cost_m)
            })
        });
    }
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .expect("radius is valid");
    let p = warehouse::paper_poses();
    let mut planner = Planner::new();
    group.bench_function("paper_map", |b| {
        b.iter(|| {
            planner
                .plan(black_box(&grid), black_box(p.a), black_box(p.b))
                .map(|p| p.cost_m)
        })
    });
    group.finish();
}

/// A* cost per expanded cell over maps of the same character (see the module doc).
fn bench_plan_scaling(c: &mut Criterion) {
    use agv_experiments::testing::shelf_map;
    let mut group = c.benchmark_group("plan");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    for n in [400usize, 1000, 2200] {
        let grid = shelf_map(n).inflate(0.3).expect("radius is valid");
        let res = grid.resolution_m();
        let corner = |k: f64| Pose::new(k * res, k * res, 0.0);
        let (start, goal) = (corner(15.5), corner(n as f64 - 15.5));
        let mut planner = Planner::new();
        let path = planner
            .plan(&grid, start, goal)
            .expect("corner-to-corner path exists");
        eprintln!(
            "plan/scaling/{n}: {} free cells, {} expanded, {:.1} m path",
            grid.free_cells(),
            path.expanded,
            path.length_m
        );
        group.throughput(Throughput::Elements(path.expanded as u64));
        group.bench_function(format!("scaling/{n}"), |b| {
            b.iter(|| {
                planner
                    .plan(black_box(&grid), black_box(start), black_box(goal))
                    .map(|p| p.expanded)
            })
        });
    }
    group.finish();
}

fn bench_inflate(c: &mut Criterion) {
    let mut group = c.benchmark_group("map/inflate");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    let (name, map) = match shared_warehouse() {
        Some(m) => ("warehouse", m),
        None => ("paper_map", warehouse::paper_map()),
    };
    group.bench_function(name, |b| {
        b.iter(|| {
            black_box(&map)
                .inflate(black_box(0.3))
                .map(|g| g.free_cells())
        })
    });
    group.finish();
}

fn bench_velocity(c: &mut Criterion) {
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .expect("radius is valid");
    let p = warehouse::paper_poses();
    let mut poses = astar::plan(&grid, p.a, p.b).expect("A to B").poses();
    poses.extend(astar::plan(&grid, p.b, p.c).expect("B to C").poses());
    let (lim, set) = (KinematicLimits::default(), VelocitySettings::default());
    c.bench_function("velocity/paper_scenario", |b| {
        b.iter(|| velocity::plan(black_box(&poses), &lim, &set).map(|t| t.duration()))
    });
}

/// Algorithm 1 without a map: the anchors' 201-waypoint path (IPOPT: 148 ms), and zig-zag
/// paths of 200, 1000 and 5000 waypoints (the cost per waypoint should stay flat).
fn bench_smoothing(c: &mut Criterion) {
    use agv_controllers::planning::smoothing::{anchor_rough_path, smooth_free, SmoothingSettings};
    let set = SmoothingSettings::default();
    let mut group = c.benchmark_group("smooth");
    group.sample_size(10);
    let anchor = anchor_rough_path();
    group.bench_function("anchor_path", |b| {
        b.iter(|| smooth_free(black_box(&anchor), &set).map(|s| s.objective_sum()))
    });
    for n in [200usize, 1000, 5000] {
        // A staircase of 20-cell runs alternating east and north-east: turns every 20 steps.
        let mut p = vec![[0.0, 0.0]];
        for i in 1..n {
            let [x, y] = p[i - 1];
            let diag = (i / 20) % 2 == 1;
            p.push(if diag {
                [x + 0.05, y + 0.05]
            } else {
                [x + 0.05, y]
            });
        }
        group.bench_function(format!("length/{n}"), |b| {
            b.iter(|| smooth_free(black_box(&p), &set).map(|s| s.objective_sum()))
        });
    }
    group.finish();
}

/// Algorithm 1 with corridors on maps (the dual active set, 4 state rows per stage):
/// `smooth/on_map/paper_task` is the paper's task on the built-in map (A -> B -> C, the two
/// legs' A* paths; IPOPT has no corridors to compare with), `smooth/on_map/length/N` tours of
/// about 200, 1000 and 5000 waypoints (10, 50, 250 m) on `../shared/maps/warehouse.yaml`
/// (legs between seeded free points, smoothed one after the other): the cost per waypoint
/// should stay flat. Those tours differ in character (1, 2 and 6 different legs), so
/// `smooth/on_map/scaling/N` and `smooth/on_map/scaling_shelf/N` smooth, in one call as
/// `agv smooth --map` does, N / 200 copies of one 200-waypoint loop (N + 1 waypoints,
/// N = 200, 1000, 5000) in an aisle of the same map: `testing::aisle_loop_corners`, in the
/// middle of the aisle and beside a shelf column. Throughput is in waypoints.
fn bench_smoothing_on_map(c: &mut Criterion) {
    use agv_controllers::planning::smoothing::{smooth_on_map, SmoothStatus, SmoothingSettings};
    use agv_experiments::testing::random_pairs;
    let set = SmoothingSettings::default();
    let mut group = c.benchmark_group("smooth/on_map");
    group.sample_size(10);
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .expect("radius is valid");
    let p = warehouse::paper_poses();
    let legs: Vec<Vec<[f64; 2]>> = [(p.a, p.b), (p.b, p.c)]
        .iter()
        .map(|&(a, b)| astar::plan(&grid, a, b).expect("a leg").points)
        .collect();
    let status: Vec<SmoothStatus> = legs
        .iter()
        .map(|l| smooth_on_map(l, &grid, &set).expect("smooths").status)
        .collect();
    eprintln!(
        "smooth/on_map/paper_task: {} waypoints, statuses {status:?}",
        legs.iter().map(Vec::len).sum::<usize>()
    );
    group.bench_function("paper_task", |b| {
        b.iter(|| {
            legs.iter()
                .map(|l| smooth_on_map(black_box(l), &grid, &set).map(|s| s.states.len()))
                .collect::<Vec<_>>()
        })
    });
    if let Some(map) = shared_warehouse() {
        let grid = map.inflate(0.3).expect("radius is valid");
        let pairs = random_pairs(&grid, 400, 7, 3.0);
        let mut planner = Planner::new();
        for n in [200usize, 1000, 5000] {
            // Legs from one free point to the next until the tour has n waypoints.
            let mut tour: Vec<Vec<[f64; 2]>> = Vec::new();
            let mut total = 0;
            for (a, b) in &pairs {
                if total >= n {
                    break;
                }
                if let Ok(path) = planner.plan(&grid, *a, *b) {
                    let take = path.points.len().min(n - total).max(2);
                    total += take;
                    tour.push(path.points[..take].to_vec());
                }
            }
            let smoothed: Vec<SmoothStatus> = tour
                .iter()
                .map(|l| smooth_on_map(l, &grid, &set).expect("smooths").status)
                .collect();
            let ok = smoothed
                .iter()
                .filter(|s| **s == SmoothStatus::Smoothed)
                .count();
            eprintln!(
                "smooth/on_map/length/{n}: {total} waypoints in {} legs, {ok} smoothed, statuses {smoothed:?}",
                tour.len()
            );
            group.bench_function(format!("length/{n}"), |b| {
                b.iter(|| {
                    tour.iter()
                        .map(|l| smooth_on_map(black_box(l), &grid, &set).map(|s| s.states.len()))
                        .collect::<Vec<_>>()
                })
            });
        }
        for (name, near_shelf) in [("scaling", false), ("scaling_shelf", true)] {
            use agv_controllers::planning::smoothing::smooth_on_map_observed;
            use agv_experiments::testing::{aisle_loop_corners, loop_tour};
            let corners = aisle_loop_corners(near_shelf);
            for n in [200usize, 1000, 5000] {
                let tour = loop_tour(&grid, &corners, n / 200).expect("the loop plans");
                let (mut solves, mut sqp) = (0usize, 0usize);
                let s = smooth_on_map_observed(&tour, &grid, &set, &mut |_, info| {
                    solves += 1;
                    sqp += info.iterations;
                })
                .expect("smooths");
                eprintln!(
                    "smooth/on_map/{name}/{n}: {} waypoints, {:?}, {} windows kept, {solves} corridor solves ({sqp} SQP iterations)",
                    tour.len(),
                    s.status,
                    s.window_objectives.len()
                );
                group.throughput(Throughput::Elements(tour.len() as u64));
                group.bench_function(format!("{name}/{n}"), |b| {
                    b.iter(|| smooth_on_map(black_box(&tour), &grid, &set).map(|s| s.states.len()))
                });
            }
        }
    }
    group.finish();
}

/// One 20 Hz tick of the hierarchy: an MPC solve and five RESO ticks with their 50 plant
/// RK4 steps, along the paper scenario (restarted at the end of the reference).
fn bench_hierarchy(c: &mut Criterion) {
    use agv_controllers::control::hierarchy::HIGH_TICK_S;
    use agv_experiments::table1::{plan_paper, ScenarioSettings};
    use agv_sim::hierarchy::{Hierarchy, HierarchySettings};
    use agv_sim::load::Load;
    let plan =
        plan_paper(&ScenarioSettings::plain().lag_aware()).expect("the paper scenario plans");
    let settings = HierarchySettings::with(Load::Payload { mass_kg: 0.0 }, 1);
    let mut h = Hierarchy::new(&plan.mpc_reference, &settings).expect("valid settings");
    let end = plan.mpc_reference.duration();
    let mut k = 0usize;
    c.bench_function("tick/hierarchy", |b| {
        b.iter(|| {
            if k as f64 * HIGH_TICK_S > end {
                h = Hierarchy::new(&plan.mpc_reference, &settings).expect("valid settings");
                k = 0;
            }
            let t = k as f64 * HIGH_TICK_S;
            k += 1;
            black_box(h.tick(t))
        })
    });
}

criterion_group!(
    benches,
    bench_astar,
    bench_plan_scaling,
    bench_inflate,
    bench_velocity,
    bench_smoothing,
    bench_smoothing_on_map,
    bench_hierarchy
);
criterion_main!(benches);

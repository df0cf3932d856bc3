//! Property: on random seeded grids A*'s cost equals that of an independent Dijkstra (same
//! moves: 8-connected, no corner cutting through blocked cells), A* finds a path exactly when
//! Dijkstra does, and the path it returns is valid and costs what it claims.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use agv_controllers::geometry::Pose;
use agv_controllers::planning::astar::{self, PlanError};
use agv_controllers::planning::map::{Cell, InflatedGrid, OccupancyGrid};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
    }
}

/// Textbook Dijkstra over the free cells (costs in cells), `None` when unreachable.
fn dijkstra(g: &InflatedGrid, s: Cell, t: Cell) -> Option<f64> {
    let (w, h) = (g.width() as i64, g.height() as i64);
    let free = |c: i64, r: i64| {
        c >= 0 && r >= 0 && c < w && r < h && g.is_free(Cell::new(c as usize, r as usize))
    };
    let mut dist = vec![f64::INFINITY; (w * h) as usize];
    let idx = |c: Cell| c.row * w as usize + c.col;
    let mut heap = BinaryHeap::new();
    dist[idx(s)] = 0.0;
    heap.push(Entry(0.0, idx(s)));
    while let Some(Entry(d, i)) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        if i == idx(t) {
            return Some(d);
        }
        let (c, r) = ((i as i64) % w, (i as i64) / w);
        for dc in -1..=1 {
            for dr in -1..=1 {
                if (dc, dr) == (0, 0) || !free(c + dc, r + dr) {
                    continue;
                }
                let diagonal = dc != 0 && dr != 0;
                if diagonal && !(free(c + dc, r) && free(c, r + dr)) {
                    continue;
                }
                let j = ((r + dr) * w + c + dc) as usize;
                let nd = d + if diagonal {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                if nd < dist[j] {
                    dist[j] = nd;
                    heap.push(Entry(nd, j));
                }
            }
        }
    }
    None
}

fn random_grid(seed: u64, w: usize, h: usize, density: f64, radius_cells: f64) -> InflatedGrid {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let data = (0..w * h)
        .map(|_| {
            let u: f64 = rng.random();
            if u < density * 0.8 {
                OccupancyGrid::OCCUPIED
            } else if u < density {
                OccupancyGrid::UNKNOWN
            } else {
                OccupancyGrid::FREE
            }
        })
        .collect();
    OccupancyGrid::new(w, h, 0.1, Pose::new(-1.0, 0.5, 0.0), data)
        .unwrap()
        .inflate(radius_cells * 0.1)
        .unwrap()
}

proptest! {
    // Failing cases are kept beside this file, in astar_property.proptest-regressions.
    #![proptest_config(ProptestConfig {
        cases: 400,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261225),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("proptest-regressions"))),
        ..ProptestConfig::default()
    })]

    #[test]
    fn astar_cost_equals_dijkstra(
        seed in any::<u64>(),
        w in 2usize..48,
        h in 2usize..48,
        density in 0.0f64..0.45,
        radius_cells in prop::sample::select(vec![0.0, 0.0, 1.0, 1.5]),
        picks in any::<(u64, u64)>(),
    ) {
        let g = random_grid(seed, w, h, density, radius_cells);
        let free: Vec<Cell> = (0..w * h).map(|i| g.grid().cell_of_index(i)).filter(|&c| g.is_free(c)).collect();
        prop_assume!(!free.is_empty());
        let s = free[(picks.0 % free.len() as u64) as usize];
        let t = free[(picks.1 % free.len() as u64) as usize];
        let (ps, pt) = (g.grid().cell_center(s), g.grid().cell_center(t));
        let reference = dijkstra(&g, s, t);
        match astar::plan(&g, Pose::new(ps[0], ps[1], 0.0), Pose::new(pt[0], pt[1], 0.0)) {
            Ok(path) => {
                let d = reference.expect("A* found a path Dijkstra did not");
                prop_assert!((path.cost_m / 0.1 - d).abs() <= 1e-9 * d.max(1.0), "A* {} vs Dijkstra {}", path.cost_m / 0.1, d);
                // The path: from s to t, free cells, unit moves, no corner cutting, cost as claimed.
                prop_assert_eq!(path.cells[0], s);
                prop_assert_eq!(*path.cells.last().unwrap(), t);
                let mut cost = 0.0;
                for p in path.cells.windows(2) {
                    let (dc, dr) = (p[1].col as i64 - p[0].col as i64, p[1].row as i64 - p[0].row as i64);
                    prop_assert!(dc.abs() <= 1 && dr.abs() <= 1 && (dc, dr) != (0, 0));
                    prop_assert!(g.is_free(p[1]));
                    if dc != 0 && dr != 0 {
                        prop_assert!(g.is_free(Cell::new(p[1].col, p[0].row)) && g.is_free(Cell::new(p[0].col, p[1].row)));
                        cost += std::f64::consts::SQRT_2;
                    } else {
                        cost += 1.0;
                    }
                }
                prop_assert!((cost - d).abs() <= 1e-9 * d.max(1.0));
                prop_assert!(g.check_polyline(&path.points).is_collision_free());
            }
            Err(PlanError::Unreachable { .. }) => prop_assert!(reference.is_none(), "Dijkstra found {:?}", reference),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

/// The generator covers both outcomes: over 300 seeded grids of the property's kind, count
/// the cases with a path (compared to Dijkstra) and without.
#[test]
fn random_grids_cover_paths_and_unreachable_goals() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let (mut found, mut unreachable) = (0, 0);
    for _ in 0..300 {
        let (w, h) = (rng.random_range(2..48), rng.random_range(2..48));
        let g = random_grid(
            rng.random(),
            w,
            h,
            rng.random_range(0.0..0.45),
            [0.0, 1.0, 1.5][rng.random_range(0..3)],
        );
        let free: Vec<Cell> = (0..w * h)
            .map(|i| g.grid().cell_of_index(i))
            .filter(|&c| g.is_free(c))
            .collect();
        if free.is_empty() {
            continue;
        }
        let (s, t) = (
            free[rng.random_range(0..free.len())],
            free[rng.random_range(0..free.len())],
        );
        let (ps, pt) = (g.grid().cell_center(s), g.grid().cell_center(t));
        match (
            astar::plan(
                &g,
                Pose::new(ps[0], ps[1], 0.0),
                Pose::new(pt[0], pt[1], 0.0),
            ),
            dijkstra(&g, s, t),
        ) {
            (Ok(p), Some(d)) => {
                assert!((p.cost_m / 0.1 - d).abs() <= 1e-9 * d.max(1.0));
                found += 1;
            }
            (Err(PlanError::Unreachable { .. }), None) => unreachable += 1,
            (a, b) => panic!("A* {a:?} vs Dijkstra {b:?}"),
        }
    }
    println!("{found} grids with a path (costs equal), {unreachable} without");
    assert!(found > 100 && unreachable > 20);
}

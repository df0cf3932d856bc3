//! Writes the inputs of the scaling benchmarks (`plan/scaling/N`, `smooth/on_map/scaling*/N`
//! in `benches/planning.rs`) as files for the CLI, not committed:
//!
//! * `shelf_N.yaml` + `shelf_N.pgm` (N = 400, 1000, 2200): `testing::shelf_map(N)`, for
//!   `agv plan --map shelf_N.yaml --start 0.465,0.465,0 --goal G,G,0` with
//!   G = 0.03 (N - 15.5);
//! * `loop_N.csv` and `loop_shelf_N.csv` (N = 200, 1000, 5000; N + 1 waypoints): the tours of
//!   `testing::loop_tour` on `../shared/maps/warehouse.yaml` inflated by 0.3 m, for
//!   `agv smooth --map ../shared/maps/warehouse.yaml --path loop_N.csv`.
//!
//! `cargo run --release --example scaling_inputs -- OUT_DIR` (default `/tmp/agv-scaling`).

use agv_controllers::planning::map::OccupancyGrid;
use agv_experiments::testing::{aisle_loop_corners, loop_tour, shelf_map};
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/tmp/agv-scaling".into()),
    );
    std::fs::create_dir_all(&dir)?;
    for n in [400usize, 1000, 2200] {
        shelf_map(n).save(
            dir.join(format!("shelf_{n}.yaml")),
            &format!("shelf_{n}.pgm"),
        )?;
    }
    let map = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/maps/warehouse.yaml");
    let grid = OccupancyGrid::load(map)?.inflate(0.3)?;
    for (name, near_shelf) in [("loop", false), ("loop_shelf", true)] {
        for n in [200usize, 1000, 5000] {
            let tour = loop_tour(&grid, &aisle_loop_corners(near_shelf), n / 200)?;
            let mut csv = String::from("x,y\n");
            for p in &tour {
                writeln!(csv, "{},{}", p[0], p[1])?;
            }
            std::fs::write(dir.join(format!("{name}_{n}.csv")), csv)?;
        }
    }
    println!("wrote {}", dir.display());
    Ok(())
}

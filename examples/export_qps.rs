//! Writes the engine's QPs for the competitors' scripts (`../shared/anchors/qp_bench.py
//! --input FILE` and `--sequence FILE`), not committed:
//!
//! * `tracking_H{10,20,40,80}.json`: the anchors' tracking QP condensed at each horizon
//!   (`tracking_H20.json` is `qp_data.json`'s QP), and `tracking_H*_corridor.json` with 4
//!   corridor rows per predicted state (dense after condensing);
//! * `corridor_window_K.json`: the QPs of the corridor windows of the paper's task on the
//!   built-in map (the last SQP iteration of each window), as the smoothing solves them;
//! * `tracking_sequence.json`: the QPs the tracking MPC solves by real-time iteration along
//!   `mpc_mpc` of the paper's scenario, seed 1, 400 ticks from 100 before the first corner.
//!
//! `cargo run --release --example export_qps -- OUT_DIR` (default `/tmp/agv-qps`).

use agv_controllers::planning::astar;
use agv_controllers::planning::smoothing::{smooth_on_map_observed, SmoothingSettings};
use agv_controllers::planning::warehouse::{paper_map, paper_poses, PAPER_INFLATION_M};
use agv_experiments::testing::{tracking_qp, tracking_sequence};
use agv_runtime::solver::{DenseQp, SolveStatus};
use serde_json::{json, Value};
use std::path::PathBuf;

/// Infinite bounds as large numbers (the scripts read plain numbers).
fn finite(x: f64) -> f64 {
    x.clamp(-1e20, 1e20)
}

fn to_json(d: &DenseQp) -> Value {
    let n = d.n;
    let p: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| d.p[j * n + i]).collect())
        .collect();
    json!({
        "P": p,
        "q": d.q,
        "c0": d.c0,
        "lb": d.lb.iter().map(|&x| finite(x)).collect::<Vec<_>>(),
        "ub": d.ub.iter().map(|&x| finite(x)).collect::<Vec<_>>(),
        "G": d.g,
        "h": d.h,
    })
}

fn write(dir: &std::path::Path, name: &str, v: &Value) -> std::io::Result<()> {
    std::fs::write(
        dir.join(name),
        serde_json::to_string(v).expect("finite numbers"),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/tmp/agv-qps".into()),
    );
    std::fs::create_dir_all(&dir)?;
    for h in [10, 20, 40, 80] {
        for corridor in [false, true] {
            let name = format!(
                "tracking_H{h}{}.json",
                if corridor { "_corridor" } else { "" }
            );
            write(&dir, &name, &to_json(&tracking_qp(h, corridor)))?;
        }
    }
    let grid = paper_map().inflate(PAPER_INFLATION_M)?;
    let mut windows = Vec::new();
    for leg in paper_poses().as_array().windows(2) {
        let path = astar::plan(&grid, leg[0], leg[1])?;
        smooth_on_map_observed(
            &path.points,
            &grid,
            &SmoothingSettings::default(),
            &mut |qp, info| {
                if info.status == SolveStatus::Solved {
                    windows.push(qp.inner().dense_qp());
                }
            },
        )?;
    }
    for (k, w) in windows.iter().enumerate() {
        write(&dir, &format!("corridor_window_{k}.json"), &to_json(w))?;
    }
    let seq = tracking_sequence(400, 100);
    let qps: Vec<Value> = seq.iter().map(to_json).collect();
    write(&dir, "tracking_sequence.json", &json!({ "qps": qps }))?;
    eprintln!(
        "wrote 8 tracking QPs, {} corridor windows and a sequence of {} QPs into {}",
        windows.len(),
        seq.len(),
        dir.display()
    );
    Ok(())
}

//! Issue 22, items 5 and 6: every subcommand's work is bounded. Long routes and large
//! batches are refused up front, naming the cap; the NMPC's iterative solvers stop at their
//! time cap.

use super::{agv, temp_dir};
use std::path::Path;

/// A `side_m` square maze at 0.5 m per cell: walls across every `spacing` cells with a gap
/// at alternate ends, so the route from the bottom to the top snakes through every corridor.
fn maze(dir: &Path, cells: usize, spacing: usize) -> String {
    let mut img = vec![254u8; cells * cells];
    for i in 0..cells {
        for (x, y) in [(i, 0), (i, cells - 1), (0, i), (cells - 1, i)] {
            img[y * cells + x] = 0;
        }
    }
    for (k, y) in (spacing..cells - 1).step_by(spacing).enumerate() {
        for x in 0..cells {
            let gap = if k % 2 == 0 { x >= cells - 9 } else { x <= 8 };
            img[y * cells + x] = if gap && x > 0 && x < cells - 1 {
                254
            } else {
                0
            };
        }
    }
    let mut pgm = format!("P5\n{cells} {cells}\n255\n").into_bytes();
    pgm.extend(img);
    std::fs::write(dir.join("maze.pgm"), pgm).unwrap();
    std::fs::write(
        dir.join("maze.yaml"),
        "image: maze.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let top = cells as f64 * 0.5 - 3.0;
    let scenario = format!(
        "name = \"maze\"\nseed = 1\n[map]\nfile = \"maze.yaml\"\ninflation_radius = 0.4\nrobot_radius = 0.3\n\
         [[waypoints]]\nx = 3.0\ny = 3.0\ntheta = 0.0\n[[waypoints]]\nx = 3.0\ny = {top}\ntheta = 0.0\n"
    );
    let f = dir.join("maze.toml");
    std::fs::write(&f, scenario).unwrap();
    f.to_string_lossy().into_owned()
}

#[test]
fn a_route_beyond_the_length_cap_is_refused_before_smoothing() {
    // 25 corridors of 100 m: about 2.5 km.
    let d = temp_dir("budget-long");
    let s = maze(&d, 200, 8);
    let out = d.join("out");
    for cmd in ["simulate", "sweep", "faults"] {
        let (code, _, err) = agv(&[cmd, "--scenario", &s, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 2, "{cmd}: {err}");
        assert!(err.contains("max_length_m = 2000 m"), "{cmd}: {err}");
    }
}

#[test]
fn batches_beyond_the_driving_cap_are_refused_up_front() {
    // 10 corridors of 100 m: a reference of about 2400 s.
    let d = temp_dir("budget-batch");
    let s = maze(&d, 200, 20);
    let out = d.join("out");
    let out = out.to_str().unwrap();
    let (code, _, err) = agv(&[
        "sweep",
        "--scenario",
        &s,
        "--seeds",
        "60",
        "--payloads",
        "0",
        "--disturbances",
        "0",
        "--out",
        out,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("60 runs x") && err.contains("at most 120000 s"),
        "{err}"
    );
    let (code, _, err) = agv(&["faults", "--scenario", &s, "--out", out]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("at most 120000 s"), "{err}");
    let (code, _, err) = agv(&["tune-baselines", "--scenario", &s]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("tuning runs") && err.contains("at most 350000 s"),
        "{err}"
    );
}

/// ADMM in an NMPC at H = 500 with a far input applied last ran 48 s; each QP now stops at
/// its share of the 10 s cap with `max_time`.
#[test]
fn the_nmpc_iterative_solvers_stop_at_their_time_cap() {
    use agv::cmd::nmpc::{parse_problem_text, solve, SOLVE_TIME_CAP_S};
    use agv::cmd::qp::QpSolverKind;
    let h = 500;
    let r: Vec<[f64; 3]> = (0..=h).map(|i| [0.02 * i as f64, 0.0, 0.0]).collect();
    let text = serde_json::json!({"z0": [0.01, 0, 0], "r": r, "u_ref": [0.4, 0.0], "dt": 0.05, "u_prev": [1e3, 0.0]}).to_string();
    let p = parse_problem_text(&text).expect("a valid problem");
    let t0 = std::time::Instant::now();
    let res = solve(&p, false, QpSolverKind::Admm).unwrap();
    let took = t0.elapsed().as_secs_f64();
    // A bound, not a speed target: the cap plus the SQP's own work between QPs.
    assert!(took < 2.0 * SOLVE_TIME_CAP_S, "{took} s, {:?}", res.info);
}

//! `agv simulate`: the JSON summary, the CSV logs, and exit code 2 for bad input.

use super::agv_command as agv;

#[test]
fn simulate_prints_table_one_and_writes_logs() {
    let dir = std::env::temp_dir().join(format!("agv-simulate-{}", std::process::id()));
    let out = agv()
        .args(["simulate", "--scenario", "paper", "--seed", "1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for group in ["schemes", "plain"] {
        for s in ["mpc_pid", "astar_mpc", "mpc_mpc"] {
            for k in ["e_max", "e_mean", "e_rmse"] {
                let x = v[group][s][k]
                    .as_f64()
                    .unwrap_or_else(|| panic!("{group}.{s}.{k}"));
                assert!(x.is_finite() && x >= 0.0);
            }
            assert_eq!(v[group][s]["limit_violations"], 0);
        }
    }
    let best = &v["schemes"]["mpc_mpc"];
    assert!(best["e_max"].as_f64().unwrap() < 0.028 && best["goals_reached"] == true);
    let csv = std::fs::read_to_string(dir.join("mpc_mpc.csv")).unwrap();
    assert!(csv.starts_with("t,x,y,theta,x_ref,y_ref,theta_ref,"));
    assert!(csv.lines().count() > 1000);
    for f in [
        "mpc_pid.csv",
        "astar_mpc.csv",
        "plain_mpc_mpc.csv",
        "astar_mpc_reference.csv",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_exits_2() {
    let out = agv()
        .args(["simulate", "--scenario", "mars", "--out", "/tmp/agv-never"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("mars"));
    let out = agv()
        .args(["simulate", "--seed", "x", "--out", "/tmp/agv-never"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// `agv simulate --fault`: a supervised run per load with the faults, its rows under `faults`
/// and every transition in `events.csv`; without `--fault` neither.
#[test]
fn simulate_with_faults_adds_the_supervised_runs() {
    let dir = std::env::temp_dir().join(format!("agv-simulate-faults-{}", std::process::id()));
    let out = agv()
        .args([
            "simulate",
            "--fault",
            "nan_pose@10,for=1",
            "--fault",
            "payload_step@30,kg=90",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["faults"].as_array().expect("faults");
    assert_eq!(rows.len(), 3, "{rows:?}");
    for r in rows {
        assert_eq!(r["outcome"], "goal_reached", "{r}");
        assert_eq!(r["stop_reason"], "pose_lost", "{r}");
        assert_eq!(r["collisions"], 0, "{r}");
        assert!(r["max_decel"].as_f64().unwrap() <= 0.5, "{r}");
    }
    let events = std::fs::read_to_string(dir.join("events.csv")).unwrap();
    assert!(events.starts_with("load,t,from,to,reason\n"), "{events}");
    assert!(events.contains(",stopped,tracking,cleared"), "{events}");
    let bad = agv()
        .args(["simulate", "--fault", "dropout@3,for=nan", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not a finite number"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scenario file's `[[faults]]` (scenarios/faults.toml: an obstacle, a dropout, a payload
/// step) in `agv simulate`'s supervised run: the obstacle stopped for and driven round.
#[test]
fn a_scenarios_faults_are_run_by_simulate() {
    let dir = std::env::temp_dir().join(format!("agv-simulate-sfaults-{}", std::process::id()));
    let out = agv()
        .args(["simulate", "--scenario", "scenarios/faults.toml", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["faults"].as_array().expect("faults");
    assert_eq!(rows.len(), 1, "the file's load: {rows:?}");
    let r = &rows[0];
    assert_eq!(r["outcome"], "goal_reached", "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
    assert_eq!(r["replans"], 1, "{r}");
    assert!(r["stop_clearance_m"].as_f64().unwrap() >= 0.3, "{r}");
    let events = std::fs::read_to_string(dir.join("events.csv")).unwrap();
    assert!(events.contains(",tracking,stopping,obstacle"), "{events}");
    assert!(events.contains(",degraded,stopping,pose_lost"), "{events}");
    let _ = std::fs::remove_dir_all(&dir);
}

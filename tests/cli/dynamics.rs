//! `agv dynamics`: the JSON it prints and its exit codes.

use serde_json::Value;

fn agv(args: &[&str]) -> std::process::Output {
    super::agv_command().args(args).output().expect("agv runs")
}

fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v
        .as_object()
        .expect("an object")
        .keys()
        .map(String::as_str)
        .collect();
    k.sort_unstable();
    k
}

#[test]
fn case_output_has_exactly_the_issues_keys() {
    for case in ["1", "2"] {
        let out = agv(&["dynamics", "--case", case]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        // The payload-adaptive b0 (the default) adds its final estimate.
        assert_eq!(
            keys(&v),
            ["inertia_estimate_kgm2", "mass_estimate_kg", "pid", "reso"]
        );
        let m = v["mass_estimate_kg"].as_f64().unwrap();
        let truth = if case == "1" { 30.0 } else { 120.0 };
        assert!((m / truth - 1.0).abs() <= 0.1, "case {case}: {m} kg");
        let paper = agv(&["dynamics", "--case", case, "--b0", "1"]);
        assert!(paper.status.success());
        let p: Value = serde_json::from_slice(&paper.stdout).unwrap();
        assert_eq!(keys(&p), ["pid", "reso"]);
        assert_eq!(keys(&v["reso"]), ["estimate_rmse", "omega", "v"]);
        assert_eq!(keys(&v["pid"]), ["omega", "v"]);
        for s in [
            &v["reso"]["v"],
            &v["reso"]["omega"],
            &v["pid"]["v"],
            &v["pid"]["omega"],
        ] {
            assert_eq!(keys(s), ["max", "rmse"]);
            assert!(s["rmse"].as_f64().unwrap() > 0.0);
            assert!(s["max"].as_f64().unwrap() >= s["rmse"].as_f64().unwrap());
        }
        assert_eq!(keys(&v["reso"]["estimate_rmse"]), ["d_omega", "d_v"]);
    }
}

#[test]
fn the_same_run_prints_the_same_figures() {
    let a = agv(&["dynamics", "--case", "2", "--seed", "5"]);
    let b = agv(&["dynamics", "--case", "2", "--seed", "5"]);
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn bad_arguments_exit_with_2() {
    let out = agv(&["dynamics", "--case", "3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--case"));
    assert_eq!(agv(&["dynamics"]).status.code(), Some(2));
    assert_eq!(
        agv(&["dynamics", "--case", "1", "--observer", "rk9"])
            .status
            .code(),
        Some(2)
    );
}

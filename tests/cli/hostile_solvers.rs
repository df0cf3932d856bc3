//! Issue 22's solver items on the command line: huge gradients (item 2), FISTA's NMPC far
//! outside the data's range (item 3), degenerate Hessians (item 12) and rows of zeros with a
//! rounding-level right-hand side (item 14).

use super::{agv, temp_dir};
use crate::common;
use serde_json::{json, Value};

/// A two-stage QP: `U = (v0, w0, v1, w1)`, the box `0 <= v <= 0.4`, `|w| <= 0.4`, the diamond
/// rows `v +- 0.8 w <= 0.6` per stage, `P = diag(p)`, plus `extra` rows of `G`.
fn qp(p: [f64; 4], q: [f64; 4], extra: &[(Vec<f64>, f64)]) -> Value {
    let mut pm = vec![vec![0.0; 4]; 4];
    for i in 0..4 {
        pm[i][i] = p[i];
    }
    let mut g = vec![
        vec![1.0, 0.8, 0.0, 0.0],
        vec![1.0, -0.8, 0.0, 0.0],
        vec![0.0, 0.0, 1.0, 0.8],
        vec![0.0, 0.0, 1.0, -0.8],
    ];
    let mut h = vec![0.6; 4];
    for (row, rhs) in extra {
        g.push(row.clone());
        h.push(*rhs);
    }
    json!({"P": pm, "q": q, "c0": 0.0, "lb": [0.0, -0.4, 0.0, -0.4], "ub": [0.4, 0.4, 0.4, 0.4], "G": g, "h": h})
}

fn run_qp(tag: &str, problem: &Value, solver: &str) -> (i32, Value, String) {
    let d = temp_dir(tag);
    let f = d.join("qp.json");
    std::fs::write(&f, problem.to_string()).unwrap();
    let (code, out, err) = agv(&["qp", "--problem", f.to_str().unwrap(), "--solver", solver]);
    let v = serde_json::from_str(&out).unwrap_or(Value::Null);
    (code, v, err)
}

/// The worst violation of the problem's bounds and rows at the printed `U`.
fn violation(problem: &Value, out: &Value) -> f64 {
    let u: Vec<f64> = out["U"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    let f = |k: &str| -> Vec<f64> {
        problem[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (lb, ub, h) = (f("lb"), f("ub"), f("h"));
    let mut worst = 0.0f64;
    for j in 0..u.len() {
        worst = worst.max(lb[j] - u[j]).max(u[j] - ub[j]);
    }
    for (r, row) in problem["G"].as_array().unwrap().iter().enumerate() {
        let a: f64 = row
            .as_array()
            .unwrap()
            .iter()
            .zip(&u)
            .map(|(x, y)| x.as_f64().unwrap() * y)
            .sum();
        worst = worst.max(a - h[r]);
    }
    worst
}

#[test]
fn huge_gradients_are_never_printed_solved_with_rows_broken() {
    for solver in ["dual", "active-set", "fista", "admm"] {
        for s in [1e20, -1e20, 1e50, -1e150] {
            let p = qp([1.0, 1.0, 1.0, 1.0], [s, -s, s, s], &[]);
            let (code, out, err) = run_qp(&format!("huge-{solver}-{s:e}"), &p, solver);
            assert_eq!(code, 0, "{solver} {s:e}: {err}");
            if out["status"] == "solved" {
                let v = violation(&p, &out);
                assert!(
                    v <= 1e-8,
                    "{solver} q = {s:e}: solved with a row broken by {v:e}"
                );
            }
        }
    }
    // The anchor QP of the issue, when ../shared is here: q = -1e20 broke a row by 0.12.
    let Some(shared) = common::shared_dir_or_skip("huge_gradients_on_the_anchor_qp") else {
        return;
    };
    let text = std::fs::read_to_string(shared.join("anchors/reference/qp_data.json")).unwrap();
    let mut p: Value = serde_json::from_str(&text).unwrap();
    for s in [1e20, -1e20, 1e50, -1e50, 1e150] {
        let n = p["q"].as_array().unwrap().len();
        p["q"] = json!(vec![s; n]);
        let (code, out, err) = run_qp(&format!("anchor-{s:e}"), &p, "dual");
        assert_eq!(code, 0, "{err}");
        let status = out["status"].as_str().unwrap();
        assert!(
            status == "solved" || status == "numerical_error",
            "{status}"
        );
        if status == "solved" {
            let v = violation(&p, &out);
            assert!(
                v <= 1e-8,
                "anchor q = {s:e}: solved with a row broken by {v:e}"
            );
        }
    }
}

#[test]
fn degenerate_hessians_are_refused_naming_the_defect() {
    let tiny = qp([1e-300; 4], [1.0, 0.0, 1.0, 0.0], &[]);
    let (code, _, err) = run_qp("tiny", &tiny, "dual");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("key `P`") && err.contains("too small"),
        "{err}"
    );
    let mut asym = qp([1.0; 4], [1.0, 0.0, 1.0, 0.0], &[]);
    asym["P"][0][1] = json!(0.5);
    for solver in ["dual", "fista"] {
        let (code, _, err) = run_qp(&format!("asym-{solver}"), &asym, solver);
        assert_eq!(code, 2, "{solver}: {err}");
        assert!(
            err.contains("key `P`") && err.contains("symmetric"),
            "{solver}: {err}"
        );
    }
}

#[test]
fn rows_of_zeros_are_judged_by_the_tolerance() {
    let zero = vec![0.0; 4];
    let ok = qp([1.0; 4], [-1.0, 0.0, -1.0, 0.0], &[(zero.clone(), -3e-17)]);
    for solver in ["dual", "active-set", "fista", "admm"] {
        let (code, out, err) = run_qp(&format!("zero-ok-{solver}"), &ok, solver);
        assert_eq!(code, 0, "{solver}: {err}");
        assert_eq!(out["status"], "solved", "{solver}: {out}");
    }
    let bad = qp([1.0; 4], [-1.0, 0.0, -1.0, 0.0], &[(zero, -1e-3)]);
    let (code, out, err) = run_qp("zero-bad", &bad, "dual");
    assert_eq!(code, 0, "a status, not a refusal: {err}");
    assert_eq!(out["status"], "infeasible");
    assert_eq!(out["infeasible_rows"], json!(["G[4]"]));
}

#[test]
fn fista_nmpc_far_outside_the_data_range_keeps_the_limits() {
    let d = temp_dir("nmpc-far");
    for (k, r1) in [[1e200, 0.0, 0.0], [1e200, -1e200, 0.0], [0.02, 1e150, 3.0]]
        .iter()
        .enumerate()
    {
        let problem = json!({"z0": [0.01, 0, 0], "r": [[0, 0, 0], r1, [0.04, 0, 0]], "u_ref": [0.4, 0.0], "dt": [0.05, 0.05]});
        let f = d.join(format!("far{k}.json"));
        std::fs::write(&f, problem.to_string()).unwrap();
        for rti in [false, true] {
            let mut args = vec![
                "nmpc",
                "--solver",
                "fista",
                "--problem",
                f.to_str().unwrap(),
            ];
            if rti {
                args.push("--rti");
            }
            let (code, out, err) = agv(&args);
            if code == 2 {
                // Refused as out of range: fine (exit 2 names the key).
                assert!(err.contains("key"), "{err}");
                continue;
            }
            assert_eq!(code, 0, "{err}");
            let v: Value = serde_json::from_str(&out).unwrap();
            for s in v["U"].as_array().unwrap() {
                let (a, b) = (s[0].as_f64().unwrap(), s[1].as_f64().unwrap());
                assert!(
                    (0.0..=0.4 + 1e-12).contains(&a) && b.abs() <= 0.4 + 1e-12,
                    "{s}"
                );
                assert!(
                    a + 0.8 * b.abs() <= 0.6 + 1e-12,
                    "r1 = {r1:?} rti {rti}: {s} breaks the diamond"
                );
            }
        }
    }
}

//! The anchor problems of ../shared/anchors/reference: our solvers reproduce DAQP's QP optimum
//! and IPOPT's NMPC optimum. Skips, saying so, where ../shared is absent.

mod common;

use agv::cmd::{nmpc, qp};

#[test]
fn qp_anchor_reproduces_daqp_objective() {
    let Some(shared) = common::shared_dir() else {
        eprintln!("SKIP qp_anchor_reproduces_daqp_objective: ../shared/anchors/reference is absent");
        return;
    };
    let path = shared.join("anchors/reference/qp_data.json");
    let r = qp::solve_file(&path, 1e-10, 20000).expect("solves");
    assert_eq!(r.info.status.as_str(), "solved");
    let data: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let j_star = data["J_star"].as_f64().unwrap();
    assert!((r.info.objective - 0.0381344869).abs() < 1e-8, "objective {}", r.info.objective);
    assert!((r.info.objective - j_star).abs() < 1e-10, "objective {} vs DAQP {j_star}", r.info.objective);
    let u_star: Vec<f64> = data["U_star_DAQP"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let err = r.u.iter().zip(&u_star).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(err < 1e-6, "inputs differ from DAQP's by {err}");
}

#[test]
fn nmpc_anchor_reproduces_ipopt_objective() {
    let Some(shared) = common::shared_dir() else {
        eprintln!("SKIP nmpc_anchor_reproduces_ipopt_objective: ../shared/anchors/reference is absent");
        return;
    };
    let path = shared.join("anchors/reference/tracking_nmpc_result.json");
    let p = nmpc::read_problem(&path).expect("reads");
    assert!(p.u_prev.is_none(), "the anchor has no u_prev");
    let r = nmpc::solve(&p, false).expect("solves");
    assert_eq!(r.info.status.as_str(), "solved");
    let rel = (r.info.objective - 0.0384907398) / 0.0384907398;
    assert!(rel.abs() < 1e-6, "J = {} is {rel:e} relative from IPOPT's", r.info.objective);
    let data: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let u_opt: Vec<f64> = data["U_opt"].as_array().unwrap().iter().flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap())).collect();
    let err = r.u.iter().flatten().zip(&u_opt).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    // IPOPT stops at its own tolerance; our optimum is at least as good and this close.
    assert!(err < 1e-3, "inputs differ from IPOPT's by {err}");
    assert!(r.info.objective <= 0.03849073985 * (1.0 + 1e-9));
    // The real-time iteration is one QP: close, not equal (one linearisation).
    let rti = nmpc::solve(&p, true).expect("solves");
    assert_eq!(rti.info.sqp_iterations, 1);
    assert!((rti.info.objective - r.info.objective).abs() / r.info.objective < 0.01);
}

#[test]
fn nmpc_with_u_prev_adds_the_anchoring_term() {
    let Some(shared) = common::shared_dir() else {
        eprintln!("SKIP nmpc_with_u_prev_adds_the_anchoring_term: ../shared/anchors/reference is absent");
        return;
    };
    let text = std::fs::read_to_string(shared.join("anchors/reference/tracking_nmpc_result.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["u_prev"] = serde_json::json!([0.0, 0.0]);
    let dir = std::env::temp_dir().join(format!("agv-anchor-uprev-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("p.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let p = nmpc::read_problem(&f).unwrap();
    let r = nmpc::solve(&p, false).unwrap();
    // Starting from rest costs more than the anchor's free start.
    assert!(r.info.objective > 0.0384907398 * 1.01, "J = {}", r.info.objective);
    assert!(r.u[0][0] < 0.4, "the first speed is pulled towards u_prev: {:?}", r.u[0]);
}

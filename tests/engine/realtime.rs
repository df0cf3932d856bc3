//! The real-time settings reach the accuracy the benchmarks claim: inputs within 1e-6 (max
//! norm) of a tightly solved reference, cold and warm along a receding-horizon sequence; and
//! our condensing of the anchor problem reproduces the anchors' P and q.

use agv_controllers::solvers::{paper_input_set, realtime_fista_settings, UnicycleFista20};
use agv_experiments::testing::TrackingFixture;
use agv_runtime::nmpc::unicycle_step;
use agv_runtime::solver::{FistaSettings, SolveStatus, WarmStart};

fn tight() -> FistaSettings {
    FistaSettings {
        eps_abs: 1e-12,
        max_iter: 100_000,
        ..FistaSettings::default()
    }
}

#[test]
fn realtime_settings_are_accurate_cold_and_warm() {
    let fx = TrackingFixture::new(20, 60);
    let set = paper_input_set(20);
    let w = UnicycleFista20::default_weights();
    let mut fast = UnicycleFista20::new(w, &set, realtime_fista_settings()).unwrap();
    let mut exact = UnicycleFista20::new(w, &set, tight()).unwrap();
    let u_ref = fx.u_ref();
    let mut z0 = fx.z0;
    let mut worst: f64 = 0.0;
    for k in 0..60 {
        let (a, b, c) = fx.linearised(k);
        let refs = fx.refs(k);
        for s in [&mut fast, &mut exact] {
            s.inner_mut().update_model_flat(&a, &b, &c).unwrap();
        }
        let warm = if k == 0 {
            WarmStart::Cold
        } else {
            WarmStart::Shifted
        };
        let info = fast.inner_mut().solve_flat(&z0, &refs, &u_ref, None, warm);
        let info_x = exact
            .inner_mut()
            .solve_flat(&z0, &refs, &u_ref, None, WarmStart::Cold);
        assert_eq!(info.status, SolveStatus::Solved, "step {k}: {info:?}");
        assert_eq!(info_x.status, SolveStatus::Solved);
        let err = fast
            .inner()
            .solution_flat()
            .iter()
            .zip(exact.inner().solution_flat())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        worst = worst.max(err);
        let u0 = fast.first_input();
        z0 = unicycle_step(&z0, &u0, fx.dt);
    }
    eprintln!("worst input error over the sequence: {worst:e}");
    assert!(worst <= 1e-6, "worst input error {worst:e}");
}

#[test]
fn condensing_reproduces_the_anchor_qp() {
    let Some(shared) = crate::common::shared_dir_or_skip("condensing_reproduces_the_anchor_qp")
    else {
        return;
    };
    let data: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(shared.join("anchors/reference/qp_data.json")).unwrap(),
    )
    .unwrap();
    let fx = TrackingFixture::new(20, 0);
    let mut s = UnicycleFista20::new(
        UnicycleFista20::default_weights(),
        &paper_input_set(20),
        tight(),
    )
    .unwrap();
    let (a, b, c) = fx.linearised(0);
    s.inner_mut().update_model_flat(&a, &b, &c).unwrap();
    let _ = s
        .inner_mut()
        .solve_flat(&fx.z0, &fx.refs(0), &fx.u_ref(), None, WarmStart::Cold);
    let p = s.inner().hessian();
    let mut err_p: f64 = 0.0;
    for (i, row) in data["P"].as_array().unwrap().iter().enumerate() {
        for (j, v) in row.as_array().unwrap().iter().enumerate() {
            err_p = err_p.max((p[j * 40 + i] - v.as_f64().unwrap()).abs());
        }
    }
    let err_q = s
        .inner()
        .linear_term()
        .iter()
        .zip(data["q"].as_array().unwrap())
        .map(|(x, y)| (x - y.as_f64().unwrap()).abs())
        .fold(0.0, f64::max);
    let c0 = data["c0"].as_f64().unwrap();
    assert!(err_p < 1e-9, "P differs from the anchors' by {err_p:e}");
    assert!(err_q < 1e-9, "q differs from the anchors' by {err_q:e}");
    assert!((s.inner().constant_term() - c0).abs() < 1e-9);
}

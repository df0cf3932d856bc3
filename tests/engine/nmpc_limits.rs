//! `agv nmpc` keeps the limits of its problem in every mode and with every solver: random
//! input references (far outside the limits too), inputs applied last and limits (reversing
//! included), SQP and RTI, the generated H = 20 solvers and the run-time ones.

use agv::cmd::nmpc::{anchor_weights, solve, Problem};
use agv::cmd::qp::QpSolverKind;
use agv_experiments::testing::TrackingFixture;
use agv_runtime::limits::KinematicLimits;
use proptest::prelude::*;

fn problem(
    h: usize,
    u_ref: [f64; 2],
    u_prev: Option<[f64; 2]>,
    limits: KinematicLimits,
) -> Problem {
    let fx = TrackingFixture::new(h, 0);
    let mut weights = anchor_weights();
    weights.rate_from_previous = u_prev.is_some();
    Problem {
        z0: fx.z0,
        refs: fx.refs(0),
        u_ref: (0..h).flat_map(|_| u_ref).collect(),
        dt: vec![fx.dt; h],
        u_prev,
        weights,
        limits,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::default() })]

    #[test]
    fn nmpc_keeps_its_limits(
        v_ref in -1.5f64..1.5, w_ref in -1.5f64..1.5,
        prev in proptest::option::of((-1.0f64..1.0, -1.0f64..1.0)),
        v_min in prop_oneof![Just(0.0), -0.5f64..0.0],
        v_max in 0.05f64..1.0, w_max in 0.05f64..1.0, k_vw in 0.0f64..1.5, v_lim in 0.05f64..1.0,
        rti in any::<bool>(),
        solver in prop_oneof![Just(QpSolverKind::Dual), Just(QpSolverKind::ActiveSet), Just(QpSolverKind::Fista), Just(QpSolverKind::Admm)],
        twenty in any::<bool>(),
    ) {
        let limits = KinematicLimits { v_min, v_max, w_max, k_vw, v_lim };
        let h = if twenty { 20 } else { 7 };
        let p = problem(h, [v_ref, w_ref], prev.map(|(a, b)| [a, b]), limits);
        let r = solve(&p, rti, solver).expect("valid limits");
        for (i, u) in r.u.iter().enumerate() {
            prop_assert!(u[0].is_finite() && u[1].is_finite(), "stage {} not finite: {:?} ({:?})", i, u, r.info);
            prop_assert!(limits.contains(u[0], u[1], 1e-9), "stage {}: {:?} outside {:?} ({:?}, {:?}, rti {})", i, u, limits, r.info.status, solver, rti);
        }
    }
}

/// Issue 22, item 3: far outside the data's range (an input applied last of 1e160, a
/// reference of 1e200) every solver keeps the limits in every status; FISTA's projection
/// once compared squared distances that overflow and left the box corner (0.4, -0.4).
#[test]
fn far_out_data_keeps_the_limits_for_every_solver() {
    let limits = KinematicLimits::default();
    for solver in [
        QpSolverKind::Dual,
        QpSolverKind::ActiveSet,
        QpSolverKind::Fista,
        QpSolverKind::Admm,
    ] {
        for rti in [false, true] {
            for case in 0..3 {
                let mut p = problem(7, [0.4, 0.0], Some([1e160, -1e160]), limits);
                match case {
                    0 => {}
                    1 => p.refs[3] = 1e200,
                    _ => {
                        p.u_prev = None;
                        p.refs[4] = -1e200;
                    }
                }
                let r = solve(&p, rti, solver).expect("valid limits");
                for u in &r.u {
                    assert!(
                        limits.contains(u[0], u[1], 1e-12),
                        "{solver:?} rti {rti} case {case}: {u:?} outside ({:?})",
                        r.info.status
                    );
                }
            }
        }
    }
}

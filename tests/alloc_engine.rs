//! No heap allocation in `update_model` + `solve` after construction: 1000 cycles of the
//! generated FISTA, ADMM and dual active-set solvers (with state rows) and of the NMPC on
//! FISTA, the dual and the primal active set, under a
//! counting allocator (per thread, `tests/common/counting.rs`).

use agv_controllers::solvers::{
    UnicycleActiveSet20, UnicycleCorridorAdmm20, UnicycleCorridorDual20, UnicycleDual20,
    UnicycleFista20,
};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::nmpc::{Nmpc, NmpcSettings};
use agv_runtime::solver::{
    ActiveSetSettings, AdmmSettings, DualSettings, FistaSettings, InputSet, WarmStart,
};
#[path = "common/counting.rs"]
mod counting;
use counting::allocations;

const H: usize = 20;

/// `(A, B, c)` of a slowly turning unicycle.
type Model = ([[[f64; 3]; 3]; H], [[[f64; 2]; 3]; H], [[f64; 3]; H]);

fn model(k: usize) -> Model {
    let mut a = [[[0.0; 3]; 3]; H];
    let mut b = [[[0.0; 2]; 3]; H];
    let mut c = [[0.0; 3]; H];
    for i in 0..H {
        let th = 0.01 * (i + k) as f64;
        let (s, co) = th.sin_cos();
        a[i] = [
            [1.0, 0.0, -0.02 * s],
            [0.0, 1.0, 0.02 * co],
            [0.0, 0.0, 1.0],
        ];
        b[i] = [[0.05 * co, 0.0], [0.05 * s, 0.0], [0.0, 0.05]];
        c[i] = [0.02 * th * s, -0.02 * th * co, 0.0];
    }
    (a, b, c)
}

#[test]
fn no_allocation_in_update_and_solve() {
    let limits = KinematicLimits::default();
    let set = InputSet::from_limits(H, &limits);
    let mut fista = UnicycleFista20::new(
        UnicycleFista20::default_weights(),
        &set,
        FistaSettings::default(),
    )
    .unwrap();
    let mut admm = UnicycleCorridorAdmm20::new(
        UnicycleCorridorAdmm20::default_weights(),
        &set,
        AdmmSettings {
            max_iter: 200,
            ..AdmmSettings::default()
        },
    )
    .unwrap();
    let rows = [[
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
    ]; H];
    let mut nmpc = Nmpc::new(
        UnicycleFista20::new(
            UnicycleFista20::default_weights(),
            &set,
            FistaSettings::default(),
        )
        .unwrap(),
        NmpcSettings::default(),
    )
    .unwrap();
    // The smoothing windows' solver: exact-Hessian SQP on the active-set QP.
    let mut nmpc_as = Nmpc::new(
        UnicycleActiveSet20::new(
            UnicycleActiveSet20::default_weights(),
            &set,
            ActiveSetSettings::default(),
        )
        .unwrap(),
        NmpcSettings {
            exact_hessian: true,
            obj_tol: 1e-10,
            ..NmpcSettings::default()
        },
    )
    .unwrap();
    // The dual active set with corridor rows, and the NMPC on it (RTI and SQP).
    let mut dual = UnicycleCorridorDual20::new(
        UnicycleCorridorDual20::default_weights(),
        &set,
        DualSettings::default(),
    )
    .unwrap();
    let mut nmpc_dual = Nmpc::new(
        UnicycleDual20::new(
            UnicycleDual20::default_weights(),
            &set,
            DualSettings::default(),
        )
        .unwrap(),
        NmpcSettings::default(),
    )
    .unwrap();
    let refs: [[f64; 3]; H] =
        std::array::from_fn(|i| [0.02 * (i + 1) as f64, 0.001 * i as f64, 0.01 * i as f64]);
    let u_ref = [[0.4, 0.25]; H];
    let refs_flat: Vec<f64> = refs.as_flattened().to_vec();
    let u_ref_flat: Vec<f64> = u_ref.as_flattened().to_vec();
    let dt = vec![0.05; H];
    let before = allocations();
    for k in 0..1000 {
        let (a, b, c) = model(k);
        fista.update_model(&a, &b, &c).unwrap();
        let warm = if k % 2 == 0 {
            WarmStart::Shifted
        } else {
            WarmStart::Cold
        };
        let info = fista.solve(&[0.05, -0.03, 0.05], &refs, &u_ref, Some(&[0.3, 0.1]), warm);
        assert!(info.objective.is_finite());
        let bounds = [[1.0 + 0.001 * k as f64, 1.0, 1.0, 1.0]; H];
        admm.set_state_rows(&rows, &bounds).unwrap();
        admm.update_model(&a, &b, &c).unwrap();
        let info = admm.solve(
            &[0.05, -0.03, 0.05],
            &refs,
            &u_ref,
            None,
            WarmStart::Previous,
        );
        assert!(info.objective.is_finite());
        dual.set_state_rows(&rows, &bounds).unwrap();
        dual.update_model(&a, &b, &c).unwrap();
        let warm = match k % 4 {
            0 => WarmStart::Cold,
            1 => WarmStart::Previous,
            2 => WarmStart::Shifted,
            _ => WarmStart::Given(&u_ref_flat),
        };
        let info = dual.solve(&[0.05, -0.03, 0.05], &refs, &u_ref, None, warm);
        assert!(info.objective.is_finite(), "{info:?}");
        let _ = dual.inner_mut().kkt_certificate();
        if k % 10 == 0 {
            let start = if k % 20 == 0 {
                WarmStart::Shifted
            } else {
                WarmStart::Given(&u_ref_flat)
            };
            let info = nmpc_dual.solve(
                &[0.05, -0.03, 0.05],
                &refs_flat,
                &u_ref_flat,
                &dt,
                None,
                start,
            );
            assert!(info.objective.is_finite());
            let info = nmpc.solve(
                &[0.05, -0.03, 0.05],
                &refs_flat,
                &u_ref_flat,
                &dt,
                None,
                WarmStart::Shifted,
            );
            assert!(info.objective.is_finite());
            let start = if k % 20 == 0 {
                WarmStart::Cold
            } else {
                WarmStart::Given(&u_ref_flat)
            };
            let info = nmpc_as.solve(
                &[0.05, -0.03, 0.05],
                &refs_flat,
                &u_ref_flat,
                &dt,
                None,
                start,
            );
            assert!(info.objective.is_finite());
        }
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} heap allocations in 1000 update + solve cycles",
        after - before
    );
}

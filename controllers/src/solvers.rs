//! The generated solvers used by both MPC problems of the paper (`equ:MPC` for smoothing,
//! `equ:MPC_new` for tracking): unicycle, `u = (v, w)`, the diamond of `equ:constraint_new` as
//! two rows per stage, the paper's weights `Q = diag(1, 1, 0.01)`, `R = diag(0.5, 0.023)`,
//! `S = diag(0.1, 0.05)`.

use mpc_codegen::condensed_mpc;

/// The dual active set, horizon 20: the tracking MPC and the smoothing windows without
/// corridors (exact KKT points).
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = dual, input_rows = 2,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleDual20;

/// The dual active set, horizon 20, with 4 corridor rows per stage on the position: the
/// smoothing windows that must stay in free space.
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = dual, input_rows = 2, state_rows = 4,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleCorridorDual20;

/// FISTA, horizon 20: the tracking MPC and the smoothing windows without corridors.
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, input_rows = 2,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleFista20;

/// The primal active set, horizon 20: the smoothing windows without corridors, solved to a
/// KKT point of every QP (exact-Hessian SQP).
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = active_set, input_rows = 2,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleActiveSet20;

/// ADMM, horizon 20, with 4 corridor rows per stage on the position: the smoothing windows
/// that must stay in free space.
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = admm, input_rows = 2, state_rows = 4,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleCorridorAdmm20;

/// ADMM, horizon 20, without state rows (the same problem as [`UnicycleFista20`]).
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = admm, input_rows = 2,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleAdmm20;

use agv_runtime::limits::KinematicLimits;
use agv_runtime::solver::{AdmmSettings, DualSettings, FistaSettings, InputSet};

/// Dual active-set settings for the real-time loop and the planners: the defaults (exact
/// KKT points, an iteration cap of 1000) without timing or a time cap, so that the same
/// inputs give the same run.
pub fn realtime_dual_settings() -> DualSettings<f64> {
    DualSettings {
        measure_time: false,
        time_limit: 0.0,
        ..DualSettings::default()
    }
}

/// FISTA settings for the real-time loop: a step tolerance that returns inputs within 1e-6
/// (max norm) of the optimum on the tracking QP (checked in `tests/engine/realtime.rs`), and
/// an iteration cap instead of a time cap, so that the same inputs give the same run.
pub fn realtime_fista_settings() -> FistaSettings {
    FistaSettings {
        eps_abs: 1e-8,
        max_iter: 500,
        measure_time: false,
        ..FistaSettings::default()
    }
}

/// ADMM settings for the real-time loop (smoothing windows with corridor rows).
pub fn realtime_admm_settings() -> AdmmSettings {
    AdmmSettings {
        eps_abs: 1e-7,
        eps_rel: 1e-7,
        max_iter: 2000,
        measure_time: false,
        ..AdmmSettings::default()
    }
}

/// The input set of the paper's limits for `horizon` stages.
pub fn paper_input_set(horizon: usize) -> InputSet<2> {
    InputSet::from_limits(horizon, &KinematicLimits::default())
}

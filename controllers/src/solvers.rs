//! The generated solvers used by both MPC problems of the paper (`equ:MPC` for smoothing,
//! `equ:MPC_new` for tracking): unicycle, `u = (v, w)`, the diamond of `equ:constraint_new` as
//! two rows per stage, the paper's weights `Q = diag(1, 1, 0.01)`, `R = diag(0.5, 0.023)`,
//! `S = diag(0.1, 0.05)`.

use mpc_codegen::condensed_mpc;

/// FISTA, horizon 20: the tracking MPC and the smoothing windows without corridors.
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, input_rows = 2,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleFista20;

/// ADMM, horizon 20, with 4 corridor rows per stage on the position: the smoothing windows
/// that must stay in free space.
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = admm, input_rows = 2, state_rows = 4,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleCorridorAdmm20;

/// ADMM, horizon 20, without state rows (the same problem as [`UnicycleFista20`]).
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = admm, input_rows = 2,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct UnicycleAdmm20;

//! # agv-runtime
//!
//! The engine of the agv controller stack: the condensed MPC solvers, the NMPC driver, the
//! RESO low level and the vehicle's types. The simulated plant they are proved on lives in
//! `agv-sim`, which depends on this crate.
//!
//! The solvers' problem, for `x_{i+1} = A_i x_i + B_i u_i + c_i` and the stacked inputs
//! `U = (u_0, ..., u_{H-1})`:
//!
//! ```text
//! min 0.5 U' P U + q' U + c0   s.t.  lb_i <= u_i <= ub_i,  G_i u_i <= h_i,  F_i x_i <= f_i
//! ```
//!
//! The `mpc-codegen` proc-macro emits horizon-specialised wrappers around these kernels, with
//! their storage sized at compile time.
//!
//! ## Modules
//! | module | what it holds | `no_std` |
//! |---|---|---|
//! | [`solver`] | one condensed-problem core ([`solver::QpSolver`]: condensing, input sets, state rows, raw QPs, warm starts) and one part per algorithm (FISTA, primal active set, ADMM) | yes, but ADMM (faer) |
//! | [`nmpc`] | the unicycle NMPC by Gauss-Newton SQP or real-time iteration on any [`solver::LtvQp`] | yes |
//! | [`observer`] | the RESO channel, the two-channel RESO controller and `sat_eps` | yes |
//! | [`limits`] | the kinematic limits shared by planners, MPC and controllers | yes |
//! | [`real`] | the scalar trait ([`real::Real`]: `f64`, `f32`) | yes |
//! | [`setting`] | the one shape of a bad setting ([`setting::BadSetting`]) | yes |
//! | [`clock`] | clocks for time caps without `std` | yes |
//! | [`vehicle`] | the vehicle's parameters, payload, actuation and wheel inputs: the types a controller names | yes |
//!
//! ## From the paper's equations to the code
//! | label (paper source) | what | where |
//! |---|---|---|
//! | `eq2`, `eq3` | a first-order channel and its total uncertainty | [`observer::ResoChannel`] |
//! | `eq4`, `eq5` | the RESO and its estimate | [`observer::ResoChannel`] |
//! | `eq6`, `eq7` | the control law with `sat_eps` | [`observer::ResoChannel`], [`observer::sat_eps`] |
//! | `eq18`, `eq19` | the AGV's two observers (`v`, `omega`) | [`observer::ResoController`] |
//! | `eq20`, `eq21` | the AGV's two control laws | [`observer::ResoController`] |
//! | `eq22` | the wheel-torque split | [`observer::ResoController`] |
//! | `equ:cost` | the stage costs (no factor 1/2) | [`solver`] (`Condenser`) |
//! | `equ:MPC`, `equ:model_trajectory` | the smoothing MPC on the unicycle | [`nmpc`] |
//! | `equ:MPC_new`, `equ:MPC_state_transition_new` | the tracking MPC on the timed reference | [`nmpc`] |
//! | `equ:constraint_new` | the box and the diamond `|v| + l_w c_v |w| <= v_max` | [`limits`], [`solver::limit_rows`] |
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod ad;
pub mod clock;
pub mod limits;
pub mod nmpc;
pub mod observer;
pub mod real;
pub mod setting;
pub mod solver;
pub mod vehicle;

/// Items the generated code names by absolute path. Not part of the public API.
#[doc(hidden)]
pub mod __private {
    pub use crate::real::Real;
    pub use crate::solver::layout;
    pub use crate::solver::*;
}

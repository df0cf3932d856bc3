//! Condensed linear-time-varying MPC.
//!
//! The problem, for stages `i = 0..H-1` and a horizon `H`:
//!
//! ```text
//! x_{i+1} = A_i x_i + B_i u_i + c_i,            x_0 given
//! J = sum_{i=1..H} (x_i - r_i)' Q_i (x_i - r_i)
//!   + sum_{i=0..H-1} (u_i - ur_i)' R_i (u_i - ur_i)
//!   + sum_{i=0..H-2} (u_{i+1} - u_i)' S_i (u_{i+1} - u_i)
//!   [+ (u_0 - u_prev)' S (u_0 - u_prev)]
//! s.t. lb_i <= u_i <= ub_i,  G_i u_i <= h_i,  F_i x_i <= f_i
//! ```
//!
//! Eliminating the states gives the condensed QP `min 0.5 U'PU + q'U + c0` over the stacked
//! inputs `U = (u_0, ..., u_{H-1})`; `J(U) = 0.5 U'PU + q'U + c0` exactly (no factor 1/2 in the
//! stage costs, as in `equ:cost`). [`Condenser`] builds `P` once per model update by a backward
//! block recursion (the left-hand side) and `q`, `c0` every solve (the right-hand side).
//! [`FistaQp`], [`AdmmQp`] and [`ActiveSetQp`] solve it.
#![allow(non_snake_case)]

mod active_set;
mod admm;
mod condense;
mod error;
mod fista;
mod kernels;
mod problem;
mod project;
mod settings;
mod status;
mod traits;

pub use active_set::{ActiveSetQp, ActiveSetSettings};
pub use admm::AdmmQp;
pub use condense::{dense_reference, Condenser};
pub use error::SetupError;
pub use fista::FistaQp;
pub use kernels::{quad_form, symv};
pub use problem::{InputSet, Weights};
pub use project::StagePolygon;
pub use settings::{AdmmSettings, FistaSettings};
pub use status::{SolveInfo, SolveStatus, WarmStart};
pub use traits::LtvQp;

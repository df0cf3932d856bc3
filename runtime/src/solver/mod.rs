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
//!
//! One core ([`QpSolver`], `core.rs`) holds the condensed problem; each algorithm is an
//! [`Algorithm`]: [`Dual`] (the dual active set, the default), [`Fista`] (projected
//! accelerated gradient), [`ActiveSet`] (primal active set), and with `std` [`Admm`] (OSQP's splitting, factorised by faer). Everything but ADMM
//! is generic over the scalar ([`Real`](crate::real::Real): `f64`, `f32`) and builds without
//! `std`; storage is one buffer of scalars and one of indices, vectors on the host or arrays
//! sized at compile time ([`Buffer`]).
#![allow(non_snake_case)]

pub mod active_set;
#[cfg(feature = "std")]
pub mod admm;
mod condense;
mod core;
mod dims;
pub mod dual;
mod error;
pub mod fista;
mod kernels;
mod problem;
mod project;
mod settings;
mod status;
mod traits;

#[cfg(feature = "std")]
pub use self::core::DenseQp;
pub use self::core::{check_symmetric, start_point, storage_len, Algorithm, Ctx, Inputs, QpSolver};
pub use active_set::{ActiveSet, ActiveSetQp};
#[cfg(feature = "std")]
pub use admm::{Admm, AdmmQp};
#[cfg(feature = "std")]
pub use condense::dense_reference;
pub use condense::Condenser;
pub use dims::{Buffer, DefaultBuffer, Dims};
pub use dual::{Dual, DualQpSolver, DualSettings};
pub use error::{HessianDefect, InputConflict, SetupError, WeightDefect};
pub use fista::{Fista, FistaQp};
pub use kernels::{inf_norm, quad_form, symv};
#[cfg(feature = "std")]
pub use problem::InputSet;
pub use problem::{limit_rows, InputLimits, StageScales, Weights};
pub use project::{zero_row_tol, StageSet};
pub use settings::{ActiveSetSettings, AdmmSettings, FistaSettings, SolverSettings};
pub use status::{Iterate, SolveInfo, SolveStatus, WarmStart};
pub use traits::LtvQp;

/// Storage lengths of each algorithm, as `const fn`s for solvers sized at compile time.
pub mod layout {
    pub use super::active_set::{index_len as active_set_index_len, storage_len as active_set_len};
    #[cfg(feature = "std")]
    pub use super::admm::storage_len as admm_len;
    pub use super::dual::{index_len as dual_index_len, storage_len as dual_len};
    pub use super::fista::storage_len as fista_len;
}

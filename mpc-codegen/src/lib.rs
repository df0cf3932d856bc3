//! # mpc-codegen
//!
//! `#[condensed_mpc(...)]` turns a unit struct into a horizon-specialised, allocation-free
//! condensed MPC solver for
//!
//! ```text
//! min  sum_{i=1..H} (x_i - r_i)' Q (x_i - r_i) + sum_{i=0..H-1} (u_i - ur_i)' R (u_i - ur_i)
//!    + sum_{i=0..H-2} (u_{i+1} - u_i)' S (u_{i+1} - u_i)
//! s.t. x_{i+1} = A_i x_i + B_i u_i + c_i,  lb <= u_i <= ub,  G u_i <= h,  F_i x_i <= f_i
//! ```
//!
//! The dimensions become literals and fixed-size array arguments, so a wrong dimension is a
//! compile error; the numerics live in `agv_runtime::solver`, which the generated code names by
//! absolute path.
//!
//! ```ignore
//! use mpc_codegen::condensed_mpc;
//! /// Tracking MPC: unicycle, 20 steps, the diamond of `equ:constraint_new` as two rows.
//! #[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = dual, input_rows = 2,
//!                 q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
//! pub struct TrackingQp;
//! ```
//!
//! ## Keys
//! | key | value | example |
//! |---|---|---|
//! | `states` | integer >= 1, required | `states = 3` |
//! | `inputs` | integer >= 1, required | `inputs = 2` |
//! | `horizon` | integer >= 1, required | `horizon = 20` |
//! | `solver` | `dual` (the dual active set: exact, the default of the tools), `fista`, `admm` or `active_set` (primal), required | `solver = dual` |
//! | `scalar` | `f64` or `f32` (not with `admm`), default `f64` | `scalar = f32` |
//! | `input_rows` | linear rows per stage on that stage's inputs (needs `inputs = 2`), default 0 | `input_rows = 2` |
//! | `state_rows` | linear state rows per stage `F_i x_i <= f_i` (needs `solver = dual` or `admm`), default 0 | `state_rows = 4` |
//! | `cost` | `diagonal` (weights given as diagonals) or `full` (as matrices), default `diagonal` | `cost = full` |
//! | `q` | state weight, default identity (`[a, b, ..]` or `[x; n]`, literals) | `q = [1.0, 1.0, 0.01]`, `[1.0; 3]` |
//! | `qf` | terminal weight, default `q` | `qf = [10.0, 10.0, 0.1]` |
//! | `r` | input weight, positive definite, default identity | `r = [0.5, 0.023]` |
//! | `s` | input-increment weight, default zero | `s = [[0.1, 0.0], [0.0, 0.05]]` with `cost = full` |
//! | `rate_from_previous` | weigh `u_0 - u_prev` by `S`, default `false` | `rate_from_previous = true` |
#![deny(missing_docs)]

mod emit;
mod model;
mod parse;

use proc_macro::TokenStream;

/// Generates a condensed MPC solver from a unit struct; see the crate documentation for keys.
#[proc_macro_attribute]
pub fn condensed_mpc(attr: TokenStream, item: TokenStream) -> TokenStream {
    let attr = proc_macro2::TokenStream::from(attr);
    let item = proc_macro2::TokenStream::from(item);
    match parse::parse(attr, item).and_then(model::validate) {
        Ok(spec) => emit::emit(&spec).into(),
        Err(e) => e.into_compile_error().into(),
    }
}

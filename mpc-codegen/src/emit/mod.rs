//! Emit: the validated spec into the struct, its consts and its typed API.

mod admm;
mod condense;
mod fista;

use crate::model::{Solver, Spec};
use proc_macro2::TokenStream;
use quote::quote;

fn matrix(m: &[Vec<f64>]) -> TokenStream {
    let rows = m.iter().map(|r| quote! { [#(#r),*] });
    quote! { [#(#rows),*] }
}

pub fn emit(spec: &Spec) -> TokenStream {
    let Spec {
        item,
        nx,
        nu,
        horizon,
        input_rows,
        state_rows,
        ..
    } = spec;
    let (vis, name, attrs) = (&item.vis, &item.ident, &item.attrs);
    let nz = nu * horizon;
    let inner_ty = match spec.solver {
        Solver::Fista => quote! { ::agv_runtime::__private::FistaQp<#nx, #nu> },
        Solver::Admm => quote! { ::agv_runtime::__private::AdmmQp<#nx, #nu> },
    };
    let (q, qf, r, s) = (
        matrix(&spec.q),
        matrix(&spec.qf),
        matrix(&spec.r),
        matrix(&spec.s),
    );
    let rate = spec.rate_from_previous;
    let ctor = match spec.solver {
        Solver::Fista => fista::constructor(spec),
        Solver::Admm => admm::constructor(spec),
    };
    let model_api = condense::model_api(spec);
    let extra = match spec.solver {
        Solver::Fista => TokenStream::new(),
        Solver::Admm => admm::state_row_api(spec),
    };
    let solver_name = match spec.solver {
        Solver::Fista => "FISTA",
        Solver::Admm => "ADMM",
    };
    let doc = format!("Generated {solver_name} condensed MPC solver: {nx} states, {nu} inputs, horizon {horizon}, {input_rows} input rows and {state_rows} state rows per stage.");
    quote! {
        #(#attrs)*
        #[doc = ""]
        #[doc = #doc]
        #vis struct #name {
            inner: #inner_ty,
        }

        impl #name {
            /// Number of states.
            pub const NX: usize = #nx;
            /// Number of inputs.
            pub const NU: usize = #nu;
            /// Horizon.
            pub const HORIZON: usize = #horizon;
            /// Number of decision variables `NU * HORIZON`.
            pub const NZ: usize = #nz;
            /// Linear input rows per stage.
            pub const INPUT_ROWS: usize = #input_rows;
            /// Linear state rows per stage.
            pub const STATE_ROWS: usize = #state_rows;

            /// The weights given to the macro (`q`, `qf`, `r`, `s`, `rate_from_previous`).
            pub fn default_weights() -> ::agv_runtime::__private::Weights<#nx, #nu> {
                ::agv_runtime::__private::Weights { q: #q, qf: #qf, r: #r, s: #s, rate_from_previous: #rate }
            }

            #ctor
            #model_api
            #extra

            /// The underlying run-time solver.
            pub fn inner(&self) -> &#inner_ty {
                &self.inner
            }

            /// The underlying run-time solver, by value.
            pub fn into_inner(self) -> #inner_ty {
                self.inner
            }

            /// The underlying run-time solver, mutably.
            pub fn inner_mut(&mut self) -> &mut #inner_ty {
                &mut self.inner
            }
        }

        impl ::agv_runtime::__private::LtvQp<#nx, #nu> for #name {
            fn horizon(&self) -> usize {
                #horizon
            }
            fn condenser(&self) -> &::agv_runtime::__private::Condenser<#nx, #nu> {
                self.inner.condenser()
            }
            fn set_stage_scales(&mut self, q: &[f64], r: &[f64], s: &[f64]) -> ::core::result::Result<(), ::agv_runtime::__private::SetupError> {
                self.inner.condenser_mut().set_stage_scales(q, r, s)
            }
            fn update_model(&mut self, a: &[f64], b: &[f64], c: &[f64]) -> ::core::result::Result<(), ::agv_runtime::__private::SetupError> {
                self.inner.update_model(a, b, c)
            }
            fn update_model_with_hessian(&mut self, a: &[f64], b: &[f64], c: &[f64], extra: &[f64], u_lin: &[f64]) -> ::core::result::Result<(), ::agv_runtime::__private::SetupError> {
                self.inner.update_model_with_hessian(a, b, c, extra, u_lin)
            }
            fn solve(&mut self, x0: &[f64], refs: &[f64], u_ref: &[f64], u_prev: ::core::option::Option<&[f64]>, warm: ::agv_runtime::__private::WarmStart) -> ::agv_runtime::__private::SolveInfo {
                self.inner.solve(x0, refs, u_ref, u_prev, warm)
            }
            fn solution(&self) -> &[f64] {
                self.inner.solution()
            }
            fn reset_warm_start(&mut self) {
                self.inner.reset_warm_start()
            }
        }
    }
}

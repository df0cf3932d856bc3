//! The ADMM constructor and the state-row API.

use crate::model::Spec;
use proc_macro2::TokenStream;
use quote::quote;

pub fn constructor(spec: &Spec) -> TokenStream {
    let Spec {
        nu,
        horizon,
        input_rows,
        state_rows,
        ..
    } = spec;
    let rt = quote! { ::agv_runtime::__private };
    quote! {
        /// A solver with the given weights, input set (`HORIZON` stages, `INPUT_ROWS` rows each)
        /// and settings; the state rows start inactive (`f = +inf`).
        ///
        /// # Errors
        /// `SetupError` for invalid weights or settings, an input set of another shape, or an
        /// empty input set (naming the stage and the limits that conflict).
        ///
        /// # Allocation
        /// Allocates everything the solver will need, faer's workspace included.
        pub fn new(
            weights: #rt::Weights<{ Self::NX }, #nu>,
            inputs: &#rt::InputSet<#nu>,
            settings: #rt::AdmmSettings,
        ) -> ::core::result::Result<Self, #rt::SetupError> {
            if inputs.rows_per_stage != #input_rows {
                return Err(#rt::SetupError::WrongSize { what: "input rows per stage", expected: #input_rows, found: inputs.rows_per_stage });
            }
            if inputs.horizon() != #horizon {
                return Err(#rt::SetupError::WrongSize { what: "input set stages", expected: #horizon, found: inputs.horizon() });
            }
            Ok(Self { inner: #rt::AdmmQp::new(#horizon, weights, inputs, #state_rows, settings)? })
        }
    }
}

pub fn state_row_api(spec: &Spec) -> TokenStream {
    let Spec {
        nx,
        horizon,
        state_rows,
        ..
    } = spec;
    if *state_rows == 0 {
        return TokenStream::new();
    }
    let rt = quote! { ::agv_runtime::__private };
    quote! {
        /// Sets the state rows `F_i x_i <= f_i` for `i = 1..H`; takes effect at the next
        /// `update_model`.
        ///
        /// # Errors
        /// `SetupError` for non-finite rows or NaN bounds.
        ///
        /// # Allocation
        /// None.
        pub fn set_state_rows(
            &mut self,
            f: &[[[f64; #nx]; #state_rows]; #horizon],
            bounds: &[[f64; #state_rows]; #horizon],
        ) -> ::core::result::Result<(), #rt::SetupError> {
            self.inner.set_state_rows(f.as_flattened().as_flattened(), bounds.as_flattened())
        }

        /// Changes only the bounds `f_i` of the state rows.
        ///
        /// # Errors
        /// `SetupError` for NaN bounds.
        pub fn set_state_bounds(&mut self, bounds: &[[f64; #state_rows]; #horizon]) -> ::core::result::Result<(), #rt::SetupError> {
            self.inner.set_state_bounds(bounds.as_flattened())
        }
    }
}

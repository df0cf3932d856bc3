//! The FISTA constructor.

use crate::model::Spec;
use proc_macro2::TokenStream;
use quote::quote;

pub fn constructor(spec: &Spec) -> TokenStream {
    let Spec {
        nu,
        horizon,
        input_rows,
        ..
    } = spec;
    let rt = quote! { ::agv_runtime::__private };
    quote! {
        /// A solver with the given weights, input set (`HORIZON` stages, `INPUT_ROWS` rows each)
        /// and settings.
        ///
        /// # Errors
        /// `SetupError` for invalid weights or settings, an input set of another shape, or an
        /// empty input set (naming the stage and the limits that conflict).
        ///
        /// # Allocation
        /// Allocates everything the solver will need; nothing else does.
        pub fn new(
            weights: #rt::Weights<{ Self::NX }, #nu>,
            inputs: &#rt::InputSet<#nu>,
            settings: #rt::FistaSettings,
        ) -> ::core::result::Result<Self, #rt::SetupError> {
            if inputs.rows_per_stage != #input_rows {
                return Err(#rt::SetupError::WrongSize { what: "input rows per stage", expected: #input_rows, found: inputs.rows_per_stage });
            }
            if inputs.horizon() != #horizon {
                return Err(#rt::SetupError::WrongSize { what: "input set stages", expected: #horizon, found: inputs.horizon() });
            }
            Ok(Self { inner: #rt::FistaQp::new(#horizon, weights, inputs, settings)? })
        }
    }
}

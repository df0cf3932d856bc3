//! The typed model and solve API shared by both algorithms: fixed-size arrays in, the
//! run-time condenser and solver underneath.

use crate::model::Spec;
use proc_macro2::TokenStream;
use quote::quote;

pub fn model_api(spec: &Spec) -> TokenStream {
    let Spec {
        nx, nu, horizon, ..
    } = spec;
    let rt = quote! { ::agv_runtime::__private };
    quote! {
        /// Loads `A_i` (`NX x NX`), `B_i` (`NX x NU`) and `c_i` for every stage and condenses
        /// the Hessian; prepares the step size (FISTA) or the factorisation (ADMM).
        ///
        /// # Errors
        /// `SetupError::NonFinite` for a NaN or infinite entry.
        ///
        /// # Allocation
        /// None.
        pub fn update_model(
            &mut self,
            a: &[[[f64; #nx]; #nx]; #horizon],
            b: &[[[f64; #nu]; #nx]; #horizon],
            c: &[[f64; #nx]; #horizon],
        ) -> ::core::result::Result<(), #rt::SetupError> {
            self.inner.update_model(a.as_flattened().as_flattened(), b.as_flattened().as_flattened(), c.as_flattened())
        }

        /// Builds the gradient for the initial state `x0`, the state references `r_1..r_H`,
        /// the input references and the input applied last (used when the weights anchor the
        /// first increment), then iterates from `warm`.
        ///
        /// # Allocation
        /// None.
        pub fn solve(
            &mut self,
            x0: &[f64; #nx],
            refs: &[[f64; #nx]; #horizon],
            u_ref: &[[f64; #nu]; #horizon],
            u_prev: ::core::option::Option<&[f64; #nu]>,
            warm: #rt::WarmStart,
        ) -> #rt::SolveInfo {
            self.inner.solve(x0, refs.as_flattened(), u_ref.as_flattened(), u_prev.map(|u| &u[..]), warm)
        }

        /// Loads a condensed QP `min 0.5 U'PU + q'U + c0` directly (`p` column-major,
        /// `NZ x NZ`), keeping the input set.
        ///
        /// # Errors
        /// `SetupError` for wrong sizes, non-finite data or an asymmetric `p`.
        pub fn load_qp(&mut self, p: &[f64], q: &[f64; #nu * #horizon], c0: f64) -> ::core::result::Result<(), #rt::SetupError> {
            self.inner.load_qp(p, q, c0)
        }

        /// Solves the QP given to `load_qp`.
        ///
        /// # Allocation
        /// None.
        pub fn solve_qp(&mut self, warm: #rt::WarmStart) -> #rt::SolveInfo {
            self.inner.solve_qp(warm)
        }

        /// The inputs `u_0..u_{H-1}` of the last solve.
        pub fn solution(&self) -> &[[f64; #nu]; #horizon] {
            let (chunks, rest) = self.inner.solution().as_chunks::<#nu>();
            debug_assert!(rest.is_empty());
            chunks.try_into().expect("the runtime solver holds NU * HORIZON inputs")
        }

        /// The first input `u_0` of the last solve: the one to apply.
        pub fn first_input(&self) -> [f64; #nu] {
            self.solution()[0]
        }
    }
}

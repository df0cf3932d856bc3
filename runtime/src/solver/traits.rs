//! The role every condensed solver plays, so that the NMPC driver is written once.

use super::{ActiveSetQp, AdmmQp, Condenser, FistaQp, SetupError, SolveInfo, WarmStart};

/// A condensed LTV-MPC QP solver with `NX` states and `NU` inputs: load a model, solve for an
/// initial state and references. Implemented by [`FistaQp`], [`AdmmQp`] and the solvers that
/// `mpc-codegen` generates.
pub trait LtvQp<const NX: usize, const NU: usize> {
    /// The horizon `H`.
    fn horizon(&self) -> usize;
    /// The condenser (weights, Hessian, sensitivities).
    fn condenser(&self) -> &Condenser<NX, NU>;
    /// Per-stage weight multipliers (see [`Condenser::set_stage_scales`]).
    ///
    /// # Errors
    /// As [`Condenser::set_stage_scales`].
    fn set_stage_scales(&mut self, q: &[f64], r: &[f64], s: &[f64]) -> Result<(), SetupError>;
    /// Loads `A_i`, `B_i`, `c_i` (row-major blocks, stage after stage) and condenses.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes or non-finite data.
    fn update_model(&mut self, a: &[f64], b: &[f64], c: &[f64]) -> Result<(), SetupError>;
    /// As `update_model`, with `extra` (column-major `n x n`) added to the condensed Hessian
    /// about the linearisation point `u_lin` (see [`Condenser::update_model_with_hessian`]).
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data or a Hessian that cannot be set up.
    fn update_model_with_hessian(
        &mut self,
        a: &[f64],
        b: &[f64],
        c: &[f64],
        extra: &[f64],
        u_lin: &[f64],
    ) -> Result<(), SetupError>;
    /// Solves for `x0`, `refs` (`r_1..r_H`), `u_ref` and the input applied last.
    fn solve(
        &mut self,
        x0: &[f64],
        refs: &[f64],
        u_ref: &[f64],
        u_prev: Option<&[f64]>,
        warm: WarmStart,
    ) -> SolveInfo;
    /// The stacked inputs of the last solve.
    fn solution(&self) -> &[f64];
    /// Forgets the last solution.
    fn reset_warm_start(&mut self);
}

macro_rules! impl_ltv_qp {
    ($t:ident) => {
        impl<const NX: usize, const NU: usize> LtvQp<NX, NU> for $t<NX, NU> {
            fn horizon(&self) -> usize {
                self.condenser().horizon()
            }
            fn condenser(&self) -> &Condenser<NX, NU> {
                $t::condenser(self)
            }
            fn set_stage_scales(
                &mut self,
                q: &[f64],
                r: &[f64],
                s: &[f64],
            ) -> Result<(), SetupError> {
                self.condenser_mut().set_stage_scales(q, r, s)
            }
            fn update_model(&mut self, a: &[f64], b: &[f64], c: &[f64]) -> Result<(), SetupError> {
                $t::update_model(self, a, b, c)
            }
            fn update_model_with_hessian(
                &mut self,
                a: &[f64],
                b: &[f64],
                c: &[f64],
                extra: &[f64],
                u_lin: &[f64],
            ) -> Result<(), SetupError> {
                $t::update_model_with_hessian(self, a, b, c, extra, u_lin)
            }
            fn solve(
                &mut self,
                x0: &[f64],
                refs: &[f64],
                u_ref: &[f64],
                u_prev: Option<&[f64]>,
                warm: WarmStart,
            ) -> SolveInfo {
                $t::solve(self, x0, refs, u_ref, u_prev, warm)
            }
            fn solution(&self) -> &[f64] {
                $t::solution(self)
            }
            fn reset_warm_start(&mut self) {
                $t::reset_warm_start(self)
            }
        }
    };
}

impl_ltv_qp!(FistaQp);
impl_ltv_qp!(AdmmQp);
impl_ltv_qp!(ActiveSetQp);

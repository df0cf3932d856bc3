//! Solver settings: plain structs with documented defaults and `validate()`.

use super::SetupError;

/// Settings of the FISTA solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FistaSettings {
    /// Iteration cap. Default 2000.
    pub max_iter: usize,
    /// Absolute tolerance on the projected-gradient step in input units. Default 1e-9.
    pub eps_abs: f64,
    /// Time cap in seconds; 0 disables it (the default, so that the same inputs give the same
    /// iterations). Checked every 16 iterations.
    pub time_limit: f64,
    /// Gradient-based adaptive restart (O'Donoghue and Candes). Default true.
    pub adaptive_restart: bool,
    /// Jacobi scaling `D = diag(P)^{-1/2}`. Default true.
    pub scaling: bool,
    /// Power iterations for the step size `1/L` at each update. Default 30.
    pub power_iter: usize,
    /// Safety factor applied to the power-iteration estimate of `L`. Default 1.01.
    pub step_safety: f64,
    /// Measure the wall time of each solve. Default true.
    pub measure_time: bool,
}

impl Default for FistaSettings {
    fn default() -> Self {
        Self {
            max_iter: 2000,
            eps_abs: 1e-9,
            time_limit: 0.0,
            adaptive_restart: true,
            scaling: true,
            power_iter: 30,
            step_safety: 1.01,
            measure_time: true,
        }
    }
}

impl FistaSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SetupError::BadSetting`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), SetupError> {
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be >= 1");
        }
        if !(self.eps_abs.is_finite() && self.eps_abs > 0.0) {
            return bad("eps_abs", self.eps_abs, "must be finite and > 0");
        }
        if !(self.time_limit.is_finite() && self.time_limit >= 0.0) {
            return bad("time_limit", self.time_limit, "must be finite and >= 0");
        }
        if self.power_iter == 0 {
            return bad("power_iter", 0.0, "must be >= 1");
        }
        if !(self.step_safety.is_finite() && self.step_safety >= 1.0) {
            return bad("step_safety", self.step_safety, "must be finite and >= 1");
        }
        Ok(())
    }
}

/// Settings of the ADMM solver (OSQP's splitting on the condensed QP).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdmmSettings {
    /// Iteration cap. Default 4000.
    pub max_iter: usize,
    /// Absolute tolerance on the primal and dual residuals. Default 1e-9.
    pub eps_abs: f64,
    /// Relative tolerance on the primal and dual residuals. Default 1e-9.
    pub eps_rel: f64,
    /// Initial penalty. Default 0.1.
    pub rho: f64,
    /// Proximal regularisation. Default 1e-8.
    pub sigma: f64,
    /// Over-relaxation in (0, 2). Default 1.6.
    pub alpha: f64,
    /// Adapt `rho` (and refactor in place) every this many iterations; 0 disables. Default 25.
    pub adaptive_rho_interval: usize,
    /// Refactor only when the new `rho` differs by more than this factor. Default 5.
    pub adaptive_rho_tolerance: f64,
    /// Time cap in seconds; 0 disables it (the default). Checked every 16 iterations.
    pub time_limit: f64,
    /// Measure the wall time of each solve. Default true.
    pub measure_time: bool,
}

impl Default for AdmmSettings {
    fn default() -> Self {
        Self {
            max_iter: 4000,
            eps_abs: 1e-9,
            eps_rel: 1e-9,
            rho: 0.1,
            sigma: 1e-8,
            alpha: 1.6,
            adaptive_rho_interval: 25,
            adaptive_rho_tolerance: 5.0,
            time_limit: 0.0,
            measure_time: true,
        }
    }
}

impl AdmmSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SetupError::BadSetting`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), SetupError> {
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be >= 1");
        }
        for (name, v) in [("eps_abs", self.eps_abs), ("eps_rel", self.eps_rel)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be finite and >= 0");
            }
        }
        if self.eps_abs == 0.0 && self.eps_rel == 0.0 {
            return bad("eps_abs", 0.0, "eps_abs and eps_rel cannot both be 0");
        }
        if !(self.rho.is_finite() && self.rho > 0.0) {
            return bad("rho", self.rho, "must be finite and > 0");
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0) {
            return bad("sigma", self.sigma, "must be finite and > 0");
        }
        if !(self.alpha > 0.0 && self.alpha < 2.0) {
            return bad("alpha", self.alpha, "must lie in (0, 2)");
        }
        if !(self.adaptive_rho_tolerance.is_finite() && self.adaptive_rho_tolerance >= 1.0) {
            return bad(
                "adaptive_rho_tolerance",
                self.adaptive_rho_tolerance,
                "must be >= 1",
            );
        }
        if !(self.time_limit.is_finite() && self.time_limit >= 0.0) {
            return bad("time_limit", self.time_limit, "must be finite and >= 0");
        }
        Ok(())
    }
}

fn bad(name: &'static str, value: f64, reason: &'static str) -> Result<(), SetupError> {
    Err(SetupError::BadSetting {
        name,
        value,
        reason,
    })
}

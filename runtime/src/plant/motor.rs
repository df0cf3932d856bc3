//! The optional DC-motor stage: voltage in, wheel torque out.
//!
//! Each wheel's motor (with its gearbox, all referred to the wheel) is
//! `L_a i' = V - R_a i - k_e omega_wheel`, `T = k_t i`: first order in the current with the
//! small electrical time constant `L_a / R_a`, as the paper approximates its drives.

use super::vehicle::ParamError;

/// Parameters of one wheel's DC motor and gearbox, referred to the wheel shaft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorParams {
    /// Armature resistance `R_a` (ohm). Default 1.0.
    pub resistance_ohm: f64,
    /// Armature inductance `L_a` (H). Default 0.005 (time constant 5 ms).
    pub inductance_h: f64,
    /// Torque constant at the wheel `k_t` (N m / A, gear ratio included). Default 1.0.
    pub torque_constant_nm_per_a: f64,
    /// Back-EMF constant at the wheel `k_e` (V s / rad). Default 1.0.
    pub back_emf_v_s_per_rad: f64,
    /// Largest |voltage| the driver applies (V). Default 24.
    pub voltage_max_v: f64,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            resistance_ohm: 1.0,
            inductance_h: 0.005,
            torque_constant_nm_per_a: 1.0,
            back_emf_v_s_per_rad: 1.0,
            voltage_max_v: 24.0,
        }
    }
}

impl MotorParams {
    /// Check every field (all must be finite and > 0).
    ///
    /// # Errors
    /// [`ParamError`] naming the field, prefixed `motor.`.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::positive("motor.resistance_ohm", self.resistance_ohm)?;
        ParamError::positive("motor.inductance_h", self.inductance_h)?;
        ParamError::positive(
            "motor.torque_constant_nm_per_a",
            self.torque_constant_nm_per_a,
        )?;
        ParamError::positive("motor.back_emf_v_s_per_rad", self.back_emf_v_s_per_rad)?;
        ParamError::positive("motor.voltage_max_v", self.voltage_max_v)?;
        Ok(())
    }

    /// `di/dt` (A/s) for voltage `voltage_v` (clamped to the driver's range), current
    /// `current_a` and wheel speed `wheel_radps`.
    #[inline]
    pub fn current_rate(&self, voltage_v: f64, current_a: f64, wheel_radps: f64) -> f64 {
        let v = voltage_v.clamp(-self.voltage_max_v, self.voltage_max_v);
        (v - self.resistance_ohm * current_a - self.back_emf_v_s_per_rad * wheel_radps)
            / self.inductance_h
    }

    /// Wheel torque (N m) at current `current_a`.
    #[inline]
    pub fn torque(&self, current_a: f64) -> f64 {
        self.torque_constant_nm_per_a * current_a
    }
}

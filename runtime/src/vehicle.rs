//! The vehicle as its controller names it: physical parameters ([`VehicleParams`], with the
//! wheel motors' [`MotorParams`]), what it carries ([`Payload`]), what its wheel inputs are
//! ([`Actuation`]) and the wheel inputs themselves ([`WheelInput`]). `no_std`, no allocation:
//! the controller that runs on the vehicle needs nothing more, and the simulated plant
//! (`agv_sim::plant`) is built from the same types.
//!
//! The differential drive of `eq1`: wheel radius `r_w`, half track `l_w`, wheel speeds
//! `v_L = v - l_w omega`, `v_R = v + l_w omega` (`equ:constraint`) with `|v_L|, |v_R| <= v_max`
//! (`equ:constraint3`), and the control gains `(b_v, b_omega) = (1 / (M r_w), l_w / (2 I r_w))`
//! of `eq17`.

use crate::setting::{non_negative, positive, require, BadSetting};

/// Parameters of one wheel's DC motor and gearbox, referred to the wheel shaft:
/// `L_a i' = V - R_a i - k_e omega_wheel`, `T = k_t i`, first order in the current with the
/// small electrical time constant `L_a / R_a`, as the paper approximates its drives.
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
    /// [`BadSetting`] naming the field, prefixed `motor.`.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("motor.resistance_ohm", self.resistance_ohm)?;
        positive("motor.inductance_h", self.inductance_h)?;
        positive(
            "motor.torque_constant_nm_per_a",
            self.torque_constant_nm_per_a,
        )?;
        positive("motor.back_emf_v_s_per_rad", self.back_emf_v_s_per_rad)?;
        positive("motor.voltage_max_v", self.voltage_max_v)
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

/// The vehicle's physical parameters: the one source the plant, the planners and the
/// controllers read. Defaults describe a small warehouse AGV of 30 kg, so that the paper's
/// 60 kg payload (Section V) is about double its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleParams {
    /// Mass of the empty vehicle `M_0` (kg). Default 30.
    pub mass_kg: f64,
    /// Yaw inertia of the empty vehicle about its centre `I_0` (kg m^2). Default 1.525, a
    /// uniform 0.6 m x 0.5 m slab of 30 kg: `30 (0.6^2 + 0.5^2) / 12`.
    pub inertia_kgm2: f64,
    /// Deck length along the heading (m); a payload is a uniform slab over the deck. Default
    /// 0.6.
    pub deck_length_m: f64,
    /// Deck width (m). Default 0.5.
    pub deck_width_m: f64,
    /// Wheel radius `r_w` (m). Default 0.1.
    pub wheel_radius_m: f64,
    /// Half the distance between the wheels `l_w` (m). Default 0.2.
    pub half_track_m: f64,
    /// Largest wheel speed `v_max` of `equ:constraint3` (m/s): `|v_L|, |v_R| <= v_max`.
    /// Default 1.0.
    pub wheel_speed_max_mps: f64,
    /// Largest |torque| per wheel (N m). Default 12.
    pub wheel_torque_max_nm: f64,
    /// The wheel motors, used when the vehicle is driven by voltage. Default
    /// [`MotorParams::default`].
    pub motor: MotorParams,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            mass_kg: 30.0,
            inertia_kgm2: 30.0 * (0.6 * 0.6 + 0.5 * 0.5) / 12.0,
            deck_length_m: 0.6,
            deck_width_m: 0.5,
            wheel_radius_m: 0.1,
            half_track_m: 0.2,
            wheel_speed_max_mps: 1.0,
            wheel_torque_max_nm: 12.0,
            motor: MotorParams::default(),
        }
    }
}

impl VehicleParams {
    /// Check every field: all finite and > 0.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("mass_kg", self.mass_kg)?;
        positive("inertia_kgm2", self.inertia_kgm2)?;
        positive("deck_length_m", self.deck_length_m)?;
        positive("deck_width_m", self.deck_width_m)?;
        positive("wheel_radius_m", self.wheel_radius_m)?;
        positive("half_track_m", self.half_track_m)?;
        positive("wheel_speed_max_mps", self.wheel_speed_max_mps)?;
        positive("wheel_torque_max_nm", self.wheel_torque_max_nm)?;
        self.motor.validate()
    }

    /// Total mass `M` with `payload` (kg).
    pub fn loaded_mass_kg(&self, payload: &Payload) -> f64 {
        self.mass_kg + payload.mass_kg
    }

    /// Total yaw inertia `I` with `payload` (kg m^2): the payload is a uniform slab over the
    /// deck, moved by its offset (parallel axes).
    pub fn loaded_inertia_kgm2(&self, payload: &Payload) -> f64 {
        let [dx, dy] = payload.offset_m;
        let (l, w) = (self.deck_length_m, self.deck_width_m);
        let slab = (l * l + w * w) / 12.0;
        self.inertia_kgm2 + payload.mass_kg * (slab + dx * dx + dy * dy)
    }

    /// Control gains of `eq17`: `(b_v, b_omega) = (1 / (M r_w), l_w / (2 I r_w))`.
    pub fn gains(&self, payload: &Payload) -> (f64, f64) {
        let m = self.loaded_mass_kg(payload);
        let i = self.loaded_inertia_kgm2(payload);
        (
            1.0 / (m * self.wheel_radius_m),
            self.half_track_m / (2.0 * i * self.wheel_radius_m),
        )
    }

    /// Wheel speeds `(v_L, v_R)` of `(v, omega)`, inverting `equ:constraint`.
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> (f64, f64) {
        (v - self.half_track_m * omega, v + self.half_track_m * omega)
    }

    /// The largest |wheel input| under `actuation`: the torque limit (N m) or the motors'
    /// voltage limit (V).
    pub fn wheel_input_max(&self, actuation: Actuation) -> f64 {
        match actuation {
            Actuation::Torque => self.wheel_torque_max_nm,
            Actuation::DcMotor => self.motor.voltage_max_v,
        }
    }
}

/// A payload on the deck.
///
/// Its offset enters only through the inertia; the coupling terms that an off-centre mass
/// adds to a differential drive are neglected, as in `eq1`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Payload {
    /// Payload mass (kg), >= 0. Default 0.
    pub mass_kg: f64,
    /// Offset of its centre from the vehicle's centre, `[along heading, lateral]` (m).
    /// Default `[0, 0]`.
    pub offset_m: [f64; 2],
}

impl Payload {
    /// Check the fields.
    ///
    /// # Errors
    /// [`BadSetting`] naming `payload.mass_kg` (negative or not finite) or
    /// `payload.offset_m` (not finite).
    pub fn validate(&self) -> Result<(), BadSetting> {
        non_negative("payload.mass_kg", self.mass_kg)?;
        for x in self.offset_m {
            require(x.is_finite(), "payload.offset_m", x, "must be finite")?;
        }
        Ok(())
    }
}

/// What the wheel inputs are.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Actuation {
    /// Wheel torques `T_r`, `T_l` (N m), as in `eq1`.
    #[default]
    Torque = 0,
    /// Motor voltages (V) through [`MotorParams`], as on the paper's experimental vehicle.
    DcMotor = 1,
}

/// Wheel inputs: torques (N m) or voltages (V), by [`Actuation`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct WheelInput {
    /// Right wheel.
    pub right: f64,
    /// Left wheel.
    pub left: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_fields_are_named() {
        let p = VehicleParams {
            half_track_m: 0.0,
            ..VehicleParams::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "half_track_m");
        let p = VehicleParams {
            motor: MotorParams {
                inductance_h: f64::NAN,
                ..MotorParams::default()
            },
            ..VehicleParams::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "motor.inductance_h");
        let bad = Payload {
            mass_kg: 1.0,
            offset_m: [0.0, f64::INFINITY],
        };
        assert_eq!(bad.validate().unwrap_err().name, "payload.offset_m");
    }
}

//! What the simulated vehicle carries ([`Load`]): a payload, the RESO experiment's case 2, or
//! a payload with a constant external force and torque, and the plant that makes of it.

use crate::plant::{Disturbance, NoiseSettings, PlantSettings};
use agv_runtime::vehicle::{Payload, VehicleParams};

/// Plant RK4 step (s): 1 kHz.
pub const PLANT_DT_S: f64 = 0.001;

/// Offset of the case-2 payload from the vehicle's centre (m): 0.1 m forward, so its inertia
/// is not simply four times the empty vehicle's.
pub const CASE2_PAYLOAD_OFFSET_M: [f64; 2] = [0.1, 0.0];

/// What the vehicle carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Load {
    /// A payload of `mass_kg` at the vehicle's centre, no external force or torque.
    Payload {
        /// Payload mass (kg).
        mass_kg: f64,
    },
    /// Case 2 of the RESO experiment: a payload of three times the vehicle's mass,
    /// [`CASE2_PAYLOAD_OFFSET_M`] off centre, and `f_e = 0.2 M`, `tau_e = 0.2 I` with the loaded
    /// `M`, `I`.
    Case2,
    /// A payload of `mass_kg` at the vehicle's centre and a constant external force `force_n`
    /// (N, along the heading) and torque `torque_nm` (N m).
    Custom {
        /// Payload mass (kg).
        mass_kg: f64,
        /// External force `f_e` (N).
        force_n: f64,
        /// External torque `tau_e` (N m).
        torque_nm: f64,
    },
}

impl Load {
    /// A short name: `payload_0kg`, `payload_60kg`, `case2`, `payload_60kg_f6n_t0.5nm`.
    pub fn name(&self) -> String {
        match *self {
            Load::Payload { mass_kg } => format!("payload_{mass_kg}kg"),
            Load::Case2 => "case2".to_string(),
            Load::Custom {
                mass_kg,
                force_n,
                torque_nm,
            } => format!("payload_{mass_kg}kg_f{force_n}n_t{torque_nm}nm"),
        }
    }

    /// The key of a hierarchy run in `agv simulate`'s `schemes`: `hierarchy_0kg`,
    /// `hierarchy_60kg`, `hierarchy_case2`, or `hierarchy_` + [`Load::name`] for a custom load.
    pub fn scheme_key(&self) -> String {
        match *self {
            Load::Payload { mass_kg } => format!("hierarchy_{}kg", mass_kg.round() as i64),
            Load::Case2 => "hierarchy_case2".to_string(),
            Load::Custom { .. } => format!("hierarchy_{}", self.name()),
        }
    }

    /// A label for captions: `0 kg`, `60 kg`, `case 2`, or the payload with `+ f_e, tau_e`.
    pub fn label(&self) -> String {
        match *self {
            Load::Payload { mass_kg } => format!("{} kg", mass_kg.round() as i64),
            Load::Case2 => "case 2".to_string(),
            Load::Custom { mass_kg, .. } => format!("{} kg + f_e, tau_e", mass_kg.round() as i64),
        }
    }

    /// The payload mass (kg).
    pub fn payload_kg(&self, params: &VehicleParams) -> f64 {
        match *self {
            Load::Payload { mass_kg } | Load::Custom { mass_kg, .. } => mass_kg,
            Load::Case2 => 3.0 * params.mass_kg,
        }
    }

    /// The plant of this load for vehicle `params` with velocity-measurement `noise` (RK4 at
    /// [`PLANT_DT_S`]).
    pub fn plant_settings(&self, params: &VehicleParams, noise: NoiseSettings) -> PlantSettings {
        let at_centre = |mass_kg| Payload {
            mass_kg,
            offset_m: [0.0, 0.0],
        };
        let (payload, disturbance) = match *self {
            Load::Payload { mass_kg } => (at_centre(mass_kg), Disturbance::None),
            Load::Case2 => {
                let payload = Payload {
                    mass_kg: 3.0 * params.mass_kg,
                    offset_m: CASE2_PAYLOAD_OFFSET_M,
                };
                let m = params.loaded_mass_kg(&payload);
                let i = params.loaded_inertia_kgm2(&payload);
                (
                    payload,
                    Disturbance::Constant {
                        force_n: 0.2 * m,
                        torque_nm: 0.2 * i,
                    },
                )
            }
            Load::Custom {
                mass_kg,
                force_n,
                torque_nm,
            } => (
                at_centre(mass_kg),
                Disturbance::Constant { force_n, torque_nm },
            ),
        };
        PlantSettings {
            params: *params,
            payload,
            disturbance,
            noise,
            dt_s: PLANT_DT_S,
            ..PlantSettings::default()
        }
    }
}

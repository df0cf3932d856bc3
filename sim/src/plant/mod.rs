//! The simulated vehicle plant of `eq1` (std only):
//!
//! ```text
//! x' = v cos(theta),  y' = v sin(theta),  theta' = omega,
//! v' = (T_r + T_l) / (M r_w) - f_e / M,
//! omega' = l_w (T_r - T_l) / (2 I r_w) - tau_e / I,
//! ```
//!
//! with a payload that changes `M` and `I`, external force and torque (constant, viscous or a
//! step), torque limits, wheel-speed limits `|v_L|, |v_R| <= v_max` (`equ:constraint`,
//! `equ:constraint3`), an optional first-order DC-motor stage with voltage input, and seeded
//! measurement noise on `v` and `omega`. Integrated by RK4 (1 kHz by default) between the
//! samples of a zero-order-hold controller ([`Plant::advance`]).
//!
//! The vehicle's own types ([`VehicleParams`](agv_runtime::vehicle::VehicleParams),
//! [`MotorParams`](agv_runtime::vehicle::MotorParams), [`Payload`](agv_runtime::vehicle::Payload),
//! [`Actuation`](agv_runtime::vehicle::Actuation), [`WheelInput`](agv_runtime::vehicle::WheelInput)) live
//! in [`agv_runtime::vehicle`], which a controller may name; this module is the simulation around
//! them.

mod integrate;
mod model;
mod noise;

pub use integrate::rk4_step;
pub use model::{Disturbance, Measurement, NoiseSettings, Plant, PlantSettings, VehicleState};
pub use noise::GaussianNoise;

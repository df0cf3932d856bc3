//! # agv-sim
//!
//! The controllers of `agv-controllers` against simulated vehicles, scored the same way. What
//! runs on a vehicle never depends on this crate.
//!
//! * [`plant`]: the vehicle of `eq1`: payload, disturbances, wheel limits, DC motors, RK4 and
//!   measurement noise.
//! * [`kinematic`]: the kinematic simulator of Table I (held commands, first-order velocity
//!   response, localisation noise) for any `Tracker` of `agv_controllers::control::tracker`.
//! * [`hierarchy`]: the `HierarchyController` of `agv_controllers::control::hierarchy` on the
//!   plant with localisation and encoder noise.
//! * [`faults`]: faults injected around the controller during a hierarchy run.
//! * [`load`]: what the simulated vehicle carries.
//! * [`metrics`]: error statistics, goal checks and the score of a run, for both simulators.
//! * [`noise`]: the seeded localisation noise.
//! * [`observe`]: what an observer (a recorder) sees of a run after each tick.
//!
//! | label | what | module |
//! |---|---|---|
//! | `eq1` | the vehicle (kinematics and dynamics) | [`plant`], [`load`] |
//! | `Fig_exp_ADRC0`, `Fig_exp_ADRC60`, `Fig_exp_error` | the hierarchy at 0 and 60 kg | [`hierarchy`] |
#![deny(missing_docs)]

pub mod faults;
pub mod hierarchy;
pub mod kinematic;
pub mod load;
pub mod metrics;
pub mod noise;
pub mod observe;
pub mod plant;

use agv_controllers::control::hierarchy::HierarchyError;
use agv_runtime::setting::BadSetting;

/// Why a simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A simulator setting is out of range.
    #[error("simulator: {0}")]
    Setting(#[from] BadSetting),
    /// A plant setting is out of range.
    #[error("plant: {0}")]
    Plant(BadSetting),
    /// The controller could not be built.
    #[error("{0}")]
    Controller(#[from] HierarchyError),
    /// A fault out of range.
    #[error("fault: {0}")]
    Fault(String),
    /// The velocity planner could not time the reference
    /// ([`agv_controllers::control::hierarchy::HierarchyControllerSettings::cruise_fraction`]).
    #[error("reference: {0}")]
    Reference(#[from] agv_controllers::planning::velocity::VelocityError),
}

//! Simulation: the controllers against simulated vehicles, scored the same way.
//!
//! * [`kinematic`]: the kinematic simulator of Table I (held commands, first-order velocity
//!   response, localisation noise) for any [`Tracker`](crate::control::tracker::Tracker).
//! * [`hierarchy`]: the [`HierarchyController`](crate::control::hierarchy::HierarchyController)
//!   on the plant of `eq1` ([`agv_runtime::plant`]) with localisation and encoder noise.
//! * [`faults`]: faults injected around the controller during a hierarchy run.
//! * [`load`]: what the simulated vehicle carries.
//! * [`metrics`]: error statistics, goal checks and the score of a run, for both simulators.
//! * [`noise`]: the seeded localisation noise.

pub mod faults;
pub mod hierarchy;
pub mod kinematic;
pub mod load;
pub mod metrics;
pub mod noise;

use crate::control::hierarchy::HierarchyError;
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
    /// ([`crate::control::hierarchy::HierarchyControllerSettings::cruise_fraction`]).
    #[error("reference: {0}")]
    Reference(#[from] crate::planning::velocity::VelocityError),
}

//! # agv-experiments
//!
//! The paper's figures and tables, built from the planners and controllers of
//! `agv-controllers` and the simulators of `agv-sim`.
//!
//! * [`table1`]: Table I, the three tracking schemes on the kinematic simulator
//!   (`tab:tracking_error`), and the paper's scenario (`Fig_sim_scenario`).
//! * [`reso_vs_pid`]: the RESO dynamic controller against the PID baseline, cases 1 and 2
//!   (Section V, `Fig_sim_ADRC_0`, `Fig_sim_ADRC_3`).
//! * [`command_profile`]: the piecewise-constant velocity commands those runs track.
//! * [`harness`]: a low-level controller on the plant along a command profile.
//! * [`pid_tuning`]: step responses and the PID tuning to the paper's specification.
//! * [`stability`]: the sampled-time stability study of the RESO loop (`eq2`-`eq7`).
//! * [`scenario_file`]: scenario files (TOML) for Table I and the hierarchy.
//! * [`baseline_tuning`]: Table I's baselines at their best, a search on a tuning scenario.
//! * `testing` (feature `testing`): fixtures for the workspace's tests and benchmarks.
//!
//! | label | what | module |
//! |---|---|---|
//! | `eq2`-`eq7` | RESO for a first-order plant | [`stability`] (on `agv_runtime::observer::ResoChannel`) |
//! | `tab:tracking_error` (Table I), `Fig_sim_scenario`, `Fig_sim_tra` | the three schemes on the kinematic model | [`table1`] |
//! | `Fig_sim_ADRC_0`, `Fig_sim_ADRC_3` | RESO against PID, cases 1 and 2 | [`reso_vs_pid`], [`harness`], [`pid_tuning`] |
#![deny(missing_docs)]

pub mod baseline_tuning;
pub mod command_profile;
pub mod harness;
pub mod pid_tuning;
pub mod reso_vs_pid;
pub mod scenario_file;
pub mod stability;
pub mod table1;
#[cfg(feature = "testing")]
pub mod testing;

use agv_runtime::observer::ResoError;
use agv_runtime::setting::BadSetting;

/// Why a low-level experiment (a profile run, the PID tuning, RESO against PID) could not run.
#[derive(Debug, thiserror::Error)]
pub enum DynamicsError {
    /// A setting (plant, PID or the experiment's own) is out of range.
    #[error(transparent)]
    Setting(#[from] BadSetting),
    /// A RESO setting is bad.
    #[error(transparent)]
    Reso(#[from] ResoError),
    /// The command profile is unusable.
    #[error("command profile: {0}")]
    Profile(&'static str),
}

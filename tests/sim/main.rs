//! Simulation: the plant of `eq1`, the kinematic simulator's Table I, the hierarchy on the
//! plant, RESO against PID, and scenario files.

#[path = "../common/mod.rs"]
mod common;

mod adaptive_reso;
mod faults;
mod hierarchy;
mod plant;
mod reso_vs_pid;
mod scenario_files;
mod table1;

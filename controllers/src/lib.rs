//! # agv-controllers
//!
//! The high level of the hierarchy (paper Section III) and its baselines, on top of
//! `agv-runtime`: occupancy maps, A*, MPC path smoothing (Algorithm 1), reference velocity
//! planning (`equ:poly` to `equ:final_T`), MPC trajectory tracking (`equ:MPC_new`), the PID
//! baselines, and the tick-driven hierarchy that joins them to the RESO low level.
#![deny(missing_docs)]

pub mod astar;
pub mod baselines;
pub mod dynamics;
pub mod hierarchy;
pub mod kinematic;
pub mod map;
pub mod pid;
pub mod scenario;
pub mod scenario_file;
pub mod smoothing;
pub mod solvers;
pub mod tracking;
pub mod velocity;
pub mod warehouse;

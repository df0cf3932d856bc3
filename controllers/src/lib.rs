//! # agv-controllers
//!
//! What runs on the vehicle: the high level of the hierarchy (paper Section III) and the
//! controller around the RESO low level of `agv-runtime`. From a map and a task it plans a
//! timed reference `nu* = {r*_i, T*_i}` and tracks it: the tracking MPC solves at 20 Hz
//!
//! ```text
//! min  sum_i (r_{k+i} - z_i)' Q (r_{k+i} - z_i) + (u^ref_{k+i} - u_i)' R (u^ref_{k+i} - u_i)
//!      + du_i' S du_i     s.t.  z_{i+1} = chi(z_i, u_i, dt_i),  u_i in U   (equ:MPC_new)
//! ```
//!
//! and the RESO dynamic controller of `agv-runtime` turns its command into wheel torques or
//! motor voltages at 100 Hz (`eq18`-`eq22`).
//!
//! The simulated vehicle and the simulators live in `agv-sim`, the paper's experiments in
//! `agv-experiments`: both depend on this crate, never the other way, so the compiler keeps
//! the direction. Reading ROS map files (YAML, PGM, PNG) is the `maps` feature: the C ABI
//! builds without it.
//!
//! ## Module map
//!
//! Inside the crate dependencies point one way, top to bottom (`tests/layering.rs` checks
//! the paths):
//!
//! ```text
//! geometry     Pose, wrap_angle, cross-track error                    (names nothing here)
//! files        reading input files with a bound on their size          (names nothing here)
//! solvers      the generated condensed MPC solvers of both MPC problems (equ:MPC, equ:MPC_new)
//!    ^
//! planning/    map, astar, smoothing (Algorithm 1), velocity, route, constant_speed, warehouse
//!    ^
//! control/     tracker, tracking (MPC), pose_filter, pid, pid_tracker, obstacles, supervisor,
//!              hierarchy (the controller)
//! ```
//!
//! * [`geometry`]: shared plane geometry.
//! * [`files`]: bounded reads of input files.
//! * [`solvers`]: the `#[condensed_mpc]` solvers. They sit below `planning` rather than in
//!   `control`, because the smoothing windows (planning) and the tracking MPC (control) solve
//!   the same unicycle problem on them.
//! * [`planning`]: occupancy maps, A*, MPC path smoothing, velocity planning, routes.
//! * [`control`]: the [`control::tracker::Tracker`]s, the PID baseline, the supervisor and
//!   the [`control::hierarchy::HierarchyController`], the part a vehicle runs.
//!
//! ## The paper's equations in this crate
//!
//! Labels as in the paper's source (`\label{...}`); `agv-runtime` holds the RESO of
//! `eq4`-`eq7` and `eq18`-`eq22` and the NMPC and QP solvers, `agv-sim` the plant of `eq1`,
//! `agv-experiments` Table I and the figures.
//!
//! | label | what | module |
//! |---|---|---|
//! | `eq16`, `eq17` | `u_v`, `u_omega` and the gains `b_v`, `b_omega` | [`control::pid`] (`eq22` split), `agv_runtime::vehicle` |
//! | `eq18`-`eq21` | the AGV's two RESO channels | [`control::hierarchy`] (on `agv_runtime::observer::ResoController`) |
//! | `eq22` | torque split `T_r`, `T_l` | [`control::hierarchy`], [`control::pid::VelocityPid`] |
//! | `alg:planning` (Algorithm 1), `equ:delta_t`, `equ:T`, `equ:model_trajectory`, `equ:cost` | MPC-based improved path planning | [`planning::smoothing`] |
//! | `equ:MPC`, `equ:MPC_inital`, `equ:MPC_state_transition`, `equ:MPC_constraint`, `equ:uv` | the smoothing window's NMPC | [`planning::smoothing`], [`solvers`] |
//! | `equ:constraint`, `equ:constraint3` | wheel speeds and their limit | `agv_runtime::vehicle::VehicleParams` |
//! | `equ:constraint_new` | the input set (box and diamond) | [`control::tracker::project_command`], [`solvers::paper_input_set`], [`planning::velocity`] |
//! | `equ:poly`, `vref_con`, `speed_d_1`, `viref`, `dot_theta`, `equ:final_T` | reference velocity planning | [`planning::velocity`] |
//! | `equ:MPC_new`, `equ:MPC_inital_new`, `equ:MPC_state_transition_new`, `equ:MPC_constraint_new`, `equ:state_transition_01` | trajectory tracking MPC | [`control::tracking`] |
//! | `Fig_exp_map`, `Fig_MPC_path` | the planned task on a map | [`planning::route`], [`planning::warehouse`] |
#![deny(missing_docs)]

pub mod control;
pub mod files;
pub mod geometry;
pub mod planning;
pub mod solvers;

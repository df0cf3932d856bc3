//! Control (paper Sections III.C and IV): what runs on the vehicle between the planner's
//! reference and the wheels. Names neither the simulator, the experiments nor the plant.
//!
//! * [`tracker`]: the 20 Hz [`tracker::Tracker`] contract and the last-guard projection of a
//!   command onto `equ:constraint_new`.
//! * [`tracking`]: the tracking MPC of `equ:MPC_new` on the generated solver.
//! * [`pose_filter`]: the pose filter between localisation and a tracker, and the
//!   first-order velocity response it dead-reckons with.
//! * [`pid`]: the PID loops of the paper's baseline (the velocity PID against the RESO).
//! * [`pid_tracker`]: the PID trajectory tracker of Table I's scheme (a).
//! * [`hierarchy`]: the [`hierarchy::HierarchyController`], MPC at 20 Hz over RESO at 100 Hz
//!   (`eq18`-`eq22`), measurements in, commands out, with the [`supervisor`] between them.
//! * [`supervisor`]: the safety supervisor (tracking, degraded, stopping, stopped).
//! * [`obstacles`]: the supervisor's collision monitor (sensed obstacles, the footprint
//!   along the MPC's prediction and the braking after it).

pub mod hierarchy;
pub mod obstacles;
pub mod pid;
pub mod pid_tracker;
pub mod pose_filter;
pub mod supervisor;
pub mod tracker;
pub mod tracking;

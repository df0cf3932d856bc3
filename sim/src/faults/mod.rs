//! Faults in the loop: what goes wrong during a hierarchy run (localisation, the load, the
//! wheels, the timing), injected by the simulator around the controller, and a run scored for
//! what the supervisor (`control::supervisor`) made of it.
//!
//! A fault is written `KIND@T[,KEY=VALUE...]` (`agv faults`, `--fault`): `T` the start (s,
//! on the reference's clock) and the keys of its kind, `for` its duration (s; infinite when
//! left out for a lasting fault).
//!
//! | kind | keys (defaults) | what |
//! |---|---|---|
//! | `dropout` | `for` (1) | no pose (marked invalid) |
//! | `jump` | `for` (1), `m` (0.5), `rad` (0.2) | the measured pose jumps sideways and turns |
//! | `noise_burst` | `for` (1), `std` (0.05) | extra localisation noise per axis (m; heading std/0.3 rad/m) |
//! | `nan_pose` | `for` (1) | NaN poses marked valid |
//! | `stale_pose` | `for` (0.3) | the same pose and stamp repeated |
//! | `payload_step` | `kg` (90) | the payload becomes `kg` (at most [`max_payload_kg`], three times the vehicle's mass) |
//! | `force_step` | `n` (20), `nm` (0) | a lasting external force and torque |
//! | `impulse` | `for` (0.1), `n` (100), `nm` (0) | a short push |
//! | `torque_saturation` | `for` (inf), `fraction` (0.5) | both wheels limited to a fraction (at least [`min_torque_fraction`], 0.25: braking the heaviest specified vehicle at the stop's deceleration) |
//! | `weak_motor` | `for` (inf), `wheel` (right), `fraction` (0.5) | one wheel's input scaled |
//! | `wheel_slip` | `for` (1), `wheel` (right), `fraction` (0.3) | one wheel transmits a fraction (traction) |
//! | `stuck_motor` | `for` (inf), `wheel` (right) | one wheel's input zero |
//! | `tick_jitter` | `for` (inf), `ms` (40) | the high-level step up to `ms` late (seeded) |
//! | `mpc_iteration_cap` | `for` (inf), `iterations` (1) | the MPC's QP capped at `iterations` per solve |
//! | `mpc_failure` | `ticks` (2) | the MPC's solve discarded as failed for `ticks` high-level ticks |
//! | `obstacle` | `m` (2), `size` (0.4), `across` (`size`) | a box on the planned path `m` ahead of the vehicle (its centre, along the reference; its near face at least [`MIN_OBSTACLE_AHEAD_M`]), `size` deep and `across` wide; sensed within [`SENSING_RANGE_M`] |
//!
//! * the faults ([`Fault`], [`FaultSpec`] with each kind's sizes typed, `KIND@T` read and
//!   written), in `spec.rs`;
//! * the injector ([`FaultInjector`]) that applies them around the controller, in
//!   `inject.rs`;
//! * a run with faults and its score ([`run_with_faults`], [`FaultRunReport`]), in `run.rs`.

mod inject;
mod run;
mod spec;

pub use inject::{FaultInjector, PlantChange};
pub use run::{
    run_with_faults, run_with_faults_observed, FaultRunReport, Outcome, MAX_EXTRA_S,
    REPLAN_MARGIN_M,
};
pub use spec::{
    max_payload_kg, min_torque_fraction, Fault, FaultError, FaultKind, FaultSpec, OutOfSpec, Wheel,
    MAX_FAULT_TIME_S, MAX_PAYLOAD_RATIO, MIN_OBSTACLE_AHEAD_M, SENSING_RANGE_M,
};

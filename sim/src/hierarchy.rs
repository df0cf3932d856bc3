//! The simulated hierarchy (paper Sections III-V): the vehicle's [`HierarchyController`]
//! (tracking MPC at 20 Hz, RESO at 100 Hz) joined to the plant of `eq1` ([`Plant`], RK4 at
//! 1 kHz) and the localisation noise, tick by tick.
//!
//! One high-level tick at time `t` ([`Hierarchy::tick`]):
//!
//! ```text
//! z_meas = z(t) + n,  n ~ N(0, diag(s_p^2, s_p^2, s_th^2))   (seeded localisation noise)
//! (v_r, w_r) = controller.step_high(t, z_meas)                (one MPC solve)
//! repeat 5:  (T_r, T_l) = controller.step_low(v_meas, w_meas) (RESO, 100 Hz)
//!            plant: 10 RK4 steps of 1 ms with (T_r, T_l) held  (1 kHz)
//! ```
//!
//! The controller sees only measurements: the pose (with localisation noise) and the
//! velocities (with the plant's encoder noise); the true pose is read only to score the run.
//!
//! [`run_hierarchy`] runs a planned route (the paper's: `experiments::table1::plan_paper`) on
//! its MPC-planned reference with a [`Load`], and scores the true pose against the time-indexed
//! reference at 100 Hz by [`RunScorer`], as [`super::kinematic::simulate`] does on the
//! kinematic model.

use super::faults::{Fault, FaultInjector};
use super::load::Load;
use super::metrics::{ErrorStats, GoalCheck, RunScorer};
use super::noise::LocalisationNoise;
use super::SimError;
use crate::plant::{NoiseSettings, Plant, PlantSettings, VehicleState};
use agv_controllers::control::hierarchy::{
    HierarchyController, HierarchyControllerSettings, PoseMeasurement, VelocityCommand,
    VelocityMeasurement, WheelCommand, HIGH_TICK_S, LOW_TICKS, LOW_TICK_S,
};
use agv_controllers::control::obstacles::MAX_OBSTACLES;
use agv_controllers::control::tracker::Tracker as _;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::route::PlannedRoute;
use agv_controllers::planning::velocity::Trajectory;
use agv_runtime::setting::{non_negative, positive, BadSetting};

/// Settings of [`Hierarchy`] and [`run_hierarchy_with`]: the controller, and the world around
/// it (load, noise, run length, goal tolerances).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchySettings {
    /// The vehicle's controller (and the vehicle, `controller.params`, the plant is built
    /// from). Default [`HierarchyControllerSettings::default`].
    pub controller: HierarchyControllerSettings,
    /// The load. Default no payload.
    pub load: Load,
    /// Standard deviation of the velocity measurement noise (m/s, rad/s). Default 0.001 and
    /// 0.003 (as in `experiments::reso_vs_pid::ExperimentSettings`).
    pub velocity_noise: [f64; 2],
    /// Standard deviation of the localisation noise per axis (m). Default 0.01.
    pub position_noise_m: f64,
    /// Standard deviation of the localisation heading noise (rad). Default 0.5 degrees.
    pub heading_noise_rad: f64,
    /// Seed of all noise (the velocity noise uses `seed + 1`). Default 1.
    pub seed: u64,
    /// Time run after the reference's end (s). Default 3.
    pub settle_s: f64,
    /// Goal tolerance on position (m). Default 0.05.
    pub goal_tolerance_m: f64,
    /// Goal tolerance on heading (rad). Default 0.05.
    pub goal_tolerance_rad: f64,
}

/// The reference [`run_hierarchy_with`] tracks on `plan`: `plan.mpc_reference`, or with
/// [`HierarchyControllerSettings::cruise_fraction`] below 1 the path re-timed at that fraction
/// of the limits.
///
/// # Errors
/// [`SimError::Reference`] if the velocity planner fails.
pub fn hierarchy_reference(
    plan: &PlannedRoute,
    settings: &HierarchySettings,
) -> Result<Trajectory, SimError> {
    let c = &settings.controller;
    if c.cruise_fraction >= 1.0 {
        return Ok(plan.mpc_reference.clone());
    }
    Ok(plan.mpc_reference_for(&c.cruise_limits(), &c.replan_velocity)?)
}

impl Default for HierarchySettings {
    fn default() -> Self {
        Self {
            controller: HierarchyControllerSettings::default(),
            load: Load::Payload { mass_kg: 0.0 },
            velocity_noise: [0.001, 0.003],
            position_noise_m: 0.01,
            heading_noise_rad: 0.5f64.to_radians(),
            seed: 1,
            settle_s: 3.0,
            goal_tolerance_m: 0.05,
            goal_tolerance_rad: 0.05,
        }
    }
}

impl HierarchySettings {
    /// The default settings with `load` and `seed`.
    pub fn with(load: Load, seed: u64) -> Self {
        Self {
            load,
            seed,
            ..Self::default()
        }
    }

    /// These settings with the controller driving the DC motors by voltage
    /// ([`HierarchyControllerSettings::with_motors`]).
    pub fn with_motors(self) -> Self {
        Self {
            controller: self.controller.with_motors(),
            ..self
        }
    }

    /// The plant: the controller's vehicle with this load, its actuation and the velocity
    /// noise (seeded `seed + 1`).
    pub fn plant_settings(&self) -> PlantSettings {
        let noise = NoiseSettings {
            v_std_mps: self.velocity_noise[0],
            omega_std_radps: self.velocity_noise[1],
            seed: self.seed.wrapping_add(1),
        };
        PlantSettings {
            actuation: self.controller.actuation,
            ..self.load.plant_settings(&self.controller.params, noise)
        }
    }

    /// Checks every field (the controller's and the plant's too).
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.controller.validate()?;
        for x in self.velocity_noise {
            non_negative("velocity_noise", x)?;
        }
        non_negative("position_noise_m", self.position_noise_m)?;
        non_negative("heading_noise_rad", self.heading_noise_rad)?;
        non_negative("settle_s", self.settle_s)?;
        positive("goal_tolerance_m", self.goal_tolerance_m)?;
        positive("goal_tolerance_rad", self.goal_tolerance_rad)?;
        self.plant_settings().validate()
    }
}

/// What one high-level tick did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// The controller's command `(v_r, w_r)` given to the RESO.
    pub command: VelocityCommand,
    /// The (noisy) pose the controller was given.
    pub measured_pose: [f64; 3],
    /// True pose at the start of each low-level tick (`t + j LOW_TICK_S`).
    pub poses: [[f64; 3]; LOW_TICKS],
    /// True `(v, omega)` at the start of each low-level tick.
    pub velocities: [[f64; 2]; LOW_TICKS],
    /// Wheel inputs `(T_r, T_l)` the RESO applied in each low-level tick: torques (N m), or
    /// motor voltages (V) under motor drive.
    pub torques: [[f64; 2]; LOW_TICKS],
    /// The RESO's estimates `(d_v_hat, d_omega_hat)` (m/s^2, rad/s^2) in each low-level tick.
    pub estimates: [[f64; 2]; LOW_TICKS],
    /// The wheel torques (N m) at the start of each low-level tick (equal to `torques` under
    /// torque drive; the motors' `k_t i` under voltage drive).
    pub wheel_torques: [[f64; 2]; LOW_TICKS],
    /// The (noisy) velocities `(v, omega)` the controller was given in each low-level tick.
    pub measured_velocities: [[f64; 2]; LOW_TICKS],
    /// The controller's whole low-level output in each low-level tick.
    pub wheel_commands: [WheelCommand; LOW_TICKS],
    /// Peaks of the true vehicle over the tick, at every plant step (1 kHz): `[|v|, |omega|,
    /// |v| + k_vw |omega|]` with the tracking limits' `k_vw`.
    pub peak: [f64; 3],
}

/// The simulated hierarchy: the controller, the plant and the localisation noise; see the
/// [module docs](self).
///
/// # Allocation
/// [`Hierarchy::new`] allocates (the controller's solver and its copy of the reference);
/// [`Hierarchy::tick`] does not.
pub struct Hierarchy {
    controller: HierarchyController,
    plant: Plant,
    localisation: LocalisationNoise,
    faults: FaultInjector,
    wheel_limit: f64,
    k_vw: f64,
    /// The MPC iteration cap the faults set last.
    mpc_cap: Option<usize>,
}

impl Hierarchy {
    /// A hierarchy tracking `reference`, the vehicle at rest at its first pose.
    ///
    /// # Errors
    /// [`SimError`] for bad settings of any part.
    ///
    /// # Allocation
    /// The controller's solver and a copy of `reference`.
    pub fn new(reference: &Trajectory, settings: &HierarchySettings) -> Result<Self, SimError> {
        Self::with_faults(reference, settings, &[])
    }

    /// [`Hierarchy::new`] with `faults` injected around the controller
    /// ([`super::faults`]).
    ///
    /// # Errors
    /// As [`Hierarchy::new`]; a fault out of range is [`SimError::Fault`].
    pub fn with_faults(
        reference: &Trajectory,
        settings: &HierarchySettings,
        faults: &[Fault],
    ) -> Result<Self, SimError> {
        settings.validate()?;
        for f in faults {
            f.validate()
                .map_err(|e| SimError::Fault(format!("{}: {e}", f.text())))?;
            f.check_vehicle(&settings.controller)
                .map_err(|e| SimError::Fault(format!("{}: {e}", f.text())))?;
        }
        let boxes = faults
            .iter()
            .filter(|f| f.kind() == super::faults::FaultKind::Obstacle)
            .count();
        if boxes > MAX_OBSTACLES {
            return Err(SimError::Fault(format!(
                "{boxes} obstacle faults: the collision monitor holds at most {MAX_OBSTACLES}"
            )));
        }
        let mut controller = HierarchyController::new(settings.controller)?;
        controller.set_reference(reference);
        let mut plant = Plant::new(settings.plant_settings()).map_err(SimError::Plant)?;
        let p = reference.first().pose();
        plant.set_state(VehicleState {
            x_m: p[0],
            y_m: p[1],
            theta_rad: p[2],
            ..VehicleState::default()
        });
        Ok(Self {
            controller,
            plant,
            localisation: LocalisationNoise::new(
                settings.position_noise_m,
                settings.heading_noise_rad,
                settings.seed,
            ),
            faults: FaultInjector::new(faults, settings),
            wheel_limit: settings.controller.wheel_output_max(),
            k_vw: settings.controller.tracking.limits.k_vw,
            mpc_cap: None,
        })
    }

    /// The true pose `[x, y, theta]` of the plant.
    pub fn pose(&self) -> [f64; 3] {
        let s = self.plant.state();
        [s.x_m, s.y_m, s.theta_rad]
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &HierarchyController {
        &self.controller
    }

    /// The controller, to give it a new reference between ticks (a route planned again).
    pub fn controller_mut(&mut self) -> &mut HierarchyController {
        &mut self.controller
    }

    /// The faults injected (the obstacles placed).
    pub fn faults(&self) -> &FaultInjector {
        &self.faults
    }

    /// One 20 Hz tick at time `t` (s, on the reference's clock; advance it by
    /// [`HIGH_TICK_S`] per call): the controller's high-level step on the noisy pose, then
    /// [`LOW_TICKS`] low-level steps on the noisy velocities, each followed by 10 plant RK4
    /// steps.
    ///
    /// # Allocation
    /// None.
    pub fn tick(&mut self, t: f64) -> TickReport {
        if let Some(c) = self.faults.plant(t) {
            // In range: the faults were validated.
            let _ = self.plant.set_payload(c.payload);
            let _ = self.plant.set_disturbance(c.disturbance);
        }
        let measured_pose = self.localisation.measure(&self.pose());
        let mut m = PoseMeasurement::fresh(t, measured_pose);
        if !self.faults.is_empty() {
            m = self.faults.pose(t, m);
            let (cap, fail) = self.faults.mpc(t);
            if cap != self.mpc_cap {
                self.controller.set_mpc_iteration_cap(cap);
                self.mpc_cap = cap;
            }
            if fail {
                self.controller.discard_next_solve();
            }
            let p = self.pose();
            let c = &self.controller;
            let offset = c.time_offset_s();
            self.faults
                .place_obstacles(t, c.mpc().trajectory(), offset, [p[0], p[1]]);
            while let Some(b) = self.faults.newly_sensed([p[0], p[1]]) {
                // In range, and at most MAX_OBSTACLES of them (checked at construction).
                let _ = self.controller.sense_obstacle(b);
            }
        }
        // A late high-level step: the previous command holds for `delay` low-level steps.
        let delay = self.faults.delay_steps(t, LOW_TICK_S, LOW_TICKS - 1);
        let command = if delay == 0 {
            self.controller.step_high(&m)
        } else {
            VelocityCommand::default()
        };
        let mut out = TickReport {
            command,
            measured_pose,
            poses: [[0.0; 3]; LOW_TICKS],
            velocities: [[0.0; 2]; LOW_TICKS],
            torques: [[0.0; 2]; LOW_TICKS],
            estimates: [[0.0; 2]; LOW_TICKS],
            wheel_torques: [[0.0; 2]; LOW_TICKS],
            measured_velocities: [[0.0; 2]; LOW_TICKS],
            wheel_commands: [WheelCommand::default(); LOW_TICKS],
            peak: [0.0; 3],
        };
        let k_vw = self.k_vw;
        let mut peak = [0.0f64; 3];
        let mut observe = |s: &VehicleState| {
            let (v, w) = (s.v_mps.abs(), s.omega_radps.abs());
            peak = [peak[0].max(v), peak[1].max(w), peak[2].max(v + k_vw * w)];
        };
        let s0 = self.plant.state();
        observe(s0);
        for j in 0..LOW_TICKS {
            if delay > 0 && j == delay {
                out.command = self.controller.step_high(&m);
            }
            let s = *self.plant.state();
            out.poses[j] = [s.x_m, s.y_m, s.theta_rad];
            out.velocities[j] = [s.v_mps, s.omega_radps];
            let meas = self.plant.measure();
            let u = self.controller.step_low(&VelocityMeasurement {
                v_mps: meas.v_mps,
                omega_radps: meas.omega_radps,
            });
            out.measured_velocities[j] = [meas.v_mps, meas.omega_radps];
            out.wheel_commands[j] = u;
            out.torques[j] = [u.wheels.right, u.wheels.left];
            out.estimates[j] = [u.d_v_hat, u.d_omega_hat];
            let wheels = if self.faults.is_empty() {
                u.wheels
            } else {
                self.faults
                    .wheels(t + j as f64 * LOW_TICK_S, u.wheels, self.wheel_limit)
            };
            out.wheel_torques[j] = self.plant.wheel_torques(wheels);
            self.plant
                .advance_observed(wheels, LOW_TICK_S, &mut observe);
        }
        out.peak = peak;
        out
    }
}

/// The outcome of [`run_hierarchy`].
#[derive(Clone, Debug, PartialEq)]
pub struct HierarchyReport {
    /// The load.
    pub load: Load,
    /// The seed.
    pub seed: u64,
    /// Position error of the true pose against the time-indexed reference, at 100 Hz (m).
    pub position: ErrorStats,
    /// Cross-track error (m), as [`cross_track_error`](agv_controllers::geometry::cross_track_error).
    pub cross_track: ErrorStats,
    /// Every pose of the plan after the first as a goal (B and C for the paper's task).
    pub goals: Vec<GoalCheck>,
    /// High-level ticks run.
    pub ticks: usize,
    /// MPC fallback commands.
    pub fallbacks: usize,
    /// MPC commands outside the kinematic limits (tolerance 1e-9).
    pub command_violations: usize,
    /// Largest |wheel torque| applied (N m).
    pub max_torque_nm: f64,
    /// The vehicle's torque limit (N m).
    pub torque_limit_nm: f64,
    /// Non-finite wheel torques.
    pub non_finite_torques: usize,
    /// Largest true |v| (m/s) and |omega| (rad/s), at every plant step (1 kHz).
    pub max_velocity: [f64; 2],
    /// Largest true `|v| + k_vw |omega|` (m/s, the diamond of the tracking limits), at every
    /// plant step.
    pub max_diamond: f64,
    /// The driven path is collision-free against the footprint grid.
    pub collision_free: bool,
    /// Smallest clearance of the driven path to the footprint grid's blocking cells (m).
    pub min_clearance_m: f64,
    /// Largest |RESO output| per wheel: torque (N m) or motor voltage (V), by
    /// [`HierarchyControllerSettings::actuation`].
    pub max_wheel_input: f64,
    /// The RESO's final estimates of the total mass (kg) and yaw inertia (kg m^2), with the
    /// payload-adaptive `b0` ([`HierarchyControllerSettings::adaptive_b0`]).
    pub estimate: Option<[f64; 2]>,
    /// The run at 100 Hz.
    pub log: Vec<HierarchyLogRow>,
}

/// One low-level (100 Hz) row of a hierarchy run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchyLogRow {
    /// Time (s).
    pub t: f64,
    /// True pose `[x, y, theta]`.
    pub pose: [f64; 3],
    /// The reference at `t`, `[x, y, theta]`.
    pub reference: [f64; 3],
    /// The reference's `(v, omega)` at `t`.
    pub reference_velocity: [f64; 2],
    /// The MPC's command `(v_r, w_r)` in force.
    pub command: [f64; 2],
    /// True `(v, omega)`.
    pub velocity: [f64; 2],
    /// The RESO's wheel outputs `(right, left)`: N m, or V under motor drive.
    pub wheel_input: [f64; 2],
    /// The wheel torques `(T_r, T_l)` (N m).
    pub wheel_torque: [f64; 2],
    /// The RESO's estimates `(d_v_hat, d_omega_hat)`.
    pub estimate: [f64; 2],
}

impl HierarchyReport {
    /// Writes [`HierarchyReport::log`] as CSV with the header
    /// `t,x,y,theta,x_ref,y_ref,theta_ref,v_ref,w_ref,v_cmd,w_cmd,v,w,u_right,u_left,torque_right,torque_left,d_v_hat,d_w_hat`
    /// (`u_*` are N m under torque drive, V under motor drive).
    ///
    /// # Errors
    /// The writer's.
    pub fn write_csv<W: std::io::Write>(&self, mut out: W) -> std::io::Result<()> {
        writeln!(
            out,
            "t,x,y,theta,x_ref,y_ref,theta_ref,v_ref,w_ref,v_cmd,w_cmd,v,w,u_right,u_left,torque_right,torque_left,d_v_hat,d_w_hat"
        )?;
        for r in &self.log {
            writeln!(
                out,
                "{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                r.t,
                r.pose[0],
                r.pose[1],
                r.pose[2],
                r.reference[0],
                r.reference[1],
                r.reference[2],
                r.reference_velocity[0],
                r.reference_velocity[1],
                r.command[0],
                r.command[1],
                r.velocity[0],
                r.velocity[1],
                r.wheel_input[0],
                r.wheel_input[1],
                r.wheel_torque[0],
                r.wheel_torque[1],
                r.estimate[0],
                r.estimate[1]
            )?;
        }
        out.flush()
    }
}

impl HierarchyReport {
    /// All goals reached.
    pub fn goals_reached(&self) -> bool {
        self.goals.iter().all(|g| g.reached)
    }
}

/// [`run_hierarchy_with`] with the default settings, `load` and `seed`.
///
/// # Errors
/// As [`run_hierarchy_with`].
pub fn run_hierarchy(
    plan: &PlannedRoute,
    load: Load,
    seed: u64,
) -> Result<HierarchyReport, SimError> {
    run_hierarchy_with(plan, &HierarchySettings::with(load, seed))
}

/// Runs the hierarchy on `plan.mpc_reference` from its first pose, at rest, until its end plus
/// the settle time; checks every pose of `plan.poses` after the first as a goal (each
/// intermediate one, B for the paper's task, over the time the reference stands there, the last,
/// C, at the end) and the driven path against `plan.footprint`.
///
/// # Errors
/// [`SimError`] for bad settings.
///
/// # Allocation
/// The hierarchy, the log and the driven path; the ticks themselves allocate nothing.
pub fn run_hierarchy_with(
    plan: &PlannedRoute,
    settings: &HierarchySettings,
) -> Result<HierarchyReport, SimError> {
    run_hierarchy_observed(plan, settings, &mut |_| {})
}

/// [`run_hierarchy_with`], showing each tick to `observe` ([`crate::observe`]).
///
/// # Errors
/// As [`run_hierarchy_with`].
pub fn run_hierarchy_observed(
    plan: &PlannedRoute,
    settings: &HierarchySettings,
    observe: crate::observe::Observer<'_>,
) -> Result<HierarchyReport, SimError> {
    let tr = &hierarchy_reference(plan, settings)?;
    let mut h = Hierarchy::new(tr, settings)?;
    let goals: &[Pose] = plan.poses.get(1..).unwrap_or(&[]);
    let t0 = tr.first().t;
    let t_end = tr.last().t + settings.settle_s;
    let ticks = ((t_end - t0) / HIGH_TICK_S).ceil().max(1.0) as usize;
    let n = ticks * LOW_TICKS + 1;
    let mut scorer = RunScorer::new(
        tr,
        goals,
        t_end,
        HIGH_TICK_S,
        [settings.goal_tolerance_m, settings.goal_tolerance_rad],
        n,
    );
    let limits = settings.controller.tracking.limits;
    let (mut violations, mut non_finite, mut max_torque) = (0, 0, 0.0f64);
    let mut max_input = 0.0f64;
    let mut peak = [0.0f64; 3];
    let mut log = Vec::with_capacity(n);
    for k in 0..ticks {
        let t = t0 + k as f64 * HIGH_TICK_S;
        let out = h.tick(t);
        let command = [out.command.v_mps, out.command.omega_radps];
        if !limits.contains(command[0], command[1], 1e-9) {
            violations += 1;
        }
        for j in 0..LOW_TICKS {
            let tj = t + j as f64 * LOW_TICK_S;
            // The reference sample scored against is the one logged.
            let r = scorer.score(tj, &out.poses[j]);
            for (x, tq) in out.torques[j].into_iter().zip(out.wheel_torques[j]) {
                if x.is_finite() && tq.is_finite() {
                    max_input = max_input.max(x.abs());
                    max_torque = max_torque.max(tq.abs());
                } else {
                    non_finite += 1;
                }
            }
            log.push(HierarchyLogRow {
                t: tj,
                pose: out.poses[j],
                reference: [r.x, r.y, r.theta],
                reference_velocity: [r.v_ref, r.w_ref],
                command,
                velocity: out.velocities[j],
                wheel_input: out.torques[j],
                wheel_torque: out.wheel_torques[j],
                estimate: out.estimates[j],
            });
        }
        for (p, x) in peak.iter_mut().zip(out.peak) {
            *p = p.max(x);
        }
        observe(&crate::observe::TickView {
            k,
            t,
            t0,
            report: &out,
            hierarchy: &h,
        });
    }
    scorer.score(t0 + ticks as f64 * HIGH_TICK_S, &h.pose());
    let score = scorer.finish(Some(&plan.footprint));
    Ok(HierarchyReport {
        load: settings.load,
        seed: settings.seed,
        position: score.position,
        cross_track: score.cross_track,
        goals: score.goals,
        ticks,
        fallbacks: h.controller().mpc().stats().fallbacks,
        command_violations: violations,
        max_torque_nm: max_torque,
        torque_limit_nm: settings.controller.params.wheel_torque_max_nm,
        non_finite_torques: non_finite,
        max_velocity: [peak[0], peak[1]],
        max_diamond: peak[2],
        collision_free: score.collision_free,
        min_clearance_m: score.min_clearance_m,
        max_wheel_input: max_input,
        estimate: h
            .controller()
            .reso()
            .estimator()
            .map(|e| [e.mass_kg(), e.inertia_kgm2()]),
        log,
    })
}

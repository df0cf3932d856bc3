//! The full hierarchy (paper Sections III-V, issue 4 item 7): the tracking MPC
//! (`equ:MPC_new`, [`TrackingMpc`]) at 20 Hz, the RESO dynamic controller (`eq18`-`eq22`,
//! [`ResoController`]) at 100 Hz, and the plant of `eq1` ([`Plant`], RK4 at 1 kHz), joined
//! tick by tick.
//!
//! One high-level tick at time `t` ([`Hierarchy::tick`]):
//!
//! ```text
//! z_meas = z(t) + n,  n ~ N(0, diag(s_p^2, s_p^2, s_th^2))   (seeded localisation noise)
//! (v_r, w_r) = MPC(t, z_meas)                                  (one solve)
//! repeat 5:  (T_r, T_l) = RESO(v_meas, w_meas; v_r, w_r)       (100 Hz)
//!            plant: 10 RK4 steps of 1 ms with (T_r, T_l) held  (1 kHz)
//! ```
//!
//! Time is passed in; there are no threads, so the same code runs in a test, a benchmark and
//! an embedded loop. The controllers see only measurements: the pose (with localisation
//! noise) and the velocities (with the plant's encoder noise); the true pose is read only to
//! score the run.
//!
//! [`run_hierarchy`] runs the paper's scenario ([`crate::scenario::plan_paper`]) on the
//! MPC-planned reference with a payload of 0 or 60 kg, or case 2 of the RESO experiment
//! ([`Case::Two`]: payload `3 M_0`, `f_e = 0.2 M`, `tau_e = 0.2 I`), and scores the true pose
//! against the time-indexed reference at 100 Hz (e_max, e_mean, e_rmse), as
//! [`crate::kinematic::simulate`] does on the kinematic model.

use crate::dynamics::Case;
use crate::kinematic::{cross_track_error, wrap_angle, ErrorStats, GoalCheck, LocalisationNoise};
use crate::map::Pose;
use crate::scenario::{PlannedScenario, ScenarioSettings};
use crate::tracking::{TrackCommand, Tracker, TrackingError, TrackingMpc, TrackingSettings};
use crate::velocity::Trajectory;
use agv_runtime::limits::KinematicLimits;
use agv_runtime::observer::{ResoController, ResoError, ResoSettings};
use agv_runtime::plant::{
    Actuation, Disturbance, NoiseSettings, ParamError, Payload, Plant, PlantSettings,
    VehicleParams, VehicleState, WheelInput,
};

/// High-level (MPC) period (s): 20 Hz.
pub const HIGH_TICK_S: f64 = 0.05;
/// Low-level (RESO) ticks per high-level tick.
pub const LOW_TICKS: usize = 5;
/// Low-level (RESO) period (s): 100 Hz.
pub const LOW_TICK_S: f64 = HIGH_TICK_S / LOW_TICKS as f64;
/// Plant RK4 step (s): 1 kHz.
pub const PLANT_DT_S: f64 = 0.001;

/// What the vehicle carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Load {
    /// A payload of `mass_kg` at the vehicle's centre, no external force or torque.
    Payload {
        /// Payload mass (kg).
        mass_kg: f64,
    },
    /// Case 2 of the RESO experiment ([`Case::Two`]): a payload of three times the vehicle's
    /// mass and `f_e = 0.2 M`, `tau_e = 0.2 I` with the loaded `M`, `I`.
    Case2,
    /// A payload of `mass_kg` at the vehicle's centre and a constant external force `force_n`
    /// (N, along the heading) and torque `torque_nm` (N m).
    Custom {
        /// Payload mass (kg).
        mass_kg: f64,
        /// External force `f_e` (N).
        force_n: f64,
        /// External torque `tau_e` (N m).
        torque_nm: f64,
    },
}

impl Load {
    /// A short name: `payload_0kg`, `payload_60kg`, `case2`, `payload_60kg_f6n_t0.5nm`.
    pub fn name(&self) -> String {
        match *self {
            Load::Payload { mass_kg } => format!("payload_{mass_kg}kg"),
            Load::Case2 => "case2".to_string(),
            Load::Custom {
                mass_kg,
                force_n,
                torque_nm,
            } => format!("payload_{mass_kg}kg_f{force_n}n_t{torque_nm}nm"),
        }
    }

    /// The key of a hierarchy run in `agv simulate`'s `schemes`: `hierarchy_0kg`,
    /// `hierarchy_60kg`, `hierarchy_case2`, or `hierarchy_` + [`Load::name`] for a custom load.
    pub fn scheme_key(&self) -> String {
        match *self {
            Load::Payload { mass_kg } => format!("hierarchy_{}kg", mass_kg.round() as i64),
            Load::Case2 => "hierarchy_case2".to_string(),
            Load::Custom { .. } => format!("hierarchy_{}", self.name()),
        }
    }

    /// A label for captions: `0 kg`, `60 kg`, `case 2`, or the payload with `+ f_e, tau_e`.
    pub fn label(&self) -> String {
        match *self {
            Load::Payload { mass_kg } => format!("{} kg", mass_kg.round() as i64),
            Load::Case2 => "case 2".to_string(),
            Load::Custom { mass_kg, .. } => format!("{} kg + f_e, tau_e", mass_kg.round() as i64),
        }
    }

    /// The payload mass (kg).
    pub fn payload_kg(&self, params: &VehicleParams) -> f64 {
        match *self {
            Load::Payload { mass_kg } | Load::Custom { mass_kg, .. } => mass_kg,
            Load::Case2 => 3.0 * params.mass_kg,
        }
    }

    /// The plant of this load for vehicle `params` with velocity-measurement `noise` (RK4 at
    /// [`PLANT_DT_S`]).
    pub fn plant_settings(&self, params: &VehicleParams, noise: NoiseSettings) -> PlantSettings {
        let base = match *self {
            Load::Payload { mass_kg } => PlantSettings {
                payload: Payload {
                    mass_kg,
                    offset_m: [0.0, 0.0],
                },
                ..Case::One.plant_settings(params, noise)
            },
            Load::Case2 => Case::Two.plant_settings(params, noise),
            Load::Custom {
                mass_kg,
                force_n,
                torque_nm,
            } => PlantSettings {
                payload: Payload {
                    mass_kg,
                    offset_m: [0.0, 0.0],
                },
                disturbance: Disturbance::Constant { force_n, torque_nm },
                ..Case::One.plant_settings(params, noise)
            },
        };
        PlantSettings {
            dt_s: PLANT_DT_S,
            ..base
        }
    }
}

/// Settings of [`Hierarchy`] and [`run_hierarchy_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchySettings {
    /// The vehicle (plant and RESO torque limit). Default [`VehicleParams::default`].
    pub params: VehicleParams,
    /// The load. Default no payload.
    pub load: Load,
    /// The tracking MPC; `tick_s` is forced to [`HIGH_TICK_S`] and `limits` to
    /// [`HierarchySettings::limits`]. Default [`hierarchy_tracking`]: that of
    /// `ScenarioSettings::plain().lag_aware()` retuned to the RESO low level (no lead, the
    /// pose filter's response time constant one command period).
    pub tracking: TrackingSettings,
    /// Kinematic limits of the MPC. Default the paper's.
    pub limits: KinematicLimits,
    /// The RESO controller; `wheel_output_max` is replaced by the vehicle's torque limit (or
    /// the motors' voltage limit, see [`HierarchySettings::actuation`]) and `dt_s`,
    /// `command_period_s` by [`LOW_TICK_S`], [`HIGH_TICK_S`]. Default the paper's.
    pub reso: ResoSettings,
    /// What the RESO drives: wheel torques (`eq1` as written, the default) or motor voltages
    /// through the plant's DC motors, as on the paper's vehicle
    /// ([`HierarchySettings::with_motors`]).
    pub actuation: Actuation,
    /// Standard deviation of the velocity measurement noise (m/s, rad/s). Default 0.001 and
    /// 0.003 (as in [`crate::dynamics::ExperimentSettings`]).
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

/// The tracking MPC's settings for the hierarchy: `ScenarioSettings::plain().lag_aware()`'s
/// (the paper's MPC with the [`crate::tracking::PoseFilter`]) with two changes for the RESO low
/// level, whose held-slope command feed-forward
/// ([`agv_runtime::observer::CommandDerivative::HeldSlope`]) makes the vehicle reach a new
/// command within about one command period rather than lag it by the kinematic simulator's
/// 0.1 s:
///
/// * no lead (`lead_s` = 0): a lead of 0.1 s, right for the kinematic model, drives ahead of
///   the reference here (seed 1, 0 kg: e_max 0.030 m with it, 0.010 m without);
/// * the pose filter's dead reckoning with a response time constant of [`HIGH_TICK_S`]
///   (rate limits unchanged).
pub fn hierarchy_tracking() -> TrackingSettings {
    let t = ScenarioSettings::plain().lag_aware().tracking;
    TrackingSettings {
        lead_s: 0.0,
        pose_filter: t.pose_filter.map(|f| crate::tracking::PoseFilter {
            response: crate::kinematic::VelocityResponse {
                time_constant_s: HIGH_TICK_S,
                ..f.response
            },
            ..f
        }),
        ..t
    }
}

impl Default for HierarchySettings {
    fn default() -> Self {
        let sc = ScenarioSettings::plain().lag_aware();
        Self {
            params: VehicleParams::default(),
            load: Load::Payload { mass_kg: 0.0 },
            tracking: hierarchy_tracking(),
            limits: sc.limits,
            reso: ResoSettings::default(),
            actuation: Actuation::Torque,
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

    /// These settings driving the plant's DC motors by voltage, as the paper's vehicle is
    /// driven (its Figs. 12c and 13c): the RESO's outputs are the motor voltages of `eq22`,
    /// limited to the motors' `voltage_max_v`, with `M_v = M_omega = 20` (back-EMF takes about
    /// 4 V per wheel at 0.4 m/s, so the torque-drive bounds of 10 are too tight).
    pub fn with_motors(self) -> Self {
        Self {
            actuation: Actuation::DcMotor,
            reso: ResoSettings {
                m_v: 20.0,
                m_omega: 20.0,
                ..self.reso
            },
            ..self
        }
    }

    /// The RESO's per-wheel output limit: the torque limit (N m) or the voltage limit (V).
    pub fn wheel_output_max(&self) -> f64 {
        match self.actuation {
            Actuation::Torque => self.params.wheel_torque_max_nm,
            Actuation::DcMotor => self.params.motor.voltage_max_v,
        }
    }

    /// Checks the fields of this struct (the parts check their own on construction).
    ///
    /// # Errors
    /// [`HierarchyError::Setting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), HierarchyError> {
        let nonneg = [
            ("velocity_noise", self.velocity_noise[0]),
            ("velocity_noise", self.velocity_noise[1]),
            ("position_noise_m", self.position_noise_m),
            ("heading_noise_rad", self.heading_noise_rad),
            ("settle_s", self.settle_s),
        ];
        for (name, x) in nonneg {
            if !(x.is_finite() && x >= 0.0) {
                return Err(HierarchyError::Setting(name));
            }
        }
        for (name, x) in [
            ("goal_tolerance_m", self.goal_tolerance_m),
            ("goal_tolerance_rad", self.goal_tolerance_rad),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(HierarchyError::Setting(name));
            }
        }
        Ok(())
    }
}

/// Why the hierarchy could not be built or run.
#[derive(Debug, thiserror::Error)]
pub enum HierarchyError {
    /// The tracking MPC.
    #[error("tracking: {0}")]
    Tracking(#[from] TrackingError),
    /// The RESO controller.
    #[error("reso: {0}")]
    Reso(#[from] ResoError),
    /// The plant.
    #[error("plant: {0}")]
    Plant(#[from] ParamError),
    /// A setting of [`HierarchySettings`] is out of range.
    #[error("hierarchy setting `{0}` is out of range")]
    Setting(&'static str),
}

/// What one high-level tick did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// The MPC's command `(v_r, w_r)` given to the RESO.
    pub command: TrackCommand,
    /// The (noisy) pose the MPC was given.
    pub measured_pose: [f64; 3],
    /// True pose at the start of each low-level tick (`t + j LOW_TICK_S`).
    pub poses: [[f64; 3]; LOW_TICKS],
    /// True `(v, omega)` at the start of each low-level tick.
    pub velocities: [[f64; 2]; LOW_TICKS],
    /// Wheel inputs `(T_r, T_l)` the RESO applied in each low-level tick: torques (N m), or
    /// motor voltages (V) under [`Actuation::DcMotor`].
    pub torques: [[f64; 2]; LOW_TICKS],
    /// The RESO's estimates `(d_v_hat, d_omega_hat)` (m/s^2, rad/s^2) in each low-level tick.
    pub estimates: [[f64; 2]; LOW_TICKS],
    /// The wheel torques (N m) at the start of each low-level tick (equal to `torques` under
    /// torque drive; the motors' `k_t i` under voltage drive).
    pub wheel_torques: [[f64; 2]; LOW_TICKS],
}

/// The tick-driven hierarchy: tracking MPC, RESO and plant; see the [module docs](self).
///
/// # Allocation
/// [`Hierarchy::new`] allocates (the MPC's solver and its copy of the reference);
/// [`Hierarchy::tick`] does not.
pub struct Hierarchy {
    mpc: TrackingMpc,
    reso: ResoController,
    plant: Plant,
    localisation: LocalisationNoise,
}

impl Hierarchy {
    /// A hierarchy tracking `reference`, the vehicle at rest at its first pose.
    ///
    /// # Errors
    /// [`HierarchyError`] for bad settings of any part.
    ///
    /// # Allocation
    /// The MPC's solver and a copy of `reference`.
    pub fn new(
        reference: &Trajectory,
        settings: &HierarchySettings,
    ) -> Result<Self, HierarchyError> {
        settings.validate()?;
        let tracking = TrackingSettings {
            tick_s: HIGH_TICK_S,
            limits: settings.limits,
            ..settings.tracking
        };
        let mpc = TrackingMpc::new(reference, tracking)?;
        let reso = ResoController::new(ResoSettings {
            wheel_output_max: settings.wheel_output_max(),
            dt_s: LOW_TICK_S,
            command_period_s: HIGH_TICK_S,
            ..settings.reso
        })?;
        let noise = NoiseSettings {
            v_std_mps: settings.velocity_noise[0],
            omega_std_radps: settings.velocity_noise[1],
            seed: settings.seed.wrapping_add(1),
        };
        let mut plant = Plant::new(PlantSettings {
            actuation: settings.actuation,
            ..settings.load.plant_settings(&settings.params, noise)
        })?;
        let p = reference.first().pose();
        plant.set_state(VehicleState {
            x_m: p[0],
            y_m: p[1],
            theta_rad: p[2],
            ..VehicleState::default()
        });
        Ok(Self {
            mpc,
            reso,
            plant,
            localisation: LocalisationNoise::new(
                settings.position_noise_m,
                settings.heading_noise_rad,
                settings.seed,
            ),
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

    /// The tracking MPC.
    pub fn mpc(&self) -> &TrackingMpc {
        &self.mpc
    }

    /// The RESO controller.
    pub fn reso(&self) -> &ResoController {
        &self.reso
    }

    /// One 20 Hz tick at time `t` (s, on the reference's clock; advance it by
    /// [`HIGH_TICK_S`] per call): one MPC solve on the noisy pose, then [`LOW_TICKS`] RESO
    /// ticks, each followed by 10 plant RK4 steps.
    ///
    /// # Allocation
    /// None.
    pub fn tick(&mut self, t: f64) -> TickReport {
        let measured_pose = self.localisation.measure(&self.pose());
        let command = self.mpc.tick(t, &measured_pose);
        // The MPC's command is projected onto the limit set, hence finite; a rejected command
        // would keep the previous one.
        let _ = self.reso.set_command(command.v, command.w);
        let mut out = TickReport {
            command,
            measured_pose,
            poses: [[0.0; 3]; LOW_TICKS],
            velocities: [[0.0; 2]; LOW_TICKS],
            torques: [[0.0; 2]; LOW_TICKS],
            estimates: [[0.0; 2]; LOW_TICKS],
            wheel_torques: [[0.0; 2]; LOW_TICKS],
        };
        for j in 0..LOW_TICKS {
            let s = *self.plant.state();
            out.poses[j] = [s.x_m, s.y_m, s.theta_rad];
            out.velocities[j] = [s.v_mps, s.omega_radps];
            let m = self.plant.measure();
            let u = self.reso.step(m.v_mps, m.omega_radps);
            out.torques[j] = [u.right, u.left];
            out.estimates[j] = [u.d_v_hat, u.d_omega_hat];
            out.wheel_torques[j] = self.plant.wheel_torques(WheelInput {
                right: u.right,
                left: u.left,
            });
            self.plant.advance(
                WheelInput {
                    right: u.right,
                    left: u.left,
                },
                LOW_TICK_S,
            );
        }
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
    /// Cross-track error (m), as [`cross_track_error`].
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
    /// Largest true |v| (m/s) and |omega| (rad/s).
    pub max_velocity: [f64; 2],
    /// The driven path is collision-free against the footprint grid.
    pub collision_free: bool,
    /// Smallest clearance of the driven path to the footprint grid's blocking cells (m).
    pub min_clearance_m: f64,
    /// Largest |RESO output| per wheel: torque (N m) or motor voltage (V), by
    /// [`HierarchySettings::actuation`].
    pub max_wheel_input: f64,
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
    plan: &PlannedScenario,
    load: Load,
    seed: u64,
) -> Result<HierarchyReport, HierarchyError> {
    run_hierarchy_with(plan, &HierarchySettings::with(load, seed))
}

/// Runs the hierarchy on `plan.mpc_reference` from its first pose, at rest, until its end plus
/// the settle time; checks every pose of `plan.poses` after the first as a goal (each
/// intermediate one, B for the paper's task, over the time the reference stands there, the last,
/// C, at the end) and the driven path against `plan.footprint`.
///
/// # Errors
/// [`HierarchyError`] for bad settings.
///
/// # Allocation
/// The hierarchy and the error series; the ticks themselves allocate nothing.
pub fn run_hierarchy_with(
    plan: &PlannedScenario,
    settings: &HierarchySettings,
) -> Result<HierarchyReport, HierarchyError> {
    let tr = &plan.mpc_reference;
    let mut h = Hierarchy::new(tr, settings)?;
    let goals: &[Pose] = plan.poses.get(1..).unwrap_or(&[]);
    let t0 = tr.first().t;
    let t_end = tr.last().t + settings.settle_s;
    let ticks = ((t_end - t0) / HIGH_TICK_S).ceil().max(1.0) as usize;
    let n = ticks * LOW_TICKS + 1;
    let mut pos_err = Vec::with_capacity(n);
    let mut cross = Vec::with_capacity(n);
    let mut driven: Vec<[f64; 2]> = Vec::with_capacity(n);
    // Goal windows: each intermediate goal (B) while the reference stands at it (plus a tick),
    // the last (C) at the end.
    let windows: Vec<(f64, f64)> = goals
        .iter()
        .enumerate()
        .map(|(gi, g)| {
            let mut at = tr
                .samples()
                .iter()
                .filter(|p| (p.x - g.x).hypot(p.y - g.y) < 1e-6)
                .map(|p| p.t);
            let a = at.next().unwrap_or(tr.last().t);
            let b = at.next_back().unwrap_or(a);
            if gi + 1 == goals.len() {
                (t_end - 0.5 * HIGH_TICK_S, f64::INFINITY)
            } else {
                (a, b + HIGH_TICK_S)
            }
        })
        .collect();
    let mut best = vec![(f64::INFINITY, f64::INFINITY, f64::INFINITY); goals.len()];
    let (tol_p, tol_h) = (settings.goal_tolerance_m, settings.goal_tolerance_rad);
    let mut score = |tm: f64, p: &[f64; 3], best: &mut [(f64, f64, f64)]| {
        let r = tr.sample_at(tm);
        pos_err.push((p[0] - r.x).hypot(p[1] - r.y));
        cross.push(cross_track_error(tr, [p[0], p[1]], tr.index_at(tm), r.s));
        driven.push([p[0], p[1]]);
        for (gi, g) in goals.iter().enumerate() {
            let (a, b) = windows[gi];
            if tm >= a && tm <= b {
                let ep = (p[0] - g.x).hypot(p[1] - g.y);
                let eh = wrap_angle(p[2] - g.theta).abs();
                let sc = (ep / tol_p).max(eh / tol_h);
                if sc < best[gi].0 {
                    best[gi] = (sc, ep, eh);
                }
            }
        }
        r
    };
    let (mut violations, mut non_finite, mut max_torque) = (0, 0, 0.0f64);
    let mut max_input = 0.0f64;
    let mut max_vel = [0.0f64; 2];
    let mut log = Vec::with_capacity(n);
    for k in 0..ticks {
        let t = t0 + k as f64 * HIGH_TICK_S;
        let out = h.tick(t);
        if !settings.limits.contains(out.command.v, out.command.w, 1e-9) {
            violations += 1;
        }
        for j in 0..LOW_TICKS {
            let tj = t + j as f64 * LOW_TICK_S;
            // The reference sample scored against is the one logged.
            let r = score(tj, &out.poses[j], &mut best);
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
                command: [out.command.v, out.command.w],
                velocity: out.velocities[j],
                wheel_input: out.torques[j],
                wheel_torque: out.wheel_torques[j],
                estimate: out.estimates[j],
            });
            max_vel[0] = max_vel[0].max(out.velocities[j][0].abs());
            max_vel[1] = max_vel[1].max(out.velocities[j][1].abs());
        }
    }
    score(t0 + ticks as f64 * HIGH_TICK_S, &h.pose(), &mut best);
    let check = plan.footprint.check_polyline(&driven);
    Ok(HierarchyReport {
        load: settings.load,
        seed: settings.seed,
        position: ErrorStats::of(&pos_err),
        cross_track: ErrorStats::of(&cross),
        goals: goals
            .iter()
            .zip(&best)
            .map(|(g, b)| GoalCheck {
                goal: *g,
                position_error_m: b.1,
                heading_error_rad: b.2,
                reached: b.0 <= 1.0,
            })
            .collect(),
        ticks,
        fallbacks: h.mpc.stats().fallbacks,
        command_violations: violations,
        max_torque_nm: max_torque,
        torque_limit_nm: settings.params.wheel_torque_max_nm,
        non_finite_torques: non_finite,
        max_velocity: max_vel,
        collision_free: check.is_collision_free(),
        min_clearance_m: check.min_clearance_m,
        max_wheel_input: max_input,
        log,
    })
}

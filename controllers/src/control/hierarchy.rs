//! The hierarchical controller that runs on the vehicle (paper Sections III.C and IV): the
//! tracking MPC (`equ:MPC_new`, [`TrackingMpc`]) at 20 Hz and the RESO dynamic controller
//! (`eq18`-`eq22`, [`ResoController`]) at 100 Hz, [`LOW_TICKS`] low-level steps per high-level
//! step. No plant, no noise, no true state: measurements in, commands out.
//!
//! ```text
//! every HIGH_TICK_S (50 ms):  (v_r, w_r), status = step_high(pose measurement)   one MPC solve
//! every LOW_TICK_S  (10 ms):  (T_r, T_l) or (V_r, V_l) = step_low(v, omega)     RESO, eq22
//! ```
//!
//! Time is passed in and there are no threads, so the same controller runs in a test, a
//! benchmark, the simulator (`sim::hierarchy` joins it to the plant and the noise), an
//! embedded loop or behind a C ABI. The inputs and outputs ([`PoseMeasurement`],
//! [`VelocityCommand`], [`VelocityMeasurement`], [`WheelCommand`]) are `#[repr(C)]` `Copy`
//! structs of `f64`s, `bool`s and `u8` enums, to be carried as they are.
//!
//! A pose that localisation marks invalid, that is older than
//! [`HierarchyControllerSettings::max_pose_age_s`] (or stamped after the step's time), or that is
//! not finite is not used: the MPC applies the stage of its last good plan that covers the time
//! (or a stop), as for an unusable solve, and the command says [`CommandStatus::PoseRejected`].

use super::obstacles::{CollisionMonitor, CollisionMonitorSettings, ObstacleBox, ObstacleError};
use super::pose_filter::{PoseFilter, VelocityResponse};
use super::supervisor::{StopReason, Supervisor, SupervisorSettings, SupervisorState, TickFacts};
pub use super::tracker::CommandStatus;
use super::tracker::{project_command, TrackCommand, Tracker};
use super::tracking::{TrackingError, TrackingMpc, TrackingSettings};
use crate::planning::velocity::{Trajectory, TrajectorySample, VelocitySettings};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::observer::{
    PayloadAdaptation, ResoController, ResoError, ResoSettings, SampleStatus, VelocityEnvelope,
};
use agv_runtime::setting::{positive, BadSetting};
use agv_runtime::vehicle::{Actuation, VehicleParams, WheelInput};

/// High-level (MPC) period (s): 20 Hz.
pub const HIGH_TICK_S: f64 = 0.05;
/// Low-level (RESO) steps per high-level step.
pub const LOW_TICKS: usize = 5;
/// Low-level (RESO) period (s): 100 Hz.
pub const LOW_TICK_S: f64 = HIGH_TICK_S / LOW_TICKS as f64;

/// Gain (1/s) of the speed limiter's barrier ([`VelocityEnvelope::gain`]): the measured
/// velocity approaches its cap with a time constant of 50 ms. At 5/s (the paper's `|K|`) the
/// barrier starts braking 0.08 m/s below the limit and the vehicle falls behind a reference
/// that cruises at it (seed 1, 0 kg: e_max 0.033 m against 0.011 without it); at 50/s the
/// noise on the measurement reaches the caps (diamond 1.018).
pub const LIMITER_GAIN: f64 = 20.0;
/// Margin of the speed limiter's caps ([`VelocityEnvelope::margin`]): the caps are 0.98 of the
/// limits, since the noise on the measured velocities (0.003 rad/s) makes the true turn rate
/// jitter by about 0.01 rad/s around a steady cap. The reference cruises lower still
/// ([`HierarchyControllerSettings::cruise_fraction`]), so the MPC can catch up.
/// Caps at 0.99 with a cruise at 0.97 let a debug-profile case-2 run reach 1.015 `w_max`.
pub const LIMITER_MARGIN: f64 = -0.02;

/// A pose from localisation, the input of [`HierarchyController::step_high`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PoseMeasurement {
    /// Time of this high-level step (s), on the reference's clock.
    pub time_s: f64,
    /// Measured x (m).
    pub x_m: f64,
    /// Measured y (m).
    pub y_m: f64,
    /// Measured heading (rad).
    pub theta_rad: f64,
    /// When the pose was measured (s, the same clock).
    pub stamp_s: f64,
    /// Localisation vouches for the pose.
    pub valid: bool,
}

impl PoseMeasurement {
    /// A valid pose `[x, y, theta]` measured at `time_s`, given at that time.
    pub fn fresh(time_s: f64, pose: [f64; 3]) -> Self {
        Self {
            time_s,
            x_m: pose[0],
            y_m: pose[1],
            theta_rad: pose[2],
            stamp_s: time_s,
            valid: true,
        }
    }

    /// `[x, y, theta]`.
    pub fn pose(&self) -> [f64; 3] {
        [self.x_m, self.y_m, self.theta_rad]
    }
}

/// The high-level command, the output of [`HierarchyController::step_high`]; the RESO tracks
/// it until the next one.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VelocityCommand {
    /// Linear velocity `v_r` (m/s).
    pub v_mps: f64,
    /// Angular velocity `omega_r` (rad/s).
    pub omega_radps: f64,
    /// How the command came about.
    pub status: CommandStatus,
    /// The last guard ([`super::tracker::project_command`]) changed the command.
    pub projected: bool,
}

/// Measured velocities (encoders), the input of [`HierarchyController::step_low`]. A non-finite
/// value is handled as [`SampleStatus`] says.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VelocityMeasurement {
    /// Linear velocity `v` (m/s).
    pub v_mps: f64,
    /// Angular velocity `omega` (rad/s).
    pub omega_radps: f64,
}

/// The low-level output of [`HierarchyController::step_low`]: the wheel inputs of `eq22` and
/// the RESO's estimates (for logging and a supervisor).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelCommand {
    /// Wheel inputs: torques (N m) or motor voltages (V), by [`WheelCommand::actuation`],
    /// within the vehicle's limit.
    pub wheels: WheelInput,
    /// Estimate of the total uncertainty `d_v` (`eq18`, m/s^2).
    pub d_v_hat: f64,
    /// Estimate of `d_omega` (`eq19`, rad/s^2).
    pub d_omega_hat: f64,
    /// What [`WheelCommand::wheels`] are.
    pub actuation: Actuation,
    /// What the RESO did with the `v` sample.
    pub v_status: SampleStatus,
    /// What the RESO did with the `omega` sample.
    pub omega_status: SampleStatus,
}

/// Settings of [`HierarchyController`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchyControllerSettings {
    /// The vehicle: its torque or voltage limit bounds the RESO's outputs. Default
    /// [`VehicleParams::default`].
    pub params: VehicleParams,
    /// The tracking MPC (with its kinematic limits); its `tick_s` must be [`HIGH_TICK_S`].
    /// Default [`hierarchy_tracking`].
    pub tracking: TrackingSettings,
    /// The RESO controller: `dt_s` must be [`LOW_TICK_S`] and `command_period_s`
    /// [`HIGH_TICK_S`]; `wheel_output_max` at most the vehicle's limit for
    /// [`HierarchyControllerSettings::actuation`], infinite (the default) for that limit;
    /// `adaptation` and `envelope` `None` (the controller sets them,
    /// [`HierarchyControllerSettings::derive`]). Default the paper's.
    pub reso: ResoSettings,
    /// What the RESO drives: wheel torques (`eq1` as written, the default) or motor voltages,
    /// as on the paper's vehicle ([`HierarchyControllerSettings::with_motors`]).
    pub actuation: Actuation,
    /// Oldest pose used (s): a pose whose stamp lies further back than this from the step's
    /// time is stale. Default two high-level periods, 0.1 s.
    pub max_pose_age_s: f64,
    /// The safety supervisor between the MPC and the RESO. Default
    /// [`SupervisorSettings::default`] (on).
    pub supervisor: SupervisorSettings,
    /// The supervisor's collision monitor (sensed obstacles,
    /// [`HierarchyController::sense_obstacle`]). Default [`CollisionMonitorSettings::default`].
    pub collision: CollisionMonitorSettings,
    /// The velocity planner that re-times the rest of the reference when a stop ends.
    /// Default [`VelocitySettings::default`].
    pub replan_velocity: VelocitySettings,
    /// The RESO's `b0` from an online estimate of the mass and inertia
    /// ([`agv_runtime::observer::adaptive`], set up from [`HierarchyControllerSettings::params`]
    /// and the actuation); `false`: the fixed `reso.b0_v`, `reso.b0_omega` (the paper's 1).
    /// Default `true`.
    pub adaptive_b0: bool,
    /// The true vehicle kept inside the tracking MPC's kinematic limits by the low level
    /// ([`VelocityEnvelope`]). Default `true`.
    pub speed_limiter: bool,
    /// References are timed at this fraction of the tracking limits' `v_max`, `w_max`, `v_lim`
    /// ([`HierarchyControllerSettings::cruise_limits`]: by the planner that gives the
    /// reference, and by the controller when it re-times the rest after a stop); the MPC and
    /// the speed limiter keep the full limits, the margin between is room to catch up. 1: at
    /// the limits. Must be in `[0.5, 1]`. Default [`CRUISE_FRACTION`].
    pub cruise_fraction: f64,
}

/// Default [`HierarchyControllerSettings::cruise_fraction`]: the measured velocities carry
/// noise of 0.001 m/s and 0.003 rad/s, which the deadbeat loop turns into a jitter of the true
/// velocity of about +-0.01 (2.5 % of `w_max`) at a steady command, so a reference cruising at
/// the limit would put the vehicle beyond 1.01 times its limits. 0.96 leaves 2 % below the
/// speed limiter's caps ([`LIMITER_MARGIN`]) for the MPC to catch up.
pub const CRUISE_FRACTION: f64 = 0.96;

/// The tracking MPC's settings for the hierarchy: the paper's MPC with the [`PoseFilter`]
/// (gain 0.3), retuned to the RESO low level, whose held-slope command feed-forward
/// ([`agv_runtime::observer::CommandDerivative::HeldSlope`]) makes the vehicle reach a new
/// command within about one command period rather than lag it by the kinematic simulator's
/// 0.1 s:
///
/// * no lead (`lead_s` = 0): a lead of 0.1 s, right for the kinematic model, drives ahead of
///   the reference here (seed 1, 0 kg: e_max 0.030 m with it, 0.010 m without);
/// * the pose filter's dead reckoning with a response time constant of [`HIGH_TICK_S`]
///   (rate limits those of [`VelocityResponse::default`]).
pub fn hierarchy_tracking() -> TrackingSettings {
    let f = PoseFilter::default();
    TrackingSettings {
        lead_s: 0.0,
        pose_filter: Some(PoseFilter {
            response: VelocityResponse {
                time_constant_s: HIGH_TICK_S,
                ..f.response
            },
            ..f
        }),
        ..TrackingSettings::default()
    }
}

impl Default for HierarchyControllerSettings {
    fn default() -> Self {
        Self {
            params: VehicleParams::default(),
            tracking: hierarchy_tracking(),
            reso: ResoSettings::default(),
            actuation: Actuation::Torque,
            max_pose_age_s: 2.0 * HIGH_TICK_S,
            supervisor: SupervisorSettings::default(),
            collision: CollisionMonitorSettings::default(),
            replan_velocity: VelocitySettings::default(),
            adaptive_b0: true,
            speed_limiter: true,
            cruise_fraction: CRUISE_FRACTION,
        }
    }
}

impl HierarchyControllerSettings {
    /// These settings driving the DC motors by voltage, as the paper's vehicle is driven (its
    /// Figs. 12c and 13c): the RESO's outputs are the motor voltages of `eq22`, limited to the
    /// motors' `voltage_max_v`, with `M_v = M_omega = 20` (back-EMF takes about 4 V per wheel
    /// at 0.4 m/s, so the torque-drive bounds of 10 are too tight).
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

    /// The vehicle's per-wheel input limit for the actuation: the torque limit (N m) or the
    /// voltage limit (V).
    pub fn wheel_output_max(&self) -> f64 {
        self.params.wheel_input_max(self.actuation)
    }

    /// The limits references are timed for: the tracking limits' `v_max`, `w_max` and `v_lim`
    /// times [`HierarchyControllerSettings::cruise_fraction`].
    pub fn cruise_limits(&self) -> KinematicLimits {
        let (l, f) = (self.tracking.limits, self.cruise_fraction);
        KinematicLimits {
            v_max: f * l.v_max,
            w_max: f * l.w_max,
            v_lim: f * l.v_lim,
            ..l
        }
    }

    /// What the controller runs, derived once from these settings: the tracking MPC at
    /// [`HIGH_TICK_S`], the RESO at [`LOW_TICK_S`] with commands every [`HIGH_TICK_S`], its
    /// output bounded by `reso.wheel_output_max` or, when that is infinite (the default), by
    /// the vehicle's limit for the actuation, its payload adaptation from
    /// [`HierarchyControllerSettings::adaptive_b0`] and its envelope from
    /// [`HierarchyControllerSettings::speed_limiter`]. Nothing a user sets is replaced: a
    /// field the controller cannot honour is a [`BadSetting`] naming it.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field: `tracking.tick_s` other than
    /// [`HIGH_TICK_S`]; `reso.dt_s` other than [`LOW_TICK_S`]; `reso.command_period_s` other
    /// than [`HIGH_TICK_S`]; `reso.wheel_output_max` above the vehicle's limit (and finite);
    /// `reso.adaptation` or `reso.envelope` given (they are `adaptive_b0`'s and
    /// `speed_limiter`'s); and every field's own range.
    pub fn derive(&self) -> Result<DerivedSettings, BadSetting> {
        use agv_runtime::setting::require;
        self.params.validate()?;
        require(
            self.tracking.tick_s == HIGH_TICK_S,
            "tracking.tick_s",
            self.tracking.tick_s,
            "must be the controller's period, HIGH_TICK_S = 0.05 s",
        )?;
        require(
            self.reso.dt_s == LOW_TICK_S,
            "reso.dt_s",
            self.reso.dt_s,
            "must be the controller's low-level step, LOW_TICK_S = 0.01 s",
        )?;
        require(
            self.reso.command_period_s == HIGH_TICK_S,
            "reso.command_period_s",
            self.reso.command_period_s,
            "must be the controller's period, HIGH_TICK_S = 0.05 s",
        )?;
        let limit = self.wheel_output_max();
        let w = self.reso.wheel_output_max;
        require(
            w <= limit || w == f64::INFINITY,
            "reso.wheel_output_max",
            w,
            "must be at most the vehicle's wheel limit for the actuation (infinity: that limit)",
        )?;
        let unset = |name, given: bool, allowed| require(!given, name, 1.0, allowed);
        unset(
            "reso.adaptation",
            self.reso.adaptation.is_some(),
            "must be None: the controller sets it from params when adaptive_b0 is on",
        )?;
        unset(
            "reso.envelope",
            self.reso.envelope.is_some(),
            "must be None: the controller sets it from tracking.limits when speed_limiter is on",
        )?;
        self.tracking.validate()?;
        let reso = self.running_reso(w.min(limit));
        reso.validate()?;
        self.supervisor.validate()?;
        self.collision.validate()?;
        require(
            (0.5..=1.0).contains(&self.cruise_fraction),
            "cruise_fraction",
            self.cruise_fraction,
            "must be in [0.5, 1]",
        )?;
        positive("max_pose_age_s", self.max_pose_age_s)?;
        // The largest wheel input the RESO can give: its output bound, or `eq22`'s mix of the
        // two channels' bounds `M (1 + eps/2)` when smaller.
        let mix = 0.5 * (reso.m_v + reso.m_omega) * (1.0 + 0.5 * reso.eps);
        Ok(DerivedSettings {
            tracking: self.tracking,
            reso,
            wheel_cap: mix.min(reso.wheel_output_max),
            cruise_limits: self.cruise_limits(),
        })
    }

    /// The RESO's settings as the controller runs them, with the output bound `wheel_max`.
    fn running_reso(&self, wheel_max: f64) -> ResoSettings {
        let p = &self.params;
        let adaptation = self.adaptive_b0.then(|| {
            let (m, i, r_w, l_w) = (p.mass_kg, p.inertia_kgm2, p.wheel_radius_m, p.half_track_m);
            match self.actuation {
                Actuation::Torque => PayloadAdaptation::for_torques(m, i, r_w, l_w),
                Actuation::DcMotor => PayloadAdaptation::for_motors(
                    m,
                    i,
                    r_w,
                    l_w,
                    [
                        p.motor.resistance_ohm,
                        p.motor.torque_constant_nm_per_a,
                        p.motor.back_emf_v_s_per_rad,
                    ],
                ),
            }
        });
        let l = self.tracking.limits;
        let envelope = self.speed_limiter.then(|| VelocityEnvelope {
            gain: LIMITER_GAIN,
            margin: LIMITER_MARGIN,
            ..VelocityEnvelope::new(l)
        });
        ResoSettings {
            wheel_output_max: wheel_max,
            adaptation,
            envelope,
            ..self.reso
        }
    }

    /// Checks every field ([`HierarchyControllerSettings::derive`]).
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.derive().map(|_| ())
    }
}

/// What a [`HierarchyController`] runs, derived once from its
/// [`HierarchyControllerSettings`] ([`HierarchyControllerSettings::derive`]); read it with
/// [`HierarchyController::derived`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivedSettings {
    /// The tracking MPC's settings.
    pub tracking: TrackingSettings,
    /// The RESO's settings: the output bound, the adaptation and the envelope filled in.
    pub reso: ResoSettings,
    /// The largest wheel input the RESO can give: its output bound, or `eq22`'s mix of the
    /// two channels' bounds `M_v (1 + eps/2)` and `M_omega (1 + eps/2)` when smaller. A wheel
    /// at 0.99 of it counts as saturated for the supervisor.
    pub wheel_cap: f64,
    /// [`HierarchyControllerSettings::cruise_limits`].
    pub cruise_limits: KinematicLimits,
}

/// Why the controller could not be built.
#[derive(Debug, thiserror::Error)]
pub enum HierarchyError {
    /// A setting is out of range.
    #[error("hierarchy controller: {0}")]
    Setting(#[from] BadSetting),
    /// The tracking MPC's solver could not be set up.
    #[error("tracking: {0}")]
    Tracking(#[from] TrackingError),
    /// The RESO controller.
    #[error("reso: {0}")]
    Reso(#[from] ResoError),
}

/// The hierarchical controller; see the [module docs](self).
///
/// # Allocation
/// [`HierarchyController::new`] allocates (the MPC's solver), and so does
/// [`HierarchyController::set_reference`] (a copy of the reference);
/// [`HierarchyController::step_high`] and [`HierarchyController::step_low`] do not (checked by
/// `tests/alloc_hierarchy.rs`).
pub struct HierarchyController {
    settings: HierarchyControllerSettings,
    derived: DerivedSettings,
    mpc: TrackingMpc,
    reso: ResoController,
    supervisor: Supervisor,
    monitor: CollisionMonitor,
    /// Stopped for an obstacle, and no new reference since: the path stays blocked.
    blocked: bool,
    /// The reference's clock is the step's time minus this (s): zero until a stop's end
    /// re-times the reference from the current pose.
    time_offset_s: f64,
    has_reference: bool,
}

impl HierarchyController {
    /// A controller without a reference (it commands a stop until
    /// [`HierarchyController::set_reference`]).
    ///
    /// # Errors
    /// [`HierarchyError`] for bad settings or a solver that cannot be set up.
    ///
    /// # Allocation
    /// The MPC's solver.
    pub fn new(settings: HierarchyControllerSettings) -> Result<Self, HierarchyError> {
        let derived = settings.derive()?;
        let none = Trajectory::from_samples(vec![TrajectorySample::default()])
            .expect("one finite sample is a trajectory");
        Ok(Self {
            settings,
            derived,
            mpc: TrackingMpc::new(&none, derived.tracking)?,
            reso: ResoController::new(derived.reso)?,
            supervisor: Supervisor::new(settings.supervisor)?,
            monitor: CollisionMonitor::new(settings.collision)?,
            blocked: false,
            time_offset_s: 0.0,
            has_reference: false,
        })
    }

    /// Tracks `reference` from now on, forgetting the MPC's plans (the RESO keeps its state:
    /// the vehicle may be moving).
    ///
    /// # Allocation
    /// A copy of `reference`.
    pub fn set_reference(&mut self, reference: &Trajectory) {
        self.mpc.set_trajectory(reference);
        self.time_offset_s = 0.0;
        self.has_reference = true;
    }

    /// The safety supervisor (its state, the reason of its last stop, its last transition).
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// Tracks `reference` from now on, its first sample due at `now_s` (the controller's
    /// clock): the route planned again, as after a stop for an obstacle. The supervisor
    /// resumes once no collision is predicted on it (its `clear_ticks`).
    ///
    /// # Allocation
    /// A copy of `reference`.
    pub fn set_reference_from(&mut self, reference: &Trajectory, now_s: f64) {
        self.mpc.set_trajectory(reference);
        self.time_offset_s = now_s - reference.first().t;
        self.has_reference = true;
        self.blocked = false;
        self.monitor.mark_routed();
    }

    /// An obstacle reported by the vehicle's sensors, for the collision monitor.
    ///
    /// # Errors
    /// [`ObstacleError`] for a box that is not valid or a full monitor.
    ///
    /// # Allocation
    /// None.
    pub fn sense_obstacle(&mut self, b: ObstacleBox) -> Result<(), ObstacleError> {
        self.monitor.add(b)
    }

    /// The collision monitor (the obstacles sensed).
    pub fn collision_monitor(&self) -> &CollisionMonitor {
        &self.monitor
    }

    /// Stopped for an obstacle with no new reference since: a route around it is wanted
    /// ([`HierarchyController::set_reference_from`]), planned outside the 20 Hz tick.
    pub fn needs_route(&self) -> bool {
        self.blocked && self.supervisor.state() == SupervisorState::Stopped
    }

    /// Caps the tracking MPC's QP iterations per solve ([`TrackingMpc::set_iteration_cap`]).
    pub fn set_mpc_iteration_cap(&mut self, cap: Option<usize>) {
        self.mpc.set_iteration_cap(cap);
    }

    /// The next high-level step's solve is discarded as failed (fault injection:
    /// [`TrackingMpc::discard_next_solve`]).
    pub fn discard_next_solve(&mut self) {
        self.mpc.discard_next_solve();
    }

    /// The reference's clock minus the controller's (s): zero, or where the last stop's end
    /// re-timed the reference.
    pub fn time_offset_s(&self) -> f64 {
        self.time_offset_s
    }

    /// After a stop: the reference's remaining poses from the sample nearest the current pose
    /// (position, and heading at 0.2 m a radian) planned again by the velocity planner from
    /// rest ([`crate::planning::velocity::plan`], the limits of the MPC), due from now. Where
    /// no plan can be made (at the goal) the reference stays and is re-timed to that sample.
    ///
    /// # Allocation
    /// The poses and the new reference: it runs on the tick that leaves `stopped`.
    fn retime(&mut self, t: f64, pose: [f64; 3]) {
        let s = self.mpc.trajectory().samples();
        let cost = |r: &TrajectorySample| {
            let dth = crate::geometry::wrap_angle(pose[2] - r.theta);
            (r.x - pose[0]).powi(2) + (r.y - pose[1]).powi(2) + (0.2 * dth).powi(2)
        };
        let mut best = 0;
        for (i, r) in s.iter().enumerate() {
            if cost(r) < cost(&s[best]) {
                best = i;
            }
        }
        let b = s[best];
        let start = [
            pose[0],
            pose[1],
            b.theta + crate::geometry::wrap_angle(pose[2] - b.theta),
        ];
        let mut poses = Vec::with_capacity(s.len() - best + 1);
        poses.push(start);
        poses.extend(s[best + 1..].iter().map(TrajectorySample::pose));
        let limits = self.derived.cruise_limits;
        match crate::planning::velocity::plan(&poses, &limits, &self.settings.replan_velocity) {
            Ok(tr) if poses.len() >= 2 => {
                self.mpc.set_trajectory(&tr);
                self.time_offset_s = t - tr.first().t;
            }
            _ => {
                self.time_offset_s = t - b.t;
                self.mpc.reset();
            }
        }
    }

    /// What the controller runs, derived from its settings at construction.
    pub fn derived(&self) -> &DerivedSettings {
        &self.derived
    }

    /// The tracking MPC.
    pub fn mpc(&self) -> &TrackingMpc {
        &self.mpc
    }

    /// The RESO controller.
    pub fn reso(&self) -> &ResoController {
        &self.reso
    }

    /// One high-level step: one MPC solve on the measured pose (or the fallback, see the
    /// [module docs](self)), the command handed to the RESO for the next [`LOW_TICKS`] low-level
    /// steps.
    ///
    /// # Allocation
    /// None.
    pub fn step_high(&mut self, m: &PoseMeasurement) -> VelocityCommand {
        if !self.has_reference {
            // A stop is finite, so the RESO takes it.
            let _ = self.reso.set_command(0.0, 0.0);
            return VelocityCommand {
                status: CommandStatus::NoReference,
                ..VelocityCommand::default()
            };
        }
        let age = m.time_s - m.stamp_s;
        let usable = m.valid && age <= self.settings.max_pose_age_s && age >= -1e-9;
        let t_ref = m.time_s - self.time_offset_s;
        // The tracker's command, not yet projected: the one projection follows the supervisor.
        let c = if usable {
            self.mpc.step(t_ref, &m.pose())
        } else {
            self.mpc.tick_without_pose(t_ref)
        };
        let pose_ok = c.status.pose_used();
        let tracking_error_m = if pose_ok {
            let r = self.mpc.trajectory().sample_at(t_ref);
            (r.x - m.x_m).hypot(r.y - m.y_m)
        } else {
            0.0
        };
        let predicted =
            pose_ok && !self.monitor.obstacles().is_empty() && self.predicts_collision(m, &c);
        let collision_predicted = self.blocked || predicted;
        let u = self.supervisor.step(&TickFacts {
            t: m.time_s,
            dt: HIGH_TICK_S,
            status: c.status,
            tracking_error_m,
            command: [c.v, c.w],
            collision_predicted,
        });
        // Stopping or stopped with a collision ahead, whatever stopped it first: the path is
        // blocked until a route round the obstacles is given.
        if self
            .supervisor
            .transitions()
            .iter()
            .any(|e| e.to == SupervisorState::Stopping && e.reason == StopReason::Obstacle)
            || (predicted
                && matches!(
                    self.supervisor.state(),
                    SupervisorState::Stopping | SupervisorState::Stopped
                ))
        {
            self.blocked = true;
        }
        if self.supervisor.take_resume() {
            self.retime(m.time_s, m.pose());
        }
        // The supervisor passes the tracker's command, scales it down, or ramps down from a
        // measured speed after a motor fault. The one projection onto the limits, the last
        // step before the command leaves: finite and within the limits whatever came in.
        let p = project_command(&self.settings.tracking.limits, u[0], u[1]);
        self.mpc.applied(p);
        let _ = self.reso.set_command(p[0], p[1]);
        VelocityCommand {
            v_mps: p[0],
            omega_radps: p[1],
            status: c.status,
            projected: !(p[0] == u[0] && p[1] == u[1]),
        }
    }

    /// The collision monitor's check: along the MPC's prediction when its solve was applied,
    /// else along the command held; then braking at the stop's deceleration.
    fn predicts_collision(&self, m: &PoseMeasurement, c: &TrackCommand) -> bool {
        let decel = self.settings.supervisor.ramp_decel_mps2();
        let z = self.mpc.predicted_states();
        let plan = self.mpc.plan();
        if c.status == CommandStatus::Solved && z.iter().all(|x| x.is_finite()) && plan.len() >= 2 {
            self.monitor.predicts(z, plan[plan.len() - 2], decel)
        } else {
            self.monitor.predicts_held(m.pose(), [c.v, c.w], decel)
        }
    }

    /// One low-level step with the measured velocities: the RESO's wheel inputs (`eq22`).
    ///
    /// # Allocation
    /// None.
    pub fn step_low(&mut self, m: &VelocityMeasurement) -> WheelCommand {
        self.reso
            .set_translation_only(self.supervisor.translation_only());
        let u = self.reso.step(m.v_mps, m.omega_radps);
        let limit = 0.99 * self.derived.wheel_cap;
        self.supervisor.low_step(
            u.right.abs().max(u.left.abs()) >= limit,
            [m.v_mps, m.omega_radps],
            LOW_TICK_S,
        );
        WheelCommand {
            wheels: WheelInput {
                right: u.right,
                left: u.left,
            },
            d_v_hat: u.d_v_hat,
            d_omega_hat: u.d_omega_hat,
            actuation: self.settings.actuation,
            v_status: u.v_status,
            omega_status: u.omega_status,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::velocity::{plan, VelocitySettings};
    use agv_runtime::limits::KinematicLimits;

    fn line() -> Trajectory {
        let poses: Vec<[f64; 3]> = (0..41).map(|i| [0.05 * i as f64, 0.0, 0.0]).collect();
        plan(
            &poses,
            &KinematicLimits::default(),
            &VelocitySettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn stops_without_a_reference_and_rejects_bad_poses() {
        let mut c = HierarchyController::new(HierarchyControllerSettings::default()).unwrap();
        let cmd = c.step_high(&PoseMeasurement::fresh(0.0, [0.0; 3]));
        assert_eq!(cmd.status, CommandStatus::NoReference);
        assert_eq!([cmd.v_mps, cmd.omega_radps], [0.0, 0.0]);
        c.set_reference(&line());
        let mut t = 0.0;
        for _ in 0..20 {
            t += HIGH_TICK_S;
            let cmd = c.step_high(&PoseMeasurement::fresh(t, [0.0; 3]));
            assert_eq!(cmd.status, CommandStatus::Solved, "t = {t}");
        }
        let stale = PoseMeasurement {
            stamp_s: t - 1.0,
            ..PoseMeasurement::fresh(t + HIGH_TICK_S, [0.0; 3])
        };
        assert_eq!(c.step_high(&stale).status, CommandStatus::PoseRejected);
        let invalid = PoseMeasurement {
            valid: false,
            ..PoseMeasurement::fresh(t + 2.0 * HIGH_TICK_S, [0.0; 3])
        };
        assert_eq!(c.step_high(&invalid).status, CommandStatus::PoseRejected);
        let nan = PoseMeasurement::fresh(t + 3.0 * HIGH_TICK_S, [f64::NAN, 0.0, 0.0]);
        let cmd = c.step_high(&nan);
        assert_eq!(cmd.status, CommandStatus::PoseRejected);
        assert!(cmd.v_mps.is_finite() && cmd.omega_radps.is_finite());
        assert_eq!(c.mpc().stats().fallbacks, 3);
        // The RESO pushes the vehicle forward towards the command.
        let w = c.step_low(&VelocityMeasurement::default());
        assert!(w.wheels.right > 0.0 && w.wheels.left > 0.0, "{w:?}");
        assert_eq!(w.actuation, Actuation::Torque);
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = HierarchyControllerSettings {
            max_pose_age_s: 0.0,
            ..HierarchyControllerSettings::default()
        };
        assert!(matches!(
            HierarchyController::new(bad),
            Err(HierarchyError::Setting(BadSetting {
                name: "max_pose_age_s",
                ..
            }))
        ));
        let mut bad = HierarchyControllerSettings::default();
        bad.reso.k_v = 1.0;
        assert_eq!(bad.validate().unwrap_err().name, "k_v");
    }
}

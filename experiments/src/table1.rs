//! Table I (`tab:tracking_error`, paper Section V.A): the three tracking schemes on the
//! kinematic simulator, on the paper's scenario (Fig. 3, `Fig_sim_scenario`: A to B, then back
//! to C with set headings, on the project's own warehouse map, [`plan_paper`]) or any planned
//! route ([`agv_controllers::planning::route`]; scenario files: [`super::scenario_file`]).
//!
//! | scheme | reference | tracker |
//! |---|---|---|
//! | [`Scheme::MpcPid`] | smoothed + velocity-planned | [`PidTracker`] |
//! | [`Scheme::AstarMpc`] | raw A* at constant `v_c` ([`constant_speed_trajectory`]) | [`TrackingMpc`] |
//! | [`Scheme::MpcMpc`] | smoothed + velocity-planned | [`TrackingMpc`] |
//!
//! All three run on the same [`SimSettings`] (lag, rate limits, seeded noise), limits, A* path
//! and MPC weights. Three variants ([`ScenarioSettings`]):
//!
//! * [`ScenarioSettings::plain`]: the paper's controllers as written (the PID tracker's gains
//!   as printed, scheme b's reference at the paper's `v_c`);
//! * [`ScenarioSettings::lag_aware`]: all three trackers with the same lag-aware additions (a
//!   lead of one time constant and a pose filter);
//! * [`ScenarioSettings::tuned`] (the default): the lag-aware trackers, and the baselines' own
//!   parts ([`BaselineSettings`]: the PID tracker's gains, scheme b's reference timing) at the
//!   values `agv tune-baselines` found on the tuning scenario
//!   ([`super::baseline_tuning`]). MPC + MPC is the same as in `lag_aware`.
//!
//! [`constant_speed_trajectory`]: agv_controllers::planning::constant_speed::constant_speed_trajectory

use agv_controllers::control::pid::PidGains;
use agv_controllers::control::pid_tracker::{PidTracker, PidTrackingSettings};
use agv_controllers::control::pose_filter::PoseFilter;
use agv_controllers::control::tracker::{TrackCommand, Tracker};
use agv_controllers::control::tracking::{TrackingError, TrackingMpc, TrackingSettings};
use agv_controllers::planning::constant_speed::{constant_speed_trajectory, ConstantSpeedSettings};
use agv_controllers::planning::route::{plan_route, PlannedRoute, RouteError, RouteSettings};
use agv_controllers::planning::velocity::{Trajectory, TrajectoryError};
use agv_controllers::planning::warehouse;
use agv_runtime::setting::BadSetting;
use agv_sim::kinematic::{simulate, RunReport, SimSettings};
use agv_sim::SimError;

/// The schemes of Table I.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scheme {
    /// (a) MPC planning + PID tracking.
    MpcPid,
    /// (b) A* + MPC tracking.
    AstarMpc,
    /// (c) MPC planning + MPC tracking (the paper's).
    MpcMpc,
}

impl Scheme {
    /// All three, in Table I's order.
    pub const ALL: [Scheme; 3] = [Scheme::MpcPid, Scheme::AstarMpc, Scheme::MpcMpc];

    /// The JSON key: `mpc_pid`, `astar_mpc`, `mpc_mpc`.
    pub fn as_str(self) -> &'static str {
        match self {
            Scheme::MpcPid => "mpc_pid",
            Scheme::AstarMpc => "astar_mpc",
            Scheme::MpcMpc => "mpc_mpc",
        }
    }
}

/// The baselines' own parts of Table I, which `agv tune-baselines`
/// ([`super::baseline_tuning`]) tunes and [`ScenarioSettings::tuned`] applies; the A* path, the
/// smoothing, the velocity planner and the MPC weights are shared by all three schemes and
/// not part of this.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaselineSettings {
    /// MPC + PID: gains of the speed loop on `e_along` ([`PidTrackingSettings::v_gains`]).
    /// Default [`BaselineSettings::TUNED`]'s.
    pub pid_v_gains: PidGains,
    /// MPC + PID: gains of the turn-rate loop on `e_theta + e_cross`
    /// ([`PidTrackingSettings::w_gains`]). Default [`BaselineSettings::TUNED`]'s.
    pub pid_w_gains: PidGains,
    /// A* + MPC: the timing of the constant-speed reference. Default
    /// [`BaselineSettings::TUNED`]'s.
    pub astar: ConstantSpeedSettings,
}

impl BaselineSettings {
    /// The values `agv tune-baselines` found on the tuning scenario
    /// ([`super::baseline_tuning::tuning_scenario`]), frozen here and in
    /// `scenarios/default.toml`'s `[baselines]`. The derivative filters keep the paper's
    /// `k_N` = 20 rad/s and the in-place turns the velocity planner's 0.8 rad/s^2.
    pub const TUNED: BaselineSettings = BaselineSettings {
        pid_v_gains: PidGains {
            k_p: 1.84375,
            k_i: 0.265625,
            k_d: 0.13,
            k_n: 20.0,
        },
        pid_w_gains: PidGains {
            k_p: 1.25,
            k_i: 0.171875,
            k_d: 0.38125000000000003,
            k_n: 20.0,
        },
        astar: ConstantSpeedSettings {
            speed_mps: 0.4,
            accel_mps2: 0.4,
            stop_angle_rad: 0.5,
            turn_rate_radps: 0.2,
            angular_accel_radps2: 0.8,
        },
    };

    /// The paper's: the PID tracker's gains as printed ([`PidTrackingSettings::default`]) and
    /// scheme b's reference at `v_c` = 0.4 with the velocity planner's accelerations
    /// ([`ConstantSpeedSettings::default`]).
    pub fn paper() -> Self {
        let pid = PidTrackingSettings::default();
        Self {
            pid_v_gains: pid.v_gains,
            pid_w_gains: pid.w_gains,
            astar: ConstantSpeedSettings::default(),
        }
    }

    /// Checks every field (the gains by [`PidGains::validate`], the timing by
    /// [`ConstantSpeedSettings::validate`]).
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.pid_v_gains.validate()?;
        self.pid_w_gains.validate()?;
        self.astar.validate()
    }
}

impl Default for BaselineSettings {
    /// [`BaselineSettings::TUNED`].
    fn default() -> Self {
        Self::TUNED
    }
}

/// Settings of the scenario: one source for the planners, controllers and simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenarioSettings {
    /// The planners and the kinematic limits of everything. Default
    /// [`RouteSettings::default`] (the paper's).
    pub route: RouteSettings,
    /// Tracking MPC (schemes b and c); its limits are replaced by the route's.
    pub tracking: TrackingSettings,
    /// PID tracker (scheme a); its limits are replaced by the route's.
    pub pid: PidTrackingSettings,
    /// Timing of scheme b's constant-speed reference along the route's A* legs.
    pub astar: ConstantSpeedSettings,
    /// Simulator (all schemes); the trackers' pose filters take its velocity response.
    pub sim: SimSettings,
    /// The tuned baselines' values, applied by [`ScenarioSettings::tuned`] (not used
    /// otherwise). Default [`BaselineSettings::TUNED`].
    pub baselines: BaselineSettings,
}

impl Default for ScenarioSettings {
    /// The paper's planners and weights; the controllers with [`ScenarioSettings::tuned`]
    /// (the lag-aware trackers, the tuned baselines).
    fn default() -> Self {
        Self::plain().tuned()
    }
}

impl ScenarioSettings {
    /// The paper's controllers as they are: the MPC starts from the measured pose and applies
    /// `u_0`; the PID feeds forward the reference at `t`, with the gains as printed; scheme b's
    /// reference runs at Algorithm 1's `v_c` with the velocity planner's accelerations.
    pub fn plain() -> Self {
        let route = RouteSettings::default();
        Self {
            route,
            tracking: TrackingSettings::default(),
            pid: PidTrackingSettings::default(),
            astar: ConstantSpeedSettings {
                speed_mps: route.smoothing.v_c,
                accel_mps2: route.velocity.accel_mps2,
                stop_angle_rad: f64::INFINITY,
                turn_rate_radps: route.limits.w_max,
                angular_accel_radps2: route.velocity.angular_accel_radps2,
            },
            sim: SimSettings::default(),
            baselines: BaselineSettings::TUNED,
        }
    }

    /// The tuned baselines: [`ScenarioSettings::lag_aware`] (a user tuning a baseline keeps
    /// the additions that help it, and MPC + MPC has them), then the PID tracker's gains and
    /// scheme b's reference timing of [`ScenarioSettings::baselines`]. The MPC weights, the A*
    /// path and the planners stay as they are: shared by the three schemes.
    pub fn tuned(self) -> Self {
        let s = self.lag_aware();
        let b = s.baselines;
        Self {
            pid: PidTrackingSettings {
                v_gains: b.pid_v_gains,
                w_gains: b.pid_w_gains,
                ..s.pid
            },
            astar: b.astar,
            ..s
        }
    }

    /// All three trackers made aware of the vehicle's velocity response, the same way: a lead
    /// of one time constant ([`TrackingSettings::lead_s`], the PID's feed-forward likewise), and
    /// the [`PoseFilter`] with gain [`FILTER_GAIN`] on the measured pose (its response model
    /// is the simulator's, [`run_scheme`] keeps them equal).
    pub fn lag_aware(self) -> Self {
        let pf = Some(PoseFilter {
            gain: FILTER_GAIN,
            response: self.sim.response,
            ..PoseFilter::default()
        });
        let lead = self.sim.response.time_constant_s;
        Self {
            tracking: TrackingSettings {
                lead_s: lead,
                pose_filter: pf,
                ..self.tracking
            },
            pid: PidTrackingSettings {
                lead_s: lead,
                pose_filter: pf,
                ..self.pid
            },
            ..self
        }
    }

    /// The trackers' settings as [`run_scheme`] runs them: the route's limits, the pose
    /// filters' response model the simulator's.
    pub fn trackers(&self) -> (TrackingSettings, PidTrackingSettings) {
        let response = self.sim.response;
        let sync = |f: Option<PoseFilter>| f.map(|f| PoseFilter { response, ..f });
        let limits = self.route.limits;
        (
            TrackingSettings {
                limits,
                pose_filter: sync(self.tracking.pose_filter),
                ..self.tracking
            },
            PidTrackingSettings {
                limits,
                pose_filter: sync(self.pid.pose_filter),
                ..self.pid
            },
        )
    }

    /// Checks every field, the parts by their own `validate` (the trackers as
    /// [`ScenarioSettings::trackers`] gives them).
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.route.validate()?;
        let (tracking, pid) = self.trackers();
        tracking.validate()?;
        pid.validate()?;
        self.astar.validate()?;
        let l = &self.route.limits;
        if self.astar.speed_mps > l.v_max.min(l.v_lim) {
            return Err(BadSetting::new(
                "astar.speed_mps",
                self.astar.speed_mps,
                "must be <= the route's v_max and v_lim",
            ));
        }
        self.baselines.validate()?;
        self.sim.validate()
    }

    /// The reference `scheme` tracks on `plan`: the MPC-planned one for (a) and (c), for (b)
    /// the raw A* legs timed by [`ScenarioSettings::astar`].
    ///
    /// # Errors
    /// [`ScenarioError::Reference`] when scheme b's reference cannot be formed (bad timing).
    pub fn reference(
        &self,
        plan: &PlannedRoute,
        scheme: Scheme,
    ) -> Result<Trajectory, ScenarioError> {
        match scheme {
            Scheme::AstarMpc => Ok(constant_speed_trajectory(
                &plan.legs,
                &self.astar,
                &self.route.limits,
            )?),
            Scheme::MpcPid | Scheme::MpcMpc => Ok(plan.mpc_reference.clone()),
        }
    }
}

/// Gain of the pose filter of [`ScenarioSettings::lag_aware`].
pub const FILTER_GAIN: f64 = 0.3;

/// Why the scenario could not run.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A setting is out of range.
    #[error("scenario: {0}")]
    Setting(#[from] BadSetting),
    /// Planning.
    #[error(transparent)]
    Route(#[from] RouteError),
    /// The tracking MPC.
    #[error("tracking: {0}")]
    Tracking(#[from] TrackingError),
    /// The simulator.
    #[error("{0}")]
    Sim(#[from] SimError),
    /// Scheme b's constant-speed reference.
    #[error("constant-speed reference: {0}")]
    Reference(#[from] TrajectoryError),
}

/// Plans the paper's scenario on [`warehouse::paper_map`] with [`warehouse::paper_poses`]:
/// [`plan_route`] with A, B, C.
///
/// # Errors
/// [`RouteError`] from any planning stage.
pub fn plan_paper(settings: &ScenarioSettings) -> Result<PlannedRoute, RouteError> {
    let map = warehouse::paper_map();
    plan_route(&map, &warehouse::paper_poses().as_array(), &settings.route)
}

/// A scheme's run.
#[derive(Clone, Debug)]
pub struct SchemeRun {
    /// Which scheme.
    pub scheme: Scheme,
    /// The reference it tracked ([`ScenarioSettings::reference`]).
    pub reference: Trajectory,
    /// The simulator's report (every pose after the first checked as a goal, B and C for the
    /// paper's task; the driven path against the footprint grid).
    pub report: RunReport,
    /// Controller wall time per tick: mean and largest (us). Not deterministic.
    pub tick_time_us: (f64, f64),
}

/// A [`Tracker`] wrapper that times its ticks.
struct Timed<'a, T: Tracker> {
    inner: &'a mut T,
    total: f64,
    max: f64,
    n: usize,
}

impl<T: Tracker> Tracker for Timed<'_, T> {
    fn tick(&mut self, t: f64, pose: &[f64; 3]) -> TrackCommand {
        let t0 = std::time::Instant::now();
        let u = self.inner.tick(t, pose);
        let us = t0.elapsed().as_secs_f64() * 1e6;
        self.total += us;
        self.max = self.max.max(us);
        self.n += 1;
        u
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn trajectory(&self) -> &Trajectory {
        self.inner.trajectory()
    }
    fn fallbacks(&self) -> usize {
        self.inner.fallbacks()
    }
}

fn run_timed<T: Tracker>(
    tracker: &mut T,
    plan: &PlannedRoute,
    settings: &ScenarioSettings,
) -> Result<(RunReport, (f64, f64)), ScenarioError> {
    let mut timed = Timed {
        inner: tracker,
        total: 0.0,
        max: 0.0,
        n: 0,
    };
    let goals = plan.poses.get(1..).unwrap_or(&[]);
    let report = simulate(
        &mut timed,
        goals,
        Some(&plan.footprint),
        &settings.route.limits,
        &settings.sim,
    )?;
    let mean = if timed.n > 0 {
        timed.total / timed.n as f64
    } else {
        0.0
    };
    Ok((report, (mean, timed.max)))
}

/// Runs one scheme on a planned route.
///
/// # Errors
/// [`ScenarioError`] for controller or simulator settings.
pub fn run_scheme(
    plan: &PlannedRoute,
    scheme: Scheme,
    settings: &ScenarioSettings,
) -> Result<SchemeRun, ScenarioError> {
    settings.validate()?;
    let (tracking, pid) = settings.trackers();
    let reference = settings.reference(plan, scheme)?;
    let (report, tick_time_us) = match scheme {
        Scheme::MpcPid => {
            let mut c = PidTracker::new(&reference, pid)?;
            run_timed(&mut c, plan, settings)?
        }
        Scheme::AstarMpc | Scheme::MpcMpc => {
            let mut c = TrackingMpc::new(&reference, tracking)?;
            run_timed(&mut c, plan, settings)?
        }
    };
    Ok(SchemeRun {
        scheme,
        reference,
        report,
        tick_time_us,
    })
}

/// Plans the paper's scenario and runs all three schemes.
///
/// # Errors
/// As [`plan_paper`] and [`run_scheme`].
pub fn run_paper(
    settings: &ScenarioSettings,
) -> Result<(PlannedRoute, Vec<SchemeRun>), ScenarioError> {
    let plan = plan_paper(settings)?;
    let runs = Scheme::ALL
        .iter()
        .map(|&s| run_scheme(&plan, s, settings))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((plan, runs))
}

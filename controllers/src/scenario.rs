//! The paper's simulation scenario (Fig. 3, `Fig_sim_scenario`; Section V.A, Table I) on the
//! kinematic simulator: A to B, then back to C with set headings, on the project's own
//! warehouse map ([`crate::warehouse`]) ([`plan_paper`]), or any map and two or more poses
//! ([`plan_scenario`]; scenario files: [`crate::scenario_file`]). Every pose after the first is
//! a goal: the intermediate ones checked while the reference stands at them, the last at the end.
//!
//! Planning, per leg: A* on the map inflated by [`PAPER_INFLATION_M`], then Algorithm 1 with
//! corridors ([`smooth_on_map`], default settings, `v_c` = 0.4). Where that keeps the original
//! path (no collision-free corridor solution), Algorithm 1 without corridors ([`smooth_free`])
//! is used if its path is collision-free against the *footprint grid*, the map inflated by
//! [`ScenarioSettings::footprint_radius_m`] (the robot's 0.3 m radius plus a cell's
//! half-diagonal: the robot's disc then overlaps no obstacle cell); otherwise the original path
//! is kept. [`PlannedScenario::smoothing`] says which. The legs' poses are joined as
//! `agv plan` joins them (each leg's start and goal pose at the same positions as its first and
//! last states, so the velocity planner turns in place there, e.g. back at B), then
//! [`velocity::plan`]. The three schemes of Table I:
//!
//! | scheme | reference | tracker |
//! |---|---|---|
//! | [`Scheme::MpcPid`] | smoothed + velocity-planned | [`PidTracker`] |
//! | [`Scheme::AstarMpc`] | raw A* at constant `v_c` ([`constant_speed_trajectory`]) | [`TrackingMpc`] |
//! | [`Scheme::MpcMpc`] | smoothed + velocity-planned | [`TrackingMpc`] |
//!
//! All three run on the same [`SimSettings`] (lag, rate limits, seeded noise) and limits, and
//! by default with the same lag-aware additions ([`ScenarioSettings::lag_aware`]: a lead of one
//! time constant and a pose filter); [`ScenarioSettings::plain`] runs the paper's controllers
//! as they are.

use crate::astar;
use crate::baselines::{constant_speed_trajectory, PidTracker, PidTrackingSettings, RawLeg};
use crate::kinematic::VelocityResponse;
use crate::kinematic::{simulate, RunReport, SimError, SimSettings};
use crate::map::{InflatedGrid, MapError, OccupancyGrid, Pose};
use crate::smoothing::{
    smooth_free, smooth_on_map, SmoothStatus, SmoothingError, SmoothingSettings,
};
use crate::tracking::{PoseFilter, TrackingError, TrackingMpc, TrackingSettings};
use crate::velocity::{self, Trajectory, VelocityError, VelocitySettings};
use crate::warehouse::{self, PAPER_INFLATION_M};
use agv_runtime::limits::KinematicLimits;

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

/// Settings of the scenario: one source for the planners, controllers and simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenarioSettings {
    /// Kinematic limits of everything. Default the paper's.
    pub limits: KinematicLimits,
    /// Inflation radius of the planning grid (m). Default [`PAPER_INFLATION_M`].
    pub inflation_m: f64,
    /// Inflation radius of the footprint grid (m), against which driven paths and the
    /// corridor-free smoothing are checked. Default 0.3 m + 0.05 m / sqrt 2.
    pub footprint_radius_m: f64,
    /// Algorithm 1.
    pub smoothing: SmoothingSettings,
    /// Velocity planner.
    pub velocity: VelocitySettings,
    /// Tracking MPC (schemes b and c).
    pub tracking: TrackingSettings,
    /// PID tracker (scheme a).
    pub pid: PidTrackingSettings,
    /// Simulator (all schemes).
    pub sim: SimSettings,
}

impl Default for ScenarioSettings {
    /// The paper's planners and weights; the controllers with [`ScenarioSettings::lag_aware`].
    fn default() -> Self {
        Self::plain().lag_aware()
    }
}

impl ScenarioSettings {
    /// The paper's controllers as they are: the MPC starts from the measured pose and applies
    /// `u_0`; the PID feeds forward the reference at `t`.
    pub fn plain() -> Self {
        Self {
            limits: KinematicLimits::default(),
            inflation_m: PAPER_INFLATION_M,
            footprint_radius_m: 0.3 + 0.5 * warehouse::RESOLUTION_M * std::f64::consts::SQRT_2,
            smoothing: SmoothingSettings::default(),
            velocity: VelocitySettings::default(),
            tracking: TrackingSettings::default(),
            pid: PidTrackingSettings::default(),
            sim: SimSettings::default(),
        }
    }

    /// All three trackers made aware of the vehicle's velocity response, the same way: a lead
    /// of one time constant ([`TrackingSettings::lead_s`], the PID's feed-forward likewise), and
    /// the [`PoseFilter`] with gain [`FILTER_GAIN`] on the measured pose (its response model
    /// is the simulator's, [`run_scheme`] keeps them equal).
    pub fn lag_aware(self) -> Self {
        let pf = Some(PoseFilter {
            gain: FILTER_GAIN,
            response: VelocityResponse::of(&self.sim),
            step_s: 0.005,
        });
        let lead = self.sim.time_constant_s;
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
}

/// Gain of the pose filter of [`ScenarioSettings::lag_aware`].
pub const FILTER_GAIN: f64 = 0.3;

/// Why the scenario could not run.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Map inflation.
    #[error("map: {0}")]
    Map(#[from] MapError),
    /// A* on a leg.
    #[error("leg {leg}: {source}")]
    Plan {
        /// Leg index.
        leg: usize,
        /// The planner's error.
        source: astar::PlanError,
    },
    /// Algorithm 1.
    #[error("smoothing: {0}")]
    Smoothing(#[from] SmoothingError),
    /// Velocity planning.
    #[error("velocity planning: {0}")]
    Velocity(#[from] VelocityError),
    /// The constant-speed reference of scheme (b).
    #[error("constant-speed reference: {0}")]
    Trajectory(#[from] velocity::TrajectoryError),
    /// The tracking MPC.
    #[error("tracking: {0}")]
    Tracking(#[from] TrackingError),
    /// The PID tracker.
    #[error("pid: {0}")]
    Pid(#[from] crate::pid::PidError),
    /// The simulator.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// Fewer than two poses: a scenario needs a start and at least one goal.
    #[error("a scenario needs at least 2 poses (a start and a goal), found {found}")]
    TooFewPoses {
        /// Poses given.
        found: usize,
    },
}

/// Which smoothing a leg's path came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegSmoothing {
    /// Algorithm 1 with corridors ([`smooth_on_map`]).
    Corridors(SmoothStatus),
    /// Algorithm 1 without corridors ([`smooth_free`]), checked against the footprint grid.
    FreeChecked(SmoothStatus),
    /// No collision-free smoothing: the original path.
    Original,
}

impl LegSmoothing {
    /// Lower-case name, as printed in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            LegSmoothing::Corridors(_) => "corridors",
            LegSmoothing::FreeChecked(_) => "free_checked",
            LegSmoothing::Original => "original",
        }
    }
}

/// The planned scenario.
#[derive(Clone, Debug)]
pub struct PlannedScenario {
    /// The planning grid (map inflated by [`ScenarioSettings::inflation_m`]).
    pub grid: InflatedGrid,
    /// The footprint grid (map inflated by [`ScenarioSettings::footprint_radius_m`]).
    pub footprint: InflatedGrid,
    /// Per leg, which smoothing produced its path.
    pub smoothing: Vec<LegSmoothing>,
    /// The task's poses: the start, then the goals in order (A, B, C for the paper's task).
    pub poses: Vec<Pose>,
    /// The raw A* legs.
    pub legs: Vec<RawLeg>,
    /// The smoothed states of all legs.
    pub smoothed: Vec<[f64; 3]>,
    /// How the smoothing that was used ended, on the worst leg.
    pub smoothing_status: SmoothStatus,
    /// The MPC-planned reference (schemes a and c).
    pub mpc_reference: Trajectory,
    /// The constant-speed A* reference (scheme b).
    pub astar_reference: Trajectory,
    /// Planning wall time (A*, smoothing, velocity planning) (ms).
    pub planning_time_ms: f64,
}

impl PlannedScenario {
    /// The reference scheme `s` tracks.
    pub fn reference(&self, s: Scheme) -> &Trajectory {
        match s {
            Scheme::AstarMpc => &self.astar_reference,
            _ => &self.mpc_reference,
        }
    }
}

/// Arc length over which [`end_at_goal`] blends the end-point correction in (m).
pub const END_BLEND_M: f64 = 1.0;

/// Ends a smoothed leg at its goal position. Algorithm 1's last state is a prediction: it may
/// stop short of the goal, run past it, or end beside it, and a reference that runs past the
/// goal and back cannot be driven forward-only. The states are cut at the one nearest the goal
/// (searched in the second half), and the offset from it to the goal is blended in over the last
/// [`END_BLEND_M`] of arc length (weight rising smoothly from 0 to 1), so the leg ends exactly at
/// the goal without a kink; the blended states' headings are recomputed as the directions of
/// their chords.
pub fn end_at_goal(mut states: Vec<[f64; 3]>, goal: [f64; 2]) -> Vec<[f64; 3]> {
    let n = states.len();
    if n < 2 {
        return states;
    }
    let d = |p: &[f64; 3]| (p[0] - goal[0]).hypot(p[1] - goal[1]);
    let j = (n / 2..n)
        .min_by(|&a, &b| d(&states[a]).total_cmp(&d(&states[b])))
        .unwrap_or(n - 1);
    states.truncate(j + 1);
    let off = [goal[0] - states[j][0], goal[1] - states[j][1]];
    let mut arc = 0.0;
    let mut first = j;
    for i in (0..=j).rev() {
        if i < j {
            arc += (states[i + 1][0] - states[i][0]).hypot(states[i + 1][1] - states[i][1]);
        }
        if arc >= END_BLEND_M || i == 0 {
            break;
        }
        let x = 1.0 - arc / END_BLEND_M;
        let w = x * x * (3.0 - 2.0 * x);
        states[i][0] += w * off[0];
        states[i][1] += w * off[1];
        first = i;
    }
    // Headings along the blended chords (the last takes its incoming chord).
    for i in first.saturating_sub(1)..=j {
        let (a, b) = if i < j { (i, i + 1) } else { (j - 1, j) };
        let h = (states[b][1] - states[a][1]).atan2(states[b][0] - states[a][0]);
        if (states[b][0] - states[a][0]).hypot(states[b][1] - states[a][1]) > 1e-9 {
            states[i][2] += crate::kinematic::wrap_angle(h - states[i][2]);
        }
    }
    states
}

/// Plans the paper's scenario on [`warehouse::paper_map`] with [`warehouse::paper_poses`]:
/// [`plan_scenario`] with A, B, C.
///
/// # Errors
/// [`ScenarioError`] from any planning stage.
pub fn plan_paper(settings: &ScenarioSettings) -> Result<PlannedScenario, ScenarioError> {
    let map = warehouse::paper_map();
    plan_scenario(&map, &warehouse::paper_poses().as_array(), settings)
}

/// Plans a scenario on `map` through `poses` (start, intermediate goals..., final goal): one
/// leg between each two consecutive poses, each planned as described in the
/// [module docs](self) (A* on the map inflated by [`ScenarioSettings::inflation_m`], Algorithm 1
/// with corridors or the checked corridor-free fallback, the leg ended at its goal), the legs
/// joined and velocity-planned; plus the constant-speed A* reference of scheme (b).
///
/// # Errors
/// [`ScenarioError::TooFewPoses`] for fewer than 2 poses; [`ScenarioError::Plan`] (with the leg)
/// when a start or goal is outside the map, in an obstacle (or within the inflation radius) or
/// unreachable; otherwise [`ScenarioError`] from any planning stage.
pub fn plan_scenario(
    map: &OccupancyGrid,
    poses: &[Pose],
    settings: &ScenarioSettings,
) -> Result<PlannedScenario, ScenarioError> {
    let t0 = std::time::Instant::now();
    if poses.len() < 2 {
        return Err(ScenarioError::TooFewPoses { found: poses.len() });
    }
    let grid = map.inflate(settings.inflation_m)?;
    let footprint = map.inflate(settings.footprint_radius_m)?;
    let mut which = Vec::new();
    let poses = poses.to_vec();
    let mut legs = Vec::new();
    let mut all_poses = Vec::new();
    let mut smoothed = Vec::new();
    let mut status = SmoothStatus::Smoothed;
    for (k, leg) in poses.windows(2).enumerate() {
        let path = astar::plan(&grid, leg[0], leg[1])
            .map_err(|source| ScenarioError::Plan { leg: k, source })?;
        let states = if path.points.len() >= 2 {
            let mut s = smooth_on_map(&path.points, &grid, &settings.smoothing)?;
            let mut how = LegSmoothing::Corridors(s.status);
            if s.status == SmoothStatus::OriginalKept {
                let f = smooth_free(&path.points, &settings.smoothing)?;
                if footprint.check_polyline(&f.states).is_collision_free() {
                    how = LegSmoothing::FreeChecked(f.status);
                    s = f;
                } else {
                    how = LegSmoothing::Original;
                }
            }
            which.push(how);
            s.states = end_at_goal(s.states, leg[1].xy());
            if s.status != SmoothStatus::Smoothed && status == SmoothStatus::Smoothed {
                status = s.status;
            }
            s.states
        } else {
            which.push(LegSmoothing::Original);
            vec![leg[0].to_array()]
        };
        all_poses.push(leg[0].to_array());
        all_poses.extend(states.iter().copied());
        all_poses.push(leg[1].to_array());
        smoothed.extend(states);
        legs.push(RawLeg {
            start: leg[0],
            points: path.points,
            goal: leg[1],
        });
    }
    let mpc_reference = velocity::plan(&all_poses, &settings.limits, &settings.velocity)?;
    let astar_reference = constant_speed_trajectory(
        &legs,
        settings.smoothing.v_c,
        &settings.limits,
        settings.velocity.angular_accel_radps2,
    )?;
    Ok(PlannedScenario {
        grid,
        footprint,
        smoothing: which,
        poses,
        legs,
        smoothed,
        smoothing_status: status,
        mpc_reference,
        astar_reference,
        planning_time_ms: t0.elapsed().as_secs_f64() * 1e3,
    })
}

/// A scheme's run.
#[derive(Clone, Debug)]
pub struct SchemeRun {
    /// Which scheme.
    pub scheme: Scheme,
    /// The simulator's report (every pose after the first checked as a goal, B and C for the
    /// paper's task; the driven path against the footprint grid).
    pub report: RunReport,
    /// Controller wall time per tick: mean and largest (us). Not deterministic.
    pub tick_time_us: (f64, f64),
}

/// A [`crate::tracking::Tracker`] wrapper that times its ticks.
struct Timed<'a, T: crate::tracking::Tracker> {
    inner: &'a mut T,
    total: f64,
    max: f64,
    n: usize,
}

impl<T: crate::tracking::Tracker> crate::tracking::Tracker for Timed<'_, T> {
    fn tick(&mut self, t: f64, pose: &[f64; 3]) -> crate::tracking::TrackCommand {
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

fn run_timed<T: crate::tracking::Tracker>(
    tracker: &mut T,
    plan: &PlannedScenario,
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
        &settings.limits,
        &settings.sim,
    )?;
    let mean = if timed.n > 0 {
        timed.total / timed.n as f64
    } else {
        0.0
    };
    Ok((report, (mean, timed.max)))
}

/// Runs one scheme on a planned scenario.
///
/// # Errors
/// [`ScenarioError`] for controller or simulator settings.
pub fn run_scheme(
    plan: &PlannedScenario,
    scheme: Scheme,
    settings: &ScenarioSettings,
) -> Result<SchemeRun, ScenarioError> {
    let response = VelocityResponse::of(&settings.sim);
    let sync = |f: Option<PoseFilter>| f.map(|f| PoseFilter { response, ..f });
    let tracking = TrackingSettings {
        limits: settings.limits,
        pose_filter: sync(settings.tracking.pose_filter),
        ..settings.tracking
    };
    let pid = PidTrackingSettings {
        limits: settings.limits,
        pose_filter: sync(settings.pid.pose_filter),
        ..settings.pid
    };
    let (report, tick_time_us) = match scheme {
        Scheme::MpcPid => {
            let mut c = PidTracker::new(plan.reference(scheme), pid)?;
            run_timed(&mut c, plan, settings)?
        }
        Scheme::AstarMpc | Scheme::MpcMpc => {
            let mut c = TrackingMpc::new(plan.reference(scheme), tracking)?;
            run_timed(&mut c, plan, settings)?
        }
    };
    Ok(SchemeRun {
        scheme,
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
) -> Result<(PlannedScenario, Vec<SchemeRun>), ScenarioError> {
    let plan = plan_paper(settings)?;
    let runs = Scheme::ALL
        .iter()
        .map(|&s| run_scheme(&plan, s, settings))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((plan, runs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn end_at_goal_cuts_overshoot_and_closes_gaps() {
        // Runs 0.2 m past the goal at (1, 0.05): cut at the nearest state, ends at the goal.
        let states: Vec<[f64; 3]> = (0..=24).map(|i| [0.05 * i as f64, 0.0, 0.0]).collect();
        let out = end_at_goal(states.clone(), [1.0, 0.05]);
        let last = *out.last().unwrap();
        assert_eq!([last[0], last[1]], [1.0, 0.05]);
        assert_eq!(out.len(), 21);
        // The correction is blended in: the start is untouched, and no step turns sharply.
        assert_eq!(out[0], states[0]);
        assert!(out.windows(2).all(|w| (w[1][2] - w[0][2]).abs() < 0.05));
        // Stops short: stretched to the goal.
        let out = end_at_goal(states[..20].to_vec(), [1.0, 0.0]);
        assert_eq!(out.last().unwrap()[..2], [1.0, 0.0]);
        assert!(out.windows(2).all(|w| w[1][0] > w[0][0]));
        assert_eq!(end_at_goal(vec![[0.0; 3]], [1.0, 1.0]), vec![[0.0; 3]]);
    }
}

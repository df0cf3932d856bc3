//! Route planning through two or more poses on a map: every pose after the first is a goal
//! (the intermediate ones stood at, the last driven to).
//!
//! Per leg: A* on the map inflated by [`RouteSettings::inflation_m`], then Algorithm 1 with
//! corridors ([`smooth_on_map`], `v_c` = 0.4 by default). Where that keeps the original path
//! (no collision-free corridor solution), Algorithm 1 without corridors ([`smooth_free`]) is
//! used if its path is collision-free against the *footprint grid*, the map inflated by
//! [`RouteSettings::footprint_radius_m`] (the robot's 0.3 m radius plus a cell's
//! half-diagonal: the robot's disc then overlaps no obstacle cell); otherwise the original
//! path is kept. [`PlannedRoute::smoothing`] says which. Each leg is ended at its goal
//! ([`end_at_goal`]); the legs' poses are joined as `agv plan` joins them (each leg's start and
//! goal pose at the same positions as its first and last states, so the velocity planner turns
//! in place there, e.g. back at B), then [`velocity::plan`] (`equ:poly` .. `equ:final_T`).
//! The raw A* legs ([`PlannedRoute::legs`]) also give the constant-speed reference of Table I's
//! scheme (b) ([`constant_speed_trajectory`]), timed by the scheme's own settings when it runs.
//!
//! [`constant_speed_trajectory`]: super::constant_speed::constant_speed_trajectory

use super::astar;
use super::constant_speed::RawLeg;
use super::map::{InflatedGrid, MapError, OccupancyGrid};
use super::smoothing::{
    smooth_free, smooth_on_map, SmoothStatus, SmoothingError, SmoothingSettings,
};
use super::velocity::{self, Trajectory, VelocityError, VelocitySettings};
use super::warehouse::{self, PAPER_INFLATION_M};
use crate::geometry::{wrap_angle, Pose};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::setting::{non_negative, positive, BadSetting};

/// Settings of [`plan_route`]: the planners and the limits they plan for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouteSettings {
    /// Kinematic limits the reference is planned within. Default the paper's.
    pub limits: KinematicLimits,
    /// Inflation radius of the planning grid (m). Default [`PAPER_INFLATION_M`].
    pub inflation_m: f64,
    /// Inflation radius of the footprint grid (m), against which driven paths and the
    /// corridor-free smoothing are checked. Default 0.3 m + 0.05 m / sqrt 2.
    pub footprint_radius_m: f64,
    /// Algorithm 1. Default [`SmoothingSettings::default`].
    pub smoothing: SmoothingSettings,
    /// Velocity planner. Default [`VelocitySettings::default`].
    pub velocity: VelocitySettings,
    /// The longest route planned (m, the A* legs together): a longer one is refused
    /// ([`RouteError::TooLong`]) before it is smoothed, so planning time stays bounded (the
    /// smoothing's work grows with the length). Default [`MAX_ROUTE_LENGTH_M`].
    pub max_length_m: f64,
}

/// The default cap on a route's length (m): 2 km, an hour and a half of driving at the
/// paper's 0.4 m/s, about 1.5 s of smoothing on this project's 2-core machine.
pub const MAX_ROUTE_LENGTH_M: f64 = 2000.0;

impl Default for RouteSettings {
    /// The paper's planners on the built-in map's resolution.
    fn default() -> Self {
        Self {
            limits: KinematicLimits::default(),
            inflation_m: PAPER_INFLATION_M,
            footprint_radius_m: 0.3 + 0.5 * warehouse::RESOLUTION_M * std::f64::consts::SQRT_2,
            smoothing: SmoothingSettings::default(),
            velocity: VelocitySettings::default(),
            max_length_m: MAX_ROUTE_LENGTH_M,
        }
    }
}

impl RouteSettings {
    /// Checks every field (the parts by their own `validate`).
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.limits.validate()?;
        non_negative("inflation_m", self.inflation_m)?;
        non_negative("footprint_radius_m", self.footprint_radius_m)?;
        self.smoothing.validate()?;
        self.velocity.validate()?;
        positive("max_length_m", self.max_length_m)
    }
}

/// Why a route could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum RouteError {
    /// A setting is out of range.
    #[error("route: {0}")]
    Setting(#[from] BadSetting),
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
    /// The A* legs together are longer than [`RouteSettings::max_length_m`].
    #[error("the route is at least {length_m:.0} m long (its A* legs): at most max_length_m = {max_m:.0} m is planned")]
    TooLong {
        /// The A* legs' length (m).
        length_m: f64,
        /// The cap (m).
        max_m: f64,
    },
    /// Fewer than two poses: a route needs a start and at least one goal.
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

/// A planned route.
#[derive(Clone, Debug)]
pub struct PlannedRoute {
    /// The planning grid (map inflated by [`RouteSettings::inflation_m`]).
    pub grid: InflatedGrid,
    /// The footprint grid (map inflated by [`RouteSettings::footprint_radius_m`]).
    pub footprint: InflatedGrid,
    /// Per leg, which smoothing produced its path.
    pub smoothing: Vec<LegSmoothing>,
    /// The task's poses: the start, then the goals in order (A, B, C for the paper's task).
    pub poses: Vec<Pose>,
    /// The raw A* legs (scheme b's reference is timed along them,
    /// [`constant_speed_trajectory`](super::constant_speed::constant_speed_trajectory)).
    pub legs: Vec<RawLeg>,
    /// The smoothed states of all legs.
    pub smoothed: Vec<[f64; 3]>,
    /// How the smoothing that was used ended, on the worst leg.
    pub smoothing_status: SmoothStatus,
    /// The MPC-planned reference: Algorithm 1, then the velocity planner (schemes a and c of
    /// Table I, and the hierarchy).
    pub mpc_reference: Trajectory,
    /// The poses the velocity planner timed into [`PlannedRoute::mpc_reference`]: each leg's
    /// start, its smoothed states, its goal ([`PlannedRoute::mpc_reference_for`]).
    pub reference_poses: Vec<[f64; 3]>,
    /// Planning wall time (A*, smoothing, velocity planning) (ms).
    pub planning_time_ms: f64,
    /// The map planned on (for a route planned again: [`plan_around`]).
    pub map: OccupancyGrid,
    /// The settings planned with.
    pub settings: RouteSettings,
}

impl PlannedRoute {
    /// The MPC-planned path timed again by the velocity planner for `limits` and `velocity`:
    /// e.g. a cruise below the vehicle's limits, so that a tracker has room to catch up
    /// (`HierarchyControllerSettings::cruise_fraction` of the controller).
    ///
    /// # Errors
    /// [`VelocityError`] from the planner.
    pub fn mpc_reference_for(
        &self,
        limits: &KinematicLimits,
        velocity: &VelocitySettings,
    ) -> Result<Trajectory, VelocityError> {
        velocity::plan(&self.reference_poses, limits, velocity)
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
            states[i][2] += wrap_angle(h - states[i][2]);
        }
    }
    states
}

/// Plans a route on `map` through `poses` (start, intermediate goals..., final goal): one
/// leg between each two consecutive poses, each planned as described in the
/// [module docs](self) (A* on the map inflated by [`RouteSettings::inflation_m`], Algorithm 1
/// with corridors or the checked corridor-free fallback, the leg ended at its goal), the legs
/// joined and velocity-planned; the raw A* legs kept for scheme (b).
///
/// # Errors
/// [`RouteError::Setting`] for bad settings; [`RouteError::TooFewPoses`] for fewer than 2
/// poses; [`RouteError::Plan`] (with the leg) when a start or goal is outside the map, in an
/// obstacle (or within the inflation radius) or unreachable; otherwise [`RouteError`] from any
/// planning stage.
///
/// # Allocation
/// The grids, the legs and the references: planning, not a control tick.
pub fn plan_route(
    map: &OccupancyGrid,
    poses: &[Pose],
    settings: &RouteSettings,
) -> Result<PlannedRoute, RouteError> {
    let t0 = std::time::Instant::now();
    settings.validate()?;
    if poses.len() < 2 {
        return Err(RouteError::TooFewPoses { found: poses.len() });
    }
    let grid = map.inflate(settings.inflation_m)?;
    let footprint = map.inflate(settings.footprint_radius_m)?;
    let mut which = Vec::new();
    let poses = poses.to_vec();
    let mut legs = Vec::new();
    let mut all_poses = Vec::new();
    let mut smoothed = Vec::new();
    let mut status = SmoothStatus::Smoothed;
    // Every leg's A* first: the route's length is known before any smoothing starts.
    let mut paths = Vec::with_capacity(poses.len() - 1);
    let mut length_m = 0.0;
    for (k, leg) in poses.windows(2).enumerate() {
        let path = astar::plan(&grid, leg[0], leg[1])
            .map_err(|source| RouteError::Plan { leg: k, source })?;
        length_m += path
            .points
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum::<f64>();
        if length_m > settings.max_length_m {
            return Err(RouteError::TooLong {
                length_m,
                max_m: settings.max_length_m,
            });
        }
        paths.push(path);
    }
    for (leg, path) in poses.windows(2).zip(paths) {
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
    Ok(PlannedRoute {
        grid,
        footprint,
        smoothing: which,
        poses,
        legs,
        smoothed,
        smoothing_status: status,
        mpc_reference,
        reference_poses: all_poses,
        planning_time_ms: t0.elapsed().as_secs_f64() * 1e3,
        map: map.clone(),
        settings: *settings,
    })
}

/// Plans `route` again from `from` through `goals` (the goals not reached yet) around
/// obstacles that were not on its map, as Nav2's planner server replans: each box `[x0, y0,
/// x1, y1]` (m) grown by `grow_m` is marked occupied on a copy of the map, then [`plan_route`]
/// with the route's settings.
///
/// # Errors
/// As [`plan_route`]: no way round is [`RouteError::Plan`] (the goal unreachable, or the
/// start within the inflation of an obstacle).
///
/// # Allocation
/// A copy of the map, the grids and the route: planning, outside a control tick.
pub fn plan_around(
    route: &PlannedRoute,
    obstacles: &[[f64; 4]],
    grow_m: f64,
    from: Pose,
    goals: &[Pose],
) -> Result<PlannedRoute, RouteError> {
    let mut map = route.map.clone();
    for b in obstacles {
        map.fill_world_box(
            b[0] - grow_m,
            b[1] - grow_m,
            b[2] + grow_m,
            b[3] + grow_m,
            OccupancyGrid::OCCUPIED,
        );
    }
    let mut poses = Vec::with_capacity(goals.len() + 1);
    poses.push(from);
    poses.extend_from_slice(goals);
    plan_route(&map, &poses, &route.settings)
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

//! A hierarchy run with faults, re-planning round sensed obstacles, and its score.

use super::spec::Fault;
use crate::hierarchy::{Hierarchy, HierarchySettings};
use crate::SimError;
use agv_controllers::control::hierarchy::{HIGH_TICK_S, LOW_TICKS, LOW_TICK_S};
use agv_controllers::control::supervisor::{StopReason, SupervisorState, Transition};
use agv_controllers::control::tracker::Tracker;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::route::{plan_around, PlannedRoute};

/// How a fault run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The vehicle reached its last goal (within the goal tolerance) and is tracking.
    GoalReached,
    /// The supervisor stopped the vehicle and it stayed stopped.
    ProtectiveStop,
    /// Neither: the run ended elsewhere, not stopped.
    Failed,
}

impl Outcome {
    /// The name in the campaign's output.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::GoalReached => "goal_reached",
            Outcome::ProtectiveStop => "protective_stop",
            Outcome::Failed => "failed",
        }
    }
}

/// The score of a run with faults ([`run_with_faults`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FaultRunReport {
    /// How it ended.
    pub outcome: Outcome,
    /// The reason of the supervisor's last stop or degradation (`none` if it never left
    /// tracking).
    pub stop_reason: StopReason,
    /// Samples of the driven path in blocked cells of the footprint grid.
    pub collisions: usize,
    /// Non-finite commands or wheel inputs.
    pub nan_count: usize,
    /// Commands outside the kinematic limits (tolerance 1e-9) or wheel inputs beyond the
    /// vehicle's limit.
    pub limit_violations: usize,
    /// Largest distance of the true position from the (re-timed) reference while tracking or
    /// degraded: before the first stop and from 2 s after the last return to tracking (m).
    pub e_max: f64,
    /// Smallest clearance of the driven path to the footprint grid's blocking cells (m).
    pub min_clearance_m: f64,
    /// Largest true |v| (m/s).
    pub max_v: f64,
    /// Largest deceleration of the true vehicle while the supervisor was stopping it (m/s^2,
    /// over 0.1 s).
    pub max_decel: f64,
    /// Every transition of the supervisor.
    pub events: Vec<Transition>,
    /// Run length (s).
    pub duration_s: f64,
    /// Routes planned again around sensed obstacles (tries, successful or not).
    pub replans: usize,
    /// Longest wall time of one of those plans (ms; 0 without one).
    pub replan_ms: f64,
    /// Smallest clearance of the footprint from the obstacles while stopping and stopped for
    /// one, before a route round it (m; `None` without a stop for an obstacle).
    pub stop_clearance_m: Option<f64>,
}

/// Margin by which a route planned around a sensed obstacle keeps off it beyond the collision
/// monitor's footprint and margin (m): the new route must not stop the vehicle again.
pub const REPLAN_MARGIN_M: f64 = 0.05;

/// Longest extra time a fault run may take beyond the reference's end and settle time (s).
pub const MAX_EXTRA_S: f64 = 60.0;

/// Runs the hierarchy on `plan.mpc_reference` with `faults` until the (re-timed) reference's
/// end plus the settle time, at most [`MAX_EXTRA_S`] more, and scores it. When the controller
/// has stopped for a sensed obstacle ([`HierarchyController::needs_route`]), the route to the
/// goals not yet reached (a goal counts as reached once passed within 0.1 m) is planned again
/// around the obstacles sensed, between two ticks, once per set of obstacles ([`plan_around`];
/// the boxes grown by the collision monitor's footprint and margin plus [`REPLAN_MARGIN_M`]
/// less the planner's inflation, but to no nearer than 0.15 m, three cells, outside the
/// inflation around the vehicle), and handed to the controller
/// ([`HierarchyController::set_reference_from`]); where there is no way round the vehicle
/// stays stopped.
///
/// [`HierarchyController::needs_route`]:
///     agv_controllers::control::hierarchy::HierarchyController::needs_route
/// [`HierarchyController::set_reference_from`]:
///     agv_controllers::control::hierarchy::HierarchyController::set_reference_from
///
/// # Errors
/// [`SimError`] for bad settings or faults.
pub fn run_with_faults(
    plan: &PlannedRoute,
    settings: &HierarchySettings,
    faults: &[Fault],
) -> Result<FaultRunReport, SimError> {
    run_with_faults_observed(plan, settings, faults, &mut |_| {})
}

/// [`run_with_faults`], showing each tick to `observe` ([`crate::observe`]), after the
/// tick and before a route is planned again.
///
/// # Errors
/// As [`run_with_faults`].
pub fn run_with_faults_observed(
    plan: &PlannedRoute,
    settings: &HierarchySettings,
    faults: &[Fault],
    observe: crate::observe::Observer<'_>,
) -> Result<FaultRunReport, SimError> {
    let tr = &crate::hierarchy::hierarchy_reference(plan, settings)?;
    let mut h = Hierarchy::with_faults(tr, settings, faults)?;
    let cs = &settings.controller;
    let limits = cs.tracking.limits;
    let wheel_max = cs.wheel_output_max();
    let radius = cs.collision.footprint_radius_m;
    // Boxes are marked on the map grown so that the planner's inflation keeps the route as far
    // from them as the collision monitor asks.
    let grow =
        (radius + cs.collision.margin_m + REPLAN_MARGIN_M - plan.settings.inflation_m).max(0.0);
    let t0 = tr.first().t;
    let mut cap = tr.last().t + settings.settle_s + MAX_EXTRA_S;
    let mut next_goal = 1;
    let (mut nan_count, mut violations, mut box_collisions) = (0, 0, 0);
    let (mut e_max, mut max_v, mut max_decel) = (0.0f64, 0.0f64, 0.0f64);
    let mut box_clearance = f64::INFINITY;
    let mut stop_clearance: Option<f64> = None;
    let (mut replans, mut replan_ms, mut tried_with) = (0, 0.0f64, 0usize);
    let mut events = Vec::new();
    let mut path: Vec<[f64; 2]> = Vec::new();
    let mut speeds: Vec<f64> = Vec::new();
    let mut score_from = t0;
    let lag = (0.1 / LOW_TICK_S).round() as usize;
    let mut k = 0usize;
    loop {
        let t = t0 + k as f64 * HIGH_TICK_S;
        let c = h.controller();
        let end = c.mpc().trajectory().last().t + c.time_offset_s() + settings.settle_s;
        if t >= end || t >= cap {
            break;
        }
        let out = h.tick(t);
        let sup = h.controller().supervisor();
        for &tr in sup.transitions() {
            if tr.to == SupervisorState::Tracking && tr.from == SupervisorState::Stopped {
                score_from = tr.t + 2.0;
            }
            events.push(tr);
        }
        let c = [out.command.v_mps, out.command.omega_radps];
        if !c.iter().all(|x| x.is_finite()) {
            nan_count += 1;
        } else if !limits.contains(c[0], c[1], 1e-9) {
            violations += 1;
        }
        let stopping = sup.state() == SupervisorState::Stopping;
        let for_obstacle = sup.reason() == StopReason::Obstacle
            && matches!(
                sup.state(),
                SupervisorState::Stopping | SupervisorState::Stopped
            );
        let offset = h.controller().time_offset_s();
        for j in 0..LOW_TICKS {
            let tj = t + j as f64 * LOW_TICK_S;
            let u = out.torques[j];
            if !u.iter().all(|x| x.is_finite()) {
                nan_count += 1;
            } else if u.iter().any(|x| x.abs() > wheel_max * (1.0 + 1e-9)) {
                violations += 1;
            }
            let p = out.poses[j];
            path.push([p[0], p[1]]);
            let clear = h
                .faults()
                .obstacles()
                .map(|b| b.distance(p[0], p[1]) - radius)
                .fold(f64::INFINITY, f64::min);
            box_clearance = box_clearance.min(clear);
            box_collisions += usize::from(clear < 0.0);
            if for_obstacle && (stopping || h.controller().needs_route()) {
                stop_clearance = Some(stop_clearance.map_or(clear, |s: f64| s.min(clear)));
            }
            if let Some(g) = plan.poses.get(next_goal) {
                if (g.x - p[0]).hypot(g.y - p[1]) <= 0.1 {
                    next_goal += 1;
                }
            }
            let v = out.velocities[j][0].abs();
            max_v = max_v.max(v);
            speeds.push(v);
            if stopping && speeds.len() > lag {
                let before = speeds[speeds.len() - 1 - lag];
                max_decel = max_decel.max((before - v) / (lag as f64 * LOW_TICK_S));
            }
            let tracking = matches!(
                sup.state(),
                SupervisorState::Tracking | SupervisorState::Degraded
            );
            if tj >= score_from && tracking {
                let r = h.controller().mpc().trajectory().sample_at(tj - offset);
                e_max = e_max.max((r.x - p[0]).hypot(r.y - p[1]));
            }
        }
        observe(&crate::observe::TickView {
            k,
            t,
            t0,
            report: &out,
            hierarchy: &h,
        });
        k += 1;
        // Stopped in front of an obstacle: the route planned again around what was sensed,
        // between ticks (once per set of obstacles), due from the next tick.
        let c = h.controller();
        let sensed = c.collision_monitor().obstacles().len();
        if c.needs_route() && sensed != tried_with && next_goal < plan.poses.len() {
            tried_with = sensed;
            replans += 1;
            let m = out.measured_pose;
            // Each box grown by `grow`, but never over the vehicle where it stopped (its start
            // would then lie within the planner's inflation of the box).
            let boxes: Vec<[f64; 4]> = c
                .collision_monitor()
                .obstacles()
                .iter()
                .map(|b| {
                    let room = b.distance(m[0], m[1]) - plan.settings.inflation_m - 0.15;
                    let g = grow.min(room.max(0.0));
                    [b.x_min_m - g, b.y_min_m - g, b.x_max_m + g, b.y_max_m + g]
                })
                .collect();
            let clock = std::time::Instant::now();
            let route = plan_around(
                plan,
                &boxes,
                0.0,
                Pose::new(m[0], m[1], m[2]),
                &plan.poses[next_goal..],
            );
            let new = route.ok().and_then(|r| {
                r.mpc_reference_for(&cs.cruise_limits(), &cs.replan_velocity)
                    .ok()
            });
            replan_ms = replan_ms.max(clock.elapsed().as_secs_f64() * 1e3);
            if let Some(new) = new {
                let now = t0 + k as f64 * HIGH_TICK_S;
                h.controller_mut().set_reference_from(&new, now);
                cap = cap.max(now + new.duration() + settings.settle_s + MAX_EXTRA_S);
            }
        }
    }
    let last = h.pose();
    path.push([last[0], last[1]]);
    let check = plan.footprint.check_polyline(&path);
    let sup = h.controller().supervisor();
    let goal = plan.poses.last().copied();
    let reached =
        goal.is_some_and(|g| (g.x - last[0]).hypot(g.y - last[1]) <= settings.goal_tolerance_m);
    let outcome = match sup.state() {
        SupervisorState::Stopped | SupervisorState::Stopping => Outcome::ProtectiveStop,
        _ if reached => Outcome::GoalReached,
        _ => Outcome::Failed,
    };
    Ok(FaultRunReport {
        outcome,
        stop_reason: sup.reason(),
        collisions: check.blocked_samples + box_collisions,
        nan_count,
        limit_violations: violations,
        e_max,
        min_clearance_m: check.min_clearance_m.min(box_clearance),
        max_v,
        max_decel,
        events,
        duration_s: k as f64 * HIGH_TICK_S,
        replans,
        replan_ms,
        stop_clearance_m: stop_clearance,
    })
}

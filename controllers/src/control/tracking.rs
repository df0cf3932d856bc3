//! MPC trajectory tracking (`equ:MPC_new`, paper Section III.C) at 20 Hz on a timed reference.
//!
//! At time `t`, with the pose `z_c(t)` from localisation and `k` the index with
//! `T*_k <= t < T*_{k+1}`, the controller solves
//!
//! ```text
//! min  sum_{i=1..H} (r_{k+i} - z_i)' Q (r_{k+i} - z_i)
//!    + sum_{i=0..H-1} (u^ref_{k+i} - u_i)' R (u^ref_{k+i} - u_i) + du_i' S du_i
//! s.t. z_0 = z_c(t),  z_{i+1} = chi(z_i, u_i, dt_i),  u_i in U (equ:constraint_new)
//! ```
//!
//! with the generated dual active-set solver [`UnicycleDual20`] under the unicycle NMPC driver
//! ([`Nmpc`]), `H = 20`, the paper's weights, and `du_0 = u_0 - u_prev` against the command
//! applied last (`rate_from_previous`). Only `u_0` is applied, held until the next tick.
//!
//! # Step timing ([`StepTiming`])
//! * [`StepTiming::Waypoints`] (the paper's): `r_{k+1..k+H}` are the trajectory's own samples,
//!   `dt_0 = T*_{k+1} - t` (at least [`TrackingSettings::min_first_step_s`]) and
//!   `dt_i = T*_{k+i+1} - T*_{k+i}`; past the end of the trajectory the last sample repeats with
//!   steps of one tick.
//! * [`StepTiming::Uniform`] (the default): `r_i = ref(t + i h)` sampled with
//!   [`Trajectory::sample_at`], `dt_i = h`, the tick. Every stage then lasts as long as a
//!   command is held, and the receding-horizon shift moves the plan by exactly one stage.
//!   The paper's first step `T*_{k+1} - t` exists to align the prediction with the waypoint
//!   grid; on the uniform grid the prediction is aligned with the ticks instead.
//!
//! In both, the input reference of stage `i` is the mean of the reference commands at the two
//! ends of the stage: with the velocity planner's linear-in-time speeds that mean moves the
//! model exactly from one reference point to the next. Reference headings are continuous
//! (unwrapped); they are shifted by a multiple of `2 pi` so that the first lies within `pi` of
//! the measured heading.
//!
//! # Warm start and fallback
//! The last good plan, shifted to the current time: [`WarmStart::Shifted`] when exactly one
//! stage elapsed since a good solve, otherwise [`WarmStart::Given`] with the plan shifted by the
//! number of stages elapsed (the last stage repeated). The decision reads the solve's status
//! alone: its inputs are applied when they lie in the input set
//! ([`SolveStatus::in_input_set`](agv_runtime::solver::SolveStatus::in_input_set): an optimum, or an iterate stopped by a cap, which the NMPC
//! keeps in the input set) and, for a capped one, when [`TrackingSettings::apply_capped`] says
//! so (counted in [`TrackingStats::capped`]; the real-time iteration keeps the warm start
//! where the capped iterate costs more). Otherwise (a non-finite value, a numerical error, an
//! infeasible QP, a cap without `apply_capped`) the stage of the last good plan that covers
//! `t` (plus the lead) is applied instead and the command says
//! [`CommandStatus::Fallback`] (counted in [`TrackingStats::fallbacks`]). Past the end of that
//! plan's horizon, or without any good plan, the fallback is a stop. Budgets are iteration
//! caps only (no time caps), so the same inputs give the same commands.
//!
//! `du_0` of `equ:MPC_new` is taken against the input the last good plan scheduled for the
//! stage before stage 0 (with no lead, the command applied last).
//!
//! # Beyond the paper (off by default)
//! * [`TrackingSettings::lead_s`]: the vehicle's velocity follows its command with a lag
//!   (a first-order response); applying the plan's input at `t + lead` rather than `u_0`
//!   makes the vehicle drive the planned velocities on time instead of one time constant late.
//! * [`TrackingSettings::pose_filter`]: a constant-gain observer ([`PoseFilter`]) between the
//!   localisation and the MPC, dead-reckoning on the controller's own commands through the
//!   vehicle's velocity response, so that i.i.d. localisation noise is not fed straight into
//!   `z_0`.
//!
//! The plan lies in the input set (the solver projects its answer onto it), so the command
//! [`TrackingMpc::step`] gives is inside the limits to rounding. It is projected onto the
//! limit set once, by whoever hands it on last: [`Tracker::tick`] here ([`project_command`]),
//! or the hierarchy after its supervisor. Either way it is finite and satisfies
//! [`KinematicLimits`] whatever the solver returned.

use super::pose_filter::{PoseFilter, PoseObserver};
use super::tracker::{project_command, CommandStatus, TrackCommand, Tracker};
use crate::planning::velocity::{Trajectory, TrajectorySample};
use crate::solvers::{paper_input_set, realtime_dual_settings, UnicycleDual20};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::nmpc::{Nmpc, NmpcMode, NmpcSettings};
use agv_runtime::setting::{non_negative, positive, BadSetting};
use agv_runtime::solver::WarmStart;
use agv_runtime::solver::{LtvQp, SetupError, SolveInfo};

/// Horizon of the tracking MPC (the paper's `H`).
pub const HORIZON: usize = 20;

/// How the prediction steps are timed; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepTiming {
    /// The trajectory's samples, first step `T*_{k+1} - t` (`equ:state_transition_01`).
    Waypoints,
    /// Uniform steps of one tick, references interpolated.
    Uniform,
}

/// Settings of [`TrackingMpc`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingSettings {
    /// Control period `h` (s). Default 0.05 (20 Hz).
    pub tick_s: f64,
    /// Step timing. Default [`StepTiming::Uniform`].
    pub timing: StepTiming,
    /// Floor of the first step `T*_{k+1} - t` with [`StepTiming::Waypoints`] (s). Default 1e-3.
    pub min_first_step_s: f64,
    /// NMPC settings. Default: real-time iteration (one Gauss-Newton QP per tick, warm started
    /// by the shifted plan), with line search.
    pub nmpc: NmpcSettings,
    /// Kinematic limits (input set of the MPC and the last-guard projection). Default the
    /// paper's.
    pub limits: KinematicLimits,
    /// Lead (s): apply the plan's input scheduled `lead_s` after `t` rather than `u_0`, so that
    /// a vehicle whose velocity follows its command with a lag of about `lead_s` (a first-order
    /// response of that time constant) drives the planned velocities on time. 0 is the paper's
    /// controller. Default 0.
    pub lead_s: f64,
    /// Optional pose filter on the measured pose (`None`: the MPC starts from the measurement,
    /// as in the paper). Default `None`.
    pub pose_filter: Option<PoseFilter>,
    /// A solve stopped by a cap whose inputs lie in the input set
    /// ([`SolveStatus::in_input_set`](agv_runtime::solver::SolveStatus::in_input_set): the real-time iteration's capped QP, an SQP at
    /// `max_sqp_iter`) is applied (feasible, suboptimal), as real-time MPC applies a
    /// budget-limited iterate; `false`: such a tick is a fallback. Default `true`.
    pub apply_capped: bool,
}

impl Default for TrackingSettings {
    fn default() -> Self {
        Self {
            tick_s: 0.05,
            timing: StepTiming::Uniform,
            min_first_step_s: 1e-3,
            nmpc: NmpcSettings {
                mode: NmpcMode::RealTimeIteration,
                ..NmpcSettings::default()
            },
            limits: KinematicLimits::default(),
            lead_s: 0.0,
            pose_filter: None,
            apply_capped: true,
        }
    }
}

/// Why a tracking controller could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TrackingError {
    /// A setting is out of range.
    #[error("tracking: {0}")]
    Setting(#[from] BadSetting),
    /// The solver could not be set up (e.g. limits that leave no input).
    #[error("tracking solver setup failed: {0}")]
    Setup(#[from] SetupError),
}

impl TrackingSettings {
    /// Checks the fields (the limits by [`KinematicLimits::validate`], the pose filter by
    /// [`PoseFilter::validate`]; the NMPC's settings are checked by the NMPC).
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("tick_s", self.tick_s)?;
        positive("min_first_step_s", self.min_first_step_s)?;
        non_negative("lead_s", self.lead_s)?;
        if let Some(f) = &self.pose_filter {
            f.validate()?;
        }
        self.limits.validate()
    }
}

/// Counters of a [`TrackingMpc`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrackingStats {
    /// Ticks run.
    pub ticks: usize,
    /// Ticks whose solve was not usable.
    pub fallbacks: usize,
    /// Ticks whose command the last guard changed.
    pub projections: usize,
    /// SQP iterations over all ticks.
    pub sqp_iterations: usize,
    /// QP iterations over all ticks (of whichever algorithm the tracker runs).
    pub qp_iterations: usize,
    /// Most QP iterations in one tick.
    pub max_qp_iterations: usize,
    /// Ticks whose solve stopped at a cap and whose iterate, in the input set, was applied
    /// ([`TrackingSettings::apply_capped`]).
    pub capped: usize,
}

/// The MPC tracking controller of `equ:MPC_new`; see the [module documentation](self).
///
/// # Allocation
/// [`TrackingMpc::new`] allocates (the solver, a copy of the trajectory); [`Tracker::tick`]
/// does not (checked by `tests/alloc_tracking.rs`).
pub struct TrackingMpc {
    nmpc: Nmpc<UnicycleDual20>,
    trajectory: Trajectory,
    settings: TrackingSettings,
    // Current window: refs r_1..r_H (3H), input references (2H), steps (H).
    refs: [f64; 3 * HORIZON],
    u_ref: [f64; 2 * HORIZON],
    dt: [f64; HORIZON],
    // The last good plan: inputs (2H), its steps (H), when it was made and its index k.
    plan: [f64; 2 * HORIZON],
    plan_dt: [f64; HORIZON],
    plan_t: f64,
    plan_k: usize,
    has_plan: bool,
    last_good: bool,
    warm: [f64; 2 * HORIZON],
    u_prev: [f64; 2],
    last_status: CommandStatus,
    last_info: Option<SolveInfo>,
    stats: TrackingStats,
    observer: PoseObserver,
    /// The next solve is discarded as failed ([`TrackingMpc::discard_next_solve`]).
    discard_next: bool,
}

impl TrackingMpc {
    /// A controller for `trajectory` with the paper's weights (`rate_from_previous` on), the
    /// paper's input set of `settings.limits`, and [`realtime_dual_settings`].
    ///
    /// # Errors
    /// [`TrackingError`] for bad settings or a solver that cannot be set up.
    ///
    /// # Allocation
    /// Allocates the solver and a copy of the trajectory.
    pub fn new(trajectory: &Trajectory, settings: TrackingSettings) -> Result<Self, TrackingError> {
        settings.validate()?;
        let mut w = UnicycleDual20::default_weights();
        w.rate_from_previous = true;
        let set = if settings.limits == KinematicLimits::default() {
            paper_input_set(HORIZON)
        } else {
            agv_runtime::solver::InputSet::from_limits(HORIZON, &settings.limits)
        };
        let qp = UnicycleDual20::new(w, &set, realtime_dual_settings())?;
        let nmpc = Nmpc::new(qp, settings.nmpc)?;
        Ok(Self {
            nmpc,
            trajectory: trajectory.clone(),
            settings,
            refs: [0.0; 3 * HORIZON],
            u_ref: [0.0; 2 * HORIZON],
            dt: [0.0; HORIZON],
            plan: [0.0; 2 * HORIZON],
            plan_dt: [0.0; HORIZON],
            plan_t: 0.0,
            plan_k: 0,
            has_plan: false,
            last_good: false,
            warm: [0.0; 2 * HORIZON],
            u_prev: [0.0; 2],
            last_status: CommandStatus::Solved,
            last_info: None,
            stats: TrackingStats::default(),
            observer: PoseObserver::new(settings.pose_filter),
            discard_next: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &TrackingSettings {
        &self.settings
    }

    /// Counters.
    pub fn stats(&self) -> TrackingStats {
        self.stats
    }

    /// What the last solve reported (`None` before the first tick or after a tick with bad
    /// input).
    pub fn last_info(&self) -> Option<SolveInfo> {
        self.last_info
    }

    /// The window of the last tick: references `r_1..r_H` (3H), input references (2H) and
    /// steps (H).
    pub fn window(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.refs, &self.u_ref, &self.dt)
    }

    /// The predicted states `z_0..z_H` of the last solve.
    pub fn predicted_states(&self) -> &[f64] {
        self.nmpc.states()
    }

    /// The last good plan `u_0..u_{H-1}`.
    pub fn plan(&self) -> &[f64] {
        &self.plan
    }

    /// The QP solver, holding the QP of the last tick (its last SQP iteration): for tests
    /// and benchmarks that export it.
    pub fn qp(&self) -> &UnicycleDual20 {
        self.nmpc.qp()
    }

    /// Caps the QP solver's iterations per solve at `cap` (`None`: the cap of
    /// [`realtime_dual_settings`]), from the next tick on: a budget cut, as an executive under
    /// load may impose. A solve stopped at the cap is applied as the module docs say
    /// ([`TrackingSettings::apply_capped`]), or is a fallback without it.
    ///
    /// # Allocation
    /// None.
    pub fn set_iteration_cap(&mut self, cap: Option<usize>) {
        let max_iter = cap.map_or(realtime_dual_settings().max_iter, |c| c.max(1));
        let qp = self.nmpc.qp_mut().inner_mut();
        if qp.settings().max_iter != max_iter {
            let settings = agv_runtime::solver::DualSettings {
                max_iter,
                ..*qp.settings()
            };
            // At least one iteration: in range.
            let _ = qp.set_settings(settings);
        }
    }

    /// The QP solver's iteration cap per solve.
    pub fn iteration_cap(&self) -> usize {
        self.nmpc.qp().inner().settings().max_iter
    }

    /// The next tick's solve is discarded as failed, as if the solver had returned an error
    /// (fault injection; [`CommandStatus::Fallback`] follows). Its plan is not kept; the NMPC's
    /// own warm start is (a solver that failed would leave it too).
    pub fn discard_next_solve(&mut self) {
        self.discard_next = true;
    }

    /// Replaces the reference and forgets all state, as [`Tracker::reset`].
    ///
    /// # Allocation
    /// A copy of `trajectory` (the solver is kept).
    pub fn set_trajectory(&mut self, trajectory: &Trajectory) {
        self.trajectory.clone_from(trajectory);
        self.reset();
    }

    /// One tick at time `t` without a usable pose (none arrived, or localisation marks it
    /// invalid or stale): the fallback of the [module documentation](self), with
    /// [`CommandStatus::PoseRejected`]. A tick with a non-finite pose or time is this one. The
    /// command is not projected (as [`TrackingMpc::step`]).
    ///
    /// # Allocation
    /// None.
    pub fn tick_without_pose(&mut self, t: f64) -> TrackCommand {
        self.stats.ticks += 1;
        self.last_info = None;
        self.last_good = false;
        self.discard_next = false;
        let u = self.fallback_command(t, self.plan_k);
        self.finish(u, CommandStatus::PoseRejected)
    }

    fn mean_command(a: &TrajectorySample, b: &TrajectorySample) -> [f64; 2] {
        [0.5 * (a.v_ref + b.v_ref), 0.5 * (a.w_ref + b.w_ref)]
    }

    /// Fills the window for time `t` and returns the index `k`.
    fn fill_window(&mut self, t: f64, heading: f64) -> usize {
        let tr = &self.trajectory;
        let h = self.settings.tick_s;
        let k = tr.index_at(t);
        match self.settings.timing {
            StepTiming::Uniform => {
                let mut prev = tr.sample_at(t);
                for i in 0..HORIZON {
                    let r = tr.sample_at(t + h * (i + 1) as f64);
                    self.refs[3 * i..3 * i + 3].copy_from_slice(&r.pose());
                    self.u_ref[2 * i..2 * i + 2].copy_from_slice(&Self::mean_command(&prev, &r));
                    self.dt[i] = h;
                    prev = r;
                }
            }
            StepTiming::Waypoints => {
                let s = tr.samples();
                let mut prev = tr.sample_at(t);
                let mut prev_t = t;
                for i in 0..HORIZON {
                    let j = k + 1 + i;
                    let (r, dt) = if j < s.len() && s[j].t > t {
                        let dt = if i == 0 {
                            (s[j].t - t).max(self.settings.min_first_step_s)
                        } else {
                            s[j].t - prev_t
                        };
                        (s[j], dt)
                    } else {
                        (*tr.last(), h)
                    };
                    self.refs[3 * i..3 * i + 3].copy_from_slice(&r.pose());
                    self.u_ref[2 * i..2 * i + 2].copy_from_slice(&Self::mean_command(&prev, &r));
                    self.dt[i] = dt;
                    prev_t = r.t.max(prev_t);
                    prev = r;
                }
            }
        }
        // Unwrap the reference headings relative to the measured heading.
        let tau = std::f64::consts::TAU;
        let offset = tau * ((heading - self.refs[2]) / tau).round();
        if offset != 0.0 {
            for i in 0..HORIZON {
                self.refs[3 * i + 2] += offset;
            }
        }
        k
    }

    /// Stages of the last good plan elapsed by time `t` (at least 0).
    fn stages_elapsed(&self, t: f64, k: usize) -> usize {
        match self.settings.timing {
            StepTiming::Uniform => {
                let n = ((t - self.plan_t) / self.settings.tick_s).round();
                if n.is_finite() && n > 0.0 {
                    (n as usize).min(HORIZON)
                } else {
                    0
                }
            }
            StepTiming::Waypoints => {
                // The plan's stage j covers [plan_t + sum_{i<j} dt_i, ... + dt_j).
                let by_index = k.saturating_sub(self.plan_k);
                let mut acc = self.plan_t;
                let mut by_time = 0;
                for d in &self.plan_dt {
                    if acc + d > t + 1e-12 {
                        break;
                    }
                    acc += d;
                    by_time += 1;
                }
                by_index.max(by_time).min(HORIZON)
            }
        }
    }

    fn shifted_plan_into_warm(&mut self, shift: usize) {
        let shift = shift.min(HORIZON - 1);
        self.warm[..2 * (HORIZON - shift)].copy_from_slice(&self.plan[2 * shift..]);
        let last = [self.plan[2 * HORIZON - 2], self.plan[2 * HORIZON - 1]];
        for i in HORIZON - shift..HORIZON {
            self.warm[2 * i..2 * i + 2].copy_from_slice(&last);
        }
    }

    /// The stage of the last good plan that covers `elapsed` seconds after it was made
    /// (`None` past its horizon).
    fn plan_stage_at(&self, elapsed: f64) -> Option<usize> {
        let mut acc = 0.0;
        for (j, d) in self.plan_dt.iter().enumerate() {
            acc += d;
            if elapsed < acc - 1e-9 {
                return Some(j);
            }
        }
        None
    }

    /// The input of the last good plan at `elapsed` seconds after it was made plus the lead; a
    /// stop past the plan's horizon or without a plan.
    fn plan_input(&self, elapsed: f64) -> [f64; 2] {
        if !(self.has_plan && elapsed.is_finite()) {
            return [0.0, 0.0];
        }
        match self.plan_stage_at(elapsed.max(0.0) + self.settings.lead_s) {
            Some(j) => [self.plan[2 * j], self.plan[2 * j + 1]],
            None => [0.0, 0.0],
        }
    }

    fn fallback_command(&self, t: f64, _k: usize) -> [f64; 2] {
        self.plan_input(t - self.plan_t)
    }

    fn finish(&mut self, u: [f64; 2], status: CommandStatus) -> TrackCommand {
        self.observer.commanded(u);
        self.stats.fallbacks += usize::from(status != CommandStatus::Solved);
        self.u_prev = u;
        self.last_status = status;
        TrackCommand {
            v: u[0],
            w: u[1],
            status,
            projected: false,
        }
    }

    /// Records the command applied after this tick's [`TrackingMpc::step`] (the one
    /// projection of it onto the limits, and whatever a supervisor made of it): the pose
    /// filter dead-reckons on it, and after a fallback the next `du_0` is taken against it.
    ///
    /// # Allocation
    /// None.
    pub fn applied(&mut self, u: [f64; 2]) {
        self.observer.commanded(u);
        if self.last_status != CommandStatus::Solved {
            self.u_prev = u;
        }
    }

    /// One control tick, its command not yet projected onto the limit set (the plan lies in
    /// the input set, so it is inside to rounding): for a caller that hands the command on
    /// through its own last guard, as the hierarchy does after its supervisor.
    /// [`Tracker::tick`] is this step and the projection.
    ///
    /// # Allocation
    /// None.
    pub fn step(&mut self, t: f64, pose: &[f64; 3]) -> TrackCommand {
        if !(t.is_finite() && pose.iter().all(|x| x.is_finite())) {
            return self.tick_without_pose(t);
        }
        self.stats.ticks += 1;
        let pose = &self.observer.update(t, pose);
        let k = self.fill_window(t, pose[2]);
        let shift = if self.has_plan {
            self.stages_elapsed(t, k)
        } else {
            0
        };
        let start = if !self.has_plan {
            WarmStart::Cold
        } else if shift == 1 && self.last_good {
            WarmStart::Shifted
        } else {
            self.shifted_plan_into_warm(shift);
            WarmStart::Given(&self.warm)
        };
        let u_prev = self.u_prev;
        let info = self.nmpc.solve(
            pose,
            &self.refs,
            &self.u_ref,
            &self.dt,
            Some(&u_prev),
            start,
        );
        self.last_info = Some(info);
        self.stats.sqp_iterations += info.iterations;
        self.stats.qp_iterations += info.qp_iterations;
        self.stats.max_qp_iterations = self.stats.max_qp_iterations.max(info.qp_iterations);
        let u = self.nmpc.inputs();
        let status = info.status;
        let capped = status.is_capped();
        let usable = !core::mem::take(&mut self.discard_next)
            && status.in_input_set()
            && (!capped || self.settings.apply_capped)
            && info.objective.is_finite()
            && u.iter().all(|x| x.is_finite());
        if usable {
            self.plan.copy_from_slice(u);
            if capped {
                self.nmpc.qp().project_inputs(&mut self.plan);
                self.stats.capped += 1;
            }
            self.plan_dt = self.dt;
            self.plan_t = t;
            self.plan_k = k;
            self.has_plan = true;
            self.last_good = true;
            let c = self.plan_input(0.0);
            let out = self.finish(c, CommandStatus::Solved);
            // du_0 is taken against the input planned for the stage before stage 0.
            self.u_prev = [self.plan[0], self.plan[1]];
            out
        } else {
            self.last_good = false;
            let u = self.fallback_command(t, k);
            self.finish(u, CommandStatus::Fallback)
        }
    }
}

impl Tracker for TrackingMpc {
    /// One control tick ([`TrackingMpc::step`]), its command projected onto the limit set;
    /// see the [module documentation](self).
    ///
    /// # Allocation
    /// None.
    fn tick(&mut self, t: f64, pose: &[f64; 3]) -> TrackCommand {
        let c = self.step(t, pose);
        let p = project_command(&self.settings.limits, c.v, c.w);
        self.applied(p);
        let projected = !(p[0] == c.v && p[1] == c.w);
        self.stats.projections += usize::from(projected);
        TrackCommand {
            v: p[0],
            w: p[1],
            projected,
            ..c
        }
    }

    fn reset(&mut self) {
        self.has_plan = false;
        self.last_good = false;
        self.u_prev = [0.0; 2];
        self.last_info = None;
        self.stats = TrackingStats::default();
        self.observer = PoseObserver::new(self.settings.pose_filter);
        self.nmpc.qp_mut().reset_warm_start();
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    fn fallbacks(&self) -> usize {
        self.stats.fallbacks
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use agv_runtime::nmpc::unicycle_step;

    fn line_trajectory() -> Trajectory {
        let lim = KinematicLimits::default();
        let poses: Vec<[f64; 3]> = (0..61).map(|i| [0.05 * i as f64, 0.0, 0.0]).collect();
        crate::planning::velocity::plan(
            &poses,
            &lim,
            &crate::planning::velocity::VelocitySettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn tracks_a_line_from_an_offset_in_both_timings() {
        let tr = line_trajectory();
        for timing in [StepTiming::Uniform, StepTiming::Waypoints] {
            let mut c = TrackingMpc::new(
                &tr,
                TrackingSettings {
                    timing,
                    ..TrackingSettings::default()
                },
            )
            .unwrap();
            let mut z = [0.0, 0.05, 0.0];
            let mut t = 0.0;
            let end = tr.duration() + 3.0;
            while t < end {
                let u = c.tick(t, &z);
                assert!(KinematicLimits::default().contains(u.v, u.w, 1e-12));
                for _ in 0..10 {
                    z = unicycle_step(&z, &[u.v, u.w], 0.005);
                }
                t += 0.05;
            }
            let last = tr.last();
            let e = (z[0] - last.x).hypot(z[1] - last.y);
            assert!(e < 0.03, "{timing:?}: final error {e}");
            assert_eq!(c.stats().fallbacks, 0, "{timing:?}");
        }
    }

    #[test]
    fn bad_pose_falls_back_and_stays_finite() {
        let tr = line_trajectory();
        let mut c = TrackingMpc::new(&tr, TrackingSettings::default()).unwrap();
        let u = c.tick(0.0, &[f64::NAN, 0.0, 0.0]);
        assert!(u.status == CommandStatus::PoseRejected && u.v == 0.0 && u.w == 0.0);
        let _ = c.tick(0.05, &[0.0, 0.0, 0.0]);
        let u = c.tick(0.10, &[0.0, f64::INFINITY, 0.0]);
        assert!(u.status == CommandStatus::PoseRejected && u.v.is_finite() && u.w.is_finite());
        assert_eq!(c.stats().fallbacks, 2);
        // The plan from t = 0.05 covers stage 1 at t = 0.10; past its horizon (1 s) a stop.
        assert_eq!([u.v, u.w], [c.plan()[2], c.plan()[3]]);
        let u = c.tick(1.2, &[f64::NAN; 3]);
        assert!(u.status == CommandStatus::PoseRejected && u.v == 0.0 && u.w == 0.0);
        assert!(matches!(
            TrackingMpc::new(
                &tr,
                TrackingSettings {
                    tick_s: 0.0,
                    ..TrackingSettings::default()
                }
            ),
            Err(TrackingError::Setting(BadSetting { name: "tick_s", .. }))
        ));
    }

    #[test]
    fn headings_are_unwrapped_towards_the_measured_heading() {
        let tr = line_trajectory();
        let mut c = TrackingMpc::new(&tr, TrackingSettings::default()).unwrap();
        let _ = c.tick(1.0, &[0.1, 0.0, std::f64::consts::TAU]);
        let (refs, _, _) = c.window();
        assert!((refs[2] - std::f64::consts::TAU).abs() < 1e-9);
    }
}

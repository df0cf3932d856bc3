//! The safety supervisor between the tracking MPC and the low level, as warehouse vehicles
//! have one (Nav2's controller server with its progress checker; the protective stop of
//! ISO 3691-4):
//!
//! ```text
//!   tracking  --(a solve not usable, a pose rejected)-->          degraded  (fallback commands)
//!   tracking, degraded --(a trigger)-->                           stopping  (decelerate)
//!   stopping  --(the command is zero)-->                          stopped   (with the reason)
//!   stopped   --(the cause clear for `clear_ticks` ticks)-->      tracking  (reference re-timed)
//! ```
//!
//! Triggers: no usable pose for `pose_timeout_s`; a collision predicted with a sensed obstacle
//! (`control::obstacles`, computed by the controller); a tracking error above
//! `max_tracking_error_m`; the MPC failing `max_mpc_failures` ticks in a row; a wheel input at
//! its limit for longer than `max_saturation_s`. While stopping, the command ramps to zero at
//! no more than `decel_mps2` and `decel_radps2`. A fault that returns each time tracking
//! resumes latches the stop: after `max_stops` stops within `restart_window_s` the vehicle stays
//! stopped (for an operator).
//!
//! The supervisor is a state machine over numbers the controller already has: it allocates
//! nothing, and where no trigger fires it passes the tracker's command through unchanged.

use super::tracker::CommandStatus;
use agv_runtime::setting::{positive, BadSetting};

/// The stop's command ramps at this fraction of the deceleration limits
/// ([`SupervisorSettings::ramp_decel_mps2`]).
const RAMP_MARGIN: f64 = 0.7;

/// Where the supervisor is.
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SupervisorState {
    /// The MPC's command is applied.
    #[default]
    Tracking = 0,
    /// The MPC's fallback commands (the last good plan, bounded) are applied.
    Degraded = 1,
    /// Decelerating to a stop within the limits.
    Stopping = 2,
    /// At rest, until the cause clears.
    Stopped = 3,
}

impl SupervisorState {
    /// The name in `events.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Tracking => "tracking",
            Self::Degraded => "degraded",
            Self::Stopping => "stopping",
            Self::Stopped => "stopped",
        }
    }
}

/// Why the supervisor left `tracking`.
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StopReason {
    /// None (tracking).
    #[default]
    None = 0,
    /// A solve was not usable or a pose was rejected (degraded, not a stop).
    Fallback = 1,
    /// No usable pose for `pose_timeout_s`.
    PoseLost = 2,
    /// The tracking error exceeded `max_tracking_error_m`.
    TrackingError = 3,
    /// The MPC failed `max_mpc_failures` ticks in a row.
    MpcFailures = 4,
    /// A wheel input stayed at its limit for longer than `max_saturation_s`.
    WheelSaturation = 5,
    /// The cause cleared: back to tracking.
    Cleared = 6,
    /// The collision monitor predicted a collision with a sensed obstacle along the MPC's
    /// prediction and the braking after it (`control::obstacles`).
    Obstacle = 7,
    /// Stopping or stopped, the vehicle did not follow the command down for `max_unheld_s`:
    /// the wheels cannot hold it (a motor lost). The stop latches, and the low level brakes
    /// the translation alone ([`Supervisor::translation_only`]).
    MotorFault = 8,
}

impl StopReason {
    /// The name in `events.csv` and the summary.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Fallback => "fallback",
            Self::PoseLost => "pose_lost",
            Self::TrackingError => "tracking_error",
            Self::MpcFailures => "mpc_failures",
            Self::WheelSaturation => "wheel_saturation",
            Self::Cleared => "cleared",
            Self::Obstacle => "obstacle",
            Self::MotorFault => "motor_fault",
        }
    }
}

/// A change of state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// When (s, the controller's clock).
    pub t: f64,
    /// The state left.
    pub from: SupervisorState,
    /// The state entered.
    pub to: SupervisorState,
    /// Why.
    pub reason: StopReason,
}

impl core::fmt::Display for Transition {
    /// `t,from,to,reason`, a row of `events.csv` (time to 10 ms).
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{:.2},{},{},{}",
            self.t,
            self.from.as_str(),
            self.to.as_str(),
            self.reason.as_str()
        )
    }
}

/// Settings of [`Supervisor`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupervisorSettings {
    /// The supervisor acts (off: the tracker's commands pass unchanged and nothing is
    /// recorded). Default on.
    pub enabled: bool,
    /// Longest time without a usable pose before a stop (s). Default 0.5.
    pub pose_timeout_s: f64,
    /// Largest distance of the measured position from the timed reference (m). Default 0.3.
    pub max_tracking_error_m: f64,
    /// MPC ticks failing in a row that stop the vehicle. Default 3.
    pub max_mpc_failures: u32,
    /// Longest time a wheel input may stay at its limit (s; the time below the limit counts
    /// back down, so short dips do not reset it). Default 0.3.
    pub max_saturation_s: f64,
    /// Deceleration of the stop (m/s^2). Default 0.5.
    pub decel_mps2: f64,
    /// Angular deceleration of the stop (rad/s^2). Default 1.0.
    pub decel_radps2: f64,
    /// High-level ticks the cause must stay clear before tracking resumes. Default 10 (0.5 s).
    pub clear_ticks: u32,
    /// Stops within `restart_window_s` after which the stop latches (the vehicle stays
    /// stopped, for an operator): a fault that returns each time tracking resumes. Default 3.
    pub max_stops: u32,
    /// The window of `max_stops` (s). Default 30.
    pub restart_window_s: f64,
    /// At rest: the measured `|v|` at most this (m/s). Default 0.05.
    pub rest_speed_mps: f64,
    /// At rest: the measured `|omega|` at most this (rad/s). Default 0.2.
    pub rest_turn_radps: f64,
    /// Longest time stopping or stopped with the measured velocity above the command by more
    /// than the rest tolerances before a motor fault latches (s). Default 0.25.
    pub max_unheld_s: f64,
}

impl Default for SupervisorSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            pose_timeout_s: 0.5,
            max_tracking_error_m: 0.3,
            max_mpc_failures: 3,
            max_saturation_s: 0.3,
            decel_mps2: 0.5,
            decel_radps2: 1.0,
            clear_ticks: 10,
            max_stops: 3,
            restart_window_s: 30.0,
            rest_speed_mps: 0.05,
            rest_turn_radps: 0.2,
            max_unheld_s: 0.25,
        }
    }
}

impl SupervisorSettings {
    /// The deceleration the stop's command ramps at (m/s^2): [`RAMP_MARGIN`] of
    /// `decel_mps2` (the collision monitor brakes at it too).
    pub fn ramp_decel_mps2(&self) -> f64 {
        RAMP_MARGIN * self.decel_mps2
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("pose_timeout_s", self.pose_timeout_s)?;
        positive("max_tracking_error_m", self.max_tracking_error_m)?;
        positive("max_mpc_failures", f64::from(self.max_mpc_failures))?;
        positive("max_saturation_s", self.max_saturation_s)?;
        positive("decel_mps2", self.decel_mps2)?;
        positive("decel_radps2", self.decel_radps2)?;
        positive("clear_ticks", f64::from(self.clear_ticks))?;
        if !(1..=MAX_STOPS as u32).contains(&self.max_stops) {
            return Err(BadSetting {
                name: "max_stops",
                value: f64::from(self.max_stops),
                allowed: "1 <= max_stops <= 16",
            });
        }
        positive("rest_speed_mps", self.rest_speed_mps)?;
        positive("rest_turn_radps", self.rest_turn_radps)?;
        positive("max_unheld_s", self.max_unheld_s)?;
        positive("restart_window_s", self.restart_window_s)
    }
}

/// What the controller measured in one high-level tick, for [`Supervisor::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickFacts {
    /// Time of the tick (s).
    pub t: f64,
    /// High-level period (s).
    pub dt: f64,
    /// How the tracker's command came about: whether a pose was used
    /// ([`CommandStatus::pose_used`]) and whether the MPC's solve failed on it
    /// ([`CommandStatus::solve_failed`]).
    pub status: CommandStatus,
    /// Distance of the measured position from the timed reference (m; 0 without a pose).
    pub tracking_error_m: f64,
    /// The tracker's command `(v, omega)` (finite, inside the limits).
    pub command: [f64; 2],
    /// The collision monitor predicts a collision, or the path is still blocked after a stop
    /// for one (no new reference yet).
    pub collision_predicted: bool,
}

/// The supervisor; see the [module docs](self).
#[derive(Clone, Copy, Debug)]
pub struct Supervisor {
    settings: SupervisorSettings,
    state: SupervisorState,
    reason: StopReason,
    last_pose_t: f64,
    failures: u32,
    saturated_s: f64,
    clear: u32,
    output: [f64; 2],
    /// The transitions of the last step (a trigger and the end of a stop that needs no ramp
    /// can fall in one tick).
    transitions: [Transition; 2],
    n_transitions: usize,
    resume: bool,
    /// Times of the last `max_stops` stops (a ring; -inf when unused).
    stops: [f64; MAX_STOPS],
    latched: bool,
    /// The vehicle's measured velocities were at rest at the last low-level step.
    at_rest: bool,
    /// Time stopping or stopped with the vehicle not following the command down (s).
    unheld_s: f64,
    /// The measured `(v, omega)` of the last low-level step.
    velocity: [f64; 2],
    motor_fault: bool,
}

/// Most `max_stops` a supervisor keeps count of.
pub const MAX_STOPS: usize = 16;

impl Supervisor {
    /// A supervisor in `tracking`.
    ///
    /// # Errors
    /// [`BadSetting`] for a bad setting.
    pub fn new(settings: SupervisorSettings) -> Result<Self, BadSetting> {
        settings.validate()?;
        Ok(Self {
            settings,
            state: SupervisorState::Tracking,
            reason: StopReason::None,
            last_pose_t: f64::NEG_INFINITY,
            failures: 0,
            saturated_s: 0.0,
            clear: 0,
            output: [0.0; 2],
            transitions: [Transition {
                t: 0.0,
                from: SupervisorState::Tracking,
                to: SupervisorState::Tracking,
                reason: StopReason::None,
            }; 2],
            n_transitions: 0,
            resume: false,
            stops: [f64::NEG_INFINITY; MAX_STOPS],
            latched: false,
            at_rest: true,
            unheld_s: 0.0,
            velocity: [0.0; 2],
            motor_fault: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &SupervisorSettings {
        &self.settings
    }

    /// The state.
    pub fn state(&self) -> SupervisorState {
        self.state
    }

    /// The reason of the last stop or degradation (`None` until there is one).
    pub fn reason(&self) -> StopReason {
        self.reason
    }

    /// The transitions of the last [`Supervisor::step`], in order (none, one or two).
    pub fn transitions(&self) -> &[Transition] {
        &self.transitions[..self.n_transitions]
    }

    /// The stop has latched: `max_stops` stops within `restart_window_s`; it stays stopped.
    pub fn latched(&self) -> bool {
        self.latched
    }

    /// True once after a stop has cleared: the controller re-times its reference from the
    /// current pose before it tracks again.
    pub fn take_resume(&mut self) -> bool {
        core::mem::take(&mut self.resume)
    }

    /// A motor fault has latched: the low level is to brake the translation alone (with one
    /// wheel lost the other cannot stop both the translation and the turn; a turn on the
    /// spot sweeps nothing beyond the footprint).
    pub fn translation_only(&self) -> bool {
        self.motor_fault
    }

    /// The low level's report of one 100 Hz step: a wheel input at its limit, or not, and the
    /// measured `(v, omega)` (a non-finite value is not at rest).
    pub fn low_step(&mut self, saturated: bool, velocity: [f64; 2], dt: f64) {
        // Leaky: a wheel held at its limit with short dips below it still counts.
        self.saturated_s = if saturated {
            self.saturated_s + dt
        } else {
            (self.saturated_s - dt).max(0.0)
        };
        self.velocity = velocity;
        let s = &self.settings;
        self.at_rest =
            velocity[0].abs() <= s.rest_speed_mps && velocity[1].abs() <= s.rest_turn_radps;
        // Stopping or stopped, the vehicle is to follow the command down (within the rest
        // tolerances); NaN compares false, so a non-finite sample is not held.
        let held = velocity[0].abs() <= self.output[0].abs() + s.rest_speed_mps
            && velocity[1].abs() <= self.output[1].abs() + s.rest_turn_radps;
        let stopping = matches!(
            self.state,
            SupervisorState::Stopping | SupervisorState::Stopped
        );
        self.unheld_s = if stopping && !held {
            self.unheld_s + dt
        } else {
            0.0
        };
    }

    /// Records a transition of this step (a step holds at most two).
    fn record(&mut self, t: f64, to: SupervisorState, reason: StopReason) {
        if self.n_transitions < self.transitions.len() {
            self.transitions[self.n_transitions] = Transition {
                t,
                from: self.state,
                to,
                reason,
            };
            self.n_transitions += 1;
        }
    }

    fn go(&mut self, t: f64, to: SupervisorState, reason: StopReason) {
        if to != self.state {
            self.record(t, to, reason);
            self.state = to;
        }
        if reason != StopReason::Cleared {
            self.reason = reason;
        }
    }

    /// The trigger that holds now, if any (the first of pose, obstacle, error, MPC, saturation).
    fn trigger(&self, f: &TickFacts) -> Option<StopReason> {
        let s = &self.settings;
        if f.t - self.last_pose_t >= s.pose_timeout_s - 1e-9 {
            Some(StopReason::PoseLost)
        } else if f.collision_predicted {
            Some(StopReason::Obstacle)
        } else if f.status.pose_used() && !(f.tracking_error_m <= s.max_tracking_error_m) {
            Some(StopReason::TrackingError)
        } else if self.failures >= s.max_mpc_failures {
            Some(StopReason::MpcFailures)
        } else if self.saturated_s > s.max_saturation_s {
            Some(StopReason::WheelSaturation)
        } else {
            None
        }
    }

    /// One high-level tick: the command to apply.
    ///
    /// # Allocation
    /// None.
    pub fn step(&mut self, f: &TickFacts) -> [f64; 2] {
        self.n_transitions = 0;
        if !self.settings.enabled {
            return f.command;
        }
        let pose_ok = f.status.pose_used();
        if pose_ok {
            self.last_pose_t = f.t;
        } else if self.last_pose_t == f64::NEG_INFINITY {
            // No pose yet: the timeout runs from the first tick.
            self.last_pose_t = f.t;
        }
        self.failures = if f.status.solve_failed() {
            self.failures + 1
        } else {
            0
        };
        let trigger = self.trigger(f);
        match self.state {
            SupervisorState::Tracking | SupervisorState::Degraded => {
                if let Some(reason) = trigger {
                    // The ramp starts from the command in force (the last one applied), not
                    // from this tick's, which the fault may have thrown.
                    self.stops.rotate_right(1);
                    self.stops[0] = f.t;
                    let n = self.settings.max_stops as usize;
                    self.latched = f.t - self.stops[n - 1] <= self.settings.restart_window_s;
                    self.go(f.t, SupervisorState::Stopping, reason);
                    return self.ramp(f);
                }
                self.output = f.command;
                if f.status == CommandStatus::Solved {
                    if self.state == SupervisorState::Degraded {
                        self.go(f.t, SupervisorState::Tracking, StopReason::Cleared);
                    }
                } else {
                    self.go(f.t, SupervisorState::Degraded, StopReason::Fallback);
                }
                f.command
            }
            SupervisorState::Stopping => {
                self.check_motor(f.t);
                self.ramp(f)
            }
            SupervisorState::Stopped => {
                self.check_motor(f.t);
                if self.state == SupervisorState::Stopping {
                    return self.ramp(f);
                }
                // While stopped a tracking error is measured against the path, not the
                // clock: the reference is re-timed at the return, so only the other causes
                // (and the error after re-timing, next tick) keep it stopped.
                let holds = match trigger {
                    Some(StopReason::TrackingError) => !pose_ok,
                    Some(_) => true,
                    None => false,
                };
                self.clear = if holds || !pose_ok || self.latched || !self.at_rest {
                    0
                } else {
                    self.clear + 1
                };
                if self.clear >= self.settings.clear_ticks {
                    self.clear = 0;
                    self.failures = 0;
                    self.saturated_s = 0.0;
                    self.resume = true;
                    self.go(f.t, SupervisorState::Tracking, StopReason::Cleared);
                }
                self.output = [0.0; 2];
                self.output
            }
        }
    }

    /// Stopping or stopped, the vehicle has not followed the command down for longer than
    /// `max_unheld_s`: a motor fault, which latches the stop and starts the ramp again from
    /// the measured speed (the translation alone is braked, [`Supervisor::translation_only`]).
    fn check_motor(&mut self, t: f64) {
        if self.unheld_s > self.settings.max_unheld_s && !self.motor_fault {
            self.motor_fault = true;
            self.latched = true;
            // The translation is braked from the speed it has, at the stop's deceleration.
            // (The turn's command ramps on as before; the low level leaves the turn free.)
            let v = self.velocity[0];
            self.output[0] = if v.is_finite() { v } else { 0.0 };
            let was = self.state;
            self.go(t, SupervisorState::Stopping, StopReason::MotorFault);
            // Already stopping: the new reason is still a row of events.csv.
            if was == SupervisorState::Stopping {
                self.record(t, SupervisorState::Stopping, StopReason::MotorFault);
            }
        }
    }

    /// One step of the stop's ramp towards zero.
    fn ramp(&mut self, f: &TickFacts) -> [f64; 2] {
        let s = &self.settings;
        // The command ramps at RAMP_MARGIN of the limits: the low level follows a ramp of
        // held commands with a transient of its own.
        // After a motor fault one wheel brakes alone, with transients of its own: 0.6 of it.
        let rate = if self.motor_fault {
            0.6 * RAMP_MARGIN
        } else {
            RAMP_MARGIN
        };
        let step = [rate * s.decel_mps2 * f.dt, rate * s.decel_radps2 * f.dt];
        for i in 0..2 {
            let x = self.output[i];
            self.output[i] = if x.abs() <= step[i] {
                0.0
            } else {
                x - step[i].copysign(x)
            };
        }
        if self.output == [0.0; 2] {
            self.clear = 0;
            let reason = self.reason;
            self.go(f.t, SupervisorState::Stopped, reason);
        }
        self.output
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facts(t: f64, pose_ok: bool, mpc_ok: bool, err: f64, v: f64) -> TickFacts {
        let status = match (pose_ok, mpc_ok) {
            (true, true) => CommandStatus::Solved,
            (true, false) => CommandStatus::Fallback,
            (false, _) => CommandStatus::PoseRejected,
        };
        TickFacts {
            t,
            dt: 0.05,
            status,
            tracking_error_m: err,
            command: [v, 0.2],
            collision_predicted: false,
        }
    }

    #[test]
    fn passes_commands_through_while_nothing_is_wrong() {
        let mut s = Supervisor::new(SupervisorSettings::default()).unwrap();
        for k in 0..100 {
            let f = facts(0.05 * k as f64, true, true, 0.01, 0.3);
            assert_eq!(s.step(&f), f.command);
            assert!(s.transitions().is_empty());
        }
        assert_eq!(s.state(), SupervisorState::Tracking);
    }

    #[test]
    fn a_short_dropout_degrades_a_long_one_stops_within_the_deceleration() {
        let mut s = Supervisor::new(SupervisorSettings::default()).unwrap();
        let mut t = 0.0;
        s.step(&facts(t, true, true, 0.0, 0.4));
        // 0.3 s without a pose: degraded, the fallback passes.
        for _ in 0..6 {
            t += 0.05;
            assert_eq!(s.step(&facts(t, false, true, 0.0, 0.4)), [0.4, 0.2]);
        }
        assert_eq!(s.state(), SupervisorState::Degraded);
        t += 0.05;
        s.step(&facts(t, true, true, 0.0, 0.4));
        assert_eq!(s.state(), SupervisorState::Tracking);
        // 0.5 s without: stopping, at 0.5 m/s^2 and 1 rad/s^2 at most, then stopped.
        let mut last = [0.4, 0.2];
        let mut stopped_at = None;
        for k in 0..40 {
            t += 0.05;
            let u = s.step(&facts(t, false, true, 0.0, 0.4));
            assert!(
                (last[0] - u[0]).abs() <= 0.5 * 0.05 + 1e-12,
                "{last:?} -> {u:?}"
            );
            assert!(
                (last[1] - u[1]).abs() <= 1.0 * 0.05 + 1e-12,
                "{last:?} -> {u:?}"
            );
            assert!(
                u[0] <= last[0] && u[1] <= last[1],
                "decelerating: {last:?} -> {u:?}"
            );
            last = u;
            if s.state() == SupervisorState::Stopped && stopped_at.is_none() {
                stopped_at = Some(k);
            }
        }
        assert_eq!(s.reason(), StopReason::PoseLost);
        assert_eq!(last, [0.0, 0.0]);
        assert!(stopped_at.is_some());
        // The pose returns: tracking after `clear_ticks`, with a re-time request.
        for _ in 0..9 {
            t += 0.05;
            assert_eq!(s.step(&facts(t, true, true, 0.0, 0.4)), [0.0, 0.0]);
        }
        t += 0.05;
        s.step(&facts(t, true, true, 0.0, 0.4));
        assert_eq!(s.state(), SupervisorState::Tracking);
        assert!(s.take_resume());
        assert!(!s.take_resume());
    }

    #[test]
    fn every_trigger_stops_with_its_reason() {
        // The state and reason of the first stop (or the last state, without one).
        let run = |f: &dyn Fn(&mut Supervisor, f64) -> [f64; 2]| {
            let mut s = Supervisor::new(SupervisorSettings::default()).unwrap();
            for k in 0..60 {
                f(&mut s, 0.05 * k as f64);
                if let Some(e) = s
                    .transitions()
                    .iter()
                    .find(|e| e.to == SupervisorState::Stopped)
                {
                    return (e.to, e.reason);
                }
            }
            (s.state(), s.reason())
        };
        let error =
            run(&|s, t| s.step(&facts(t, true, true, if t > 1.0 { 0.5 } else { 0.0 }, 0.3)));
        assert_eq!(error, (SupervisorState::Stopped, StopReason::TrackingError));
        let mpc = run(&|s, t| s.step(&facts(t, true, t < 1.0, 0.0, 0.3)));
        assert_eq!(mpc, (SupervisorState::Stopped, StopReason::MpcFailures));
        let two = run(&|s, t| {
            let k = (t / 0.05).round() as i64;
            s.step(&facts(t, true, k % 3 != 0 || t < 1.0, 0.0, 0.3))
        });
        assert!(
            matches!(two.0, SupervisorState::Tracking | SupervisorState::Degraded),
            "fewer than 3 failures in a row do not stop: {two:?}"
        );
        let sat = run(&|s, t| {
            for _ in 0..5 {
                s.low_step(t > 0.5, [0.0; 2], 0.01);
            }
            s.step(&facts(t, true, true, 0.0, 0.3))
        });
        assert_eq!(sat, (SupervisorState::Stopped, StopReason::WheelSaturation));
    }

    #[test]
    fn a_fault_that_returns_latches_the_stop() {
        let mut s = Supervisor::new(SupervisorSettings::default()).unwrap();
        let mut t = 0.0;
        let mut stops = 0;
        for _ in 0..2000 {
            t += 0.05;
            // The error returns a second after every resumption.
            let bad = s.state() == SupervisorState::Tracking;
            s.step(&facts(t, true, true, if bad { 0.5 } else { 0.0 }, 0.3));
            stops += s
                .transitions()
                .iter()
                .filter(|e| e.to == SupervisorState::Stopping)
                .count();
        }
        assert_eq!(stops, 3);
        assert!(s.latched());
        assert_eq!(s.state(), SupervisorState::Stopped);
    }

    #[test]
    fn a_vehicle_that_does_not_follow_the_stop_is_a_motor_fault() {
        let mut s = Supervisor::new(SupervisorSettings::default()).unwrap();
        let mut t = 0.0;
        // A tracking error stops the vehicle; it keeps its 0.4 m/s.
        let mut rows = Vec::new();
        for _ in 0..60 {
            t += 0.05;
            for _ in 0..5 {
                s.low_step(false, [0.4, 0.0], 0.01);
            }
            s.step(&facts(t, true, true, 0.5, 0.4));
            rows.extend_from_slice(s.transitions());
        }
        assert!(s.translation_only());
        assert!(s.latched());
        assert_eq!(s.reason(), StopReason::MotorFault);
        assert!(
            rows.iter().any(|e| e.reason == StopReason::MotorFault),
            "{rows:?}"
        );
        // A vehicle that follows the ramp down is no fault.
        let mut s = Supervisor::new(SupervisorSettings::default()).unwrap();
        let mut v = 0.4;
        for k in 0..100 {
            for _ in 0..5 {
                s.low_step(false, [v, 0.0], 0.01);
            }
            v = s.step(&facts(0.05 * k as f64, true, true, 0.5, v))[0];
        }
        assert!(!s.translation_only());
        assert_eq!(s.reason(), StopReason::TrackingError);
    }

    #[test]
    fn off_it_changes_nothing() {
        let mut s = Supervisor::new(SupervisorSettings {
            enabled: false,
            ..SupervisorSettings::default()
        })
        .unwrap();
        for k in 0..60 {
            let f = facts(0.05 * k as f64, false, false, 9.0, 0.3);
            assert_eq!(s.step(&f), f.command);
        }
        assert_eq!(s.state(), SupervisorState::Tracking);
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = SupervisorSettings {
            decel_mps2: 0.0,
            ..SupervisorSettings::default()
        };
        assert_eq!(Supervisor::new(bad).unwrap_err().name, "decel_mps2");
    }
}

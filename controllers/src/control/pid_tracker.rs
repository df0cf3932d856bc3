//! The PID tracker of Table I's scheme (a) (`tab:tracking_error`, paper Section V.A, MPC
//! planning + PID tracking): [`PidTracker`] on the MPC-smoothed, velocity-planned trajectory.
//! (Scheme b's reference is [`crate::planning::constant_speed`]; schemes b and c track with
//! [`TrackingMpc`](super::tracking::TrackingMpc).)
//!
//! # PID error signals
//! At time `t` the reference point is the time-indexed `r(t) = (x_r, y_r, theta_r)` of
//! [`Trajectory::sample_at`], with its `v_ref`, `w_ref`. With `(dx, dy) = (x_r - x, y_r - y)`
//! in the reference frame at `r(t)`:
//!
//! ```text
//! e_along = cos(theta_r) dx + sin(theta_r) dy    (> 0: the vehicle lags behind r(t))
//! e_cross = -sin(theta_r) dx + cos(theta_r) dy   (> 0: r(t) lies to the vehicle's left)
//! e_theta = wrap(theta_r - theta)                (in (-pi, pi])
//! v = v_ref + PID_v(e_along),   PID_v gains (k_P, k_I, k_D) = (0.065, 0, 0.13)
//! w = w_ref + PID_w(e_theta + e_cross),   PID_w gains (0.1, 0.05, 0.2)
//! ```
//!
//! The loops are [`Pid`] at the 20 Hz tick, their derivative filtered at `k_N = 1 / h` =
//! 20 rad/s (backward Euler, `k_N h = 1`), which keeps the localisation noise from being
//! differenced raw; the commands are projected onto the kinematic limits as the MPC's are.
//! The feed-forward may be taken `lead_s` ahead (`v_ref`, `w_ref` of `r(t + lead_s)`; the errors
//! stay at `r(t)`) and the pose filtered, exactly as for the tracking MPC
//! ([`PidTrackingSettings::lead_s`], [`PidTrackingSettings::pose_filter`]); the scenario gives
//! all schemes the same.

use super::pid::{Pid, PidGains, PidSettings};
use super::pose_filter::{PoseFilter, PoseObserver};
use super::tracker::{project_command, CommandStatus, TrackCommand, Tracker};
use crate::geometry::wrap_angle;
use crate::planning::velocity::Trajectory;
use agv_runtime::limits::KinematicLimits;
use agv_runtime::setting::{non_negative, BadSetting};

/// Settings of [`PidTracker`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidTrackingSettings {
    /// Gains of the speed loop on `e_along`. Default the paper's (0.065, 0, 0.13), `k_N` 20.
    pub v_gains: PidGains,
    /// Gains of the turn-rate loop on `e_theta + e_cross`. Default the paper's
    /// (0.1, 0.05, 0.2), `k_N` 20.
    pub w_gains: PidGains,
    /// Control period (s). Default 0.05.
    pub tick_s: f64,
    /// Saturation of the speed correction (m/s). Default 0.4.
    pub v_correction_max: f64,
    /// Saturation of the turn-rate correction (rad/s). Default 0.8.
    pub w_correction_max: f64,
    /// Kinematic limits of the last-guard projection. Default the paper's.
    pub limits: KinematicLimits,
    /// Lead of the feed-forward (s): `v_ref`, `w_ref` are taken at `t + lead_s` (as the tracking
    /// MPC's [`TrackingSettings::lead_s`](super::tracking::TrackingSettings)). Default 0.
    pub lead_s: f64,
    /// Pose filter on the measured pose, as the tracking MPC's. Default `None`.
    pub pose_filter: Option<PoseFilter>,
}

impl Default for PidTrackingSettings {
    fn default() -> Self {
        Self {
            v_gains: PidGains {
                k_p: 0.065,
                k_i: 0.0,
                k_d: 0.13,
                k_n: 20.0,
            },
            w_gains: PidGains {
                k_p: 0.1,
                k_i: 0.05,
                k_d: 0.2,
                k_n: 20.0,
            },
            tick_s: 0.05,
            v_correction_max: 0.4,
            w_correction_max: 0.8,
            limits: KinematicLimits::default(),
            lead_s: 0.0,
            pose_filter: None,
        }
    }
}

impl PidTrackingSettings {
    /// The two loops' settings `[speed, turn rate]`.
    fn loops(&self) -> [PidSettings; 2] {
        [
            (self.v_gains, self.v_correction_max),
            (self.w_gains, self.w_correction_max),
        ]
        .map(|(gains, output_max)| PidSettings {
            gains,
            dt_s: self.tick_s,
            output_max,
        })
    }

    /// Checks every field: both loops as [`PidSettings::validate`] (gains, `tick_s`, the
    /// correction limits), `lead_s` >= 0, the pose filter and the limits.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        for l in self.loops() {
            l.validate()?;
        }
        non_negative("lead_s", self.lead_s)?;
        if let Some(f) = &self.pose_filter {
            f.validate()?;
        }
        self.limits.validate()
    }
}

/// The errors of one [`PidTracker`] tick (see the [module documentation](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidErrors {
    /// Along-track error (m).
    pub along_m: f64,
    /// Cross-track error (m).
    pub cross_m: f64,
    /// Heading error (rad).
    pub heading_rad: f64,
}

/// Scheme (a)'s tracker: feed-forward plus PID; see the [module documentation](self).
///
/// # Allocation
/// [`PidTracker::new`] copies the trajectory; [`Tracker::tick`] allocates nothing.
#[derive(Clone, Debug)]
pub struct PidTracker {
    trajectory: Trajectory,
    settings: PidTrackingSettings,
    v_loop: Pid,
    w_loop: Pid,
    last: PidErrors,
    observer: PoseObserver,
}

impl PidTracker {
    /// A tracker of `trajectory`.
    ///
    /// # Errors
    /// As [`PidTrackingSettings::validate`].
    pub fn new(trajectory: &Trajectory, settings: PidTrackingSettings) -> Result<Self, BadSetting> {
        settings.validate()?;
        let [v, w] = settings.loops();
        let (v_loop, w_loop) = (Pid::new(v)?, Pid::new(w)?);
        let observer = PoseObserver::new(settings.pose_filter);
        Ok(Self {
            trajectory: trajectory.clone(),
            settings,
            v_loop,
            w_loop,
            last: PidErrors::default(),
            observer,
        })
    }

    /// The errors of the last tick.
    pub fn last_errors(&self) -> PidErrors {
        self.last
    }
}

impl Tracker for PidTracker {
    fn tick(&mut self, t: f64, pose: &[f64; 3]) -> TrackCommand {
        let r = self.trajectory.sample_at(t);
        let ff = self.trajectory.sample_at(t + self.settings.lead_s);
        if !pose.iter().all(|x| x.is_finite()) {
            let [v, w] = project_command(&self.settings.limits, ff.v_ref, ff.w_ref);
            self.observer.commanded([v, w]);
            return TrackCommand {
                v,
                w,
                status: CommandStatus::PoseRejected,
                projected: false,
            };
        }
        let pose = &self.observer.update(t, pose);
        let (dx, dy) = (r.x - pose[0], r.y - pose[1]);
        let (s, c) = r.theta.sin_cos();
        let e = PidErrors {
            along_m: c * dx + s * dy,
            cross_m: -s * dx + c * dy,
            heading_rad: wrap_angle(r.theta - pose[2]),
        };
        self.last = e;
        let v = ff.v_ref + self.v_loop.step(e.along_m);
        let w = ff.w_ref + self.w_loop.step(e.heading_rad + e.cross_m);
        let [pv, pw] = project_command(&self.settings.limits, v, w);
        self.observer.commanded([pv, pw]);
        TrackCommand {
            v: pv,
            w: pw,
            status: CommandStatus::Solved,
            projected: !(pv == v && pw == w),
        }
    }

    fn reset(&mut self) {
        self.v_loop.reset();
        self.w_loop.reset();
        self.last = PidErrors::default();
        self.observer = PoseObserver::new(self.settings.pose_filter);
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::velocity::TrajectorySample;

    #[test]
    fn pid_errors_have_documented_signs() {
        let s = |t, x| TrajectorySample {
            t,
            x,
            s: x,
            v_ref: 0.2,
            ..Default::default()
        };
        let tr = Trajectory::from_samples(vec![s(0.0, 0.0), s(10.0, 2.0)]).unwrap();
        let mut p = PidTracker::new(&tr, PidTrackingSettings::default()).unwrap();
        // At t = 5 the reference is at x = 1; the vehicle behind and to the right.
        let u = p.tick(5.0, &[0.9, -0.1, 0.0]);
        let e = p.last_errors();
        assert!(
            (e.along_m - 0.1).abs() < 1e-12
                && (e.cross_m - 0.1).abs() < 1e-12
                && e.heading_rad == 0.0
        );
        assert!(u.v > 0.2 && u.w > 0.0);
    }
}

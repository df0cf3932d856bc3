//! The baselines of Table I (`tab:tracking_error`), paper Section V.A:
//!
//! * (a) MPC planning + PID tracking: [`PidTracker`] on the MPC-smoothed, velocity-planned
//!   trajectory;
//! * (b) A* + MPC tracking: [`constant_speed_trajectory`] times the unsmoothed A* path at the
//!   constant speed `v_c`, tracked by [`TrackingMpc`](crate::tracking::TrackingMpc);
//! * (c) MPC + MPC, the paper's scheme, needs nothing here: the smoothed path (Algorithm 1),
//!   [`velocity::plan`](crate::velocity::plan), then the tracking MPC.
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

use crate::map::Pose;
use crate::pid::{Pid, PidError, PidGains, PidSettings};
use crate::tracking::{project_command, PoseFilter, PoseObserver, TrackCommand, Tracker};
use crate::velocity::{Trajectory, TrajectoryError, TrajectorySample};
use agv_runtime::limits::KinematicLimits;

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
    /// MPC's [`TrackingSettings::lead_s`](crate::tracking::TrackingSettings)). Default 0.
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
    /// [`PidError`] for bad gains, tick or saturation.
    pub fn new(trajectory: &Trajectory, settings: PidTrackingSettings) -> Result<Self, PidError> {
        let v_loop = Pid::new(PidSettings {
            gains: settings.v_gains,
            dt_s: settings.tick_s,
            output_max: settings.v_correction_max,
        })?;
        let w_loop = Pid::new(PidSettings {
            gains: settings.w_gains,
            dt_s: settings.tick_s,
            output_max: settings.w_correction_max,
        })?;
        if !(settings.lead_s.is_finite() && settings.lead_s >= 0.0) {
            return Err(PidError::OutOfRange {
                name: "lead_s",
                requirement: ">= 0",
                value: settings.lead_s,
            });
        }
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
                fallback: true,
                projected: false,
            };
        }
        let pose = &self.observer.update(t, pose);
        let (dx, dy) = (r.x - pose[0], r.y - pose[1]);
        let (s, c) = r.theta.sin_cos();
        let e = PidErrors {
            along_m: c * dx + s * dy,
            cross_m: -s * dx + c * dy,
            heading_rad: crate::kinematic::wrap_angle(r.theta - pose[2]),
        };
        self.last = e;
        let v = ff.v_ref + self.v_loop.step(e.along_m);
        let w = ff.w_ref + self.w_loop.step(e.heading_rad + e.cross_m);
        let [pv, pw] = project_command(&self.settings.limits, v, w);
        self.observer.commanded([pv, pw]);
        TrackCommand {
            v: pv,
            w: pw,
            fallback: false,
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

/// One leg of an unsmoothed path: start pose, waypoints (start position first, goal position
/// last), goal pose.
#[derive(Clone, Debug, PartialEq)]
pub struct RawLeg {
    /// Start pose (its heading is where the leg's first in-place turn starts).
    pub start: Pose,
    /// Waypoints (m).
    pub points: Vec<[f64; 2]>,
    /// Goal pose (its heading is where the leg's last in-place turn ends).
    pub goal: Pose,
}

/// Scheme (b)'s reference: the raw A* legs timed at the constant speed `v_c`.
///
/// Along each leg the speed is `v_c` at every waypoint but the first and last, which are at rest
/// (so the first and last segments take `2 d / v_c`, a ramp as in `equ:final_T`); `w_ref` = 0
/// while driving, as a constant-speed polyline has no curvature; each sample's heading is that of
/// the segment arriving at it (the first, of the segment leaving it), unwrapped. At each leg's
/// start and end the vehicle turns in place (`v` = 0) from the current heading to the first
/// segment's and to the goal's, with a trapezoidal turn-rate profile, peak
/// `min(w_max, v_lim / k_vw)`, angular acceleration `angular_accel_radps2`. Turns below 1e-3 rad
/// are skipped.
///
/// # Errors
/// [`TrajectoryError`] when the samples do not form a trajectory (no legs, non-finite input).
pub fn constant_speed_trajectory(
    legs: &[RawLeg],
    v_c: f64,
    limits: &KinematicLimits,
    angular_accel_radps2: f64,
) -> Result<Trajectory, TrajectoryError> {
    let Some(first) = legs.first() else {
        return Err(TrajectoryError::Empty);
    };
    let w_peak = if limits.k_vw > 0.0 {
        limits.w_max.min(limits.v_lim / limits.k_vw)
    } else {
        limits.w_max
    };
    let alpha = angular_accel_radps2;
    let mut out = vec![TrajectorySample {
        t: 0.0,
        x: first.start.x,
        y: first.start.y,
        theta: first.start.theta,
        ..Default::default()
    }];
    let turn_to = |out: &mut Vec<TrajectorySample>, heading: f64| {
        let last = *out.last().expect("non-empty");
        let d = crate::kinematic::wrap_angle(heading - last.theta);
        if d.abs() < 1e-3 || !(w_peak > 0.0 && alpha > 0.0) {
            return;
        }
        let sg = d.signum();
        let ramp_angle = w_peak * w_peak / (2.0 * alpha);
        let mut push = |dt: f64, dth: f64, w: f64| {
            let p = *out.last().expect("non-empty");
            out.push(TrajectorySample {
                t: p.t + dt,
                theta: p.theta + sg * dth,
                v_ref: 0.0,
                w_ref: sg * w,
                ..p
            });
        };
        if d.abs() <= 2.0 * ramp_angle {
            let wp = (alpha * d.abs()).sqrt();
            push(wp / alpha, 0.5 * d.abs(), wp);
            push(wp / alpha, 0.5 * d.abs(), 0.0);
        } else {
            let tr = w_peak / alpha;
            push(tr, ramp_angle, w_peak);
            push(
                (d.abs() - 2.0 * ramp_angle) / w_peak,
                d.abs() - 2.0 * ramp_angle,
                w_peak,
            );
            push(tr, ramp_angle, 0.0);
        }
    };
    for leg in legs {
        let pts: Vec<[f64; 2]> = leg.points.iter().copied().fold(Vec::new(), |mut acc, p| {
            if acc
                .last()
                .is_none_or(|q: &[f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) > 1e-9)
            {
                acc.push(p);
            }
            acc
        });
        if pts.len() >= 2 {
            let h0 = (pts[1][1] - pts[0][1]).atan2(pts[1][0] - pts[0][0]);
            turn_to(&mut out, h0);
            let n = pts.len();
            for i in 1..n {
                let p = *out.last().expect("non-empty");
                let d = (pts[i][0] - pts[i - 1][0]).hypot(pts[i][1] - pts[i - 1][1]);
                let h = (pts[i][1] - pts[i - 1][1]).atan2(pts[i][0] - pts[i - 1][0]);
                let v1 = if i + 1 == n { 0.0 } else { v_c };
                let dt = d / (0.5 * (p.v_ref + v1));
                out.push(TrajectorySample {
                    t: p.t + dt,
                    x: pts[i][0],
                    y: pts[i][1],
                    theta: p.theta + crate::kinematic::wrap_angle(h - p.theta),
                    s: p.s + d,
                    v_ref: v1,
                    w_ref: 0.0,
                });
            }
        }
        turn_to(&mut out, leg.goal.theta);
    }
    Trajectory::from_samples(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_speed_timing_and_turns() {
        let lim = KinematicLimits::default();
        let leg = RawLeg {
            start: Pose::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            points: vec![[0.0, 0.0], [0.05, 0.0], [0.1, 0.0], [0.15, 0.05]],
            goal: Pose::new(0.15, 0.05, std::f64::consts::PI),
        };
        let tr = constant_speed_trajectory(&[leg], 0.4, &lim, 0.8).unwrap();
        tr.check_limits(&lim, 1e-12).unwrap();
        // Turn of -pi/2 first (trapezoid: 0.5 s ramps at 0.4 rad/s peak).
        let drive_start = tr.samples().iter().position(|s| s.s > 0.0).unwrap() - 1;
        let turn_t = tr.samples()[drive_start].t;
        assert!(
            (turn_t - (0.5 + std::f64::consts::FRAC_PI_2 / 0.4)).abs() < 1e-9,
            "{turn_t}"
        );
        assert!(tr.samples()[drive_start].theta.abs() < 1e-12);
        // Drive: 0.05 / 0.2 + 0.05 / 0.4 + 0.0707 / 0.2.
        let drive_end = tr
            .samples()
            .iter()
            .position(|s| s.s == tr.last().s)
            .unwrap();
        let dt = tr.samples()[drive_end].t - turn_t;
        assert!(
            (dt - (0.25 + 0.125 + 0.05f64.hypot(0.05) / 0.2)).abs() < 1e-9,
            "{dt}"
        );
        assert!(
            (crate::kinematic::wrap_angle(tr.last().theta - std::f64::consts::PI)).abs() < 1e-12
        );
        assert!(constant_speed_trajectory(&[], 0.4, &lim, 0.8).is_err());
    }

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

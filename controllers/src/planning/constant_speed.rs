//! Scheme (b)'s reference of Table I (`tab:tracking_error`): the raw A* legs timed at the
//! constant speed `v_c` ([`constant_speed_trajectory`]), with ramps at each leg's ends and
//! in-place turns there.

use super::velocity::{Trajectory, TrajectoryError, TrajectorySample};
use crate::geometry::{wrap_angle, Pose};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::setting::{positive, BadSetting};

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

/// Timing of [`constant_speed_trajectory`]: scheme (b)'s own part of Table I, which
/// `agv tune-baselines` tunes (the A* path itself is shared with the other schemes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantSpeedSettings {
    /// Cruise speed `v_c` (m/s). Default 0.4, the paper's `v_c` (that of Algorithm 1).
    pub speed_mps: f64,
    /// Acceleration and deceleration of the ramps at each leg's start and end (m/s^2). Default
    /// 0.4, the velocity planner's ([`VelocitySettings`](super::velocity::VelocitySettings)).
    pub accel_mps2: f64,
    /// Corners of the A* path turning by more than this (rad) are stopped at and turned in
    /// place; smaller ones are driven through at speed, the heading jumping. Default
    /// `f64::INFINITY` (none, as the paper's constant speed).
    pub stop_angle_rad: f64,
    /// Peak turn rate of the in-place turns (rad/s), at most the limits' `w_max` and
    /// `v_lim / k_vw`. Default 0.4, the paper's `w_max`.
    pub turn_rate_radps: f64,
    /// Angular acceleration of the in-place turns (rad/s^2). Default 0.8, the velocity
    /// planner's.
    pub angular_accel_radps2: f64,
}

impl Default for ConstantSpeedSettings {
    fn default() -> Self {
        Self {
            speed_mps: 0.4,
            accel_mps2: 0.4,
            stop_angle_rad: f64::INFINITY,
            turn_rate_radps: 0.4,
            angular_accel_radps2: 0.8,
        }
    }
}

impl ConstantSpeedSettings {
    /// Checks every field: all positive and finite, `stop_angle_rad` >= 0 (may be infinite).
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("speed_mps", self.speed_mps)?;
        positive("accel_mps2", self.accel_mps2)?;
        positive("turn_rate_radps", self.turn_rate_radps)?;
        if !(self.stop_angle_rad >= 0.0) {
            return Err(BadSetting::new(
                "stop_angle_rad",
                self.stop_angle_rad,
                "must be >= 0 (infinite: no stops)",
            ));
        }
        positive("angular_accel_radps2", self.angular_accel_radps2)
    }
}

/// Interior A* points closer than this to a leg's start or goal are left out of scheme (b)'s
/// reference (m): two cells of the built-in map, so that the sub-cell steps from the start and
/// goal positions to their cells' centres are not driven as heading jumps.
pub const END_SNAP_M: f64 = 0.1;

/// Scheme (b)'s reference: the raw A* legs timed at the constant speed `v_c`
/// ([`ConstantSpeedSettings::speed_mps`]).
///
/// Each leg is split at the corners that turn by more than
/// [`ConstantSpeedSettings::stop_angle_rad`] into runs. Along each run the speed at arc length
/// `s` of a run of length `L` is
/// `min(v_c, sqrt(2 a s), sqrt(2 a (L - s)))` at the waypoints (a trapezoid, or a triangle on a
/// short run, with `a` = [`ConstantSpeedSettings::accel_mps2`]), linear in time between them,
/// so each run starts and ends at rest; `w_ref` = 0 while driving, as a polyline has no
/// curvature; each sample's heading is that of the segment arriving at it (the first, of the
/// segment leaving it), unwrapped. At each run's start and each leg's end the vehicle turns in
/// place (`v` = 0) from the current heading to the run's first segment's and to the goal's,
/// with a
/// trapezoidal turn-rate profile, peak `min(turn_rate, w_max, v_lim / k_vw)`
/// ([`ConstantSpeedSettings::turn_rate_radps`]), angular acceleration
/// [`ConstantSpeedSettings::angular_accel_radps2`]. Turns below 1e-3 rad are skipped. Interior
/// points within [`END_SNAP_M`] of a leg's start or goal are left out; a leg of one segment
/// gets its midpoint as a waypoint (it would otherwise start and end at rest with nothing
/// between); so does a run of one segment.
///
/// (Until issue 12 the ramps were the first and last A* segments alone, one cell: 1.6 m/s^2
/// at `v_c` = 0.4 on the built-in map, three times what the vehicle can do; and the sub-cell
/// steps at the ends turned the reference by up to 135 degrees within 3.5 cm of a goal.)
///
/// # Errors
/// [`TrajectoryError`] when the samples do not form a trajectory (no legs, non-finite input,
/// non-positive timing).
pub fn constant_speed_trajectory(
    legs: &[RawLeg],
    timing: &ConstantSpeedSettings,
    limits: &KinematicLimits,
) -> Result<Trajectory, TrajectoryError> {
    let Some(first) = legs.first() else {
        return Err(TrajectoryError::Empty);
    };
    let w_peak = if limits.k_vw > 0.0 {
        limits.w_max.min(limits.v_lim / limits.k_vw)
    } else {
        limits.w_max
    }
    .min(timing.turn_rate_radps);
    let alpha = timing.angular_accel_radps2;
    let (v_c, accel) = (timing.speed_mps, timing.accel_mps2);
    let mut out = vec![TrajectorySample {
        t: 0.0,
        x: first.start.x,
        y: first.start.y,
        theta: first.start.theta,
        ..Default::default()
    }];
    let turn_to = |out: &mut Vec<TrajectorySample>, heading: f64| {
        let last = *out.last().expect("non-empty");
        let d = wrap_angle(heading - last.theta);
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
        let mut pts: Vec<[f64; 2]> = leg.points.iter().copied().fold(Vec::new(), |mut acc, p| {
            if acc
                .last()
                .is_none_or(|q: &[f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) > 1e-9)
            {
                acc.push(p);
            }
            acc
        });
        // The first and last A* points are the start and goal positions, the next their cells'
        // centres: a sub-cell step in any direction, which no vehicle can drive as a heading
        // jump. Interior points that close to the leg's ends are left out.
        if let (Some(&a), Some(&b)) = (pts.first(), pts.last()) {
            let near = |p: &[f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) < END_SNAP_M;
            let n = pts.len();
            let mut i = 0;
            pts.retain(|p| {
                i += 1;
                i == 1 || i == n || !(near(p, a) || near(p, b))
            });
        }
        // Split at the corners turning by more than the stop angle: each run is driven from
        // rest to rest, with an in-place turn to the next run's heading between.
        let heading = |a: [f64; 2], b: [f64; 2]| (b[1] - a[1]).atan2(b[0] - a[0]);
        let mut runs: Vec<Vec<[f64; 2]>> = Vec::new();
        let mut run: Vec<[f64; 2]> = pts.first().copied().into_iter().collect();
        for i in 1..pts.len() {
            run.push(pts[i]);
            let corner = i + 1 < pts.len()
                && wrap_angle(heading(pts[i], pts[i + 1]) - heading(pts[i - 1], pts[i])).abs()
                    > timing.stop_angle_rad;
            if corner {
                runs.push(std::mem::replace(&mut run, vec![pts[i]]));
            }
        }
        runs.push(run);
        for mut pts in runs {
            if pts.len() == 2 {
                let (a, b) = (pts[0], pts[1]);
                pts.insert(1, [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]);
            }
            if pts.len() < 2 {
                continue;
            }
            turn_to(&mut out, heading(pts[0], pts[1]));
            let length: f64 = pts
                .windows(2)
                .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                .sum();
            let s0 = out.last().expect("non-empty").s;
            let n = pts.len();
            for i in 1..n {
                let p = *out.last().expect("non-empty");
                let d = (pts[i][0] - pts[i - 1][0]).hypot(pts[i][1] - pts[i - 1][1]);
                let h = heading(pts[i - 1], pts[i]);
                let along = p.s - s0 + d;
                let v1 = if i + 1 == n {
                    0.0
                } else {
                    v_c.min((2.0 * accel * along).sqrt())
                        .min((2.0 * accel * (length - along).max(0.0)).sqrt())
                };
                let dt = d / (0.5 * (p.v_ref + v1));
                out.push(TrajectorySample {
                    t: p.t + dt,
                    x: pts[i][0],
                    y: pts[i][1],
                    theta: p.theta + wrap_angle(h - p.theta),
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
            points: vec![[0.0, 0.0], [0.2, 0.0], [0.4, 0.0], [0.6, 0.2]],
            goal: Pose::new(0.6, 0.2, std::f64::consts::PI),
        };
        let timing = ConstantSpeedSettings {
            speed_mps: 0.4,
            accel_mps2: 0.2,
            stop_angle_rad: f64::INFINITY,
            turn_rate_radps: 0.4,
            angular_accel_radps2: 0.8,
        };
        let tr = constant_speed_trajectory(std::slice::from_ref(&leg), &timing, &lim).unwrap();
        tr.check_limits(&lim, 1e-12).unwrap();
        // Turn of -pi/2 first (trapezoid: 0.5 s ramps at 0.4 rad/s peak).
        let drive_start = tr.samples().iter().position(|s| s.s > 0.0).unwrap() - 1;
        let turn_t = tr.samples()[drive_start].t;
        assert!(
            (turn_t - (0.5 + std::f64::consts::FRAC_PI_2 / 0.4)).abs() < 1e-9,
            "{turn_t}"
        );
        assert!(tr.samples()[drive_start].theta.abs() < 1e-12);
        // Drive: a triangle on the 0.683 m leg at 0.2 m/s^2 (the peak sqrt(a L) = 0.37 m/s
        // is below v_c); the waypoints' speeds sqrt(2 a s) and sqrt(2 a (L - s)).
        let drive: Vec<_> = tr.samples()[drive_start..=drive_start + 3].to_vec();
        let l = 0.4 + 0.2f64.hypot(0.2);
        for (k, s) in [(1, 0.2f64), (2, 0.4)] {
            let want = (0.4 * s).sqrt().min((0.4 * (l - s)).sqrt());
            assert!(
                (drive[k].v_ref - want).abs() < 1e-12,
                "{k}: {}",
                drive[k].v_ref
            );
        }
        assert_eq!(drive[3].v_ref, 0.0);
        // Nowhere faster than the ramp allows: |dv/dt| <= a between samples.
        for w in tr.samples().windows(2) {
            let a = (w[1].v_ref - w[0].v_ref).abs() / (w[1].t - w[0].t);
            assert!(a <= 0.2 + 1e-9, "{a} at {}", w[0].t);
        }
        assert!((wrap_angle(tr.last().theta - std::f64::consts::PI)).abs() < 1e-12);
        // At v_c = 0.1 the leg cruises: the middle waypoints at v_c.
        let slow = ConstantSpeedSettings {
            speed_mps: 0.1,
            ..timing
        };
        let tr = constant_speed_trajectory(&[leg], &slow, &lim).unwrap();
        assert!(tr.samples().iter().filter(|s| s.v_ref == 0.1).count() == 2);
        assert!(constant_speed_trajectory(&[], &timing, &lim).is_err());
        // A leg of one segment: its midpoint is added, it starts and ends at rest.
        let one = RawLeg {
            start: Pose::new(0.0, 0.0, 0.0),
            points: vec![[0.0, 0.0], [0.1, 0.0]],
            goal: Pose::new(0.1, 0.0, 0.0),
        };
        let tr = constant_speed_trajectory(&[one], &timing, &lim).unwrap();
        assert_eq!(tr.len(), 3);
        assert!(tr.samples()[1].v_ref > 0.0 && tr.last().v_ref == 0.0);
    }

    #[test]
    fn sub_cell_steps_at_the_ends_are_left_out() {
        let lim = KinematicLimits::default();
        // Start and goal off their cells' centres (0.025, 0.025) and (0.425, 0.025).
        let leg = RawLeg {
            start: Pose::new(0.0, 0.0, 0.0),
            points: vec![
                [0.0, 0.0],
                [0.025, 0.025],
                [0.225, 0.025],
                [0.425, 0.025],
                [0.45, 0.0],
            ],
            goal: Pose::new(0.45, 0.0, 0.0),
        };
        let tr =
            constant_speed_trajectory(&[leg], &ConstantSpeedSettings::default(), &lim).unwrap();
        let xs: Vec<f64> = tr
            .samples()
            .iter()
            .filter(|s| s.v_ref > 0.0)
            .map(|s| s.x)
            .collect();
        assert_eq!(xs, vec![0.225]);
        // No heading turns by more than the 0.025 m over 0.225 m of the kept segments.
        let drive: Vec<_> = tr.samples().iter().filter(|s| s.w_ref == 0.0).collect();
        for w in drive.windows(2) {
            assert!(
                (w[1].theta - w[0].theta).abs() < 0.25,
                "{} {}",
                w[0].theta,
                w[1].theta
            );
        }
    }

    #[test]
    fn corners_beyond_the_stop_angle_are_stopped_at() {
        let lim = KinematicLimits::default();
        let leg = RawLeg {
            start: Pose::new(0.0, 0.0, 0.0),
            points: vec![[0.0, 0.0], [0.2, 0.0], [0.4, 0.0], [0.6, 0.2], [0.8, 0.4]],
            goal: Pose::new(0.8, 0.4, 0.0),
        };
        let through = ConstantSpeedSettings::default();
        let tr = constant_speed_trajectory(std::slice::from_ref(&leg), &through, &lim).unwrap();
        let at_corner = |tr: &Trajectory| {
            tr.samples()
                .iter()
                .filter(|s| (s.x - 0.4).abs() < 1e-12 && s.y == 0.0)
                .map(|s| (s.v_ref, s.theta))
                .collect::<Vec<_>>()
        };
        // Driven through: one sample, at speed, the heading jumping there.
        let c = at_corner(&tr);
        assert_eq!(c.len(), 1);
        assert!(c[0].0 > 0.0);
        let stop = ConstantSpeedSettings {
            stop_angle_rad: 0.5,
            ..through
        };
        let tr = constant_speed_trajectory(&[leg], &stop, &lim).unwrap();
        tr.check_limits(&lim, 1e-12).unwrap();
        // Stopped at: at rest, turned in place from 0 to pi/4.
        let c = at_corner(&tr);
        assert!(c.len() >= 3, "{c:?}");
        assert!(c.iter().all(|&(v, _)| v == 0.0));
        assert!(c[0].1.abs() < 1e-12);
        assert!((c.last().unwrap().1 - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(stop.validate().is_ok());
        assert!(ConstantSpeedSettings {
            stop_angle_rad: f64::NAN,
            ..stop
        }
        .validate()
        .is_err());
    }
}

//! A kinematic vehicle simulator for comparing tracking controllers (Table I,
//! `tab:tracking_error`), with what makes tracking errors real on a kinematic model:
//!
//! * commands held between the 20 Hz ticks (zero-order hold);
//! * a first-order velocity response `dv/dt = sat_a((v_cmd - v) / tau)`, `tau` = 0.1 s, its
//!   rate saturated at 0.5 m/s^2 (linear) and 1.0 rad/s^2 (angular);
//! * seeded Gaussian localisation noise (1 cm per axis, 0.5 degrees) on the pose the
//!   controller sees, drawn independently at every tick from a `ChaCha8Rng`.
//!
//! The unicycle is integrated at 1 kHz (by default): each substep updates the velocities by
//! forward Euler of the lag (exact for a saturated rate) and moves the pose along the exact arc
//! of the substep's mean velocities. Errors are measured on the true pose at every
//! [`SimSettings::metrics_every`]-th substep (100 Hz by default), over the trajectory's
//! duration plus [`SimSettings::settle_s`]:
//!
//! * position error `|p(t) - r(t)|` against the time-indexed reference `r(t)` of
//!   [`Trajectory::sample_at`] (e_max, e_mean, e_rmse);
//! * cross-track error: the distance from `p(t)` to the reference polyline (segments whose arc
//!   length lies within [`CROSS_TRACK_WINDOW_M`] of `s(t)`, so that the two legs of an out-and-back
//!   task do not mix).

use crate::map::{InflatedGrid, Pose};
use crate::tracking::Tracker;
use crate::velocity::Trajectory;
use agv_runtime::limits::KinematicLimits;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Arc-length window of the cross-track search (m).
pub const CROSS_TRACK_WINDOW_M: f64 = 1.0;

/// Simulator settings: the same for every scheme compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSettings {
    /// Control period (s). Default 0.05.
    pub tick_s: f64,
    /// Integration substeps per tick. Default 50 (1 kHz).
    pub substeps: usize,
    /// Time constant of the velocity response (s). Default 0.1.
    pub time_constant_s: f64,
    /// Largest |dv/dt| (m/s^2). Default 0.5.
    pub accel_mps2: f64,
    /// Largest |dw/dt| (rad/s^2). Default 1.0.
    pub angular_accel_radps2: f64,
    /// Standard deviation of the position noise per axis (m). Default 0.01.
    pub position_noise_m: f64,
    /// Standard deviation of the heading noise (rad). Default 0.5 degrees.
    pub heading_noise_rad: f64,
    /// Seed of the noise. Default 1.
    pub seed: u64,
    /// Time run after the trajectory's end (s). Default 3.
    pub settle_s: f64,
    /// Measure errors every this many substeps. Default 10 (100 Hz).
    pub metrics_every: usize,
    /// Goal tolerance on position (m). Default 0.05.
    pub goal_tolerance_m: f64,
    /// Goal tolerance on heading (rad). Default 0.05.
    pub goal_tolerance_rad: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            tick_s: 0.05,
            substeps: 50,
            time_constant_s: 0.1,
            accel_mps2: 0.5,
            angular_accel_radps2: 1.0,
            position_noise_m: 0.01,
            heading_noise_rad: 0.5f64.to_radians(),
            seed: 1,
            settle_s: 3.0,
            metrics_every: 10,
            goal_tolerance_m: 0.05,
            goal_tolerance_rad: 0.05,
        }
    }
}

/// Why a simulation could not run.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A setting is out of range.
    #[error("simulator setting {name} = {value} is invalid: {reason}")]
    BadSetting {
        /// Field.
        name: &'static str,
        /// Value.
        value: f64,
        /// What is allowed.
        reason: &'static str,
    },
}

impl SimSettings {
    /// Checks the fields.
    ///
    /// # Errors
    /// [`SimError::BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SimError> {
        let pos = [
            ("tick_s", self.tick_s),
            ("time_constant_s", self.time_constant_s),
            ("accel_mps2", self.accel_mps2),
            ("angular_accel_radps2", self.angular_accel_radps2),
            ("goal_tolerance_m", self.goal_tolerance_m),
            ("goal_tolerance_rad", self.goal_tolerance_rad),
        ];
        for (name, value) in pos {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::BadSetting {
                    name,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        for (name, value) in [
            ("position_noise_m", self.position_noise_m),
            ("heading_noise_rad", self.heading_noise_rad),
            ("settle_s", self.settle_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::BadSetting {
                    name,
                    value,
                    reason: "must be finite and >= 0",
                });
            }
        }
        for (name, value) in [
            ("substeps", self.substeps),
            ("metrics_every", self.metrics_every),
        ] {
            if value == 0 {
                return Err(SimError::BadSetting {
                    name,
                    value: 0.0,
                    reason: "must be >= 1",
                });
            }
        }
        Ok(())
    }
}

/// The simulated vehicle: true pose and velocities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicVehicle {
    /// Pose `[x, y, theta]`.
    pub pose: [f64; 3],
    /// Linear velocity (m/s).
    pub v: f64,
    /// Angular velocity (rad/s).
    pub w: f64,
}

impl KinematicVehicle {
    /// At rest at `pose`.
    pub fn at_rest(pose: [f64; 3]) -> Self {
        Self {
            pose,
            v: 0.0,
            w: 0.0,
        }
    }

    /// One substep of `dt` seconds under the held command `(v_cmd, w_cmd)`.
    pub fn step(&mut self, v_cmd: f64, w_cmd: f64, dt: f64, s: &SimSettings) {
        let r = VelocityResponse {
            time_constant_s: s.time_constant_s,
            accel_mps2: s.accel_mps2,
            angular_accel_radps2: s.angular_accel_radps2,
        };
        r.step(&mut self.pose, &mut self.v, &mut self.w, v_cmd, w_cmd, dt);
    }
}

/// The vehicle's velocity response: first order with time constant `time_constant_s`, its rate
/// saturated. One parameter source for the simulated plant and for a controller's model of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityResponse {
    /// Time constant (s).
    pub time_constant_s: f64,
    /// Largest |dv/dt| (m/s^2).
    pub accel_mps2: f64,
    /// Largest |dw/dt| (rad/s^2).
    pub angular_accel_radps2: f64,
}

impl VelocityResponse {
    /// The response of [`SimSettings`].
    pub fn of(s: &SimSettings) -> Self {
        Self {
            time_constant_s: s.time_constant_s,
            accel_mps2: s.accel_mps2,
            angular_accel_radps2: s.angular_accel_radps2,
        }
    }

    /// One step of `dt` seconds: velocities by forward Euler of the saturated lag (not past the
    /// command), the pose along the exact arc of the step's mean velocities.
    ///
    /// # Allocation
    /// None.
    pub fn step(
        &self,
        pose: &mut [f64; 3],
        v: &mut f64,
        w: &mut f64,
        v_cmd: f64,
        w_cmd: f64,
        dt: f64,
    ) {
        let (v0, w0) = (*v, *w);
        let tc = self.time_constant_s.max(1e-12);
        let a = ((v_cmd - v0) / tc).clamp(-self.accel_mps2, self.accel_mps2);
        let b = ((w_cmd - w0) / tc).clamp(-self.angular_accel_radps2, self.angular_accel_radps2);
        let v1 = if a >= 0.0 {
            (v0 + a * dt).min(v_cmd.max(v0))
        } else {
            (v0 + a * dt).max(v_cmd.min(v0))
        };
        let w1 = if b >= 0.0 {
            (w0 + b * dt).min(w_cmd.max(w0))
        } else {
            (w0 + b * dt).max(w_cmd.min(w0))
        };
        let (vm, wm) = (0.5 * (v0 + v1), 0.5 * (w0 + w1));
        let th = pose[2];
        let dth = wm * dt;
        if dth.abs() < 1e-9 {
            let thm = th + 0.5 * dth;
            pose[0] += vm * dt * thm.cos();
            pose[1] += vm * dt * thm.sin();
        } else {
            let r = vm / wm;
            pose[0] += r * ((th + dth).sin() - th.sin());
            pose[1] -= r * ((th + dth).cos() - th.cos());
        }
        pose[2] = th + dth;
        *v = v1;
        *w = w1;
    }
}

/// Seeded Gaussian localisation noise (Box-Muller on a `ChaCha8Rng`).
#[derive(Clone, Debug)]
pub struct LocalisationNoise {
    rng: ChaCha8Rng,
    position_m: f64,
    heading_rad: f64,
}

impl LocalisationNoise {
    /// Noise with the given standard deviations and seed.
    pub fn new(position_m: f64, heading_rad: f64, seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            position_m,
            heading_rad,
        }
    }

    fn gaussian_pair(&mut self) -> (f64, f64) {
        let u1: f64 = 1.0 - self.rng.random::<f64>(); // (0, 1]
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        (r * c, r * s)
    }

    /// The measured pose: `pose` plus noise.
    pub fn measure(&mut self, pose: &[f64; 3]) -> [f64; 3] {
        let (a, b) = self.gaussian_pair();
        let (c, _) = self.gaussian_pair();
        [
            pose[0] + self.position_m * a,
            pose[1] + self.position_m * b,
            pose[2] + self.heading_rad * c,
        ]
    }
}

/// Maximum, mean and root mean square of a series.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats {
    /// Largest value.
    pub max: f64,
    /// Mean.
    pub mean: f64,
    /// Root mean square.
    pub rmse: f64,
}

impl ErrorStats {
    /// Of the values (all 0 for none).
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let n = values.len() as f64;
        Self {
            max: values.iter().copied().fold(0.0, f64::max),
            mean: values.iter().sum::<f64>() / n,
            rmse: (values.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        }
    }
}

/// One control tick of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRow {
    /// Time (s).
    pub t: f64,
    /// True pose.
    pub pose: [f64; 3],
    /// Reference pose at `t`.
    pub reference: [f64; 3],
    /// Measured pose given to the controller.
    pub measured: [f64; 3],
    /// Command `(v, w)`.
    pub command: [f64; 2],
    /// Actual velocities `(v, w)` at `t`.
    pub velocity: [f64; 2],
    /// The command was a fallback.
    pub fallback: bool,
}

/// Whether a goal pose was reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalCheck {
    /// The goal.
    pub goal: Pose,
    /// Position error at the best moment (m).
    pub position_error_m: f64,
    /// Heading error (wrapped) at that moment (rad).
    pub heading_error_rad: f64,
    /// Both within tolerance.
    pub reached: bool,
}

/// The outcome of [`simulate`].
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport {
    /// Position error against the time-indexed reference (m).
    pub position: ErrorStats,
    /// Cross-track error (m).
    pub cross_track: ErrorStats,
    /// Goals checked, in order.
    pub goals: Vec<GoalCheck>,
    /// Commands outside the kinematic limits (tolerance 1e-9).
    pub limit_violations: usize,
    /// Non-finite commands.
    pub non_finite_commands: usize,
    /// Fallback commands.
    pub fallbacks: usize,
    /// Ticks run.
    pub ticks: usize,
    /// The driven path (true positions at the metrics rate) is collision-free against the grid
    /// given (true without a grid).
    pub collision_free: bool,
    /// Smallest clearance of the driven path to the grid's blocking cells (m; infinite without a
    /// grid).
    pub min_clearance_m: f64,
    /// The per-tick log.
    pub log: Vec<LogRow>,
}

impl RunReport {
    /// All goals reached.
    pub fn goals_reached(&self) -> bool {
        self.goals.iter().all(|g| g.reached)
    }

    /// Writes the log as CSV:
    /// `t,x,y,theta,x_ref,y_ref,theta_ref,x_meas,y_meas,theta_meas,v_cmd,w_cmd,v,w,fallback`.
    ///
    /// # Errors
    /// The writer's I/O errors.
    pub fn write_csv<W: std::io::Write>(&self, mut out: W) -> std::io::Result<()> {
        writeln!(
            out,
            "t,x,y,theta,x_ref,y_ref,theta_ref,x_meas,y_meas,theta_meas,v_cmd,w_cmd,v,w,fallback"
        )?;
        for r in &self.log {
            writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.t,
                r.pose[0],
                r.pose[1],
                r.pose[2],
                r.reference[0],
                r.reference[1],
                r.reference[2],
                r.measured[0],
                r.measured[1],
                r.measured[2],
                r.command[0],
                r.command[1],
                r.velocity[0],
                r.velocity[1],
                u8::from(r.fallback)
            )?;
        }
        Ok(())
    }
}

/// Wraps an angle to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let r =
        a - std::f64::consts::TAU * ((a + std::f64::consts::PI) / std::f64::consts::TAU).floor();
    if r <= -std::f64::consts::PI {
        r + std::f64::consts::TAU
    } else {
        r
    }
}

/// Distance from `p` to the reference polyline near arc length `s` (see the module docs).
pub fn cross_track_error(tr: &Trajectory, p: [f64; 2], k: usize, s: f64) -> f64 {
    let smp = tr.samples();
    if smp.len() < 2 {
        return (p[0] - smp[0].x).hypot(p[1] - smp[0].y);
    }
    let mut lo = k.min(smp.len() - 2);
    while lo > 0 && smp[lo].s > s - CROSS_TRACK_WINDOW_M {
        lo -= 1;
    }
    let mut best = f64::INFINITY;
    let mut j = lo;
    while j + 1 < smp.len() && (j <= k || smp[j].s < s + CROSS_TRACK_WINDOW_M) {
        let (a, b) = (&smp[j], &smp[j + 1]);
        let ab = [b.x - a.x, b.y - a.y];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1];
        let u = if l2 > 0.0 {
            (((p[0] - a.x) * ab[0] + (p[1] - a.y) * ab[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((p[0] - a.x - u * ab[0]).hypot(p[1] - a.y - u * ab[1]));
        j += 1;
    }
    best
}

/// Runs `tracker` on its trajectory from the trajectory's first pose, at rest, until the
/// trajectory's end plus the settle time; checks `goals` (each over the time the reference
/// stands at it; the last one at the end of the run) and the driven path against `grid`.
///
/// # Errors
/// [`SimError`] for bad settings.
///
/// # Allocation
/// The log and the error series; the control ticks themselves are the tracker's business.
pub fn simulate<T: Tracker + ?Sized>(
    tracker: &mut T,
    goals: &[Pose],
    grid: Option<&InflatedGrid>,
    limits: &KinematicLimits,
    settings: &SimSettings,
) -> Result<RunReport, SimError> {
    settings.validate()?;
    let tr = tracker.trajectory().clone();
    let s = settings;
    let mut vehicle = KinematicVehicle::at_rest(tr.first().pose());
    let mut noise = LocalisationNoise::new(s.position_noise_m, s.heading_noise_rad, s.seed);
    let t0 = tr.first().t;
    let t_end = tr.last().t + s.settle_s;
    let ticks = ((t_end - t0) / s.tick_s).ceil().max(1.0) as usize;
    let sub_dt = s.tick_s / s.substeps as f64;
    let fallbacks_before = tracker.fallbacks();
    let mut pos_err = Vec::with_capacity(ticks * s.substeps / s.metrics_every + 1);
    let mut cross = Vec::with_capacity(pos_err.capacity());
    let mut driven: Vec<[f64; 2]> = Vec::with_capacity(pos_err.capacity());
    let mut log = Vec::with_capacity(ticks);
    // Per goal: best (score, position error, heading error).
    let windows: Vec<(f64, f64)> = goals
        .iter()
        .enumerate()
        .map(|(gi, g)| {
            let at: Vec<f64> = tr
                .samples()
                .iter()
                .filter(|p| (p.x - g.x).hypot(p.y - g.y) < 1e-6)
                .map(|p| p.t)
                .collect();
            let (a, b) = match (at.first(), at.last()) {
                (Some(a), Some(b)) => (*a, *b),
                _ => (tr.last().t, tr.last().t),
            };
            if gi + 1 == goals.len() {
                (t_end - 0.5 * s.tick_s, f64::INFINITY)
            } else {
                (a, b + s.tick_s)
            }
        })
        .collect();
    let mut best: Vec<(f64, f64, f64)> =
        vec![(f64::INFINITY, f64::INFINITY, f64::INFINITY); goals.len()];
    let (mut violations, mut non_finite) = (0, 0);
    let check_goals = |t: f64, pose: &[f64; 3], best: &mut Vec<(f64, f64, f64)>| {
        for (gi, g) in goals.iter().enumerate() {
            let (a, b) = windows[gi];
            if t >= a && t <= b {
                let ep = (pose[0] - g.x).hypot(pose[1] - g.y);
                let eh = wrap_angle(pose[2] - g.theta).abs();
                let score = (ep / s.goal_tolerance_m).max(eh / s.goal_tolerance_rad);
                if score < best[gi].0 {
                    best[gi] = (score, ep, eh);
                }
            }
        }
    };
    for n in 0..ticks {
        let t = t0 + n as f64 * s.tick_s;
        let measured = noise.measure(&vehicle.pose);
        let cmd = tracker.tick(t, &measured);
        if !(cmd.v.is_finite() && cmd.w.is_finite()) {
            non_finite += 1;
        } else if !limits.contains(cmd.v, cmd.w, 1e-9) {
            violations += 1;
        }
        let r = tr.sample_at(t);
        log.push(LogRow {
            t,
            pose: vehicle.pose,
            reference: r.pose(),
            measured,
            command: [cmd.v, cmd.w],
            velocity: [vehicle.v, vehicle.w],
            fallback: cmd.fallback,
        });
        let (vc, wc) = if cmd.v.is_finite() && cmd.w.is_finite() {
            (cmd.v, cmd.w)
        } else {
            (0.0, 0.0)
        };
        for j in 0..s.substeps {
            if j % s.metrics_every == 0 {
                let tm = t + j as f64 * sub_dt;
                let r = tr.sample_at(tm);
                let p = vehicle.pose;
                pos_err.push((p[0] - r.x).hypot(p[1] - r.y));
                cross.push(cross_track_error(&tr, [p[0], p[1]], tr.index_at(tm), r.s));
                driven.push([p[0], p[1]]);
                check_goals(tm, &p, &mut best);
            }
            vehicle.step(vc, wc, sub_dt, s);
        }
    }
    // The final pose.
    let t = t0 + ticks as f64 * s.tick_s;
    let r = tr.sample_at(t);
    let p = vehicle.pose;
    pos_err.push((p[0] - r.x).hypot(p[1] - r.y));
    cross.push(cross_track_error(&tr, [p[0], p[1]], tr.index_at(t), r.s));
    driven.push([p[0], p[1]]);
    check_goals(t, &p, &mut best);
    let (collision_free, min_clearance_m) = match grid {
        Some(g) => {
            let c = g.check_polyline(&driven);
            (c.is_collision_free(), c.min_clearance_m)
        }
        None => (true, f64::INFINITY),
    };
    let goals = goals
        .iter()
        .zip(&best)
        .map(|(g, b)| GoalCheck {
            goal: *g,
            position_error_m: b.1,
            heading_error_rad: b.2,
            reached: b.0 <= 1.0,
        })
        .collect();
    Ok(RunReport {
        position: ErrorStats::of(&pos_err),
        cross_track: ErrorStats::of(&cross),
        goals,
        limit_violations: violations,
        non_finite_commands: non_finite,
        fallbacks: tracker.fallbacks() - fallbacks_before,
        ticks,
        collision_free,
        min_clearance_m,
        log,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag_and_rate_limit() {
        let s = SimSettings::default();
        let mut v = KinematicVehicle::at_rest([0.0; 3]);
        for _ in 0..100 {
            v.step(0.4, 0.0, 1e-3, &s);
        }
        // Rate-limited at 0.5 m/s^2 while (0.4 - v) / 0.1 > 0.5: 0.05 m/s after 0.1 s.
        assert!((v.v - 0.05).abs() < 1e-9, "{}", v.v);
        assert!((v.pose[0] - 0.5 * 0.5 * 0.01).abs() < 1e-6);
        for _ in 0..5000 {
            v.step(0.4, 0.0, 1e-3, &s);
        }
        assert!((v.v - 0.4).abs() < 1e-6);
    }

    #[test]
    fn arcs_are_exact() {
        let s = SimSettings {
            time_constant_s: 1e-9,
            accel_mps2: 1e9,
            angular_accel_radps2: 1e9,
            ..SimSettings::default()
        };
        let mut v = KinematicVehicle {
            pose: [0.0; 3],
            v: 0.2,
            w: 0.4,
        };
        for _ in 0..1000 {
            v.step(0.2, 0.4, 1e-3, &s);
        }
        // Circle of radius 0.5 about (0, 0.5).
        assert!(((v.pose[0]).hypot(v.pose[1] - 0.5) - 0.5).abs() < 1e-12);
        assert!((v.pose[2] - 0.4).abs() < 1e-12);
    }

    #[test]
    fn noise_is_seeded() {
        let mut a = LocalisationNoise::new(0.01, 0.01, 7);
        let mut b = LocalisationNoise::new(0.01, 0.01, 7);
        let xs: Vec<[f64; 3]> = (0..1000).map(|_| a.measure(&[0.0; 3])).collect();
        let ys: Vec<[f64; 3]> = (0..1000).map(|_| b.measure(&[0.0; 3])).collect();
        assert_eq!(xs, ys);
        let sd = (xs.iter().map(|p| p[0] * p[0]).sum::<f64>() / 1000.0).sqrt();
        assert!((sd - 0.01).abs() < 0.001, "{sd}");
        assert_eq!(
            ErrorStats::of(&[3.0, 4.0]),
            ErrorStats {
                max: 4.0,
                mean: 3.5,
                rmse: 12.5f64.sqrt()
            }
        );
    }
}

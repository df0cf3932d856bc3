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
//!   [`Trajectory::sample_at`](agv_controllers::planning::velocity::Trajectory::sample_at) (e_max,
//!   e_mean, e_rmse);
//! * cross-track error: the distance from `p(t)` to the reference polyline
//!   ([`cross_track_error`](agv_controllers::geometry::cross_track_error));
//!
//! and goals and the driven path as [`RunScorer`] scores them, the same as for the hierarchy
//! ([`super::hierarchy`]).

use super::metrics::{ErrorStats, GoalCheck, RunScorer};
use super::noise::LocalisationNoise;
use super::SimError;
use agv_controllers::control::pose_filter::VelocityResponse;
use agv_controllers::control::tracker::Tracker;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::map::InflatedGrid;
use agv_runtime::limits::KinematicLimits;
use agv_runtime::setting::{at_least_one, non_negative, positive, BadSetting};

/// Simulator settings: the same for every scheme compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSettings {
    /// Control period (s). Default 0.05.
    pub tick_s: f64,
    /// Integration substeps per tick. Default 50 (1 kHz).
    pub substeps: usize,
    /// The vehicle's velocity response. Default [`VelocityResponse::default`]: time constant
    /// 0.1 s, rates 0.5 m/s^2 and 1.0 rad/s^2.
    pub response: VelocityResponse,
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
            response: VelocityResponse::default(),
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

impl SimSettings {
    /// Checks the fields.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("tick_s", self.tick_s)?;
        self.response.validate()?;
        positive("goal_tolerance_m", self.goal_tolerance_m)?;
        positive("goal_tolerance_rad", self.goal_tolerance_rad)?;
        non_negative("position_noise_m", self.position_noise_m)?;
        non_negative("heading_noise_rad", self.heading_noise_rad)?;
        non_negative("settle_s", self.settle_s)?;
        at_least_one("substeps", self.substeps)?;
        at_least_one("metrics_every", self.metrics_every)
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
        s.response
            .step(&mut self.pose, &mut self.v, &mut self.w, v_cmd, w_cmd, dt);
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

/// Runs `tracker` on its trajectory from the trajectory's first pose, at rest, until the
/// trajectory's end plus the settle time; checks `goals` (each over the time the reference
/// stands at it; the last one at the end of the run) and the driven path against `grid`.
///
/// # Errors
/// [`SimError::Setting`] for bad settings.
///
/// # Allocation
/// The log and the driven path; the control ticks themselves are the tracker's business.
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
    let mut scorer = RunScorer::new(
        &tr,
        goals,
        t_end,
        s.tick_s,
        [s.goal_tolerance_m, s.goal_tolerance_rad],
        ticks * s.substeps / s.metrics_every + 1,
    );
    let mut log = Vec::with_capacity(ticks);
    let (mut violations, mut non_finite) = (0, 0);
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
            fallback: cmd.status != agv_controllers::control::tracker::CommandStatus::Solved,
        });
        let (vc, wc) = if cmd.v.is_finite() && cmd.w.is_finite() {
            (cmd.v, cmd.w)
        } else {
            (0.0, 0.0)
        };
        for j in 0..s.substeps {
            if j % s.metrics_every == 0 {
                scorer.score(t + j as f64 * sub_dt, &vehicle.pose);
            }
            vehicle.step(vc, wc, sub_dt, s);
        }
    }
    // The final pose.
    scorer.score(t0 + ticks as f64 * s.tick_s, &vehicle.pose);
    let score = scorer.finish(grid);
    Ok(RunReport {
        position: score.position,
        cross_track: score.cross_track,
        goals: score.goals,
        limit_violations: violations,
        non_finite_commands: non_finite,
        fallbacks: tracker.fallbacks() - fallbacks_before,
        ticks,
        collision_free: score.collision_free,
        min_clearance_m: score.min_clearance_m,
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
            response: VelocityResponse {
                time_constant_s: 1e-9,
                accel_mps2: 1e9,
                angular_accel_radps2: 1e9,
            },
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
}

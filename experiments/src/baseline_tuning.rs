//! The baselines of Table I at their best (issue 12): a search over each baseline's own part
//! on a tuning scenario that is not the evaluated one.
//!
//! What is shared and not tuned: the A* path, Algorithm 1, the velocity planner, the MPC
//! weights and limits, the simulator, the lag-aware additions (a lead of one time constant
//! and the pose filter, which MPC + MPC has too). What is tuned:
//!
//! * MPC + PID ([`Baseline::MpcPid`]): the PID tracker's gains, `(k_P, k_I, k_D)` of the speed
//!   loop and of the turn-rate loop (`k_N` stays 20 rad/s, the saturations stay at 0.4 m/s
//!   and 0.8 rad/s, beyond the kinematic limits);
//! * A* + MPC ([`Baseline::AstarMpc`]): the timing of its constant-speed reference along the
//!   A* path: `v_c`, the ramps' acceleration, the in-place turns' peak rate (their angular
//!   acceleration stays the velocity planner's 0.8 rad/s^2) and the corner angle beyond which
//!   it stops and turns in place rather than driving through.
//!
//! The objective: minimise `e_max` (position error against the time-indexed reference) subject
//! to every goal reached and a collision-free driven path. A point that violates a constraint
//! ranks after every point that does not ([`Evaluation::better_than`]).
//!
//! The search ([`tune`]), deterministic:
//!
//! 1. a full grid over each dimension's [`Dimension::grid`];
//! 2. a compass search from the grid's best point: each iteration tries every dimension one
//!    step up and one step down (clamped to [`Dimension::range`]), moves to the best of those
//!    if it is better, otherwise halves the steps; it stops when every step is below
//!    [`Dimension::min_step`] or after [`TuningSettings::max_iterations`]. The first steps are
//!    half the grid's spacing.
//!
//! Ties go to the point evaluated first. The batches of points (the grid, each iteration's
//! neighbours) go through a [`Map`], sequential here ([`Sequential`]), parallel in `agv
//! tune-baselines`; the results do not depend on it.
//!
//! The tuning scenario ([`tuning_scenario`], `scenarios/tuning.toml`): another task on the
//! built-in map, D -> E -> F -> G, with another noise seed.

use super::scenario_file::Scenario;
use super::table1::{run_scheme, BaselineSettings, ScenarioError, ScenarioSettings, Scheme};
use agv_controllers::control::pid::PidGains;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::route::PlannedRoute;

/// A baseline of Table I.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Baseline {
    /// MPC planning + PID tracking: the PID tracker's gains.
    MpcPid,
    /// A* + MPC tracking: the constant-speed reference's timing.
    AstarMpc,
}

impl Baseline {
    /// Both, in Table I's order.
    pub const ALL: [Baseline; 2] = [Baseline::MpcPid, Baseline::AstarMpc];

    /// The scheme it is.
    pub fn scheme(self) -> Scheme {
        match self {
            Baseline::MpcPid => Scheme::MpcPid,
            Baseline::AstarMpc => Scheme::AstarMpc,
        }
    }

    /// The JSON key: `mpc_pid`, `astar_mpc`.
    pub fn as_str(self) -> &'static str {
        self.scheme().as_str()
    }

    /// The tuned values of `b` as a point of this baseline's dimensions (in the order of
    /// [`TuningSettings::dimensions`]).
    pub fn point_of(self, b: &BaselineSettings) -> Vec<f64> {
        match self {
            Baseline::MpcPid => {
                let (v, w) = (b.pid_v_gains, b.pid_w_gains);
                vec![v.k_p, v.k_i, v.k_d, w.k_p, w.k_i, w.k_d]
            }
            Baseline::AstarMpc => vec![
                b.astar.speed_mps,
                b.astar.accel_mps2,
                b.astar.turn_rate_radps,
                b.astar.stop_angle_rad,
            ],
        }
    }

    /// `b` with this baseline's part replaced by `point` (in the order of
    /// [`TuningSettings::dimensions`]; missing values keep `b`'s).
    pub fn apply(self, b: &BaselineSettings, point: &[f64]) -> BaselineSettings {
        let at = |i: usize, d: f64| point.get(i).copied().unwrap_or(d);
        match self {
            Baseline::MpcPid => {
                let (v, w) = (b.pid_v_gains, b.pid_w_gains);
                BaselineSettings {
                    pid_v_gains: PidGains {
                        k_p: at(0, v.k_p),
                        k_i: at(1, v.k_i),
                        k_d: at(2, v.k_d),
                        ..v
                    },
                    pid_w_gains: PidGains {
                        k_p: at(3, w.k_p),
                        k_i: at(4, w.k_i),
                        k_d: at(5, w.k_d),
                        ..w
                    },
                    ..*b
                }
            }
            Baseline::AstarMpc => {
                let mut out = *b;
                out.astar.speed_mps = at(0, b.astar.speed_mps);
                out.astar.accel_mps2 = at(1, b.astar.accel_mps2);
                out.astar.turn_rate_radps = at(2, b.astar.turn_rate_radps);
                out.astar.stop_angle_rad = at(3, b.astar.stop_angle_rad);
                out
            }
        }
    }
}

/// One searched dimension.
#[derive(Clone, Debug, PartialEq)]
pub struct Dimension {
    /// Name, as in the scenario file's `[baselines]` (`v_kp`, `speed_mps`, ...).
    pub name: &'static str,
    /// The values of the first stage's grid, inside `range`.
    pub grid: Vec<f64>,
    /// The range the compass search stays in, `[lo, hi]`.
    pub range: [f64; 2],
    /// The compass search stops refining this dimension below this step.
    pub min_step: f64,
}

/// Settings of [`tune`]: the dimensions of each baseline and the search's limits.
#[derive(Clone, Debug, PartialEq)]
pub struct TuningSettings {
    /// MPC + PID: `v_kp`, `v_ki`, `v_kd`, `w_kp`, `w_ki`, `w_kd`. Default: grids
    /// `{0.25, 0.5, 1, 2}`, `{0, 0.25}`, `{0, 0.13}`, `{0.5, 1, 2, 4}`, `{0, 0.25}`,
    /// `{0, 0.2}` (256 points), ranges `[0, 4]`, `[0, 1]`, `[0, 0.5]`, `[0, 8]`, `[0, 2]`,
    /// `[0, 0.5]`.
    pub pid: Vec<Dimension>,
    /// A* + MPC: `speed_mps`, `accel_mps2`, `turn_rate_radps`, `stop_angle_rad`. Default:
    /// grids `{0.1, 0.15, .., 0.4}`, `{0.1, 0.25, 0.4}`, `{0.2, 0.3, 0.4}` and
    /// `{0.5, 1.0, 3.2}` (189 points; the A* path turns by multiples of 45 degrees, so 0.5
    /// stops at every corner, 1.0 at those of 90 degrees and more, 3.2 at none), ranges
    /// `[0.1, 0.4]` (from a quarter of the speed limit, so that the task takes at most about
    /// four times as long as on the MPC-planned reference, to the limit), `[0.05, 0.5]` (the
    /// vehicle's acceleration limit), `[0.1, 0.4]` (the turn-rate limit) and `[0, 3.2]`.
    pub astar: Vec<Dimension>,
    /// Largest number of compass iterations. Default 40.
    pub max_iterations: usize,
}

impl Default for TuningSettings {
    fn default() -> Self {
        let dim = |name, grid: &[f64], range, min_step| Dimension {
            name,
            grid: grid.to_vec(),
            range,
            min_step,
        };
        Self {
            pid: vec![
                dim("v_kp", &[0.25, 0.5, 1.0, 2.0], [0.0, 4.0], 0.02),
                dim("v_ki", &[0.0, 0.25], [0.0, 1.0], 0.01),
                dim("v_kd", &[0.0, 0.13], [0.0, 0.5], 0.005),
                dim("w_kp", &[0.5, 1.0, 2.0, 4.0], [0.0, 8.0], 0.05),
                dim("w_ki", &[0.0, 0.25], [0.0, 2.0], 0.01),
                dim("w_kd", &[0.0, 0.2], [0.0, 0.5], 0.005),
            ],
            astar: vec![
                dim(
                    "speed_mps",
                    &[0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4],
                    [0.1, 0.4],
                    0.005,
                ),
                dim("accel_mps2", &[0.1, 0.25, 0.4], [0.05, 0.5], 0.01),
                dim("turn_rate_radps", &[0.2, 0.3, 0.4], [0.1, 0.4], 0.005),
                dim("stop_angle_rad", &[0.5, 1.0, 3.2], [0.0, 3.2], 0.05),
            ],
            max_iterations: 40,
        }
    }
}

impl TuningSettings {
    /// The dimensions of `baseline`.
    pub fn dimensions(&self, baseline: Baseline) -> &[Dimension] {
        match baseline {
            Baseline::MpcPid => &self.pid,
            Baseline::AstarMpc => &self.astar,
        }
    }

    /// The most evaluations [`tune`] runs for `baseline`: the full grid, then two
    /// neighbours per dimension in each of at most `max_iterations` compass iterations.
    pub fn max_evaluations(&self, baseline: Baseline) -> usize {
        let dims = self.dimensions(baseline);
        let grid: usize = dims.iter().map(|d| d.grid.len()).product();
        grid + self.max_iterations * 2 * dims.len()
    }

    /// Checks every dimension: a non-empty grid inside a finite range `lo <= hi`, a positive
    /// `min_step`, the number of dimensions each baseline has.
    ///
    /// # Errors
    /// [`TuningError::Dimension`] naming the dimension.
    pub fn validate(&self) -> Result<(), TuningError> {
        for (b, n) in [(Baseline::MpcPid, 6), (Baseline::AstarMpc, 4)] {
            let dims = self.dimensions(b);
            if dims.len() != n {
                return Err(TuningError::Dimension {
                    name: b.as_str().to_string(),
                    message: format!("{} dimensions given, {n} needed", dims.len()),
                });
            }
            for d in dims {
                let [lo, hi] = d.range;
                let bad = |message: String| TuningError::Dimension {
                    name: d.name.to_string(),
                    message,
                };
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return Err(bad(format!(
                        "range [{lo}, {hi}] is not finite with lo <= hi"
                    )));
                }
                if d.grid.is_empty() || d.grid.iter().any(|x| !(*x >= lo && *x <= hi)) {
                    return Err(bad(format!(
                        "grid {:?} empty or outside [{lo}, {hi}]",
                        d.grid
                    )));
                }
                if !(d.min_step.is_finite() && d.min_step > 0.0) {
                    return Err(bad(format!("min_step {} must be > 0", d.min_step)));
                }
            }
        }
        Ok(())
    }
}

/// Why a search could not run.
#[derive(Debug, thiserror::Error)]
pub enum TuningError {
    /// A searched dimension is unusable.
    #[error("tuning dimension {name}: {message}")]
    Dimension {
        /// The dimension (or the baseline, for a wrong number of them).
        name: String,
        /// What is wrong.
        message: String,
    },
    /// Planning or a run failed.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// One evaluated point.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// The point, in the order of [`TuningSettings::dimensions`].
    pub point: Vec<f64>,
    /// Largest position error (m).
    pub e_max: f64,
    /// Mean position error (m).
    pub e_mean: f64,
    /// Every goal reached.
    pub goals_reached: bool,
    /// The driven path is collision-free.
    pub collision_free: bool,
    /// Smallest clearance of the driven path (m).
    pub min_clearance_m: f64,
}

impl Evaluation {
    /// Every constraint holds: all goals reached, collision-free, `e_max` finite.
    pub fn feasible(&self) -> bool {
        self.goals_reached && self.collision_free && self.e_max.is_finite()
    }

    /// Strictly better: feasible before infeasible, then the lower `e_max` (a NaN is never
    /// better).
    pub fn better_than(&self, other: &Evaluation) -> bool {
        match (self.feasible(), other.feasible()) {
            (true, false) => true,
            (false, true) => false,
            _ => self.e_max < other.e_max || (other.e_max.is_nan() && !self.e_max.is_nan()),
        }
    }
}

/// What [`tune`] found for one baseline.
#[derive(Clone, Debug, PartialEq)]
pub struct TuningResult {
    /// The baseline.
    pub baseline: Baseline,
    /// The best point (feasible if any point was).
    pub best: Evaluation,
    /// The best point of the grid stage.
    pub grid_best: Evaluation,
    /// Every evaluation, in order (the grid first).
    pub evaluations: Vec<Evaluation>,
    /// Compass iterations run.
    pub iterations: usize,
}

impl TuningResult {
    /// Evaluations that satisfied the constraints.
    pub fn feasible(&self) -> usize {
        self.evaluations.iter().filter(|e| e.feasible()).count()
    }
}

/// How a batch of independent evaluations is run: in order, or in parallel with the results
/// in the items' order.
pub trait Map {
    /// `f` over `items`, results in the items' order.
    fn map<T: Sync, R: Send>(&self, items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R>;
}

/// One after the other.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sequential;

impl Map for Sequential {
    fn map<T: Sync, R: Send>(&self, items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
        items.iter().map(f).collect()
    }
}

/// Runs `baseline` on `plan` with `base` ([`ScenarioSettings::tuned`] of it, the baseline's
/// part replaced by `point`).
///
/// # Errors
/// [`ScenarioError`] from the run (a point the settings reject, such as a speed above the
/// limits, is an error, not an infeasible point).
pub fn evaluate(
    plan: &PlannedRoute,
    base: &ScenarioSettings,
    baseline: Baseline,
    point: &[f64],
) -> Result<Evaluation, ScenarioError> {
    let s = ScenarioSettings {
        baselines: baseline.apply(&base.baselines, point),
        ..*base
    }
    .tuned();
    let r = run_scheme(plan, baseline.scheme(), &s)?.report;
    Ok(Evaluation {
        point: point.to_vec(),
        e_max: r.position.max,
        e_mean: r.position.mean,
        goals_reached: r.goals_reached(),
        collision_free: r.collision_free,
        min_clearance_m: r.min_clearance_m,
    })
}

/// Every combination of the dimensions' grids, the last dimension fastest.
fn full_grid(dims: &[Dimension]) -> Vec<Vec<f64>> {
    let mut points = vec![Vec::new()];
    for d in dims {
        points = points
            .into_iter()
            .flat_map(|p| {
                d.grid.iter().map(move |&x| {
                    let mut q = p.clone();
                    q.push(x);
                    q
                })
            })
            .collect();
    }
    points
}

/// The first best of `evals` (ties to the earlier).
fn best_of(evals: &[Evaluation]) -> Option<&Evaluation> {
    evals
        .iter()
        .fold(None, |best: Option<&Evaluation>, e| match best {
            Some(b) if !e.better_than(b) => Some(b),
            _ => Some(e),
        })
}

/// Half the grid's spacing around `x` in `d` (a one-value grid: a quarter of the range).
fn first_step(d: &Dimension) -> f64 {
    let mut g = d.grid.clone();
    g.sort_by(f64::total_cmp);
    let gaps: Vec<f64> = g
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|x| *x > 0.0)
        .collect();
    let s = gaps.iter().copied().fold(f64::INFINITY, f64::min);
    if s.is_finite() {
        0.5 * s
    } else {
        0.25 * (d.range[1] - d.range[0])
    }
}

/// Tunes `baseline` on `plan` (the tuning scenario's, planned with `base.route`) from `base`:
/// the grid, then the compass search (see the [module documentation](self)), each batch
/// through `map`.
///
/// # Errors
/// [`TuningError::Dimension`] for bad settings; [`TuningError::Scenario`] when a run fails.
pub fn tune(
    plan: &PlannedRoute,
    base: &ScenarioSettings,
    baseline: Baseline,
    settings: &TuningSettings,
    map: &impl Map,
) -> Result<TuningResult, TuningError> {
    settings.validate()?;
    let dims = settings.dimensions(baseline);
    let run = |points: &[Vec<f64>]| -> Result<Vec<Evaluation>, TuningError> {
        map.map(points, |p| evaluate(plan, base, baseline, p))
            .into_iter()
            .map(|r| r.map_err(TuningError::from))
            .collect()
    };
    let mut evaluations = run(&full_grid(dims))?;
    let grid_best = best_of(&evaluations)
        .cloned()
        .ok_or_else(|| TuningError::Dimension {
            name: baseline.as_str().to_string(),
            message: "empty grid".to_string(),
        })?;
    let mut best = grid_best.clone();
    let mut steps: Vec<f64> = dims.iter().map(first_step).collect();
    let mut iterations = 0;
    while iterations < settings.max_iterations
        && steps.iter().zip(dims).any(|(s, d)| *s >= d.min_step)
    {
        iterations += 1;
        let mut neighbours = Vec::new();
        for (i, d) in dims.iter().enumerate() {
            if steps[i] < d.min_step {
                continue;
            }
            for sign in [-1.0, 1.0] {
                let mut q = best.point.clone();
                q[i] = (q[i] + sign * steps[i]).clamp(d.range[0], d.range[1]);
                if q[i] != best.point[i] && !neighbours.contains(&q) {
                    neighbours.push(q);
                }
            }
        }
        if neighbours.is_empty() {
            break;
        }
        let evals = run(&neighbours)?;
        let improved = best_of(&evals).filter(|e| e.better_than(&best)).cloned();
        evaluations.extend(evals);
        match improved {
            Some(e) => best = e,
            None => steps.iter_mut().for_each(|s| *s *= 0.5),
        }
    }
    Ok(TuningResult {
        baseline,
        best,
        grid_best,
        evaluations,
        iterations,
    })
}

/// The `[baselines]` section of a scenario file holding `b` (every value written so that it
/// reads back exactly: `ScenarioFile::parse` and `resolve` give `b` again).
pub fn baselines_toml(b: &BaselineSettings) -> String {
    let mut t = String::from("[baselines.mpc_pid]\n");
    for (d, x) in TuningSettings::default()
        .pid
        .iter()
        .zip(Baseline::MpcPid.point_of(b))
    {
        t.push_str(&format!("{} = {x:?}\n", d.name));
    }
    t.push_str("\n[baselines.astar_mpc]\n");
    for (d, x) in TuningSettings::default()
        .astar
        .iter()
        .zip(Baseline::AstarMpc.point_of(b))
    {
        t.push_str(&format!("{} = {x:?}\n", d.name));
    }
    t
}

/// The tuning task's poses on the built-in map, D -> E -> F -> G: D at the top of the staging
/// area facing +x, E in the back aisle facing +y, F in the cross aisle between the third and
/// fourth shelf rows facing -y, G in the staging area between the pallets facing -x. Every leg
/// turns through aisles, as the paper's task does, but along other aisles and headings.
pub fn tuning_poses() -> [Pose; 4] {
    use std::f64::consts::{FRAC_PI_2, PI};
    [
        Pose::new(3.0, 11.0, 0.0),
        Pose::new(19.0, 3.4, FRAC_PI_2),
        Pose::new(10.8, 8.2, -FRAC_PI_2),
        Pose::new(3.0, 5.8, PI),
    ]
}

/// Seed of the tuning scenario's noise (the paper's task has 1).
pub const TUNING_SEED: u64 = 2;

/// The tuning scenario (`scenarios/tuning.toml` spells it out): [`tuning_poses`] on the
/// built-in map, seed [`TUNING_SEED`], every other setting the paper's scenario's
/// ([`Scenario::paper`]).
pub fn tuning_scenario() -> Scenario {
    Scenario {
        name: "tuning".to_string(),
        poses: tuning_poses().to_vec(),
        ..Scenario::paper()
    }
    .with_seed(TUNING_SEED)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_and_ordering() {
        let s = TuningSettings::default();
        s.validate().unwrap();
        assert_eq!(full_grid(&s.pid).len(), 256);
        assert_eq!(full_grid(&s.astar).len(), 189);
        let e = |e_max, ok| Evaluation {
            point: vec![],
            e_max,
            e_mean: 0.0,
            goals_reached: ok,
            collision_free: true,
            min_clearance_m: 1.0,
        };
        assert!(e(0.5, true).better_than(&e(0.1, false)));
        assert!(e(0.1, true).better_than(&e(0.2, true)));
        assert!(!e(f64::NAN, true).better_than(&e(0.2, true)));
        let b = BaselineSettings::TUNED;
        for k in Baseline::ALL {
            assert_eq!(k.apply(&b, &k.point_of(&b)), b);
        }
        let mut bad = TuningSettings::default();
        bad.astar[0].grid = vec![0.5];
        assert!(bad.validate().is_err());
    }
}

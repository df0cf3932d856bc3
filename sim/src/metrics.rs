//! How a simulated run is scored, the same for every simulator: error statistics
//! ([`ErrorStats`], streamed by [`ErrorAccumulator`]), goal checks ([`GoalScorer`]) and the
//! whole tracking score of a run ([`RunScorer`]: position error against the time-indexed
//! reference, cross-track error, goals, and the driven path against a grid).

use agv_controllers::geometry::{cross_track_error, wrap_angle, Pose};
use agv_controllers::planning::map::InflatedGrid;
use agv_controllers::planning::velocity::{Trajectory, TrajectorySample};

/// Largest, mean and root mean square of the magnitudes `|e|` of a series of errors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats {
    /// Largest `|e|`.
    pub max: f64,
    /// Mean of `|e|`.
    pub mean: f64,
    /// Root mean square of `e`.
    pub rmse: f64,
}

impl ErrorStats {
    /// Of the values (all 0 for none).
    pub fn of(values: &[f64]) -> Self {
        let mut a = ErrorAccumulator::default();
        for &e in values {
            a.add(e);
        }
        a.stats()
    }
}

/// [`ErrorStats`] accumulated one error at a time.
///
/// # Allocation
/// None.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorAccumulator {
    sum: f64,
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl ErrorAccumulator {
    /// Adds the error `e`.
    #[inline]
    pub fn add(&mut self, e: f64) {
        let a = e.abs();
        self.sum += a;
        self.sum_sq += e * e;
        self.max = self.max.max(a);
        self.n += 1;
    }

    /// Errors added.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when none was added.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The statistics so far (all 0 for none).
    pub fn stats(&self) -> ErrorStats {
        if self.n == 0 {
            return ErrorStats::default();
        }
        let n = self.n as f64;
        ErrorStats {
            max: self.max,
            mean: self.sum / n,
            rmse: (self.sum_sq / n).sqrt(),
        }
    }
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

/// Checks goal poses along a run. Each goal but the last is checked over the time the
/// reference stands at it (plus one tick); the last from half a tick before the run's end on.
/// A goal is reached when, at its best moment, both the position and the wrapped heading error
/// are within tolerance (the best moment minimises the larger of the two errors over its
/// tolerance).
#[derive(Clone, Debug)]
pub struct GoalScorer<'a> {
    goals: &'a [Pose],
    windows: Vec<(f64, f64)>,
    // Per goal: best (score, position error, heading error).
    best: Vec<(f64, f64, f64)>,
    tolerance: [f64; 2],
}

impl<'a> GoalScorer<'a> {
    /// A scorer of `goals` along `reference` for a run ending at `t_end` in ticks of `tick_s`,
    /// with tolerances `[position (m), heading (rad)]`.
    ///
    /// # Allocation
    /// Two vectors of the goals' length.
    pub fn new(
        reference: &Trajectory,
        goals: &'a [Pose],
        t_end: f64,
        tick_s: f64,
        tolerance: [f64; 2],
    ) -> Self {
        let last = reference.last().t;
        let windows = goals
            .iter()
            .enumerate()
            .map(|(gi, g)| {
                if gi + 1 == goals.len() {
                    return (t_end - 0.5 * tick_s, f64::INFINITY);
                }
                let mut at = reference
                    .samples()
                    .iter()
                    .filter(|p| (p.x - g.x).hypot(p.y - g.y) < 1e-6)
                    .map(|p| p.t);
                let a = at.next().unwrap_or(last);
                let b = at.next_back().unwrap_or(a);
                (a, b + tick_s)
            })
            .collect();
        Self {
            goals,
            windows,
            best: vec![(f64::INFINITY, f64::INFINITY, f64::INFINITY); goals.len()],
            tolerance,
        }
    }

    /// Scores the true `pose` at time `t`.
    ///
    /// # Allocation
    /// None.
    pub fn observe(&mut self, t: f64, pose: &[f64; 3]) {
        let [tol_p, tol_h] = self.tolerance;
        for ((g, &(a, b)), best) in self.goals.iter().zip(&self.windows).zip(&mut self.best) {
            if t >= a && t <= b {
                let ep = (pose[0] - g.x).hypot(pose[1] - g.y);
                let eh = wrap_angle(pose[2] - g.theta).abs();
                let score = (ep / tol_p).max(eh / tol_h);
                if score < best.0 {
                    *best = (score, ep, eh);
                }
            }
        }
    }

    /// The checks, in the goals' order.
    pub fn finish(self) -> Vec<GoalCheck> {
        self.goals
            .iter()
            .zip(&self.best)
            .map(|(g, b)| GoalCheck {
                goal: *g,
                position_error_m: b.1,
                heading_error_rad: b.2,
                reached: b.0 <= 1.0,
            })
            .collect()
    }
}

/// The tracking score of a run: [`RunScorer::finish`]'s result.
#[derive(Clone, Debug, PartialEq)]
pub struct RunScore {
    /// Position error `|p(t) - r(t)|` against the time-indexed reference (m).
    pub position: ErrorStats,
    /// Cross-track error (m), as [`cross_track_error`].
    pub cross_track: ErrorStats,
    /// The goals, in order.
    pub goals: Vec<GoalCheck>,
    /// The driven path is collision-free against the grid given (true without one).
    pub collision_free: bool,
    /// Smallest clearance of the driven path to the grid's blocking cells (m; infinite without
    /// a grid).
    pub min_clearance_m: f64,
}

/// Scores the true poses of a run against its reference, at whatever rate it is called
/// (100 Hz in both simulators): position and cross-track errors, goals ([`GoalScorer`]) and
/// the driven path.
#[derive(Clone, Debug)]
pub struct RunScorer<'a> {
    reference: &'a Trajectory,
    position: ErrorAccumulator,
    cross_track: ErrorAccumulator,
    driven: Vec<[f64; 2]>,
    goals: GoalScorer<'a>,
}

impl<'a> RunScorer<'a> {
    /// A scorer of a run along `reference` with `goals` (see [`GoalScorer::new`]), with room
    /// for `samples` scored poses.
    ///
    /// # Allocation
    /// The driven path (`samples` points) and the goal scorer.
    pub fn new(
        reference: &'a Trajectory,
        goals: &'a [Pose],
        t_end: f64,
        tick_s: f64,
        tolerance: [f64; 2],
        samples: usize,
    ) -> Self {
        Self {
            reference,
            position: ErrorAccumulator::default(),
            cross_track: ErrorAccumulator::default(),
            driven: Vec::with_capacity(samples),
            goals: GoalScorer::new(reference, goals, t_end, tick_s, tolerance),
        }
    }

    /// Scores the true `pose` at time `t`; returns the reference sample at `t` it was scored
    /// against.
    ///
    /// # Allocation
    /// None within the capacity given to [`RunScorer::new`].
    pub fn score(&mut self, t: f64, pose: &[f64; 3]) -> TrajectorySample {
        let tr = self.reference;
        let r = tr.sample_at(t);
        let p = [pose[0], pose[1]];
        self.position.add((p[0] - r.x).hypot(p[1] - r.y));
        self.cross_track
            .add(cross_track_error(tr.samples(), p, tr.index_at(t), r.s));
        self.driven.push(p);
        self.goals.observe(t, pose);
        r
    }

    /// The score; the driven path is checked against `grid` if given.
    pub fn finish(self, grid: Option<&InflatedGrid>) -> RunScore {
        let (collision_free, min_clearance_m) = match grid {
            Some(g) => {
                let c = g.check_polyline(&self.driven);
                (c.is_collision_free(), c.min_clearance_m)
            }
            None => (true, f64::INFINITY),
        };
        RunScore {
            position: self.position.stats(),
            cross_track: self.cross_track.stats(),
            goals: self.goals.finish(),
            collision_free,
            min_clearance_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_series() {
        assert_eq!(
            ErrorStats::of(&[3.0, -4.0]),
            ErrorStats {
                max: 4.0,
                mean: 3.5,
                rmse: 12.5f64.sqrt()
            }
        );
        assert_eq!(ErrorStats::of(&[]), ErrorStats::default());
    }
}

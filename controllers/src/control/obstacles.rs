//! The collision monitor of the supervisor (as Nav2's collision monitor): obstacles that the
//! vehicle's sensors report, held as boxes in a fixed array, and a check of the footprint along
//! the MPC's prediction followed by braking.
//!
//! ```text
//!   collision predicted  <=>  some point p of  z_0 .. z_H  (the MPC's 1 s prediction, or the
//!                             command held for 1 s where the solve was not usable)
//!                             and the straight braking run from z_H at the stop's deceleration
//!                             has  dist(p, box) < footprint_radius_m + margin_m
//! ```
//!
//! A box with a route planned round it ([`CollisionMonitor::mark_routed`]) is checked with no
//! margin: the footprint touching it.
//!
//! Only sensed obstacles are checked: the static map is the planner's matter (the reference
//! keeps clear of it), so a run without sensed obstacles is unchanged by the monitor.

use agv_runtime::setting::{non_negative, positive, BadSetting};

/// Most obstacles the monitor holds.
pub const MAX_OBSTACLES: usize = 8;

/// An axis-aligned box (m), an obstacle reported by the vehicle's sensors.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObstacleBox {
    /// Least x (m).
    pub x_min_m: f64,
    /// Least y (m).
    pub y_min_m: f64,
    /// Greatest x (m).
    pub x_max_m: f64,
    /// Greatest y (m).
    pub y_max_m: f64,
}

impl ObstacleBox {
    /// The box of centre `(x, y)` with half extents `hx`, `hy`.
    pub fn around(x: f64, y: f64, hx: f64, hy: f64) -> Self {
        Self {
            x_min_m: x - hx,
            y_min_m: y - hy,
            x_max_m: x + hx,
            y_max_m: y + hy,
        }
    }

    /// Distance of the point `(x, y)` from the box (0 inside).
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.x_min_m - x).max(x - self.x_max_m).max(0.0);
        let dy = (self.y_min_m - y).max(y - self.y_max_m).max(0.0);
        dx.hypot(dy)
    }

    /// Finite, and each least value at most the greatest.
    pub fn is_valid(&self) -> bool {
        let v = [self.x_min_m, self.y_min_m, self.x_max_m, self.y_max_m];
        v.iter().all(|x| x.is_finite())
            && self.x_min_m <= self.x_max_m
            && self.y_min_m <= self.y_max_m
    }
}

/// Why an obstacle was not taken.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ObstacleError {
    /// Not finite, or a least value above the greatest.
    #[error("obstacle box {0:?}: not finite, or a minimum above its maximum")]
    Invalid(ObstacleBox),
    /// [`MAX_OBSTACLES`] are held already.
    #[error("the collision monitor holds {MAX_OBSTACLES} obstacles already")]
    Full,
}

/// Settings of [`CollisionMonitor`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionMonitorSettings {
    /// Radius of the vehicle's footprint (m). Default 0.3.
    pub footprint_radius_m: f64,
    /// Clearance asked of the prediction from an obstacle not yet routed round (m): a stop is
    /// triggered when the prediction and its braking come closer than this. Default 0.35.
    pub margin_m: f64,
    /// Time the command is held for the check where the solve was not usable (s). Default 1.
    pub horizon_s: f64,
}

impl Default for CollisionMonitorSettings {
    fn default() -> Self {
        Self {
            footprint_radius_m: 0.3,
            margin_m: 0.35,
            horizon_s: 1.0,
        }
    }
}

impl CollisionMonitorSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("footprint_radius_m", self.footprint_radius_m)?;
        non_negative("margin_m", self.margin_m)?;
        positive("horizon_s", self.horizon_s)?;
        agv_runtime::setting::require(
            self.horizon_s <= 10.0,
            "horizon_s",
            self.horizon_s,
            "must be at most 10",
        )
    }
}

/// Step of the points checked along the braking run (m).
const BRAKE_STEP_M: f64 = 0.05;

/// The collision monitor; see the [module docs](self).
#[derive(Clone, Copy, Debug)]
pub struct CollisionMonitor {
    settings: CollisionMonitorSettings,
    boxes: [ObstacleBox; MAX_OBSTACLES],
    n: usize,
    /// The first `routed` boxes have a route planned round them
    /// ([`CollisionMonitor::mark_routed`]): their margin is 0.
    routed: usize,
}

impl CollisionMonitor {
    /// A monitor without obstacles.
    ///
    /// # Errors
    /// [`BadSetting`] for a bad setting.
    pub fn new(settings: CollisionMonitorSettings) -> Result<Self, BadSetting> {
        settings.validate()?;
        Ok(Self {
            settings,
            boxes: [ObstacleBox::default(); MAX_OBSTACLES],
            n: 0,
            routed: 0,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &CollisionMonitorSettings {
        &self.settings
    }

    /// Adds a sensed obstacle.
    ///
    /// # Errors
    /// [`ObstacleError`] for a box that is not valid or a full monitor.
    pub fn add(&mut self, b: ObstacleBox) -> Result<(), ObstacleError> {
        if !b.is_valid() {
            return Err(ObstacleError::Invalid(b));
        }
        if self.n == MAX_OBSTACLES {
            return Err(ObstacleError::Full);
        }
        self.boxes[self.n] = b;
        self.n += 1;
        Ok(())
    }

    /// Forgets every obstacle.
    pub fn clear(&mut self) {
        self.n = 0;
        self.routed = 0;
    }

    /// The obstacles held have a route planned round them: from now on only the footprint
    /// touching one of them is a collision (the route keeps the planner's inflation from them,
    /// which may be less than the margin where the vehicle stopped close to one).
    pub fn mark_routed(&mut self) {
        self.routed = self.n;
    }

    /// The obstacles held.
    pub fn obstacles(&self) -> &[ObstacleBox] {
        &self.boxes[..self.n]
    }

    /// Distance of the footprint at `(x, y)` from the nearest obstacle (m; infinite without
    /// one, negative when overlapping).
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        self.obstacles()
            .iter()
            .map(|b| b.distance(x, y))
            .fold(f64::INFINITY, f64::min)
            - self.settings.footprint_radius_m
    }

    fn hits(&self, x: f64, y: f64) -> bool {
        let r = self.settings.footprint_radius_m;
        self.obstacles().iter().enumerate().any(|(i, b)| {
            let margin = if i < self.routed {
                0.0
            } else {
                self.settings.margin_m
            };
            b.distance(x, y) - r < margin
        })
    }

    /// A collision is predicted along `states` (`z_0 .. z_H`, 3 per state) and the braking
    /// run at `decel_mps2` from the last state at speed `v_end` (m/s).
    ///
    /// # Allocation
    /// None.
    pub fn predicts(&self, states: &[f64], v_end: f64, decel_mps2: f64) -> bool {
        if self.n == 0 {
            return false;
        }
        let mut last = None;
        for z in states.chunks_exact(3) {
            if self.hits(z[0], z[1]) {
                return true;
            }
            last = Some([z[0], z[1], z[2]]);
        }
        let Some([x, y, th]) = last else {
            return false;
        };
        let v = v_end.max(0.0);
        let d = v * v / (2.0 * decel_mps2);
        let (s, c) = th.sin_cos();
        let steps = (d / BRAKE_STEP_M).ceil().min(1000.0) as usize;
        (1..=steps).any(|i| {
            let l = d * i as f64 / steps as f64;
            self.hits(x + l * c, y + l * s)
        })
    }

    /// [`CollisionMonitor::predicts`] for the command `(v, omega)` held from `pose` for
    /// [`CollisionMonitorSettings::horizon_s`] (unicycle, steps of 0.05 s), then braking.
    ///
    /// # Allocation
    /// None.
    pub fn predicts_held(&self, pose: [f64; 3], command: [f64; 2], decel_mps2: f64) -> bool {
        if self.n == 0 {
            return false;
        }
        const STEPS: usize = 200;
        let dt = 0.05;
        let n = ((self.settings.horizon_s / dt).round() as usize).min(STEPS);
        let [mut x, mut y, mut th] = pose;
        if self.hits(x, y) {
            return true;
        }
        for _ in 0..n {
            x += command[0] * th.cos() * dt;
            y += command[0] * th.sin() * dt;
            th += command[1] * dt;
            if self.hits(x, y) {
                return true;
            }
        }
        self.predicts(&[x, y, th], command[0], decel_mps2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_ahead_is_predicted_one_beside_the_path_is_not() {
        let mut m = CollisionMonitor::new(CollisionMonitorSettings::default()).unwrap();
        let line: Vec<f64> = (0..=20).flat_map(|i| [0.02 * i as f64, 0.0, 0.0]).collect();
        assert!(!m.predicts(&line, 0.4, 0.35), "no obstacle");
        // 0.4 m of prediction, 0.23 m of braking, 0.65 m of footprint and margin: 1.28 m.
        m.add(ObstacleBox::around(1.35, 0.0, 0.1, 0.1)).unwrap();
        assert!(m.predicts(&line, 0.4, 0.35));
        m.clear();
        m.add(ObstacleBox::around(1.45, 0.0, 0.1, 0.1)).unwrap();
        assert!(!m.predicts(&line, 0.4, 0.35));
        assert!(!m.predicts(&line, 0.0, 0.35), "at rest nothing is ahead");
        m.clear();
        m.add(ObstacleBox::around(0.5, 0.8, 0.1, 0.1)).unwrap();
        assert!(!m.predicts(&line, 0.4, 0.35), "beside the path");
        assert!(m.predicts_held([0.0, 0.0, 1.2], [0.4, 0.0], 0.35));
        assert!((m.clearance(0.5, 0.0) - 0.4).abs() < 1e-12);
    }

    #[test]
    fn bad_boxes_and_a_full_monitor_are_refused() {
        let mut m = CollisionMonitor::new(CollisionMonitorSettings::default()).unwrap();
        let bad = ObstacleBox::around(f64::NAN, 0.0, 0.1, 0.1);
        assert!(matches!(m.add(bad), Err(ObstacleError::Invalid(_))));
        let flipped = ObstacleBox::around(0.0, 0.0, -1.0, 0.1);
        assert!(m.add(flipped).is_err());
        for _ in 0..MAX_OBSTACLES {
            m.add(ObstacleBox::around(0.0, 0.0, 0.1, 0.1)).unwrap();
        }
        assert_eq!(
            m.add(ObstacleBox::around(0.0, 0.0, 0.1, 0.1)),
            Err(ObstacleError::Full)
        );
        assert!(CollisionMonitor::new(CollisionMonitorSettings {
            margin_m: -1.0,
            ..CollisionMonitorSettings::default()
        })
        .is_err());
    }
}

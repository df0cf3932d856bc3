//! The 20 Hz tracking controller's contract ([`Tracker`], [`TrackCommand`]) and the last guard
//! every tracker applies to its command ([`project_command`], onto `equ:constraint_new`).

use crate::planning::velocity::Trajectory;
use agv_runtime::limits::KinematicLimits;

/// How a command came about: the controller's one status, from the tracker to the C ABI.
/// A solve's own outcome is [`agv_runtime::solver::SolveStatus`]; this says what the
/// controller made of it.
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CommandStatus {
    /// The solve's inputs were applied: an optimum, or an iterate stopped by its budget that
    /// lies in the input set (`SolveStatus::in_input_set`).
    #[default]
    Solved = 0,
    /// The solve was not usable: the last good plan's stage covering the time (or a stop).
    Fallback = 1,
    /// The pose was invalid, stale or not finite: the last good plan's stage (or a stop).
    PoseRejected = 2,
    /// No reference has been set: a stop.
    NoReference = 3,
}

impl CommandStatus {
    /// True unless the command was made without a pose (rejected, or no reference).
    pub const fn pose_used(self) -> bool {
        matches!(self, CommandStatus::Solved | CommandStatus::Fallback)
    }

    /// True when the MPC solved on a pose and its solve was not usable (a pose rejected is
    /// the pose timeout's matter, not a failure of the MPC).
    pub const fn solve_failed(self) -> bool {
        matches!(self, CommandStatus::Fallback)
    }
}

/// One command of a tracking controller.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackCommand {
    /// Linear velocity (m/s).
    pub v: f64,
    /// Angular velocity (rad/s).
    pub w: f64,
    /// How it came about.
    pub status: CommandStatus,
    /// The last-guard projection ([`project_command`]) changed the command.
    pub projected: bool,
}

/// A 20 Hz tracking controller, tick-driven: time and the measured pose in, a command out.
pub trait Tracker {
    /// The command at time `t` (s) for the measured pose `[x, y, theta]`.
    fn tick(&mut self, t: f64, pose: &[f64; 3]) -> TrackCommand;
    /// Forgets all state (plans, integrators, counters), keeping the reference.
    fn reset(&mut self);
    /// The reference being tracked.
    fn trajectory(&self) -> &Trajectory;
    /// Number of fallback commands since construction or reset.
    fn fallbacks(&self) -> usize {
        0
    }
}

/// Projects `(v, w)` onto the limit set: the speed and turn-rate box, then, if the diamond
/// `|v| + k_vw |w| <= v_lim` is broken, the Euclidean projection onto its edge (kept in the
/// box). A non-finite input gives a stop (`v` = 0 clamped into the box, `w` = 0).
///
/// # Allocation
/// None.
pub fn project_command(limits: &KinematicLimits, v: f64, w: f64) -> [f64; 2] {
    let l = limits;
    if !(v.is_finite() && w.is_finite()) {
        return [0.0f64.clamp(l.v_min.min(l.v_max), l.v_max), 0.0];
    }
    let v = v.clamp(l.v_min.min(l.v_max), l.v_max);
    let w = w.clamp(-l.w_max, l.w_max);
    let (sv, sw) = (v.signum(), w.signum());
    let (mut p, mut q) = (v.abs(), w.abs());
    if p + l.k_vw * q > l.v_lim {
        let d = (p + l.k_vw * q - l.v_lim) / (1.0 + l.k_vw * l.k_vw);
        p = (p - d).max(0.0);
        q = (q - l.k_vw * d).max(0.0);
        if p + l.k_vw * q > l.v_lim {
            if l.k_vw > 0.0 {
                q = ((l.v_lim - p) / l.k_vw).max(0.0);
            }
            if p + l.k_vw * q > l.v_lim {
                p = l.v_lim.max(0.0);
                q = 0.0;
            }
        }
    }
    [sv * p, sw * q]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_lands_in_the_limit_set() {
        let l = KinematicLimits::default();
        for (v, w) in [
            (0.5, 0.5),
            (0.4, 0.3),
            (-1.0, -2.0),
            (0.2, -0.39),
            (f64::NAN, 0.1),
            (0.3, f64::INFINITY),
            (0.1, 0.1),
        ] {
            let [pv, pw] = project_command(&l, v, w);
            assert!(l.contains(pv, pw, 1e-12), "({v}, {w}) -> ({pv}, {pw})");
        }
        assert_eq!(project_command(&l, 0.1, 0.1), [0.1, 0.1]);
        // The diamond edge: (0.4, 0.3) -> nearest point of v + 0.8 w = 0.6 in the box.
        let [pv, pw] = project_command(&l, 0.4, 0.3);
        assert!((pv + 0.8 * pw - 0.6).abs() < 1e-12 && pv <= 0.4);
    }
}

//! Watching a hierarchy run tick by tick: [`TickView`] is what an observer (a recorder, a live
//! view) is shown after each 20 Hz tick of [`run_hierarchy_observed`] and
//! [`run_with_faults_observed`]. Nothing here knows how it is shown.
//!
//! [`run_hierarchy_observed`]: crate::hierarchy::run_hierarchy_observed
//! [`run_with_faults_observed`]: crate::faults::run_with_faults_observed

use crate::hierarchy::{Hierarchy, TickReport};

/// One 20 Hz tick as an observer sees it, after the tick ran.
pub struct TickView<'a> {
    /// The tick's index from 0.
    pub k: usize,
    /// Time at the tick's start (s, the reference's clock).
    pub t: f64,
    /// The reference's first time (s): `t - t0` is the time since the run's start.
    pub t0: f64,
    /// What the tick did.
    pub report: &'a TickReport,
    /// The hierarchy after the tick: the controller (its MPC's prediction and window, the
    /// RESO, the supervisor's transitions of this tick), the plant and the faults.
    pub hierarchy: &'a Hierarchy,
}

/// An observer of a run: called once per tick.
pub type Observer<'o> = &'o mut dyn FnMut(&TickView<'_>);

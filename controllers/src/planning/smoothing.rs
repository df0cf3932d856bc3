//! MPC-based improved path planning: Algorithm 1 of the paper (`equ:delta_t`, `equ:T`,
//! `equ:MPC`, `equ:model_trajectory`, `equ:cost`) on the generated condensed solvers, plus
//! what a vehicle on a real map needs: corridor constraints that keep the smoothed path in
//! free space.
//!
//! Windows follow `../shared/anchors/smoothing.py`: references `r_k = (x_k, y_k, theta_k)` with
//! `theta_k` the direction of segment `k -> k+1` (unwrapped; the last repeats), steps
//! `dt_k = |r_{k+1} - r_k| / v_c`, `u_ref = (v_c, 0)`; window `k` has horizon
//! `H_k = min(H, N - 1 - k)`, keeps its first `H_u` states (all of them in the last window),
//! and the next window starts from the last state kept. A window shorter than the solver's
//! fixed horizon is padded with zero-length steps whose state and increment weights are zero
//! and whose inputs rest at `u_ref`, so its objective equals the shorter window's.

use super::map::{Cell, InflatedGrid};
use crate::solvers::{
    paper_input_set, realtime_dual_settings, UnicycleCorridorDual20, UnicycleDual20,
};
use agv_runtime::nmpc::{Nmpc, NmpcSettings};
use agv_runtime::setting::{at_least_one, positive, require, BadSetting};
use agv_runtime::solver::{LtvQp, SetupError, SolveInfo, SolveStatus, WarmStart};

/// Settings of Algorithm 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingSettings {
    /// Constant reference speed `v_c` (m/s). Paper: 0.4.
    pub v_c: f64,
    /// Update horizon `H_u` (the planning horizon `H` is the solver's, 20). Paper: 10.
    pub update_horizon: usize,
    /// Largest half-size of a corridor box (m).
    pub corridor_max_half_m: f64,
    /// SQP iterations per window.
    pub max_sqp_iter: usize,
    /// [`smooth_free`]: start each window's SQP from the previous window's inputs shifted by
    /// `H_u` (the windows overlap by `H - H_u` stages) instead of from `u_ref`. Default true.
    /// [`smooth_on_map`] always starts from `u_ref`: on the paper map's 20 seeded pairs the
    /// warm start cost its ADMM 18 % more iterations (443 805 against 375 045) for the same
    /// 20 smoothed paths.
    pub warm_start: bool,
}

impl SmoothingSettings {
    /// Checks the fields.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        positive("v_c", self.v_c)?;
        require(
            self.update_horizon >= 1 && self.update_horizon < H,
            "update_horizon",
            self.update_horizon as f64,
            "must satisfy 1 <= H_u < H = 20",
        )?;
        positive("corridor_max_half_m", self.corridor_max_half_m)?;
        at_least_one("max_sqp_iter", self.max_sqp_iter)
    }
}

impl Default for SmoothingSettings {
    fn default() -> Self {
        Self {
            v_c: 0.4,
            update_horizon: 10,
            corridor_max_half_m: 1.0,
            max_sqp_iter: 20,
            warm_start: true,
        }
    }
}

/// Distance (m) within which two consecutive waypoints coincide
/// ([`SmoothingError::DuplicateWaypoint`]): a reader that drops repeated points drops those.
pub const COINCIDENT_M: f64 = 1e-12;

/// Why smoothing could not run.
#[derive(Debug, thiserror::Error)]
pub enum SmoothingError {
    /// Fewer than two waypoints, or a non-finite one.
    #[error("the path needs at least 2 finite waypoints ({0})")]
    BadPath(String),
    /// Two consecutive waypoints coincide (within [`COINCIDENT_M`]): `dt_k = 0` would make the
    /// reference timing singular.
    #[error("waypoints {0} and {1} coincide")]
    DuplicateWaypoint(usize, usize),
    /// A setting is out of range.
    #[error("smoothing: {0}")]
    Setting(#[from] BadSetting),
    /// The solver could not be set up.
    #[error("solver setup failed: {0}")]
    Setup(#[from] SetupError),
}

/// How smoothing ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SmoothStatus {
    /// Every window solved; the path is smoothed (and, with a map, collision-free).
    Smoothed,
    /// Some window did not converge within its cap; its best iterate was used.
    SmoothedWithUnconvergedWindows,
    /// No collision-free smoothing was found: the original path is returned.
    OriginalKept,
}

impl SmoothStatus {
    /// Lower-case name, as printed in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SmoothStatus::Smoothed => "smoothed",
            SmoothStatus::SmoothedWithUnconvergedWindows => "smoothed_unconverged_windows",
            SmoothStatus::OriginalKept => "original_kept",
        }
    }
}

/// A smoothed path.
#[derive(Clone, Debug)]
pub struct SmoothedPath {
    /// States `r*_0..r*_{N-1}` (x, y, theta).
    pub states: Vec<[f64; 3]>,
    /// Inputs applied between them (N - 1).
    pub inputs: Vec<[f64; 2]>,
    /// The NMPC objective of every window, in the anchors' convention.
    pub window_objectives: Vec<f64>,
    /// SQP iterations of every window.
    pub window_sqp_iterations: Vec<usize>,
    /// QP iterations of every window (over all its SQP iterations).
    pub window_qp_iterations: Vec<usize>,
    /// Outcome.
    pub status: SmoothStatus,
}

impl SmoothedPath {
    /// Sum of the window objectives.
    pub fn objective_sum(&self) -> f64 {
        self.window_objectives.iter().sum()
    }
}

/// The references and steps of `path_reference` in the anchors.
///
/// # Errors
/// [`SmoothingError`] for fewer than 2 or non-finite waypoints, or coinciding ones.
pub fn path_reference(
    path: &[[f64; 2]],
    v_c: f64,
) -> Result<(Vec<[f64; 3]>, Vec<f64>), SmoothingError> {
    if path.len() < 2 {
        return Err(SmoothingError::BadPath(format!("{} given", path.len())));
    }
    if let Some(i) = path
        .iter()
        .position(|p| !p[0].is_finite() || !p[1].is_finite())
    {
        return Err(SmoothingError::BadPath(format!(
            "waypoint {i} is not finite"
        )));
    }
    positive("v_c", v_c)?;
    let n = path.len();
    let mut th = Vec::with_capacity(n);
    let mut dt = Vec::with_capacity(n - 1);
    for k in 0..n - 1 {
        let (dx, dy) = (path[k + 1][0] - path[k][0], path[k + 1][1] - path[k][1]);
        let d = dx.hypot(dy);
        if d <= COINCIDENT_M {
            return Err(SmoothingError::DuplicateWaypoint(k, k + 1));
        }
        th.push(dy.atan2(dx));
        dt.push(d / v_c);
    }
    th.push(th[n - 2]);
    for k in 1..n {
        // np.unwrap: keep consecutive differences within (-pi, pi].
        let mut d = th[k] - th[k - 1];
        while d > std::f64::consts::PI {
            d -= 2.0 * std::f64::consts::PI;
        }
        while d < -std::f64::consts::PI {
            d += 2.0 * std::f64::consts::PI;
        }
        th[k] = th[k - 1] + d;
    }
    Ok((
        path.iter().zip(th).map(|(p, t)| [p[0], p[1], t]).collect(),
        dt,
    ))
}

const H: usize = UnicycleDual20::HORIZON;

const OBJ_TOL: f64 = 1e-10;

/// A convex free region per waypoint: an axis-aligned box of free inflated-grid cells grown
/// from the waypoint's cell, as `[x_min, x_max, y_min, y_max]` of the cell centres the path
/// may occupy.
pub fn corridor_box(grid: &InflatedGrid, x: f64, y: f64, max_half_m: f64) -> Option<[f64; 4]> {
    let g = grid.grid();
    let c = g.world_to_cell(x, y)?;
    if !grid.is_free(c) {
        return None;
    }
    let res = g.resolution_m();
    let max_cells = (max_half_m / res).floor().max(0.0) as usize;
    let (mut c0, mut c1, mut r0, mut r1) = (c.col, c.col, c.row, c.row);
    let free_col =
        |col: usize, r0: usize, r1: usize| (r0..=r1).all(|row| grid.is_free(Cell { col, row }));
    let free_row =
        |row: usize, c0: usize, c1: usize| (c0..=c1).all(|col| grid.is_free(Cell { col, row }));
    let mut grew = true;
    while grew {
        grew = false;
        if c.col - c0 < max_cells && c0 > 0 && free_col(c0 - 1, r0, r1) {
            c0 -= 1;
            grew = true;
        }
        if c1 - c.col < max_cells && c1 + 1 < g.width() && free_col(c1 + 1, r0, r1) {
            c1 += 1;
            grew = true;
        }
        if c.row - r0 < max_cells && r0 > 0 && free_row(r0 - 1, c0, c1) {
            r0 -= 1;
            grew = true;
        }
        if r1 - c.row < max_cells && r1 + 1 < g.height() && free_row(r1 + 1, c0, c1) {
            r1 += 1;
            grew = true;
        }
    }
    let lo = g.cell_center(Cell { col: c0, row: r0 });
    let hi = g.cell_center(Cell { col: c1, row: r1 });
    // One cell of margin, but never closer to the waypoint than a small play `w`: a box that
    // pins a coordinate of the state exactly (a free band narrower than two cells) makes the
    // linearised window an equality in that coordinate, infeasible by rounding (a heading of
    // pi moves y by dt sin(pi) v = 1e-17 v). The play is a fiftieth of a cell, far inside the
    // inflation band; the dense collision check of the result has the last word.
    let m = res;
    let w = 0.02 * res;
    let (bx0, bx1) = (lo[0].min(hi[0]), lo[0].max(hi[0]));
    let (by0, by1) = (lo[1].min(hi[1]), lo[1].max(hi[1]));
    Some([
        (bx0 + m).min(x - w),
        (bx1 - m).max(x + w),
        (by0 + m).min(y - w),
        (by1 - m).max(y + w),
    ])
}

fn debug_window(k: usize, f: f64, what: &str, info: &SolveInfo) {
    if std::env::var_os("AGV_DEBUG_SMOOTH").is_some() {
        eprintln!("window at {k} (time scale {f}) {what}: {info:?}");
    }
}

/// Time scales a corridor window is retried at when its QP is infeasible: the reference runs
/// at `v_c` times each (the same waypoints, longer steps), so that a vehicle slowed at a
/// corner by the turn-rate limits keeps up with the time-indexed waypoints and stays in
/// their corridors. The kept states are geometry: the velocity planner times the path afresh.
const WINDOW_SLOWDOWNS: [f64; 4] = [1.0, 0.75, 0.5, 0.35];

/// What [`run_windows`] smooths, and how.
struct WindowRun<'a> {
    /// The reference waypoints.
    refs: &'a [[f64; 3]],
    /// The step of each waypoint to the next (s).
    dt: &'a [f64],
    settings: &'a SmoothingSettings,
    /// Each window starts from the previous one's shifted inputs.
    warm_start: bool,
    /// An infeasible window is solved again at the time scales of [`WINDOW_SLOWDOWNS`].
    retry_slower: bool,
    /// The run ends, returning `None`, at the first window that does not converge.
    stop_unconverged: bool,
}

/// Runs Algorithm 1 over any unicycle NMPC whose QP has horizon 20. `set_corridor(nmpc, k,
/// hk, on)` bounds the predicted states of the window at waypoint `k` (or lifts the bounds;
/// the solver must then take state rows); with `retry_slower` a window whose QP is
/// infeasible is solved again, linearised about its corridor-free solution, at the time
/// scales of [`WINDOW_SLOWDOWNS`]. `after_window` sees every solve with corridors. With
/// `stop_unconverged` the run ends, returning `None`, at the first window that does not end
/// [`SolveStatus::Solved`].
fn run_windows<S: LtvQp<3, 2, Real = f64>>(
    nmpc: &mut Nmpc<S>,
    run: WindowRun<'_>,
    mut set_corridor: impl FnMut(&mut Nmpc<S>, usize, usize, bool) -> Result<(), SetupError>,
    mut after_window: impl FnMut(&Nmpc<S>, &SolveInfo),
) -> Result<Option<SmoothedPath>, SmoothingError> {
    let WindowRun {
        refs: refs_all,
        dt: dt_all,
        settings,
        warm_start,
        retry_slower,
        stop_unconverged,
    } = run;
    let n = refs_all.len();
    let hu = settings.update_horizon;
    let mut states = vec![refs_all[0]];
    let mut inputs = Vec::with_capacity(n - 1);
    let mut objectives = Vec::new();
    let mut sqp = Vec::new();
    let mut qpit = Vec::new();
    let mut all_ok = true;
    let (mut k, mut z) = (0usize, refs_all[0]);
    let u_ref: Vec<f64> = (0..H).flat_map(|_| [settings.v_c, 0.0]).collect();
    let mut refs = vec![0.0; 3 * H];
    let mut dt = vec![0.0; H];
    // Each window after the first starts from the previous one's inputs shifted by the
    // stages kept (the windows overlap by H - H_u stages), the new tail at u_ref.
    let mut guess = u_ref.clone();
    let mut u_win = u_ref.clone();
    let mut have_guess = false;
    let (mut qs, mut rs, mut ss) = (vec![1.0; H], vec![1.0; H], vec![1.0; H - 1]);
    while k < n - 1 {
        let hk = H.min(n - 1 - k);
        for i in 0..H {
            let src = refs_all[(k + 1 + i).min(k + hk)];
            refs[3 * i..3 * i + 3].copy_from_slice(&src);
            dt[i] = if i < hk { dt_all[k + i] } else { 0.0 };
            qs[i] = if i < hk { 1.0 } else { 0.0 };
            if i + 1 < H {
                ss[i] = if i + 1 < hk { 1.0 } else { 0.0 };
            }
            rs[i] = 1.0;
        }
        nmpc.qp_mut().set_stage_scales(&qs, &rs, &ss)?;
        set_corridor(nmpc, k, hk, true)?;
        let start = if have_guess && warm_start {
            WarmStart::Given(&guess)
        } else {
            WarmStart::Cold
        };
        let mut info = nmpc.solve(&z, &refs, &u_win, &dt, None, start);
        debug_window(k, 1.0, "", &info);
        after_window(nmpc, &info);
        if retry_slower && info.status == SolveStatus::Infeasible {
            // The linearisation about the start (a straight line, at a corner) may leave the
            // QP infeasible though the window is not: linearise about the corridor-free
            // solution instead, and where that fails too, slow the reference down.
            for &f in &WINDOW_SLOWDOWNS {
                for i in 0..H {
                    dt[i] = if i < hk { dt_all[k + i] / f } else { 0.0 };
                    u_win[2 * i] = settings.v_c * f;
                }
                set_corridor(nmpc, k, hk, false)?;
                let free = nmpc.solve(&z, &refs, &u_win, &dt, None, WarmStart::Cold);
                debug_window(k, f, "without corridors", &free);
                set_corridor(nmpc, k, hk, true)?;
                let start = if free.status == SolveStatus::NumericalError {
                    WarmStart::Cold
                } else {
                    WarmStart::Previous
                };
                info = nmpc.solve(&z, &refs, &u_win, &dt, None, start);
                debug_window(k, f, "from it", &info);
                after_window(nmpc, &info);
                if info.status != SolveStatus::Infeasible {
                    break;
                }
            }
            for i in 0..H {
                dt[i] = if i < hk { dt_all[k + i] } else { 0.0 };
            }
            u_win.copy_from_slice(&u_ref);
        }
        all_ok &= info.status == SolveStatus::Solved;
        if stop_unconverged && !all_ok {
            return Ok(None);
        }
        objectives.push(info.objective);
        sqp.push(info.iterations);
        qpit.push(info.qp_iterations);
        let last = k + hk == n - 1;
        let keep = if last { hk } else { hu.min(hk) };
        let zs = nmpc.states();
        let us = nmpc.inputs();
        for i in 0..keep {
            states.push([zs[3 * (i + 1)], zs[3 * (i + 1) + 1], zs[3 * (i + 1) + 2]]);
            inputs.push([us[2 * i], us[2 * i + 1]]);
        }
        guess[..2 * (H - keep)].copy_from_slice(&us[2 * keep..]);
        guess[2 * (H - keep)..].copy_from_slice(&u_ref[2 * (H - keep)..]);
        have_guess = info.status != SolveStatus::NumericalError;
        z = *states.last().expect("non-empty");
        k += keep;
    }
    Ok(Some(SmoothedPath {
        states,
        inputs,
        window_objectives: objectives,
        window_sqp_iterations: sqp,
        window_qp_iterations: qpit,
        status: if all_ok {
            SmoothStatus::Smoothed
        } else {
            SmoothStatus::SmoothedWithUnconvergedWindows
        },
    }))
}

/// Algorithm 1 without a map, every window solved to convergence by exact-Hessian SQP on
/// the active-set QP solver (a KKT point of every QP to rounding; this is what reproduces
/// IPOPT), each window warm-started from the previous one (see
/// [`SmoothingSettings::warm_start`]).
///
/// # Errors
/// [`SmoothingError`] for a bad path or settings.
pub fn smooth_free(
    path: &[[f64; 2]],
    settings: &SmoothingSettings,
) -> Result<SmoothedPath, SmoothingError> {
    settings.validate()?;
    let (refs, dt) = path_reference(path, settings.v_c)?;
    let qp = UnicycleDual20::new(
        UnicycleDual20::default_weights(),
        &paper_input_set(H),
        realtime_dual_settings(),
    )?;
    let mut nmpc = Nmpc::new(
        qp,
        NmpcSettings {
            max_sqp_iter: settings.max_sqp_iter,
            step_tol: 1e-8,
            obj_tol: OBJ_TOL,
            exact_hessian: true,
            ..NmpcSettings::default()
        },
    )?;
    let run = WindowRun {
        refs: &refs,
        dt: &dt,
        settings,
        warm_start: settings.warm_start,
        retry_slower: false,
        stop_unconverged: false,
    };
    run_windows(&mut nmpc, run, |_, _, _, _| Ok(()), |_, _| {}).map(|s| s.expect("runs to the end"))
}

/// Algorithm 1 with corridor constraints from the inflated grid (the dual active set with 4
/// state rows per stage), followed by a dense collision check of the result. Where a waypoint has no free
/// corridor or the smoothed path still collides, the original path is returned with
/// [`SmoothStatus::OriginalKept`].
///
/// The whole path is smoothed at `v_c`, else (some window did not converge) at 0.75 `v_c`, else
/// at 0.5 `v_c`; the first attempt whose every window converged is returned, else the first
/// collision-free one. An attempt stops at its first unconverged window, and runs again to
/// its end only when no attempt converged everywhere.
///
/// # Errors
/// [`SmoothingError`] for a bad path or settings.
pub fn smooth_on_map(
    path: &[[f64; 2]],
    grid: &InflatedGrid,
    settings: &SmoothingSettings,
) -> Result<SmoothedPath, SmoothingError> {
    smooth_on_map_observed(path, grid, settings, &mut |_, _| {})
}

/// [`smooth_on_map`], calling `observe` after every solve of a corridor window (the first and
/// any retry, in every attempt that ran it) with its solver (holding the QP of the last SQP iteration:
/// [`agv_runtime::solver::QpSolver::dense_qp`] exports it) and what the NMPC reported: for
/// tests and the solvers' benchmarks.
///
/// # Errors
/// As [`smooth_on_map`].
pub fn smooth_on_map_observed(
    path: &[[f64; 2]],
    grid: &InflatedGrid,
    settings: &SmoothingSettings,
    observe: &mut dyn FnMut(&UnicycleCorridorDual20, &SolveInfo),
) -> Result<SmoothedPath, SmoothingError> {
    settings.validate()?;
    // With v_c at the speed limit the simulated vehicle lags the time-indexed waypoints at
    // corners and leaves their corridors (the windows become infeasible); a slower reference
    // keeps up. The geometry is what is kept: the velocity planner times the path afresh.
    // The first attempt whose every window converged is taken; else the first collision-free
    // one; else the original path.
    const SLOWER: [f64; 3] = [1.0, 0.75, 0.5];
    let mut at = |f: f64, stop_unconverged: bool| {
        let set = SmoothingSettings {
            v_c: settings.v_c * f,
            ..*settings
        };
        smooth_on_map_at(path, grid, &set, observe, stop_unconverged)
    };
    // An attempt stops at its first unconverged window: it can no longer be taken as it is,
    // and on a long path the rest of it would cost as much as the slower attempt that is
    // taken (one window anywhere used to double the cost of the whole path). `None`: stopped.
    let mut ended: [Option<SmoothedPath>; 3] = [None, None, None];
    for (e, &f) in ended.iter_mut().zip(&SLOWER) {
        match at(f, true)? {
            Some(s) if s.status == SmoothStatus::Smoothed => return Ok(s),
            s => *e = s,
        }
    }
    // No attempt converged in every window: the stopped ones run to their end (the same
    // deterministic solves), in order, until one is collision-free.
    let mut first = None;
    for (e, &f) in ended.into_iter().zip(&SLOWER) {
        let s = match e {
            Some(s) => s,
            None => at(f, false)?.expect("runs to the end"),
        };
        if s.status != SmoothStatus::OriginalKept {
            return Ok(s);
        }
        first.get_or_insert(s);
    }
    Ok(first.expect("three attempts"))
}

/// One attempt of [`smooth_on_map_observed`] at `settings.v_c`; `None` when
/// `stop_unconverged` stopped it at an unconverged window.
fn smooth_on_map_at(
    path: &[[f64; 2]],
    grid: &InflatedGrid,
    settings: &SmoothingSettings,
    observe: &mut dyn FnMut(&UnicycleCorridorDual20, &SolveInfo),
    stop_unconverged: bool,
) -> Result<Option<SmoothedPath>, SmoothingError> {
    let (refs, dt) = path_reference(path, settings.v_c)?;
    let original = || SmoothedPath {
        states: refs.clone(),
        inputs: dt.iter().map(|_| [settings.v_c, 0.0]).collect(),
        window_objectives: Vec::new(),
        window_sqp_iterations: Vec::new(),
        window_qp_iterations: Vec::new(),
        status: SmoothStatus::OriginalKept,
    };
    let mut boxes = Vec::with_capacity(refs.len());
    for r in &refs {
        match corridor_box(grid, r[0], r[1], settings.corridor_max_half_m) {
            Some(b) => boxes.push(b),
            None => {
                if std::env::var_os("AGV_DEBUG_SMOOTH").is_some() {
                    eprintln!("no corridor at ({}, {})", r[0], r[1]);
                }
                return Ok(Some(original()));
            }
        }
    }
    // The corridor windows on the dual active set: exact QP solves, so the Gauss-Newton SQP
    // converges in every window.
    let qp = UnicycleCorridorDual20::new(
        UnicycleCorridorDual20::default_weights(),
        &paper_input_set(H),
        realtime_dual_settings(),
    )?;
    // Full Gauss-Newton steps: a line search on the cost alone would stop short of the
    // corridor the QP step restores (the state rows are not in that merit function).
    let mut nmpc = Nmpc::new(
        qp,
        NmpcSettings {
            max_sqp_iter: settings.max_sqp_iter,
            step_tol: 1e-6,
            line_search: false,
            ..NmpcSettings::default()
        },
    )?;
    let rows = [[
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
    ]; H];
    let mut bounds = [[f64::INFINITY; 4]; H];
    let run = WindowRun {
        refs: &refs,
        dt: &dt,
        settings,
        warm_start: true,
        retry_slower: true,
        stop_unconverged,
    };
    let out = run_windows(
        &mut nmpc,
        run,
        |nm, k, hk, on| {
            for (i, b) in bounds.iter_mut().enumerate() {
                *b = if i < hk && on {
                    let bx = boxes[k + 1 + i];
                    [bx[1], -bx[0], bx[3], -bx[2]]
                } else {
                    [f64::INFINITY; 4]
                };
            }
            nm.qp_mut().set_state_rows(&rows, &bounds)
        },
        |nm, info| observe(nm.qp(), info),
    )?;
    let Some(out) = out else {
        return Ok(None);
    };
    let xy: Vec<[f64; 2]> = out.states.iter().map(|s| [s[0], s[1]]).collect();
    let check = grid.check_polyline(&xy);
    if !check.is_collision_free() {
        if std::env::var_os("AGV_DEBUG_SMOOTH").is_some() {
            let worst = out
                .states
                .iter()
                .zip(&boxes)
                .map(|(s, b)| {
                    (b[0] - s[0])
                        .max(s[0] - b[1])
                        .max(b[2] - s[1])
                        .max(s[1] - b[3])
                })
                .fold(f64::NEG_INFINITY, f64::max);
            eprintln!(
                "collision at {:?}; largest box violation {worst:.4} m; status {:?}",
                check.first_collision, out.status
            );
        }
        return Ok(Some(original()));
    }
    Ok(Some(out))
}

/// Largest distance from any point of `path` to the polyline `poly` (m). Exact, in about
/// `O((n + m) k)` for `n` points, `m` segments and `k` distinct segments near each point (it
/// was the `O(n m)` double loop, minutes at 100 000 waypoints). A segment that repeats an
/// earlier one exactly (a tour driving the same loop again) is searched once: it is at the
/// same distance.
pub fn max_deviation(path: &[[f64; 2]], poly: &[[f64; 2]]) -> f64 {
    match poly {
        [] => return 0.0,
        [q] => {
            return path
                .iter()
                .map(|p| (p[0] - q[0]).hypot(p[1] - q[1]))
                .fold(0.0, f64::max)
        }
        _ => {}
    }
    // The segments in a uniform grid of cells (each segment in every cell its bounding box
    // covers); a point searches rings of cells outwards until the nearest segment found is
    // closer than any unsearched cell can be. Near-linear in the sizes, exact. Exact repeats
    // are left out: k copies of a loop would put k copies of each segment in every cell.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut total = 0.0;
    let mut seen = std::collections::HashSet::with_capacity(poly.len());
    let mut distinct: Vec<u32> = Vec::with_capacity(poly.len() - 1);
    for (n, s) in poly.windows(2).enumerate() {
        for q in s {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let bits = [s[0][0], s[0][1], s[1][0], s[1][1]].map(f64::to_bits);
        if seen.insert(bits) {
            distinct.push(n as u32);
            total += (s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1]);
        }
    }
    if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
        return f64::NAN;
    }
    let segments = distinct.len();
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    // About two segments' length per cell, and at most ~4 segments' worth of cells per side.
    let cell = (2.0 * total / segments as f64)
        .max(extent / (4.0 * segments as f64).sqrt().max(1.0))
        .max(1e-9);
    let dims = [
        ((hi[0] - lo[0]) / cell) as usize + 1,
        ((hi[1] - lo[1]) / cell) as usize + 1,
    ];
    let index = |x: f64, k: usize| (((x - lo[k]) / cell).max(0.0) as usize).min(dims[k] - 1);
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1]];
    for &n in &distinct {
        let s = [poly[n as usize], poly[n as usize + 1]];
        let (x0, x1) = (
            index(s[0][0].min(s[1][0]), 0),
            index(s[0][0].max(s[1][0]), 0),
        );
        let (y0, y1) = (
            index(s[0][1].min(s[1][1]), 1),
            index(s[0][1].max(s[1][1]), 1),
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                cells[y * dims[0] + x].push(n);
            }
        }
    }
    let distance = |p: &[f64; 2], n: usize| {
        let (a, b) = (poly[n], poly[n + 1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let l2 = (ab[0] * ab[0] + ab[1] * ab[1]).max(1e-30);
        let t = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0);
        (p[0] - a[0] - t * ab[0]).hypot(p[1] - a[1] - t * ab[1])
    };
    let rings = dims[0].max(dims[1]);
    let mut worst = 0.0f64;
    for p in path {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return f64::NAN;
        }
        // A point outside the grid starts from the nearest cell (the bound below only grows
        // for it).
        let (cx, cy) = (index(p[0], 0), index(p[1], 1));
        let mut best = f64::INFINITY;
        for r in 0..=rings {
            let (xa, xb) = (cx.saturating_sub(r), (cx + r).min(dims[0] - 1));
            let (ya, yb) = (cy.saturating_sub(r), (cy + r).min(dims[1] - 1));
            for y in ya..=yb {
                for x in xa..=xb {
                    // Only the ring's border (the inside was searched before).
                    let on_ring = x + r == cx || x == cx + r || y + r == cy || y == cy + r;
                    if !on_ring {
                        continue;
                    }
                    for &n in &cells[y * dims[0] + x] {
                        best = best.min(distance(p, n as usize));
                    }
                }
            }
            // Every segment not yet seen lies in cells at ring r + 1 or beyond: at least
            // r cells away from p's cell.
            if best <= r as f64 * cell {
                break;
            }
        }
        worst = worst.max(best);
    }
    worst
}

/// The anchors' rough path (../shared/anchors/common.py `rough_path`): 201 waypoints on a
/// 0.05 m grid, 60 east, 4 north-east, 60 north, 76 west.
pub fn anchor_rough_path() -> Vec<[f64; 2]> {
    let mut moves = vec![(1, 0); 60];
    moves.extend(vec![(1, 1); 4]);
    moves.extend(vec![(0, 1); 60]);
    moves.extend(vec![(-1, 0); 76]);
    let mut p = vec![(0i32, 0i32)];
    for (dx, dy) in moves {
        let l = *p.last().expect("non-empty");
        p.push((l.0 + dx, l.1 + dy));
    }
    p.into_iter()
        .map(|(x, y)| [0.05 * x as f64, 0.05 * y as f64])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid search equals the double loop it replaced, on random walks, their noisy
    /// copies, points far outside, repeated points and a single-point polyline.
    #[test]
    fn max_deviation_equals_the_brute_force() {
        fn brute(path: &[[f64; 2]], poly: &[[f64; 2]]) -> f64 {
            path.iter()
                .map(|p| {
                    poly.windows(2)
                        .map(|s| {
                            let (a, b) = (s[0], s[1]);
                            let ab = [b[0] - a[0], b[1] - a[1]];
                            let l2 = (ab[0] * ab[0] + ab[1] * ab[1]).max(1e-30);
                            let t = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2)
                                .clamp(0.0, 1.0);
                            (p[0] - a[0] - t * ab[0]).hypot(p[1] - a[1] - t * ab[1])
                        })
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
        }
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for case in 0..60 {
            let m = 2 + case * 7;
            let mut poly = vec![[0.0, 0.0]];
            for i in 1..m {
                let l = poly[i - 1];
                let repeat = case % 5 == 0 && i % 4 == 0;
                poly.push(if repeat {
                    l
                } else {
                    [l[0] + rnd(), l[1] + 0.3 * rnd()]
                });
            }
            let mut path: Vec<[f64; 2]> = poly
                .iter()
                .map(|p| [p[0] + 0.2 * rnd(), p[1] + 0.2 * rnd()])
                .collect();
            path.push([50.0 * rnd(), 50.0 * rnd()]);
            let (fast, slow) = (max_deviation(&path, &poly), brute(&path, &poly));
            assert!(
                (fast - slow).abs() <= 1e-12 * (1.0 + slow),
                "case {case}: {fast} vs {slow}"
            );
        }
        // A loop driven again and again (exact repeats of its segments, searched once).
        let lap: Vec<[f64; 2]> = (0..40)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 40.0;
                [a.cos(), 0.5 * a.sin()]
            })
            .collect();
        let tour: Vec<[f64; 2]> = lap
            .iter()
            .cycle()
            .take(5 * lap.len() + 1)
            .copied()
            .collect();
        let path: Vec<[f64; 2]> = tour
            .iter()
            .map(|p| [p[0] + 0.1 * rnd(), p[1] + 0.1 * rnd()])
            .collect();
        assert_eq!(max_deviation(&path, &tour), brute(&path, &tour));
        assert_eq!(max_deviation(&[[3.0, 4.0]], &[[0.0, 0.0]]), 5.0);
        assert_eq!(max_deviation(&[[3.0, 4.0]], &[]), 0.0);
    }

    #[test]
    fn reference_headings_and_steps_follow_the_anchors() {
        let p = anchor_rough_path();
        let (r, dt) = path_reference(&p, 0.4).unwrap();
        assert_eq!(r.len(), 201);
        assert_eq!(dt.len(), 200);
        assert!((dt[0] - 0.05 / 0.4).abs() < 1e-15);
        assert!((r[60][2] - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        // The turn west is +90 degrees from north: unwrapped to pi, not -pi.
        assert!((r[199][2] - std::f64::consts::PI).abs() < 1e-12);
        assert!(path_reference(&[[0.0, 0.0], [0.0, 0.0]], 0.4).is_err());
        assert!(path_reference(&[[0.0, 0.0]], 0.4).is_err());
        assert!(path_reference(&[[0.0, f64::NAN], [1.0, 0.0]], 0.4).is_err());
    }
}

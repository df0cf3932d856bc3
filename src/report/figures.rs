//! The paper's figures, numbered in the order of the source's figure environments:
//!
//! | file | paper | shows |
//! |---|---|---|
//! | `fig03_scenario` | Fig. 3 `Fig_sim_scenario` | the map and the task's poses A, B, C |
//! | `fig04_mpc_path` | Fig. 4 `Fig_MPC_path` | the A* path and the MPC-smoothed path |
//! | `fig05_velocity_profile` | Fig. 5 `Fig_sim_tra` | the planned path coloured by v_ref; v_ref, w_ref over time |
//! | `fig06_trajectories` | Fig. 6 | planned against actual trajectories, schemes (a)-(c) |
//! | `fig07_tracking_errors` | Fig. 7 | tracking errors of schemes (a)-(c) |
//! | `fig08_reso_vs_pid` | Fig. 8 `Fig_sim_ADRC_0` | RESO against PID, cases 1 and 2 |
//! | `fig09_reso_estimates` | Fig. 9 `Fig_sim_ADRC_3` | the RESO's estimates of the total uncertainty |
//! | `fig11_experiment_plan` | Fig. 11 `Fig_exp_map` | map with the original path; the improved path by speed |
//! | `fig12_hierarchy_0kg` | Fig. 12 `Fig_exp_ADRC0` | the hierarchy, 0 kg: tracking, RESO response, motor voltages |
//! | `fig13_hierarchy_60kg` | Fig. 13 `Fig_exp_ADRC60` | the same with 60 kg |
//! | `fig14_payload_errors` | Fig. 14 `Fig_exp_error` | tracking errors with 0 and 60 kg |
//!
//! Figs. 1, 2 and 10 are the control scheme's diagram, the vehicle's schematic and a photograph
//! of the platform: nothing to compute.

use super::plot::{
    chart, dashed, draw_map, draw_poses, headroom, legend, line, map_size, map_window,
    quiet_corner, range_of, render, DrawResult, FONT_FAMILY, PALETTE,
};
use agv_controllers::geometry::cross_track_error;
use agv_controllers::planning::route::PlannedRoute;
use agv_controllers::planning::velocity::Trajectory;
use agv_experiments::harness::TraceRow;
use agv_experiments::table1::{Scheme, SchemeRun};
use agv_sim::hierarchy::HierarchyReport;
use agv_sim::kinematic::RunReport;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::error::Error;
use std::ops::Range;
use std::path::Path;

/// Everything the figures show.
pub struct FigureData<'a> {
    /// The planned scenario (map, A* legs, smoothed path, references).
    pub plan: &'a PlannedRoute,
    /// A short description of the map, for captions (`built-in warehouse map`).
    pub map_name: &'a str,
    /// The kinematic runs of Table I, in the order (a), (b), (c), each with the reference it
    /// tracked.
    pub schemes: &'a [SchemeRun],
    /// The hierarchy's runs for Figs. 12-14 (Figs. 12 and 13 show the first two).
    pub hierarchy: &'a [HierarchyRun],
    /// The dynamic-control traces for Figs. 8-9: per case, the RESO's and the PID's.
    pub dynamics: &'a [(u32, Vec<TraceRow>, Vec<TraceRow>)],
}

/// A hierarchy run to plot.
pub struct HierarchyRun {
    /// What it carried (`0 kg`), for captions and file names.
    pub label: String,
    /// The run.
    pub report: HierarchyReport,
    /// The RESO drove motor voltages (else wheel torques).
    pub voltage: bool,
}

/// One written figure.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem in the output directory (`.svg` and `.png` beside each other).
    pub stem: String,
    /// Paper figure it reproduces (`Fig. 4`).
    pub paper: String,
    /// One-line description.
    pub title: String,
}

fn scheme_title(s: Scheme) -> &'static str {
    match s {
        Scheme::MpcPid => "(a) MPC planning + PID tracking",
        Scheme::AstarMpc => "(b) A* + MPC tracking",
        Scheme::MpcMpc => "(c) MPC planning + MPC tracking",
    }
}

/// Writes every figure `data` allows into `dir` (SVG and PNG each).
///
/// # Errors
/// File or drawing errors.
pub fn write_all(dir: &Path, data: &FigureData<'_>) -> Result<Vec<Figure>, Box<dyn Error>> {
    let mut figs = Vec::new();
    let mut add = |stem: &str, paper: &str, title: &str| {
        figs.push(Figure {
            stem: stem.into(),
            paper: paper.into(),
            title: title.into(),
        })
    };
    let plan = data.plan;
    let win = map_window(plan.grid.grid(), path_points(plan), 1.5);
    let size = map_size(&win, 960, 0);

    render!(dir, "fig03_scenario", size, fig03, data, &win);
    add(
        "fig03_scenario",
        "Fig. 3",
        "The task: from A to B, then back to C, with set headings",
    );
    render!(dir, "fig04_mpc_path", size, fig04, data, &win);
    add(
        "fig04_mpc_path",
        "Fig. 4",
        "The original (A*) and MPC-improved paths",
    );
    let s5 = map_size(&win, 960, 110);
    render!(
        dir,
        "fig05_velocity_profile",
        (s5.0, s5.1 + 320),
        fig05,
        data,
        &win
    );
    add(
        "fig05_velocity_profile",
        "Fig. 5",
        "Velocity profile along the planned path",
    );
    if !data.schemes.is_empty() {
        let n = data.schemes.len() as u32;
        render!(
            dir,
            "fig06_trajectories",
            (size.0, size.1 * n),
            fig06,
            data,
            &win
        );
        add(
            "fig06_trajectories",
            "Fig. 6",
            "Planned (black dashed) and actual (red) trajectories of the three schemes",
        );
        render!(dir, "fig07_tracking_errors", (960, 300 * n), fig07, data);
        add(
            "fig07_tracking_errors",
            "Fig. 7",
            "Tracking errors of the three schemes",
        );
    }
    if !data.dynamics.is_empty() {
        let n = data.dynamics.len() as u32;
        render!(dir, "fig08_reso_vs_pid", (1200, 380 * n), fig08, data);
        add(
            "fig08_reso_vs_pid",
            "Fig. 8",
            "RESO-based controller against PID: (a) case 1, (b) case 2",
        );
        render!(dir, "fig09_reso_estimates", (1200, 380 * n), fig09, data);
        add(
            "fig09_reso_estimates",
            "Fig. 9",
            "The RESO's estimates of the total uncertainty: (a) case 1, (b) case 2",
        );
    }
    render!(
        dir,
        "fig11_experiment_plan",
        (s5.0, 2 * s5.1),
        fig11,
        data,
        &win
    );
    add(
        "fig11_experiment_plan",
        "Fig. 11",
        "Trajectory planning: (a) the map and the original path, (b) the improved path by speed",
    );
    for (k, run) in data.hierarchy.iter().enumerate().take(2) {
        let n = 12 + k;
        let stem = format!("fig{n}_hierarchy_{}", run.label.replace(' ', ""));
        render!(
            dir,
            &stem,
            (960, size.1 + 2 * 340),
            fig12,
            data,
            &win,
            n,
            run
        );
        add(
            &stem,
            &format!("Fig. {n}"),
            &format!(
                "The hierarchy with {}: (a) trajectory tracking, (b) RESO response, (c) {}",
                run.label,
                if run.voltage {
                    "motor voltages"
                } else {
                    "wheel torques"
                }
            ),
        );
    }
    if !data.hierarchy.is_empty() {
        let n = data.hierarchy.len() as u32;
        render!(dir, "fig14_payload_errors", (960, 300 * n), fig14, data);
        add(
            "fig14_payload_errors",
            "Fig. 14",
            "Trajectory tracking errors with different payloads",
        );
    }
    Ok(figs)
}

fn path_points(plan: &PlannedRoute) -> Vec<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = plan
        .legs
        .iter()
        .flat_map(|l| l.points.iter().copied())
        .collect();
    pts.extend(plan.smoothed.iter().map(|s| [s[0], s[1]]));
    pts.extend(plan.poses.iter().map(|p| [p.x, p.y]));
    pts
}

type Win = (Range<f64>, Range<f64>);

/// Where the legend of a map figure hides the least of the paths and poses.
fn corner(d: &FigureData<'_>, win: &Win) -> SeriesLabelPosition {
    quiet_corner(&win.0, &win.1, path_points(d.plan))
}

fn map_chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    win: &Win,
    data: &FigureData<'_>,
) -> Result<super::plot::Chart<'a, DB>, Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    let mut c = chart(
        area,
        caption,
        win.0.clone(),
        win.1.clone(),
        "x (m)",
        "y (m)",
    )?;
    draw_map(&mut c, &data.plan.grid)?;
    Ok(c)
}

fn fig03<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
    win: &Win,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let cap = format!("Fig. 3: the task on the {}", d.map_name);
    let mut c = map_chart(root, &cap, win, d)?;
    draw_poses(&mut c, &d.plan.poses, 0.8)?;
    legend(&mut c, corner(d, win))
}

fn original_path(plan: &PlannedRoute) -> Vec<(f64, f64)> {
    plan.legs
        .iter()
        .flat_map(|l| l.points.iter().map(|p| (p[0], p[1])))
        .collect()
}

fn fig04<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
    win: &Win,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut c = map_chart(root, "Fig. 4: the original and MPC-improved paths", win, d)?;
    dashed(
        &mut c,
        original_path(d.plan),
        PALETTE[0],
        2,
        "original path (A*)",
    )?;
    let sm = d.plan.smoothed.iter().map(|s| (s[0], s[1]));
    line(&mut c, sm, PALETTE[1], 2, "MPC-improved path (Algorithm 1)")?;
    draw_poses(&mut c, &d.plan.poses, 0.8)?;
    legend(&mut c, corner(d, win))
}

/// The reference path coloured by `v_ref`, with a colour bar on the right.
fn speed_panel<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    d: &FigureData<'_>,
    win: &Win,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let (left, right) = area.split_horizontally(w.saturating_sub(110));
    let tr = &d.plan.mpc_reference;
    let vmax = tr
        .samples()
        .iter()
        .map(|s| s.v_ref)
        .fold(0.0f64, f64::max)
        .max(1e-6);
    let mut c = map_chart(&left, caption, win, d)?;
    let s = tr.samples();
    c.draw_series(s.windows(2).map(|p| {
        let v = 0.5 * (p[0].v_ref + p[1].v_ref);
        PathElement::new(
            vec![(p[0].x, p[0].y), (p[1].x, p[1].y)],
            ViridisRGB::get_color_normalized(v, 0.0, vmax).stroke_width(4),
        )
    }))?;
    draw_poses(&mut c, &d.plan.poses, 0.8)?;
    legend(&mut c, corner(d, win))?;
    // Colour bar.
    let mut bar = ChartBuilder::on(&right)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(28)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..1.0, 0.0..vmax)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("v_ref (m/s)")
        .label_style((FONT_FAMILY, 13))
        .axis_desc_style((FONT_FAMILY, 15))
        .draw()?;
    let n = 100;
    bar.draw_series((0..n).map(|k| {
        let (a, b) = (vmax * k as f64 / n as f64, vmax * (k + 1) as f64 / n as f64);
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ViridisRGB::get_color_normalized(0.5 * (a + b), 0.0, vmax).filled(),
        )
    }))?;
    Ok(())
}

fn velocity_panel<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    tr: &Trajectory,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let s = tr.samples();
    let y = headroom(range_of(s.iter().flat_map(|p| [p.v_ref, p.w_ref]), 0.08));
    let t0 = tr.first().t;
    let mut c = chart(
        area,
        "planned speed and turn rate",
        0.0..tr.duration().max(1e-6),
        y,
        "t (s)",
        "v_ref (m/s), w_ref (rad/s)",
    )?;
    line(
        &mut c,
        s.iter().map(|p| (p.t - t0, p.v_ref)),
        PALETTE[2],
        2,
        "v_ref (m/s)",
    )?;
    line(
        &mut c,
        s.iter().map(|p| (p.t - t0, p.w_ref)),
        PALETTE[4],
        2,
        "w_ref (rad/s)",
    )?;
    legend(&mut c, SeriesLabelPosition::UpperRight)
}

fn fig05<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
    win: &Win,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (_, h) = root.dim_in_pixel();
    let (top, bottom) = root.split_vertically(h - 320);
    speed_panel(
        &top,
        "Fig. 5: velocity profile along the planned path",
        d,
        win,
    )?;
    velocity_panel(&bottom, &d.plan.mpc_reference)
}

fn fig06<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
    win: &Win,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let areas = root.split_evenly((d.schemes.len(), 1));
    for (run, area) in d.schemes.iter().zip(&areas) {
        let cap = format!("Fig. 6{}", scheme_title(run.scheme));
        let xy = run.report.log.iter().map(|r| (r.pose[0], r.pose[1]));
        tracking_panel(area, &cap, win, d, &run.reference, xy)?;
    }
    Ok(())
}

/// The map with a planned trajectory (black dashed) and the driven path (red).
fn tracking_panel<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    win: &Win,
    d: &FigureData<'_>,
    planned: &Trajectory,
    actual: impl IntoIterator<Item = (f64, f64)>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut c = map_chart(area, caption, win, d)?;
    let p = planned.samples().iter().map(|p| (p.x, p.y));
    dashed(&mut c, p, PALETTE[0], 2, "planned")?;
    line(&mut c, actual, PALETTE[1], 2, "actual")?;
    legend(&mut c, corner(d, win))
}

/// `(t - t_0, position error, |cross-track error|)` of rows `(t, pose, reference pose)`
/// against `tr`.
fn error_series(
    rows: impl Iterator<Item = (f64, [f64; 3], [f64; 3])>,
    tr: &Trajectory,
) -> Vec<(f64, f64, f64)> {
    let mut t0 = None;
    rows.map(|(t, pose, reference)| {
        let t0 = *t0.get_or_insert(t);
        let e = (pose[0] - reference[0]).hypot(pose[1] - reference[1]);
        let s = tr.sample_at(t);
        let ct = cross_track_error(tr.samples(), [pose[0], pose[1]], tr.index_at(t), s.s);
        (t - t0, e, ct.abs())
    })
    .collect()
}

/// `(t, position error, cross-track error)` series of a kinematic run.
fn kinematic_errors(run: &RunReport, tr: &Trajectory) -> Vec<(f64, f64, f64)> {
    error_series(run.log.iter().map(|r| (r.t, r.pose, r.reference)), tr)
}

fn error_panel<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    series: &[(f64, f64, f64)],
    y_max: f64,
    t_max: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut c = chart(
        area,
        caption,
        0.0..t_max,
        0.0..1.3 * y_max,
        "t (s)",
        "error (m)",
    )?;
    line(
        &mut c,
        series.iter().map(|e| (e.0, e.1)),
        PALETTE[1],
        2,
        "position error",
    )?;
    line(
        &mut c,
        series.iter().map(|e| (e.0, e.2)),
        PALETTE[2],
        1,
        "|cross-track error|",
    )?;
    legend(&mut c, SeriesLabelPosition::UpperRight)
}

fn fig07<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let series: Vec<_> = d
        .schemes
        .iter()
        .map(|r| kinematic_errors(&r.report, &r.reference))
        .collect();
    let t_max = series.iter().flatten().map(|e| e.0).fold(1.0, f64::max);
    let areas = root.split_evenly((d.schemes.len(), 1));
    for ((run, e), area) in d.schemes.iter().zip(&series).zip(&areas) {
        let scheme = &run.scheme;
        // Each panel on its own scale: scheme (b)'s errors are ten times (c)'s.
        let y_max = e.iter().map(|e| e.1.max(e.2)).fold(1e-3, f64::max) * 1.1;
        let cap = format!("Fig. 7{}", scheme_title(*scheme));
        error_panel(area, &cap, e, y_max, t_max)?;
    }
    Ok(())
}

/// One series of a dynamic-control panel: which trace (RESO or PID), what it plots of a row
/// on channel `ch`, and how.
struct TraceSeries {
    pid: bool,
    value: fn(&TraceRow, usize) -> f64,
    color: RGBColor,
    width: u32,
    dashed: bool,
    label: &'static str,
}

/// Figs. 8 and 9: one row of panels per case, one column per channel (`v`, `omega`), each
/// drawing `series` of the case's traces.
fn case_grid<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
    fig: u32,
    channels: [(&str, &str); 2],
    series: &[TraceSeries],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let areas = root.split_evenly((d.dynamics.len(), 2));
    for (k, (case, reso, pid)) in d.dynamics.iter().enumerate() {
        let trace = |s: &TraceSeries| if s.pid { pid } else { reso };
        for (ch, (name, unit)) in channels.into_iter().enumerate() {
            let t_max = reso.last().map_or(1.0, |r| r.t_s);
            let values = series
                .iter()
                .flat_map(|s| trace(s).iter().map(move |r| (s.value)(r, ch)));
            let y = headroom(range_of(values, 0.08));
            let panel = char::from(b'a' + k as u8);
            let cap = format!("Fig. {fig}({panel}) case {case}: {name}");
            let unit = format!("{name} ({unit})");
            let mut c = chart(&areas[2 * k + ch], &cap, 0.0..t_max, y, "t (s)", &unit)?;
            for s in series {
                let pts = trace(s).iter().map(|r| (r.t_s, (s.value)(r, ch)));
                if s.dashed {
                    dashed(&mut c, pts, s.color, s.width, s.label)?;
                } else {
                    line(&mut c, pts, s.color, s.width, s.label)?;
                }
            }
            legend(&mut c, SeriesLabelPosition::UpperRight)?;
        }
    }
    Ok(())
}

fn fig08<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let series = [
        TraceSeries {
            pid: false,
            value: |r, ch| r.reference[ch],
            color: PALETTE[0],
            width: 2,
            dashed: true,
            label: "command",
        },
        TraceSeries {
            pid: true,
            value: |r, ch| r.velocity[ch],
            color: PALETTE[2],
            width: 1,
            dashed: false,
            label: "PID",
        },
        TraceSeries {
            pid: false,
            value: |r, ch| r.velocity[ch],
            color: PALETTE[1],
            width: 2,
            dashed: false,
            label: "RESO",
        },
    ];
    case_grid(root, d, 8, [("v", "m/s"), ("omega", "rad/s")], &series)
}

fn fig09<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let series = [
        TraceSeries {
            pid: false,
            value: |r, ch| r.d_hat[ch],
            color: PALETTE[1],
            width: 1,
            dashed: false,
            label: "RESO estimate",
        },
        TraceSeries {
            pid: false,
            value: |r, ch| r.d[ch],
            color: PALETTE[0],
            width: 1,
            dashed: false,
            label: "true total uncertainty",
        },
    ];
    case_grid(
        root,
        d,
        9,
        [("d_v", "m/s^2"), ("d_omega", "rad/s^2")],
        &series,
    )
}

fn fig11<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
    win: &Win,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (_, h) = root.dim_in_pixel();
    let (top, bottom) = root.split_vertically(h / 2);
    let (w, _) = top.dim_in_pixel();
    let (left, _) = top.split_horizontally(w.saturating_sub(110));
    let mut c = map_chart(&left, "Fig. 11(a): the map and the original path", win, d)?;
    line(
        &mut c,
        original_path(d.plan),
        PALETTE[0],
        2,
        "original path (A*)",
    )?;
    draw_poses(&mut c, &d.plan.poses, 0.8)?;
    legend(&mut c, corner(d, win))?;
    speed_panel(
        &bottom,
        "Fig. 11(b): the MPC-improved path and its speed",
        d,
        win,
    )
}

fn fig12<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
    win: &Win,
    n: usize,
    h: &HierarchyRun,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (label, run) = (&h.label, &h.report);
    let (_, h) = root.dim_in_pixel();
    let (top, rest) = root.split_vertically(h - 2 * 340);
    let (mid, bottom) = rest.split_vertically(340);
    let cap = format!("Fig. {n}(a): trajectory tracking, {label}");
    let xy = run.log.iter().map(|r| (r.pose[0], r.pose[1]));
    tracking_panel(&top, &cap, win, d, &d.plan.mpc_reference, xy)?;

    let t0 = run.log.first().map_or(0.0, |r| r.t);
    let t_max = run.log.last().map_or(1.0, |r| r.t - t0).max(1e-6);
    let halves = mid.split_evenly((1, 2));
    for (ch, (name, unit)) in [("v", "m/s"), ("omega", "rad/s")].into_iter().enumerate() {
        let y = headroom(range_of(
            run.log.iter().flat_map(|r| [r.command[ch], r.velocity[ch]]),
            0.08,
        ));
        let cap = format!("Fig. {n}(b): RESO response, {name}");
        let mut c = chart(
            &halves[ch],
            &cap,
            0.0..t_max,
            y,
            "t (s)",
            &format!("{name} ({unit})"),
        )?;
        dashed(
            &mut c,
            run.log.iter().map(|r| (r.t - t0, r.command[ch])),
            PALETTE[0],
            2,
            "MPC command",
        )?;
        line(
            &mut c,
            run.log.iter().map(|r| (r.t - t0, r.velocity[ch])),
            PALETTE[1],
            1,
            "actual",
        )?;
        legend(&mut c, SeriesLabelPosition::UpperRight)?;
    }
    let y = headroom(range_of(run.log.iter().flat_map(|r| r.wheel_input), 0.08));
    let cap = format!("Fig. {n}(c): motor voltages, {label}");
    let mut c = chart(&bottom, &cap, 0.0..t_max, y, "t (s)", "voltage (V)")?;
    line(
        &mut c,
        run.log.iter().map(|r| (r.t - t0, r.wheel_input[0])),
        PALETTE[1],
        1,
        "right motor",
    )?;
    line(
        &mut c,
        run.log.iter().map(|r| (r.t - t0, r.wheel_input[1])),
        PALETTE[2],
        1,
        "left motor",
    )?;
    legend(&mut c, SeriesLabelPosition::UpperRight)
}

fn hierarchy_errors(run: &HierarchyReport, tr: &Trajectory) -> Vec<(f64, f64, f64)> {
    error_series(run.log.iter().map(|r| (r.t, r.pose, r.reference)), tr)
}

fn fig14<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    d: &FigureData<'_>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let series: Vec<_> = d
        .hierarchy
        .iter()
        .map(|h| hierarchy_errors(&h.report, &d.plan.mpc_reference))
        .collect();
    let t_max = series.iter().flatten().map(|e| e.0).fold(1.0, f64::max);
    let y_max = series
        .iter()
        .flatten()
        .map(|e| e.1.max(e.2))
        .fold(1e-3, f64::max)
        * 1.1;
    let areas = root.split_evenly((d.hierarchy.len(), 1));
    for (k, ((h, e), area)) in d.hierarchy.iter().zip(&series).zip(&areas).enumerate() {
        let cap = format!(
            "Fig. 14({}): {} payload",
            char::from(b'a' + k as u8),
            h.label
        );
        error_panel(area, &cap, e, y_max, t_max)?;
    }
    Ok(())
}

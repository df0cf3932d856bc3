//! `agv plan`: map -> A* -> MPC smoothing with corridors (Algorithm 1) -> velocity planning.

use super::output::say;
use super::CliError;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::astar;
use agv_controllers::planning::map::{InflatedGrid, OccupancyGrid};
use agv_controllers::planning::smoothing::{
    max_deviation, smooth_on_map, SmoothStatus, SmoothingSettings,
};
use agv_controllers::planning::velocity::{self, VelocitySettings};
use agv_controllers::planning::warehouse;
use agv_runtime::limits::KinematicLimits;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Plan a timed trajectory on a ROS map from a start pose through optional waypoints to a goal.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  agv plan --map ../shared/maps/warehouse.yaml --start 0,0,0 --goal 3,2,1.57 --out out/plan\n  agv plan --map builtin --start 1,1,0 --waypoint 17,5.8,0 --goal 1,10.8,1.57 --out out/paper"
)]
pub struct Args {
    /// ROS map_server YAML file, or `builtin` for the project's own warehouse map.
    #[arg(long, value_parser = super::MapArg::value_parser())]
    pub map: super::MapArg,
    /// Start pose `X,Y,THETA` (m, m, rad).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal pose `X,Y,THETA`.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// Intermediate poses `X,Y,THETA`, visited in order (repeatable).
    #[arg(long, allow_hyphen_values = true)]
    pub waypoint: Vec<String>,
    /// Robot radius plus margin for the inflation (m).
    #[arg(long, default_value_t = 0.3)]
    pub radius: f64,
    /// Reference speed v_c of the smoothing (m/s).
    #[arg(long, default_value_t = 0.4)]
    pub vc: f64,
    /// Output directory: original.csv (x,y) and trajectory.csv (t,x,y,theta,s,v_ref,w_ref).
    #[arg(long)]
    pub out: PathBuf,
}

/// Parses `X,Y,THETA`.
///
/// # Errors
/// [`CliError::Input`] naming the argument.
pub fn parse_pose(name: &str, s: &str) -> Result<Pose, CliError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| CliError::Input(format!("--{name} {s:?}: {e}; expected X,Y,THETA")))?;
    if v.len() != 3 {
        return Err(CliError::Input(format!(
            "--{name} {s:?}: expected 3 numbers X,Y,THETA, found {}",
            v.len()
        )));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(CliError::Input(format!(
            "--{name} {s:?}: values must be finite"
        )));
    }
    Ok(Pose::new(v[0], v[1], v[2]))
}

/// Loads `builtin` or a YAML map.
///
/// # Errors
/// [`CliError::Input`] with the map error.
pub fn load_map(spec: &super::MapArg) -> Result<OccupancyGrid, CliError> {
    match spec {
        super::MapArg::Builtin => Ok(warehouse::paper_map()),
        super::MapArg::File(path) => {
            OccupancyGrid::load(path).map_err(|e| CliError::Input(format!("map {spec}: {e}")))
        }
    }
}

/// The planned result.
pub struct Planned {
    /// The A* polyline of every leg, concatenated.
    pub original: Vec<[f64; 2]>,
    /// The timed reference.
    pub trajectory: velocity::Trajectory,
    /// Outcome of the smoothing (the worst over the legs).
    pub status: SmoothStatus,
    /// A* time (ms).
    pub planning_time_ms: f64,
    /// Smoothing time (ms).
    pub smoothing_time_ms: f64,
    /// Largest distance of the smoothed path from the original polyline (m).
    pub max_deviation_m: f64,
    /// Smallest clearance of the smoothed path in the inflated grid (m).
    pub min_clearance_m: f64,
    /// Length of the A* paths (m).
    pub original_length_m: f64,
    /// Length of the smoothed path (m).
    pub smoothed_length_m: f64,
}

/// Plans through `poses` (start, waypoints..., goal) on `grid`.
///
/// # Errors
/// [`CliError::Input`] for unplannable input (obstacle, unreachable, no motion).
pub fn plan_poses(grid: &InflatedGrid, poses: &[Pose], vc: f64) -> Result<Planned, CliError> {
    let settings = SmoothingSettings {
        v_c: vc,
        ..SmoothingSettings::default()
    };
    let (mut original, mut all_poses, mut smoothed_xy) = (Vec::new(), Vec::new(), Vec::new());
    let (mut t_plan, mut t_smooth) = (0.0, 0.0);
    let mut status = SmoothStatus::Smoothed;
    let mut original_length = 0.0;
    for (k, leg) in poses.windows(2).enumerate() {
        let t0 = Instant::now();
        let path = astar::plan(grid, leg[0], leg[1])
            .map_err(|e| CliError::Input(format!("leg {k}: {e}")))?;
        t_plan += t0.elapsed().as_secs_f64() * 1e3;
        original_length += path.length_m;
        original.extend_from_slice(&path.points);
        let t1 = Instant::now();
        let states: Vec<[f64; 3]> = if path.points.len() >= 2 {
            let s = smooth_on_map(&path.points, grid, &settings)
                .map_err(|e| CliError::Input(format!("leg {k}: smoothing: {e}")))?;
            if s.status != SmoothStatus::Smoothed && status == SmoothStatus::Smoothed {
                status = s.status;
            }
            s.states
        } else {
            vec![leg[0].to_array()]
        };
        t_smooth += t1.elapsed().as_secs_f64() * 1e3;
        // Leg start and goal headings at the same positions mark the in-place turns.
        all_poses.push(leg[0].to_array());
        all_poses.extend(states.iter().copied());
        all_poses.push(leg[1].to_array());
        smoothed_xy.extend(states.iter().map(|s| [s[0], s[1]]));
    }
    let trajectory = velocity::plan(
        &all_poses,
        &KinematicLimits::default(),
        &VelocitySettings::default(),
    )
    .map_err(|e| CliError::Input(format!("velocity planning: {e}")))?;
    let check = grid.check_polyline(&smoothed_xy);
    let smoothed_length = smoothed_xy
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    Ok(Planned {
        max_deviation_m: max_deviation(&smoothed_xy, &original),
        min_clearance_m: check.min_clearance_m,
        original,
        trajectory,
        status,
        planning_time_ms: t_plan,
        smoothing_time_ms: t_smooth,
        original_length_m: original_length,
        smoothed_length_m: smoothed_length,
    })
}

/// `original.csv` of `agv plan`: `x,y` and one line a point, a point that repeats the one
/// before it written once (each leg's A* path starts where the one before ends, at the
/// waypoint; `agv smooth --path` reads the file).
pub fn original_csv(points: &[[f64; 2]]) -> String {
    let mut csv = String::from("x,y\n");
    for (i, q) in points.iter().enumerate() {
        if i > 0 && points[i - 1] == *q {
            continue;
        }
        csv.push_str(&format!("{},{}\n", q[0], q[1]));
    }
    csv
}

/// Runs `agv plan`.
///
/// # Errors
/// As [`plan_poses`], and for unwritable output.
pub fn run(a: Args) -> Result<(), CliError> {
    if !(a.radius.is_finite() && a.radius >= 0.0) {
        return Err(CliError::Input(format!(
            "--radius {} must be finite and >= 0",
            a.radius
        )));
    }
    if !(a.vc.is_finite() && a.vc > 0.0 && a.vc <= KinematicLimits::default().v_max) {
        return Err(CliError::Input(format!(
            "--vc {} must lie in (0, {}]",
            a.vc,
            KinematicLimits::default().v_max
        )));
    }
    super::output::prepare_dir(&a.out, "--out")?;
    let mut poses = vec![parse_pose("start", &a.start)?];
    for w in &a.waypoint {
        poses.push(parse_pose("waypoint", w)?);
    }
    poses.push(parse_pose("goal", &a.goal)?);
    let grid = load_map(&a.map)?
        .inflate(a.radius)
        .map_err(|e| CliError::Input(format!("--radius: {e}")))?;
    let spin = super::spinner("A*, MPC smoothing, velocity planning");
    let p = plan_poses(&grid, &poses, a.vc);
    spin.finish_and_clear();
    let p = p?;
    tracing::info!(
        status = p.status.as_str(),
        planning_ms = p.planning_time_ms,
        smoothing_ms = p.smoothing_time_ms,
        "planned"
    );
    let orig = original_csv(&p.original);
    super::write_file(&a.out, "original.csv", |w| {
        std::io::Write::write_all(w, orig.as_bytes())
    })?;
    super::write_file(&a.out, "trajectory.csv", |w| p.trajectory.write_csv(w))?;
    let out = json!({
        "status": p.status.as_str(),
        "original_length_m": p.original_length_m,
        "smoothed_length_m": p.smoothed_length_m,
        "planning_time_ms": p.planning_time_ms,
        "smoothing_time_ms": p.smoothing_time_ms,
        "max_deviation_m": p.max_deviation_m,
        "min_clearance_m": p.min_clearance_m,
        "duration_s": p.trajectory.duration(),
    });
    say!("{}", super::output::json_text(&out)?)?;
    Ok(())
}

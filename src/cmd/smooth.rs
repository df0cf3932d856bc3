//! `agv smooth`: Algorithm 1 on a given path, with or without a map.

use super::output::say;
use super::plan::load_map;
use super::CliError;
use agv_controllers::planning::smoothing::{
    max_deviation, smooth_free, smooth_on_map, SmoothingSettings, COINCIDENT_M,
};
use agv_controllers::planning::velocity::{self, VelocitySettings};
use agv_runtime::limits::KinematicLimits;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Smooth a path (x,y per line) by MPC (Algorithm 1) and time it.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  agv smooth --path path.csv --out smoothed.csv\n  agv smooth --path path.csv --map ../shared/maps/depot.yaml --out smoothed.csv"
)]
pub struct Args {
    /// CSV with x,y per line (a header line is skipped).
    #[arg(long)]
    pub path: PathBuf,
    /// Keep the path in free space of this map (corridor constraints); `builtin` for the
    /// project's own map. Without it, Algorithm 1 alone.
    #[arg(long, value_parser = super::MapArg::value_parser())]
    pub map: Option<super::MapArg>,
    /// Robot radius plus margin for the inflation (m), with --map.
    #[arg(long, default_value_t = 0.3)]
    pub radius: f64,
    /// Reference speed v_c (m/s).
    #[arg(long, default_value_t = 0.4)]
    pub vc: f64,
    /// Output CSV (t,x,y,theta,s,v_ref,w_ref).
    #[arg(long)]
    pub out: PathBuf,
}

/// Most waypoints of a path file: Algorithm 1 takes 10-30 us a waypoint (BENCHMARKS.md), so
/// this bounds a smoothing to well under a minute.
pub const MAX_WAYPOINTS: usize = 1_000_000;

/// Most bytes of a path file (64 bytes a line for [`MAX_WAYPOINTS`] lines).
pub const MAX_PATH_BYTES: u64 = 64 * MAX_WAYPOINTS as u64;

/// Reads `x,y` lines; a first line that does not parse is taken as a header, and a point
/// repeating the one before it (within [`COINCIDENT_M`]) is dropped.
///
/// # Errors
/// [`CliError::Input`] naming the line.
pub fn read_path(path: &Path) -> Result<Vec<[f64; 2]>, CliError> {
    let text = agv_controllers::files::read_text_bounded(path, MAX_PATH_BYTES, "path file")
        .map_err(|e| CliError::Input(e.to_string()))?;
    parse_path(&text, &path.display().to_string())
}

/// Parses a path file's text (what [`read_path`] does after reading it); `name` names the file
/// in errors. Repeated consecutive points are dropped: a path that stands still for a moment
/// (as `agv plan`'s `original.csv` did at each waypoint) is the same path.
///
/// # Errors
/// [`CliError::Input`] naming the line.
pub fn parse_path(text: &str, name: &str) -> Result<Vec<[f64; 2]>, CliError> {
    // A byte-order mark is not part of the first line: without a header, that line would be
    // taken for one and its point lost.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if out.len() == MAX_WAYPOINTS {
            return Err(CliError::Input(format!(
                "{} line {}: more than {MAX_WAYPOINTS} waypoints (smoothing takes about 25 us each on a map)",
                name,
                i + 1
            )));
        }
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let parts: Vec<&str> = line.split(',').collect();
        let parsed: Result<Vec<f64>, _> = parts
            .iter()
            .take(2)
            .map(|x| x.trim().parse::<f64>())
            .collect();
        match parsed {
            Ok(v) if v.len() == 2 => {
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(CliError::Input(format!(
                        "{} line {}: non-finite value",
                        name,
                        i + 1
                    )));
                }
                let p = [v[0], v[1]];
                let repeats = out
                    .last()
                    .is_some_and(|q: &[f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) <= COINCIDENT_M);
                if !repeats {
                    out.push(p);
                }
            }
            _ if i == 0 => continue,
            _ => {
                return Err(CliError::Input(format!(
                    "{} line {}: expected x,y, found {line:?}",
                    name,
                    i + 1
                )))
            }
        }
    }
    if out.len() < 2 {
        return Err(CliError::Input(format!(
            "{}: needs at least 2 waypoints, found {}",
            name,
            out.len()
        )));
    }
    Ok(out)
}

/// Runs `agv smooth`.
///
/// # Errors
/// [`CliError::Input`] for a bad path, map or setting.
pub fn run(a: Args) -> Result<(), CliError> {
    if !(a.vc.is_finite() && a.vc > 0.0 && a.vc <= KinematicLimits::default().v_max) {
        return Err(CliError::Input(format!(
            "--vc {} must lie in (0, {}]",
            a.vc,
            KinematicLimits::default().v_max
        )));
    }
    super::output::prepare_parent(&a.out, "--out")?;
    let path = read_path(&a.path)?;
    let settings = SmoothingSettings {
        v_c: a.vc,
        ..SmoothingSettings::default()
    };
    let t0 = Instant::now();
    let spin = super::spinner("MPC smoothing (Algorithm 1)");
    let smoothed = || -> Result<_, CliError> {
        Ok(match &a.map {
            None => (
                smooth_free(&path, &settings).map_err(|e| CliError::Input(e.to_string()))?,
                None,
            ),
            Some(m) => {
                let grid = load_map(m)?
                    .inflate(a.radius)
                    .map_err(|e| CliError::Input(format!("--radius: {e}")))?;
                // A path through obstacles has no collision-free smoothing to keep: bad input,
                // not a path to return.
                if let Some(c) = grid.check_polyline(&path).first_collision {
                    return Err(CliError::Input(format!(
                        "{}: the path crosses blocked space (inflated by --radius {} m) at ({:.3}, {:.3}), between waypoints {} and {}",
                        a.path.display(),
                        a.radius,
                        c.point[0],
                        c.point[1],
                        c.segment + 1,
                        c.segment + 2
                    )));
                }
                let s = smooth_on_map(&path, &grid, &settings)
                    .map_err(|e| CliError::Input(e.to_string()))?;
                let xy: Vec<[f64; 2]> = s.states.iter().map(|q| [q[0], q[1]]).collect();
                let c = grid.check_polyline(&xy).min_clearance_m;
                (s, Some(c))
            }
        })
    };
    let smoothed = smoothed();
    spin.finish_and_clear();
    let (s, clearance) = smoothed?;
    let smoothing_time_ms = t0.elapsed().as_secs_f64() * 1e3;
    let traj = velocity::plan(
        &s.states,
        &KinematicLimits::default(),
        &VelocitySettings::default(),
    )
    .map_err(|e| CliError::Input(format!("velocity planning: {e}")))?;
    super::output::write_atomic(&a.out, |w| traj.write_csv(w))?;
    let xy: Vec<[f64; 2]> = s.states.iter().map(|q| [q[0], q[1]]).collect();
    let mut out = json!({
        "status": s.status.as_str(),
        "window_objectives": s.window_objectives,
        "objective_sum": s.objective_sum(),
        "smoothing_time_ms": smoothing_time_ms,
        "max_deviation_m": max_deviation(&xy, &path),
        "waypoints": s.states.len(),
    });
    // Without a map there is no clearance: the key is left out, never `null`.
    if let Some(c) = clearance {
        out["min_clearance_m"] = json!(c);
    }
    say!("{}", super::output::json_text(&out)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_points_and_a_byte_order_mark_are_dropped() {
        let p = parse_path("x,y\n0,0\n1,0\n1,0\n1,0\n2,1\n2,1\n", "t.csv").unwrap();
        assert_eq!(p, vec![[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]]);
        let bom = parse_path("\u{feff}0,0\n1,0\n", "t.csv").unwrap();
        assert_eq!(bom, vec![[0.0, 0.0], [1.0, 0.0]]);
        // One point however often repeated is not a path.
        let e = parse_path("0,0\n0,0\n0,0\n", "t.csv").unwrap_err();
        assert!(e.to_string().contains("at least 2 waypoints"), "{e}");
    }
}

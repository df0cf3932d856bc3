//! The properties every reader and solver keeps on any input, shared by the fuzz targets
//! (`fuzz/fuzz_targets/*.rs`, which include this file) and the bounded property tests of
//! `tests/readers`: no panic, a typed error with a message or a value whose numbers are
//! finite, and for the solvers an answer that is what its status says.
//!
//! Each function panics when a property does not hold; that is what the fuzzer reports.

use agv::cmd::qp::{solve_text, QpSolverKind};
use agv_controllers::geometry::Pose;
use agv_controllers::planning::map::{MapMetadata, MapMode, OccupancyGrid};
use agv_experiments::scenario_file::ScenarioFile;
use std::path::{Path, PathBuf};

/// A folder that holds nothing: a relative file named by the input resolves to a missing file.
fn nowhere() -> &'static Path {
    Path::new("/nonexistent-agv-fuzz")
}

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

fn says_something(e: &impl std::fmt::Display) {
    assert!(
        !e.to_string().trim().is_empty(),
        "an error without a message"
    );
}

/// A byte-order mark: a file that starts with one reads as the file without it.
const BOM: &str = "\u{feff}";

/// Text of more than 40 characters (the cut of an error's quoted value), none of them ASCII
/// and of two to four bytes each, picked by `data`: what a reader must name, never cut inside
/// a character.
fn non_ascii(data: &[u8]) -> String {
    const CHARS: [char; 6] = [
        '\u{e9}',
        '\u{df}',
        '\u{20ac}',
        '\u{1f600}',
        '\u{feff}',
        '\u{4e2d}',
    ];
    (0..41 + data.len() % 8)
        .map(|i| CHARS[usize::from(data.get(i).copied().unwrap_or(0)) % CHARS.len()])
        .collect()
}

/// `map_server` YAML: parsed and validated, or a named error; the same after a byte-order
/// mark. Its bytes taken as a `--map` and a `--scenario` argument are a path with those bytes,
/// whatever they are (a name that is not UTF-8 is a name).
pub fn map_yaml(data: &[u8]) {
    path_arguments(data);
    let Some(yaml) = text(data) else { return };
    let plain = MapMetadata::parse(yaml, nowhere());
    // One mark opens a stream; a second would be text.
    let unmarked = yaml.strip_prefix(BOM).unwrap_or(yaml);
    let marked = MapMetadata::parse(&format!("{BOM}{unmarked}"), nowhere());
    match (&plain, &marked) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "a byte-order mark changed the map"),
        (Err(_), Err(_)) => {}
        _ => panic!("a byte-order mark changed the outcome: {plain:?} / {marked:?}"),
    }
    match plain {
        Ok(meta) => {
            meta.validate().map_or_else(
                |e| says_something(&e),
                |()| {
                    assert!(meta.resolution_m.is_finite() && meta.resolution_m > 0.0);
                    assert!(meta.origin.x.is_finite() && meta.origin.y.is_finite());
                    assert!((0.0..=1.0).contains(&meta.free_thresh));
                    assert!((0.0..=1.0).contains(&meta.occupied_thresh));
                },
            );
        }
        Err(e) => says_something(&e),
    }
}

/// `data` as the value of `--map` and `--scenario`: `builtin`, `paper`, `tuning` or a path
/// with exactly these bytes; an unknown scenario is a message naming `--scenario`.
#[cfg(unix)]
fn path_arguments(data: &[u8]) {
    use agv::cmd::{MapArg, ScenarioArg};
    use std::os::unix::ffi::OsStrExt;
    let arg = std::ffi::OsStr::from_bytes(data);
    match MapArg::from_os(arg.to_os_string()) {
        MapArg::Builtin => assert_eq!(data, b"builtin"),
        MapArg::File(p) => assert_eq!(p.as_os_str().as_bytes(), data),
    }
    match ScenarioArg::from_os(arg.to_os_string()) {
        Ok(ScenarioArg::Paper) => assert_eq!(data, b"paper"),
        Ok(ScenarioArg::Tuning) => assert_eq!(data, b"tuning"),
        Ok(ScenarioArg::File(p)) => assert_eq!(p.as_os_str().as_bytes(), data),
        Err(e) => assert!(e.starts_with("--scenario "), "{e}"),
    }
}

#[cfg(not(unix))]
fn path_arguments(_: &[u8]) {}

fn metadata(mode: MapMode) -> MapMetadata {
    MapMetadata {
        image: PathBuf::from("fuzz.img"),
        resolution_m: 0.05,
        origin: Pose::new(-1.0, 2.0, 0.3),
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode,
    }
}

/// A map image (PGM P2/P5 or PNG, told apart by the magic bytes) in every mode: a grid of
/// `nav_msgs/OccupancyGrid` values, or a named error.
pub fn map_image(data: &[u8]) {
    for mode in [MapMode::Trinary, MapMode::Scale, MapMode::Raw] {
        match OccupancyGrid::from_image_bytes(&metadata(mode), data) {
            Ok(grid) => {
                assert_eq!(grid.data().len(), grid.width() * grid.height());
                assert!(grid
                    .data()
                    .iter()
                    .all(|&v| v == -1 || (0..=100).contains(&v)));
                // Small grids are inflated too (the planner's next step).
                if grid.width() * grid.height() <= 1 << 16 {
                    let inflated = grid.inflate(0.1).expect("a valid grid inflates");
                    assert_eq!(inflated.blocked().len(), grid.data().len());
                }
            }
            Err(e) => says_something(&e),
        }
    }
}

/// A scenario file: parsed and resolved (its map may only be built in: a file it names is
/// looked for in a missing folder), or a named error.
///
/// A byte-order mark before the text changes nothing.
pub fn scenario_toml(data: &[u8]) {
    let Some(toml) = text(data) else { return };
    let unmarked = toml.strip_prefix(BOM).unwrap_or(toml);
    let marked = ScenarioFile::parse(&format!("{BOM}{unmarked}"));
    assert_eq!(
        marked.is_ok(),
        ScenarioFile::parse(toml).is_ok(),
        "a byte-order mark changed the outcome: {:?}",
        marked.err().map(|e| e.to_string())
    );
    match ScenarioFile::parse(toml) {
        Ok(file) => match file.resolve(nowhere()) {
            Ok(s) => {
                assert!(s.poses.len() >= 2, "a scenario has a start and a goal");
                assert!(s.poses.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
                // `[[faults]]`: each in range and written back as it was read.
                for f in &s.faults {
                    assert!(f.validate().is_ok(), "{f:?}");
                    let again = agv_sim::faults::Fault::parse(&f.text());
                    assert_eq!(again.as_ref(), Ok(f), "{}", f.text());
                }
            }
            Err(e) => says_something(&e),
        },
        Err(e) => says_something(&e),
    }
}

/// A path file (`x,y` lines): at least two finite waypoints, none repeating the one before
/// it, or a named error; the same path after a byte-order mark, and with every line after the
/// first written twice (a point standing still is the same path).
pub fn path_csv(data: &[u8]) {
    use agv::cmd::smooth::parse_path;
    let Some(csv) = text(data) else { return };
    match parse_path(csv, "fuzz.csv") {
        Ok(path) => {
            assert!(path.len() >= 2);
            assert!(path.iter().flatten().all(|x| x.is_finite()));
            assert!(path.windows(2).all(|w| w[0] != w[1]), "a repeated point");
            let unmarked = csv.strip_prefix(BOM).unwrap_or(csv);
            let marked = parse_path(&format!("{BOM}{unmarked}"), "fuzz.csv");
            assert_eq!(marked.as_ref().ok(), Some(&path), "{marked:?}");
            let mut lines = csv.lines();
            let mut twice: String = lines.next().map(|l| format!("{l}\n")).unwrap_or_default();
            for l in lines {
                twice.push_str(&format!("{l}\n{l}\n"));
            }
            let doubled = parse_path(&twice, "fuzz.csv");
            assert_eq!(doubled.as_ref().ok(), Some(&path), "{doubled:?}");
        }
        Err(e) => says_something(&e),
    }
}

/// `json` with the value of `key` replaced by [`non_ascii`] text, or `None` when `json` is not
/// an object holding `key`.
fn with_text_at(json: &str, key: &str, data: &[u8]) -> Option<String> {
    let mut v: serde_json::Value = serde_json::from_str(json).ok()?;
    let slot = v.as_object_mut()?.get_mut(key)?;
    *slot = serde_json::Value::String(non_ascii(data));
    Some(v.to_string())
}

/// An error that names `key` (as `` key `K` `` or `` key `K[..` ``).
fn names_key(e: &impl std::fmt::Display, key: &str) {
    let e = e.to_string();
    assert!(
        e.contains(&format!("key `{key}`")) || e.contains(&format!("key `{key}[")),
        "the error does not name `{key}`: {e}"
    );
}

/// One of `keys`, picked by `data` (one variant an input keeps a run's executions fast; the
/// fuzzer's inputs cover the keys).
fn pick<'a>(keys: &[&'a str], data: &[u8]) -> &'a str {
    let h = data.iter().fold(data.len(), |h, &b| {
        h.wrapping_mul(31).wrapping_add(usize::from(b))
    });
    keys[h % keys.len()]
}

/// The keys of a QP problem file.
const QP_KEYS: [&str; 8] = ["P", "q", "c0", "lb", "ub", "G", "h", "u_ref"];

/// Iteration cap of the solvers in these properties.
const MAX_ITER: usize = 2000;

/// Condition number of `P` up to which a `solved` answer must be a KKT point to 1e-6 (scaled):
/// an exact method in double precision loses about `kappa * eps` (1e-8 here); beyond it only
/// finiteness and the bounds are asked.
const KAPPA_EXACT: f64 = 1e8;

fn check_qp_answer(
    who: &str,
    r: &agv::cmd::qp::QpResult,
    bounds: Option<(&[f64], &[f64])>,
    well_conditioned: bool,
) {
    use agv_runtime::solver::SolveStatus;
    if r.info.status == SolveStatus::Solved {
        assert!(
            r.u.iter().all(|x| x.is_finite()),
            "{who}: solved with a non-finite input: {:?}",
            r.u
        );
        assert!(
            r.info.objective.is_finite(),
            "{who}: solved with objective {}",
            r.info.objective
        );
        if let (Some(k), true) = (r.kkt_residual, well_conditioned) {
            assert!(k <= 1e-6, "{who}: solved with a KKT residual of {k:e}");
        }
        if let Some((lb, ub)) = bounds {
            for (i, &u) in r.u.iter().enumerate() {
                let tol = 1e-6 * (1.0 + lb[i].abs().max(ub[i].abs()));
                assert!(
                    u >= lb[i] - tol && u <= ub[i] + tol,
                    "{who}: solved with U[{i}] = {u} outside [{}, {}]",
                    lb[i],
                    ub[i]
                );
            }
        }
    }
}

/// A QP problem file (`agv qp`'s format): solved by the default dual solver with an iteration
/// cap, or a named error.
///
/// A key of a valid file (one, picked by the input) holding non-ASCII text instead is an
/// error naming the key.
pub fn qp_json(data: &[u8]) {
    let Some(json) = text(data) else { return };
    let valid = match solve_text(json, QpSolverKind::Dual, 1e-9, MAX_ITER, 1) {
        Ok(r) => {
            check_qp_answer("dual", &r, None, false);
            true
        }
        Err(e) => {
            says_something(&e);
            false
        }
    };
    let key = pick(&QP_KEYS, data);
    if let Some(bad) = with_text_at(json, key, data) {
        match solve_text(&bad, QpSolverKind::Dual, 1e-9, MAX_ITER, 1) {
            Ok(_) => panic!("text at `{key}` was taken for numbers"),
            Err(e) if valid => names_key(&e, key),
            Err(e) => says_something(&e),
        }
    }
}

/// An NMPC problem file (`agv nmpc`'s format): solved by SQP and by one real-time iteration on
/// the dual solver, inside the file's limits, or a named error.
///
/// A key of a valid file (one, picked by the input) holding non-ASCII text instead is an
/// error naming the key; so is a key the format does not have (a misspelling).
pub fn nmpc_json(data: &[u8]) {
    use agv::cmd::nmpc::{parse_problem_text, ANCHOR_RESULT_KEYS, PROBLEM_KEYS};
    let Some(json) = text(data) else { return };
    let parsed = parse_problem_text(json);
    let valid = parsed.is_ok();
    let key = pick(&PROBLEM_KEYS, data);
    if let Some(bad) = with_text_at(json, key, data) {
        match parse_problem_text(&bad) {
            // `u_prev` may be null: text is not.
            Ok(_) => panic!("text at `{key}` was taken for numbers"),
            Err(e) if valid => names_key(&e, key),
            Err(e) => says_something(&e),
        }
    }
    if let Ok(serde_json::Value::Object(mut o)) = serde_json::from_str(json) {
        // A key of the input's own characters, made unknown.
        let unknown = format!("{}_", non_ascii(data).chars().take(3).collect::<String>());
        assert!(!PROBLEM_KEYS.contains(&unknown.as_str()));
        assert!(!ANCHOR_RESULT_KEYS.contains(&unknown.as_str()));
        o.insert(unknown.clone(), serde_json::Value::from(0.5));
        match parse_problem_text(&serde_json::Value::Object(o).to_string()) {
            Ok(_) => panic!("the unknown key `{unknown}` was read past"),
            Err(e) if valid => names_key(&e, &unknown),
            Err(e) => says_something(&e),
        }
    }
    match parsed {
        Ok(p) => {
            for rti in [false, true] {
                match agv::cmd::nmpc::solve(&p, rti, QpSolverKind::Dual) {
                    Ok(r) => {
                        for u in &r.u {
                            assert!(u.iter().all(|x| x.is_finite()), "input {u:?}");
                            let l = &p.limits;
                            let tol = 1e-6;
                            assert!(
                                u[0] >= l.v_min - tol && u[0] <= l.v_max + tol,
                                "v = {} outside [{}, {}]",
                                u[0],
                                l.v_min,
                                l.v_max
                            );
                            assert!(u[1].abs() <= l.w_max + tol, "w = {}", u[1]);
                            assert!(
                                u[0].abs() + l.k_vw * u[1].abs() <= l.v_lim + tol,
                                "|v| + k |w| = {} over {}",
                                u[0].abs() + l.k_vw * u[1].abs(),
                                l.v_lim
                            );
                        }
                    }
                    Err(e) => says_something(&e),
                }
            }
        }
        Err(e) => says_something(&e),
    }
}

/// Reads finite numbers in `[-scale, scale]` from the bytes, two a number; zeros when they
/// run out.
struct Numbers<'a> {
    data: &'a [u8],
}

impl Numbers<'_> {
    fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    fn next(&mut self, scale: f64) -> f64 {
        let raw = u16::from_le_bytes([self.byte(), self.byte()]);
        scale * (f64::from(raw) / 32767.5 - 1.0)
    }
}

/// Arbitrary finite QPs (`P = M M' + delta I`, with `delta` from zero up, bounds that may
/// cross, input rows and dense rows) through `agv qp`'s four solvers with iteration caps: no
/// panic, and a `solved` answer is finite, inside its bounds and (the dual) a KKT point.
pub fn solvers(data: &[u8]) {
    let mut d = Numbers { data };
    let stages = 1 + usize::from(d.byte() % 5);
    let n = 2 * stages;
    let rows_per_stage = usize::from(d.byte() % 3);
    let dense = usize::from(d.byte() % 3);
    let delta = [0.0, 1e-9, 1e-3, 1.0][usize::from(d.byte() % 4)];
    let crossing = d.byte().is_multiple_of(8);
    let mut m = vec![0.0; n * n];
    for x in &mut m {
        *x = d.next(3.0);
    }
    let mut p = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            p[i][j] = (0..n).map(|k| m[i * n + k] * m[j * n + k]).sum::<f64>();
        }
        p[i][i] += delta;
    }
    let q: Vec<f64> = (0..n).map(|_| d.next(5.0)).collect();
    let (mut lb, mut ub) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let (a, b) = (d.next(2.0), d.next(2.0));
        (lb[i], ub[i]) = if crossing {
            (a, b)
        } else {
            (a.min(b), a.max(b))
        };
    }
    let mut g = Vec::new();
    let mut h = Vec::new();
    for s in 0..stages {
        for _ in 0..rows_per_stage {
            let mut row = vec![0.0; n];
            row[2 * s] = d.next(1.0);
            row[2 * s + 1] = d.next(1.0);
            g.push(row);
            h.push(d.next(2.0));
        }
    }
    for _ in 0..dense {
        g.push((0..n).map(|_| d.next(1.0)).collect());
        h.push(d.next(2.0));
    }
    let eig = faer::Mat::from_fn(n, n, |i, j| p[i][j])
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .expect("a symmetric eigenvalue problem of 10 x 10");
    let (lo, hi) = (eig[0], eig[n - 1]);
    let well_conditioned = lo > 0.0 && hi <= KAPPA_EXACT * lo;
    let json = serde_json::json!({
        "P": p, "q": q, "c0": 0.0, "lb": lb, "ub": ub, "G": g, "h": h,
    })
    .to_string();
    for solver in [
        QpSolverKind::Dual,
        QpSolverKind::ActiveSet,
        QpSolverKind::Fista,
        QpSolverKind::Admm,
    ] {
        match solve_text(&json, solver, 1e-8, MAX_ITER, 1) {
            Ok(r) => check_qp_answer(
                &format!("{solver:?}"),
                &r,
                Some((&lb, &ub)),
                well_conditioned,
            ),
            Err(e) => says_something(&e),
        }
    }
}

//! `agv qp`: one condensed QP (the anchors' `qp_data.json` format), by default with the dual
//! active-set solver; `--solver` picks another of the engine's.

use super::json::{f64_key, mat_key, parse_object, read_object, vec_key, Object};
use super::output::say;
use super::CliError;
use agv_runtime::solver::dual::{DualLayout, DualQp, DualSettings, Row, Status};
use agv_runtime::solver::{
    check_symmetric, zero_row_tol, ActiveSetQp, ActiveSetSettings, AdmmQp, AdmmSettings, FistaQp,
    FistaSettings, InputSet, SolveInfo, SolveStatus, WarmStart, Weights,
};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Inputs per stage of the files this reads (the unicycle's `(v, w)`).
const NU: usize = 2;

/// The solvers `--solver` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum QpSolverKind {
    /// The dual active set (exact; the default).
    Dual,
    /// The primal active set (exact; rows acting on one stage's inputs only).
    ActiveSet,
    /// FISTA (to `--eps`).
    Fista,
    /// ADMM (to `--eps`).
    Admm,
}

impl QpSolverKind {
    fn as_str(self) -> &'static str {
        match self {
            QpSolverKind::Dual => "dual",
            QpSolverKind::ActiveSet => "active_set",
            QpSolverKind::Fista => "fista",
            QpSolverKind::Admm => "admm",
        }
    }
}

/// Solve one condensed QP `min 0.5 U'PU + q'U + c0, lb <= U <= ub, G U <= h`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  agv qp --problem ../shared/anchors/reference/qp_data.json\n  \
agv qp --problem ../shared/anchors/reference/qp_data.json --solver fista\n\n\
Any even number of variables (2 inputs per stage) and any rows of G: rows acting on one stage's\n\
inputs are that stage's input rows (any number per stage), other rows are dense rows (dual solver\n\
only). solve_time_us is the median of --repeats cold solves with the factor of P cached (DAQP's\n\
own accounting), setup_time_us the median of as many set-ups (the factor of P: what a new\n\
model costs)."
)]
pub struct Args {
    /// JSON file with keys P (n x n), q (n), c0, lb (n), ub (n), G (m x n), h (m), and
    /// optionally u_ref (2: the start of FISTA and ADMM, tiled).
    #[arg(long)]
    pub problem: PathBuf,
    /// The solver.
    #[arg(long, value_enum, default_value_t = QpSolverKind::Dual)]
    pub solver: QpSolverKind,
    /// Tolerance of FISTA and ADMM (the active sets are exact).
    #[arg(long, default_value_t = 1e-10)]
    pub eps: f64,
    /// Iteration cap.
    #[arg(long, default_value_t = 20000)]
    pub max_iter: usize,
    /// Timed repetitions of the set-up and of the solve (medians reported), 1 to 100000.
    #[arg(long, default_value_t = 200)]
    pub repeats: usize,
}

/// The solved QP.
pub struct QpResult {
    /// The inputs.
    pub u: Vec<f64>,
    /// What the solver reported.
    pub info: SolveInfo,
    /// Median set-up time (s).
    pub setup_time_s: f64,
    /// Median solve time (s).
    pub solve_time_s: f64,
    /// Factorisations of `P` (the dual solver), if counted.
    pub refactorizations: Option<u64>,
    /// The conflicting rows when infeasible (the dual solver): their names.
    pub infeasible_rows: Vec<String>,
    /// The exactness certificate (the dual solver): the KKT residual scaled by
    /// `max(1, |P| |U|, |q|)`.
    pub kkt_residual: Option<f64>,
}

/// A QP read from a file, split for the engine: the bounds, the rows acting on one stage's
/// inputs (padded to the same number per stage with inactive zero rows) and the other rows.
struct Problem {
    n: usize,
    stages: usize,
    /// Column-major.
    p: Vec<f64>,
    q: Vec<f64>,
    c0: f64,
    lb: Vec<f64>,
    ub: Vec<f64>,
    /// Input rows per stage after padding.
    m: usize,
    /// `stages * m` rows of `NU`, stage-major, and their right-hand sides.
    g: Vec<[f64; NU]>,
    h: Vec<f64>,
    /// Original row index of each input row (`None` for padding).
    g_origin: Vec<Option<usize>>,
    /// Dense rows (row-major, `n` each), their right-hand sides and original indices.
    a: Vec<f64>,
    b: Vec<f64>,
    a_origin: Vec<usize>,
    /// Rows of zeros whose `h` is below `-zero_row_tol`: no point satisfies them.
    broken_zero_rows: Vec<usize>,
    start: Vec<f64>,
}

/// Most variables of a problem: a dense `P` of 8 MB, factored in well under a second.
pub const MAX_VARIABLES: usize = 1024;

/// Wall-time cap of one solve (s): a solve that runs longer stops with `max_time`.
pub const SOLVE_TIME_CAP_S: f64 = 10.0;

/// Wall time the timed repetitions of one measurement may take together (s); at least one
/// repetition runs.
pub const TIMING_BUDGET_S: f64 = 5.0;

fn parse_problem(o: &Object) -> Result<Problem, CliError> {
    let rows = o.get("P").and_then(|v| v.as_array()).map_or(0, Vec::len);
    let n = rows;
    if n == 0 || !n.is_multiple_of(NU) {
        return Err(CliError::Input(format!(
            "key `P`: {n} rows; expected n x n with n a positive multiple of {NU} (two inputs per stage)"
        )));
    }
    if n > MAX_VARIABLES {
        return Err(CliError::Input(format!(
            "key `P`: {n} variables; at most {MAX_VARIABLES} are accepted"
        )));
    }
    let stages = n / NU;
    let pm = mat_key(o, "P", Some(n), Some(n))?;
    let q = vec_key(o, "q", Some(n))?;
    let c0 = f64_key(o, "c0")?;
    let lb = vec_key_inf(o, "lb", n)?;
    let ub = vec_key_inf(o, "ub", n)?;
    let gm = mat_key(o, "G", None, Some(n))?;
    let hv = vec_key(o, "h", Some(gm.len()))?;
    let mut per_stage: Vec<Vec<usize>> = vec![Vec::new(); stages];
    let mut dense = Vec::new();
    let mut broken_zero_rows = Vec::new();
    for (r, row) in gm.iter().enumerate() {
        let nz: Vec<usize> = (0..n).filter(|&j| row[j] != 0.0).collect();
        match nz.first() {
            // A row of zeros holds when h is not below rounding; beyond that no point
            // satisfies it, which the solve reports as `infeasible`.
            None if hv[r] < -zero_row_tol::<f64>() => broken_zero_rows.push(r),
            None => {}
            Some(&j0) if nz.iter().all(|&j| j / NU == j0 / NU) => per_stage[j0 / NU].push(r),
            Some(_) => dense.push(r),
        }
    }
    let m = per_stage.iter().map(Vec::len).max().unwrap_or(0);
    let (mut g, mut h, mut g_origin) = (Vec::new(), Vec::new(), Vec::new());
    for (i, rows) in per_stage.iter().enumerate() {
        for k in 0..m {
            match rows.get(k) {
                Some(&r) => {
                    g.push([gm[r][NU * i], gm[r][NU * i + 1]]);
                    h.push(hv[r]);
                    g_origin.push(Some(r));
                }
                None => {
                    g.push([0.0; NU]);
                    h.push(f64::INFINITY);
                    g_origin.push(None);
                }
            }
        }
    }
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            p[j * n + i] = pm[i][j];
        }
    }
    // The dual reads only the lower triangle: an asymmetric P would be solved as another QP.
    check_symmetric(&p, n).map_err(setup_error)?;
    let start: Vec<f64> = match o.get("u_ref") {
        Some(v) => {
            let ur = super::json::vec_of("u_ref", v, Some(NU))?;
            (0..n).map(|j| ur[j % NU]).collect()
        }
        None => vec![0.0; n],
    };
    Ok(Problem {
        n,
        stages,
        p,
        q,
        c0,
        lb,
        ub,
        m,
        g,
        h,
        g_origin,
        a: dense.iter().flat_map(|&r| gm[r].iter().copied()).collect(),
        b: dense.iter().map(|&r| hv[r]).collect(),
        a_origin: dense,
        broken_zero_rows,
        start,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Times `f` `repeats` times; the median in seconds.
fn timed(repeats: usize, mut f: impl FnMut()) -> f64 {
    let mut t = Vec::with_capacity(repeats);
    let start = Instant::now();
    for _ in 0..repeats {
        let t0 = Instant::now();
        f();
        t.push(t0.elapsed().as_secs_f64());
        if start.elapsed().as_secs_f64() > TIMING_BUDGET_S {
            break;
        }
    }
    median(t)
}

fn setup_error(e: impl std::fmt::Display) -> CliError {
    CliError::Input(format!("key `P`: {e}"))
}

/// Reads and solves the QP in `path`.
///
/// # Errors
/// [`CliError::Input`] for a bad file (naming the key), [`CliError::Internal`] otherwise.
pub fn solve_file(
    path: &Path,
    solver: QpSolverKind,
    eps: f64,
    max_iter: usize,
    repeats: usize,
) -> Result<QpResult, CliError> {
    solve_object(&read_object(path)?, solver, eps, max_iter, repeats)
}

/// Solves the QP of a problem file's text (what [`solve_file`] does after reading it).
///
/// # Errors
/// As [`solve_file`].
pub fn solve_text(
    text: &str,
    solver: QpSolverKind,
    eps: f64,
    max_iter: usize,
    repeats: usize,
) -> Result<QpResult, CliError> {
    solve_object(&parse_object(text)?, solver, eps, max_iter, repeats)
}

fn solve_object(
    o: &Object,
    solver: QpSolverKind,
    eps: f64,
    max_iter: usize,
    repeats: usize,
) -> Result<QpResult, CliError> {
    let p = parse_problem(o)?;
    if solver != QpSolverKind::Dual && !p.a_origin.is_empty() {
        return Err(CliError::Input(format!(
            "key `G`: row {} acts on inputs of more than one stage; only --solver dual takes such rows",
            p.a_origin[0]
        )));
    }
    if !p.broken_zero_rows.is_empty() {
        return Ok(infeasible_at_zero_rows(&p));
    }
    match solver {
        QpSolverKind::Dual => solve_dual(&p, max_iter, repeats),
        _ => solve_core(&p, solver, eps, max_iter, repeats),
    }
}

/// The answer for a QP with a row `0 <= h < -tol`: `infeasible`, those rows named, no solve.
fn infeasible_at_zero_rows(p: &Problem) -> QpResult {
    QpResult {
        u: vec![0.0; p.n],
        info: SolveInfo {
            status: SolveStatus::Infeasible,
            iterations: 0,
            qp_iterations: 0,
            primal_residual: f64::INFINITY,
            dual_residual: f64::INFINITY,
            objective: f64::NAN,
            solve_time_s: 0.0,
            active: 0,
        },
        setup_time_s: 0.0,
        solve_time_s: 0.0,
        refactorizations: None,
        infeasible_rows: p
            .broken_zero_rows
            .iter()
            .map(|r| format!("G[{r}]"))
            .collect(),
        kkt_residual: None,
    }
}

fn solve_dual(p: &Problem, max_iter: usize, repeats: usize) -> Result<QpResult, CliError> {
    let layout = DualLayout::new(NU, p.stages, p.m, p.b.len());
    let settings = DualSettings {
        max_iter,
        ..DualSettings::default()
    };
    let deadline = |t0: Instant| move || t0.elapsed().as_secs_f64() > SOLVE_TIME_CAP_S;
    let mut qp = DualQp::new(
        layout,
        settings,
        vec![0.0; layout.real_len()],
        vec![0u16; layout.index_len()],
    )
    .map_err(|e| CliError::Input(format!("the problem's size: {e}")))?;
    qp.set_input_rows(p.g.as_flattened())
        .map_err(|e| CliError::Input(format!("key `G`: {e}")))?;
    qp.set_dense_rows(&p.a)
        .map_err(|e| CliError::Input(format!("key `G`: {e}")))?;
    qp.set_hessian(&p.p).map_err(setup_error)?;
    let solve = |qp: &mut DualQp<f64, Vec<f64>, Vec<u16>>| {
        let mut expired = deadline(Instant::now());
        qp.solve_timed(
            agv_runtime::solver::dual::Data {
                q: &p.q,
                lb: &p.lb,
                ub: &p.ub,
                h: &p.h,
                b: &p.b,
            },
            WarmStart::Cold,
            &mut expired,
        )
    };
    let info = solve(&mut qp);
    // The factorisations of this problem's solve (the timing below repeats the set-up).
    let refactorizations = qp.refactorizations();
    let setup_time_s = timed(repeats, || {
        let _ = qp.set_hessian(&p.p);
    });
    let solve_time_s = timed(repeats, || {
        let _ = solve(&mut qp);
    });
    let kkt = qp.kkt_residual(&p.q, &p.lb, &p.ub, &p.h, &p.b);
    let name = |code: u16| -> String {
        match Row::from_code(code, p.n, p.m, p.stages) {
            Row::Upper(j) => format!("ub[{j}]"),
            Row::Lower(j) => format!("lb[{j}]"),
            Row::Input { stage, row } => {
                let r = p.g_origin[stage * p.m + row].map_or(usize::MAX, |r| r);
                format!("G[{r}]")
            }
            Row::Dense(k) => format!("G[{}]", p.a_origin[k]),
        }
    };
    let solved = info.status == Status::Solved;
    Ok(QpResult {
        u: qp.solution().to_vec(),
        info: SolveInfo {
            objective: info.objective + p.c0,
            solve_time_s,
            ..info
        },
        setup_time_s,
        solve_time_s,
        refactorizations: Some(refactorizations),
        infeasible_rows: qp.infeasible_rows().iter().map(|&c| name(c)).collect(),
        kkt_residual: solved.then(|| kkt.max_scaled()),
    })
}

fn solve_core(
    p: &Problem,
    solver: QpSolverKind,
    eps: f64,
    max_iter: usize,
    repeats: usize,
) -> Result<QpResult, CliError> {
    let mut set = InputSet::<NU>::uniform(
        p.stages,
        [0.0; NU],
        [0.0; NU],
        &vec![[0.0; NU]; p.m],
        &vec![0.0; p.m],
    );
    for i in 0..p.stages {
        set.lb[i] = [p.lb[NU * i], p.lb[NU * i + 1]];
        set.ub[i] = [p.ub[NU * i], p.ub[NU * i + 1]];
    }
    set.g.copy_from_slice(&p.g);
    set.h.copy_from_slice(&p.h);
    // The weights only shape the model's Hessian, which a loaded QP replaces.
    let w = Weights::<3, NU>::diagonal([1.0; 3], [1.0; NU], [0.0; NU]);
    let limits = |e: agv_runtime::solver::SetupError| CliError::Input(format!("the limits: {e}"));
    let start = WarmStart::Given(&p.start);
    macro_rules! run {
        ($qp:expr) => {{
            let mut qp = $qp;
            qp.load_qp(&p.p, &p.q, p.c0).map_err(setup_error)?;
            let info = qp.solve_qp(start);
            let setup_time_s = timed(repeats, || {
                let _ = qp.load_qp(&p.p, &p.q, p.c0);
            });
            let solve_time_s = timed(repeats, || {
                let _ = qp.solve_qp(start);
            });
            let _ = qp.solve_qp(start);
            QpResult {
                u: qp.solution_flat().to_vec(),
                info: SolveInfo {
                    solve_time_s,
                    ..info
                },
                setup_time_s,
                solve_time_s,
                refactorizations: None,
                infeasible_rows: Vec::new(),
                kkt_residual: None,
            }
        }};
    }
    Ok(match solver {
        QpSolverKind::ActiveSet => run!(ActiveSetQp::<3, NU>::new(
            p.stages,
            w,
            &set,
            ActiveSetSettings {
                max_iter,
                ..ActiveSetSettings::default()
            }
        )
        .map_err(limits)?),
        QpSolverKind::Fista => run!(FistaQp::<3, NU>::new(
            p.stages,
            w,
            &set,
            FistaSettings {
                eps_abs: eps,
                max_iter,
                measure_time: false,
                time_limit: SOLVE_TIME_CAP_S,
                ..FistaSettings::default()
            }
        )
        .map_err(limits)?),
        QpSolverKind::Admm => run!(AdmmQp::<3, NU>::new(
            p.stages,
            w,
            &set,
            AdmmSettings {
                eps_abs: eps,
                eps_rel: eps,
                max_iter,
                measure_time: false,
                time_limit: SOLVE_TIME_CAP_S,
                ..AdmmSettings::default()
            }
        )
        .map_err(limits)?),
        QpSolverKind::Dual => unreachable!("solved by solve_dual"),
    })
}

fn vec_key_inf(o: &Object, key: &str, n: usize) -> Result<Vec<f64>, CliError> {
    // Bounds may be +-inf, written as null or as large numbers; NaN is rejected.
    let v = o
        .get(key)
        .ok_or_else(|| CliError::Input(format!("key `{key}`: missing")))?;
    let arr = v
        .as_array()
        .ok_or_else(|| CliError::Input(format!("key `{key}`: expected an array of {n} numbers")))?;
    if arr.len() != n {
        return Err(CliError::Input(format!(
            "key `{key}`: expected {n} numbers, found {}",
            arr.len()
        )));
    }
    arr.iter()
        .enumerate()
        .map(|(i, x)| match x {
            serde_json::Value::Null => Ok(if key == "lb" {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }),
            _ => x.as_f64().ok_or_else(|| {
                CliError::Input(format!("key `{key}[{i}]`: expected a number, found {x}"))
            }),
        })
        .collect()
}

/// Runs `agv qp`.
///
/// # Errors
/// As [`solve_file`].
pub fn run(a: Args) -> Result<(), CliError> {
    if !(a.eps.is_finite() && a.eps > 0.0) {
        return Err(CliError::Input(format!(
            "--eps {} must be finite and > 0",
            a.eps
        )));
    }
    if !(1..=100_000).contains(&a.repeats) {
        return Err(CliError::Input(format!(
            "--repeats {} must lie in 1..=100000",
            a.repeats
        )));
    }
    if !(1..=10_000_000).contains(&a.max_iter) {
        return Err(CliError::Input(format!(
            "--max-iter {} must lie in 1..=10000000",
            a.max_iter
        )));
    }
    let r = solve_file(&a.problem, a.solver, a.eps, a.max_iter, a.repeats)?;
    let u: Vec<[f64; 2]> = r.u.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let mut out = json!({
        "solver": a.solver.as_str(),
        "iterations": r.info.iterations,
        "setup_time_us": r.setup_time_s * 1e6,
        "solve_time_us": r.solve_time_s * 1e6,
        "status": r.info.status.as_str(),
    });
    // Numbers that are not defined (no solution) are left out, never written as null.
    if r.u.iter().all(|x| x.is_finite()) {
        out["U"] = json!(u);
    }
    if r.info.objective.is_finite() {
        out["objective"] = json!(r.info.objective);
    }
    if r.info.primal_residual.is_finite() {
        out["residual"] = json!(r.info.primal_residual);
    }
    if let Some(k) = r.refactorizations {
        out["refactorizations"] = json!(k);
    }
    if let Some(k) = r.kkt_residual {
        out["kkt_residual"] = json!(k);
    }
    if !r.infeasible_rows.is_empty() {
        out["infeasible_rows"] = json!(r.infeasible_rows);
    }
    say!("{}", super::output::json_text(&out)?)?;
    Ok(())
}

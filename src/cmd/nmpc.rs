//! `agv nmpc`: one tracking NMPC problem (the anchors' `tracking_nmpc_result.json` format)
//! by Gauss-Newton SQP (or one real-time iteration) on a generated condensed solver (the dual
//! active set by default).

use super::json::{dt_key, f64_key, mat_key, read_object, vec_key, weight_key, Object};
use super::output::say;
use super::qp::QpSolverKind;
use super::CliError;
use agv_controllers::solvers::{
    UnicycleActiveSet20, UnicycleAdmm20, UnicycleDual20, UnicycleFista20,
};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::nmpc::{Nmpc, NmpcSettings};
use agv_runtime::solver::{
    ActiveSetQp, ActiveSetSettings, AdmmQp, AdmmSettings, DualQpSolver, DualSettings, FistaQp,
    FistaSettings, InputSet, LtvQp, SolveInfo, WarmStart, Weights,
};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Solve one tracking NMPC problem (`equ:MPC_new`) given as JSON.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  agv nmpc --problem ../shared/anchors/reference/tracking_nmpc_result.json\n\n\
Keys: z0 (3), r (H+1 rows of 3: r_0..r_H), u_ref (2), dt (number or H numbers), optional u_prev (2);\n\
optional overrides Q (3 or 3x3), R (2 or 2x2), S (2 or 2x2), v_min, v_max, w_max, k_vw, v_lim.\n\
Any other key is refused (the anchors' result keys, U_opt, J_opt, ..., are read past).\n\
Ranges: |x|, |y| of z0 and r <= 1e4 m, |theta| <= 1000 rad; |u_prev|, |u_ref| <= 1000; 0 <= dt <= 10 s;\n\
entries of Q, R, S within 1e6 in size, diagonals >= 0; the limits within 1000."
)]
pub struct Args {
    /// The problem file.
    #[arg(long)]
    pub problem: PathBuf,
    /// One linearisation and one QP (real-time iteration) instead of SQP to convergence.
    #[arg(long)]
    pub rti: bool,
    /// The QP solver.
    #[arg(long, value_enum, default_value_t = QpSolverKind::Dual)]
    pub solver: QpSolverKind,
}

/// A solved NMPC problem.
pub struct NmpcResult {
    /// Inputs `u_0..u_{H-1}`.
    pub u: Vec<[f64; 2]>,
    /// Predicted states `z_1..z_H` (nonlinear rollout).
    pub z: Vec<[f64; 3]>,
    /// What the NMPC reported.
    pub info: SolveInfo,
    /// Wall time of the solve in microseconds.
    pub solve_time_us: f64,
}

/// The tracking problem read from a file.
pub struct Problem {
    /// Initial pose.
    pub z0: [f64; 3],
    /// References `r_1..r_H`, flattened.
    pub refs: Vec<f64>,
    /// Input references, flattened (u_ref tiled).
    pub u_ref: Vec<f64>,
    /// Steps.
    pub dt: Vec<f64>,
    /// The input applied last.
    pub u_prev: Option<[f64; 2]>,
    /// Weights.
    pub weights: Weights<3, 2>,
    /// Limits.
    pub limits: KinematicLimits,
}

/// The anchors' weights (../shared/anchors/common.py): `Q = diag(1, 1, 0.01)`,
/// `R = diag(0.5, 0.023)`, `S = diag(0.1, 0.05)`.
pub fn anchor_weights() -> Weights<3, 2> {
    UnicycleFista20::default_weights()
}

/// Reads a problem file.
///
/// # Errors
/// [`CliError::Input`] naming the key and what is wrong.
pub fn read_problem(path: &Path) -> Result<Problem, CliError> {
    let o = read_object(path)?;
    parse_problem(&o)
}

/// Reads a problem from a file's text (what [`read_problem`] does after reading it).
///
/// # Errors
/// As [`read_problem`].
pub fn parse_problem_text(text: &str) -> Result<Problem, CliError> {
    parse_problem(&super::json::parse_object(text)?)
}

/// Wall-time cap of one NMPC solve (s), shared by its QPs: each of the SQP's at most
/// `max_sqp_iter` QPs stops at its share with `max_time` (the primal active set is bounded by
/// its iteration cap instead).
pub const SOLVE_TIME_CAP_S: f64 = 10.0;

/// The longest horizon a problem file may have: the condensed QP of `H` steps is dense in
/// `2H` inputs (`H = 500`: an 8 MB Hessian, factored in milliseconds).
pub const MAX_HORIZON: usize = 500;

/// The keys of a problem file.
pub const PROBLEM_KEYS: [&str; 13] = [
    "z0", "r", "u_ref", "dt", "u_prev", "Q", "R", "S", "v_min", "v_max", "w_max", "k_vw", "v_lim",
];

/// The results in the anchors' `tracking_nmpc_result.json` (a problem file with IPOPT's answer
/// beside it): read past, not used.
pub const ANCHOR_RESULT_KEYS: [&str; 9] = [
    "machine",
    "nlpsol_build_s(2 solvers)",
    "J_opt",
    "J_check_by_simulation",
    "max_violation",
    "active_constraints(count of stages)",
    "U_opt",
    "Z_opt",
    "timings",
];

/// Refuses a key that is neither a problem key nor one of the anchors' results: a misspelt
/// key (`v_mx`) would otherwise leave its setting at the default without a word.
fn known_keys(o: &Object) -> Result<(), CliError> {
    match o
        .keys()
        .find(|k| !PROBLEM_KEYS.contains(&k.as_str()) && !ANCHOR_RESULT_KEYS.contains(&k.as_str()))
    {
        None => Ok(()),
        Some(k) => Err(CliError::Input(format!(
            "key `{k}`: unknown; a problem's keys are {}",
            PROBLEM_KEYS.join(", ")
        ))),
    }
}

/// Largest `|x|`, `|y|` of a pose in `z0` and `r` (m): a map of the largest size read
/// (2^24 cells) at 1 m cells is 4 km across.
pub const MAX_POSITION_M: f64 = 1e4;
/// Largest `|theta|` in `z0` and `r` (rad): headings may be unwrapped, over some 160 turns.
pub const MAX_HEADING_RAD: f64 = 1e3;
/// Largest `|v|`, `|w|` of `u_prev` and `u_ref` (m/s, rad/s): the limits' own bound
/// ([`agv_runtime::limits::MAX_LIMIT`], as `v_max`).
pub const MAX_INPUT: f64 = agv_runtime::limits::MAX_LIMIT;
/// Largest step `dt` (s): the anchors' is 0.05.
pub const MAX_DT_S: f64 = 10.0;
/// Largest entry of `Q`, `R`, `S` in size: weights span six decades above 1 (the anchors'
/// smallest is 0.01), beyond which the condensed QP's conditioning, not the problem, decides.
pub const MAX_WEIGHT: f64 = 1e6;

/// `Err` naming `key` unless `lo <= x <= hi`; `rule` says the range.
fn within(key: &str, x: f64, lo: f64, hi: f64, rule: &str) -> Result<(), CliError> {
    if (lo..=hi).contains(&x) {
        Ok(())
    } else {
        // 1e300, not its 301 digits.
        let shown = if x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
            format!("{x:e}")
        } else {
            format!("{x}")
        };
        Err(CliError::Input(format!(
            "key `{key}`: {shown} is out of range: allowed {rule}"
        )))
    }
}

/// A pose of `z0` or `r` (named `key`) within [`MAX_POSITION_M`] and [`MAX_HEADING_RAD`].
fn pose_within(key: &str, p: &[f64]) -> Result<(), CliError> {
    let (m, rad) = (MAX_POSITION_M, MAX_HEADING_RAD);
    within(&format!("{key}[0]"), p[0], -m, m, "|x| <= 1e4 m")?;
    within(&format!("{key}[1]"), p[1], -m, m, "|y| <= 1e4 m")?;
    within(&format!("{key}[2]"), p[2], -rad, rad, "|theta| <= 1000 rad")
}

/// An input `(v, w)` of `u_prev` or `u_ref` within [`MAX_INPUT`].
fn input_within(key: &str, u: &[f64]) -> Result<(), CliError> {
    for (i, &x) in u.iter().enumerate() {
        let rule = "|v|, |w| <= 1000 (m/s, rad/s), as the limits";
        within(&format!("{key}[{i}]"), x, -MAX_INPUT, MAX_INPUT, rule)?;
    }
    Ok(())
}

/// A weight as the file gives it (a diagonal or rows) within [`MAX_WEIGHT`], its diagonal
/// `>= 0`.
fn weight_within<const N: usize>(o: &Object, key: &str, m: &[[f64; N]; N]) -> Result<(), CliError> {
    let Some(v) = o.get(key) else {
        return Ok(());
    };
    let diagonal = v
        .as_array()
        .is_some_and(|a| a.iter().all(serde_json::Value::is_number));
    let (w, diag_rule, rule) = (
        MAX_WEIGHT,
        "0 <= a diagonal entry <= 1e6",
        "|an entry| <= 1e6",
    );
    for i in 0..N {
        for j in 0..N {
            let name = if diagonal {
                format!("{key}[{i}]")
            } else {
                format!("{key}[{i}][{j}]")
            };
            if i == j {
                within(&name, m[i][j], 0.0, w, diag_rule)?;
            } else if !diagonal {
                within(&name, m[i][j], -w, w, rule)?;
            }
        }
    }
    Ok(())
}

fn parse_problem(o: &Object) -> Result<Problem, CliError> {
    known_keys(o)?;
    let z0 = vec_key(o, "z0", Some(3))?;
    let r = mat_key(o, "r", None, Some(3))?;
    if r.len() < 2 {
        return Err(CliError::Input(format!(
            "key `r`: expected H+1 >= 2 rows (r_0..r_H), found {}",
            r.len()
        )));
    }
    let h = r.len() - 1;
    if h > MAX_HORIZON {
        return Err(CliError::Input(format!(
            "key `r`: a horizon of {h} steps; at most {MAX_HORIZON} are accepted"
        )));
    }
    pose_within("z0", &z0)?;
    for (k, row) in r.iter().enumerate() {
        pose_within(&format!("r[{k}]"), row)?;
    }
    let u_ref = vec_key(o, "u_ref", Some(2))?;
    input_within("u_ref", &u_ref)?;
    let dt = dt_key(o, "dt", h)?;
    let one_dt = !o.get("dt").is_some_and(serde_json::Value::is_array);
    for (i, &x) in dt.iter().enumerate() {
        let key = if one_dt {
            "dt".to_string()
        } else {
            format!("dt[{i}]")
        };
        within(&key, x, 0.0, MAX_DT_S, "0 <= dt <= 10 s")?;
    }
    let u_prev = match o.get("u_prev") {
        None | Some(serde_json::Value::Null) => None,
        Some(v) => {
            let u = super::json::vec_of("u_prev", v, Some(2))?;
            input_within("u_prev", &u)?;
            Some([u[0], u[1]])
        }
    };
    let base = anchor_weights();
    let mut weights = Weights {
        q: weight_key(o, "Q", base.q)?,
        qf: base.qf,
        r: weight_key(o, "R", base.r)?,
        s: weight_key(o, "S", base.s)?,
        rate_from_previous: u_prev.is_some(),
    };
    weights.qf = weights.q;
    weight_within(o, "Q", &weights.q)?;
    weight_within(o, "R", &weights.r)?;
    weight_within(o, "S", &weights.s)?;
    weights
        .validate()
        .map_err(|e| CliError::Input(format!("weights: {e}")))?;
    let mut limits = KinematicLimits::default();
    for (key, slot) in [
        ("v_min", &mut limits.v_min),
        ("v_max", &mut limits.v_max),
        ("w_max", &mut limits.w_max),
        ("k_vw", &mut limits.k_vw),
        ("v_lim", &mut limits.v_lim),
    ] {
        if o.contains_key(key) {
            *slot = f64_key(o, key)?;
        }
    }
    limits
        .validate()
        .map_err(|e| CliError::Input(format!("the limits: {e}")))?;
    Ok(Problem {
        z0: [z0[0], z0[1], z0[2]],
        refs: r[1..].iter().flatten().copied().collect(),
        u_ref: (0..h).flat_map(|_| [u_ref[0], u_ref[1]]).collect(),
        dt,
        u_prev,
        weights,
        limits,
    })
}

fn run_nmpc<S: LtvQp<3, 2, Real = f64>>(
    qp: S,
    p: &Problem,
    rti: bool,
) -> Result<NmpcResult, CliError> {
    let settings = NmpcSettings {
        mode: if rti {
            agv_runtime::nmpc::NmpcMode::RealTimeIteration
        } else {
            agv_runtime::nmpc::NmpcMode::Sqp
        },
        ..NmpcSettings::default()
    };
    let mut nmpc = Nmpc::new(qp, settings).map_err(|e| CliError::Internal(e.to_string()))?;
    let t0 = Instant::now();
    let info = nmpc.solve(
        &p.z0,
        &p.refs,
        &p.u_ref,
        &p.dt,
        p.u_prev.as_ref().map(|u| &u[..]),
        WarmStart::Cold,
    );
    let solve_time_us = t0.elapsed().as_secs_f64() * 1e6;
    let u = nmpc
        .inputs()
        .chunks_exact(2)
        .map(|c| [c[0], c[1]])
        .collect();
    let z = nmpc.states()[3..]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Ok(NmpcResult {
        u,
        z,
        info,
        solve_time_us,
    })
}

/// Solves a problem with `solver`: the generated H = 20 solver when H = 20, the run-time one
/// of that kind otherwise.
///
/// # Errors
/// [`CliError::Input`] when the limits admit no input.
pub fn solve(p: &Problem, rti: bool, solver: QpSolverKind) -> Result<NmpcResult, CliError> {
    let h = p.dt.len();
    // Exactly the problem's limits (four diamond rows when it may reverse).
    let set = InputSet::from_limits_exact(h, &p.limits);
    // Each QP of the SQP gets its share of the solve's time cap (the iterative solvers have
    // no bound on their work otherwise: ADMM at H = 500 with u_prev = 1e6 ran 48 s).
    let time_limit = SOLVE_TIME_CAP_S / NmpcSettings::default().max_sqp_iter as f64;
    let fista = FistaSettings {
        eps_abs: 1e-10,
        max_iter: 20000,
        time_limit,
        ..FistaSettings::default()
    };
    let admm = AdmmSettings {
        eps_abs: 1e-10,
        eps_rel: 1e-10,
        max_iter: 20000,
        time_limit,
        ..AdmmSettings::default()
    };
    let dual = DualSettings {
        time_limit,
        ..DualSettings::default()
    };
    let active = ActiveSetSettings::default();
    let e = |e| CliError::Input(format!("the limits admit no motion: {e}"));
    let w = p.weights;
    let twenty = h == UnicycleDual20::HORIZON && set.rows_per_stage == UnicycleDual20::INPUT_ROWS;
    match (solver, twenty) {
        (QpSolverKind::Dual, true) => {
            run_nmpc(UnicycleDual20::new(w, &set, dual).map_err(e)?, p, rti)
        }
        (QpSolverKind::Dual, false) => run_nmpc(
            DualQpSolver::<3, 2>::new(h, w, &set, dual).map_err(e)?,
            p,
            rti,
        ),
        (QpSolverKind::ActiveSet, true) => run_nmpc(
            UnicycleActiveSet20::new(w, &set, active).map_err(e)?,
            p,
            rti,
        ),
        (QpSolverKind::ActiveSet, false) => run_nmpc(
            ActiveSetQp::<3, 2>::new(h, w, &set, active).map_err(e)?,
            p,
            rti,
        ),
        (QpSolverKind::Fista, true) => {
            run_nmpc(UnicycleFista20::new(w, &set, fista).map_err(e)?, p, rti)
        }
        (QpSolverKind::Fista, false) => {
            run_nmpc(FistaQp::<3, 2>::new(h, w, &set, fista).map_err(e)?, p, rti)
        }
        (QpSolverKind::Admm, true) => {
            run_nmpc(UnicycleAdmm20::new(w, &set, admm).map_err(e)?, p, rti)
        }
        (QpSolverKind::Admm, false) => {
            run_nmpc(AdmmQp::<3, 2>::new(h, w, &set, admm).map_err(e)?, p, rti)
        }
    }
}

/// Runs `agv nmpc`.
///
/// # Errors
/// As [`read_problem`] and [`solve`].
pub fn run(a: Args) -> Result<(), CliError> {
    let p = read_problem(&a.problem)?;
    let r = solve(&p, a.rti, a.solver)?;
    let out = json!({
        "U": r.u,
        "Z": r.z,
        "J": r.info.objective,
        "sqp_iterations": r.info.iterations,
        "qp_iterations": r.info.qp_iterations,
        "solve_time_us": r.solve_time_us,
        "status": r.info.status.as_str(),
    });
    say!("{}", super::output::json_text(&out)?)?;
    Ok(())
}

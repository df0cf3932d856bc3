//! Model: the validated specification. Every error keeps the span of what caused it, and all
//! errors are reported together.

use crate::parse::Raw;
use proc_macro2::Span;
use syn::{Expr, ExprArray, ExprLit, ExprRepeat, ExprUnary, Ident, ItemStruct, Lit, UnOp};

/// Which algorithm to emit.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    Dual,
    Fista,
    Admm,
    ActiveSet,
}

impl Solver {
    /// The names `solver =` accepts, in the order of [`Solver::ALL`].
    pub const NAMES: &'static [&'static str] = &["dual", "fista", "admm", "active_set"];
    const ALL: [Solver; 4] = [Solver::Dual, Solver::Fista, Solver::Admm, Solver::ActiveSet];

    fn from_name(name: &str) -> Option<Self> {
        Self::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }

    /// Whether the algorithm handles state rows.
    pub fn state_rows(self) -> bool {
        matches!(self, Solver::Admm | Solver::Dual)
    }

    /// Whether the algorithm computes in `f32` too (ADMM's faer factorisation is `f64`).
    pub fn any_scalar(self) -> bool {
        !matches!(self, Solver::Admm)
    }
}

/// The scalar the generated solver computes in.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    F64,
    F32,
}

/// A validated specification.
pub struct Spec {
    pub item: ItemStruct,
    pub nx: usize,
    pub nu: usize,
    pub horizon: usize,
    pub solver: Solver,
    pub scalar: Scalar,
    pub input_rows: usize,
    pub state_rows: usize,
    /// Row-major weights.
    pub q: Vec<Vec<f64>>,
    pub qf: Vec<Vec<f64>>,
    pub r: Vec<Vec<f64>>,
    pub s: Vec<Vec<f64>>,
    pub rate_from_previous: bool,
}

const KEYS: &[&str] = &[
    "states",
    "inputs",
    "horizon",
    "solver",
    "scalar",
    "input_rows",
    "state_rows",
    "cost",
    "q",
    "qf",
    "r",
    "s",
    "rate_from_previous",
];

struct Errors(Option<syn::Error>);

impl Errors {
    fn push(&mut self, span: Span, msg: impl std::fmt::Display) {
        let e = syn::Error::new(span, msg);
        match &mut self.0 {
            Some(all) => all.combine(e),
            None => self.0 = Some(e),
        }
    }
}

fn int(e: &Expr, key: &str, errs: &mut Errors) -> Option<usize> {
    if let Expr::Lit(ExprLit {
        lit: Lit::Int(i), ..
    }) = e
    {
        match i.base10_parse::<usize>() {
            Ok(v) => return Some(v),
            Err(_) => {
                errs.push(
                    i.span(),
                    format!("`{key}` must be a non-negative integer that fits in usize"),
                );
                return None;
            }
        }
    }
    errs.push(
        syn::spanned::Spanned::span(e),
        format!("`{key}` expects an integer literal, such as `{key} = 20`"),
    );
    None
}

fn ident<'a>(e: &'a Expr, key: &str, allowed: &[&str], errs: &mut Errors) -> Option<&'a Ident> {
    if let Expr::Path(p) = e {
        if let Some(id) = p.path.get_ident() {
            if allowed.iter().any(|a| id == a) {
                return Some(id);
            }
            errs.push(
                id.span(),
                format!(
                    "unknown value `{id}` for `{key}`; expected one of: {}",
                    allowed.join(", ")
                ),
            );
            return None;
        }
    }
    errs.push(
        syn::spanned::Spanned::span(e),
        format!("`{key}` expects one of: {}", allowed.join(", ")),
    );
    None
}

fn number(e: &Expr) -> Option<f64> {
    match e {
        Expr::Lit(ExprLit {
            lit: Lit::Float(f), ..
        }) => f.base10_parse().ok(),
        Expr::Lit(ExprLit {
            lit: Lit::Int(i), ..
        }) => i.base10_parse::<i64>().ok().map(|v| v as f64),
        Expr::Unary(ExprUnary {
            op: UnOp::Neg(_),
            expr,
            ..
        }) => number(expr).map(|v| -v),
        _ => None,
    }
}

/// The elements of an array expression: `[a, b, c]` as written, `[x; k]` as `k` copies of
/// `x` (`k` an integer literal).
fn elements(e: &Expr) -> Option<Vec<&Expr>> {
    match e {
        Expr::Array(ExprArray { elems, .. }) => Some(elems.iter().collect()),
        Expr::Repeat(ExprRepeat { expr, len, .. }) => {
            let Expr::Lit(ExprLit {
                lit: Lit::Int(k), ..
            }) = &**len
            else {
                return None;
            };
            let k = k.base10_parse::<usize>().ok()?;
            Some(vec![&**expr; k])
        }
        _ => None,
    }
}

/// A vector of `n` numbers.
fn vector(e: &Expr, key: &str, n: usize, dim: &str, errs: &mut Errors) -> Option<Vec<f64>> {
    let Some(elems) = elements(e) else {
        errs.push(
            syn::spanned::Spanned::span(e),
            format!("`{key}` expects an array of {n} numbers ({dim}): `[a, b, ..]` or `[x; {n}]` with literals"),
        );
        return None;
    };
    if elems.len() != n {
        errs.push(
            syn::spanned::Spanned::span(e),
            format!("`{key}` has {} entries, expected {n} ({dim})", elems.len()),
        );
        return None;
    }
    let mut out = Vec::with_capacity(n);
    for el in elems {
        match number(el) {
            Some(v) if v.is_finite() => out.push(v),
            _ => {
                errs.push(
                    syn::spanned::Spanned::span(el),
                    format!("`{key}` entries must be finite number literals"),
                );
                return None;
            }
        }
    }
    Some(out)
}

/// A square weight: a diagonal (`diagonal`) or `n` rows of `n` (`full`).
fn weight(
    e: &Expr,
    key: &str,
    n: usize,
    dim: &str,
    full: bool,
    errs: &mut Errors,
) -> Option<Vec<Vec<f64>>> {
    if !full {
        let d = vector(e, key, n, dim, errs)?;
        if let Some(i) = d.iter().position(|&v| v < 0.0) {
            errs.push(
                syn::spanned::Spanned::span(e),
                format!("`{key}` entry {i} is negative; weights must be >= 0"),
            );
            return None;
        }
        return Some(
            (0..n)
                .map(|i| (0..n).map(|j| if i == j { d[i] } else { 0.0 }).collect())
                .collect(),
        );
    }
    let Some(elems) = elements(e) else {
        errs.push(
            syn::spanned::Spanned::span(e),
            format!("`{key}` expects {n} rows of {n} numbers ({dim}) with `cost = full`"),
        );
        return None;
    };
    if elems.len() != n {
        errs.push(
            syn::spanned::Spanned::span(e),
            format!("`{key}` has {} rows, expected {n} ({dim})", elems.len()),
        );
        return None;
    }
    let mut rows = Vec::with_capacity(n);
    for (i, row) in elems.iter().enumerate() {
        rows.push(vector(row, &format!("{key}[{i}]"), n, dim, errs)?);
    }
    for i in 0..n {
        for j in 0..i {
            if (rows[i][j] - rows[j][i]).abs() > 1e-12 * (rows[i][j].abs() + rows[j][i].abs()) {
                errs.push(
                    syn::spanned::Spanned::span(e),
                    format!(
                        "`{key}` is not symmetric: [{i}][{j}] = {} but [{j}][{i}] = {}",
                        rows[i][j], rows[j][i]
                    ),
                );
                return None;
            }
        }
    }
    Some(rows)
}

/// The most scalars a generated solver's storage may hold: 2^24 (128 MiB in `f64`).
pub const MAX_STORAGE: usize = 1 << 24;

/// Why sizes cannot be generated: more constraints than the dual's 15-bit codes number, or
/// more storage than [`MAX_STORAGE`] (computed by the runtime's own formulas); `None` when
/// they can.
fn storage_excess(
    nx: usize,
    nu: usize,
    h: usize,
    mi: usize,
    mx: usize,
    solver: Solver,
) -> Option<String> {
    use agv_runtime::solver::dual::{DualLayout, MAX_CONSTRAINTS};
    use agv_runtime::solver::layout;
    use agv_runtime::solver::Dims;
    let sizes = format!(
        "states = {nx}, inputs = {nu}, horizon = {h}, input_rows = {mi}, state_rows = {mx}"
    );
    let d = Dims::new(nx, nu, h, mi, mx);
    // The condensed state rows are the dual's dense rows.
    let constraints = DualLayout::new(nu, h, mi, h * mx).constraints();
    if solver == Solver::Dual && constraints > MAX_CONSTRAINTS {
        return Some(format!(
            "{sizes} make {constraints} constraints (bounds once per input, then every row); the dual active set numbers at most {MAX_CONSTRAINTS}"
        ));
    }
    let own = match solver {
        Solver::Dual => layout::dual_len(&d),
        Solver::Fista => layout::fista_len(&d),
        Solver::ActiveSet => layout::active_set_len(&d),
        // ADMM's factor lives in faer's own storage, on the heap.
        Solver::Admm => 0,
    };
    let total = d.core_len().saturating_add(own);
    (total > MAX_STORAGE).then(|| {
        format!(
            "{sizes} need {total} scalars of storage ({} MiB in f64); at most {MAX_STORAGE} are generated (a shorter horizon or fewer rows)",
            total.saturating_mul(8) >> 20
        )
    })
}

/// The first Cholesky pivot of the symmetric `a` that is not above `1e-12` of its largest
/// diagonal entry (and positive), with its value; `None` when `a` is positive definite.
fn cholesky_failure(a: &[Vec<f64>]) -> Option<(usize, f64)> {
    let n = a.len();
    let dmax = (0..n).map(|i| a[i][i]).fold(0.0f64, f64::max);
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let d = a[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if !(d > 1e-12 * dmax) || d <= 0.0 {
            return Some((j, d));
        }
        l[j][j] = d.sqrt();
        for i in j + 1..n {
            l[i][j] = (a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
    None
}

pub fn validate(raw: Raw) -> syn::Result<Spec> {
    let mut errs = Errors(None);
    let mut seen: Vec<(String, Span)> = Vec::new();
    let mut get = std::collections::BTreeMap::<String, &Expr>::new();
    for e in &raw.entries {
        let k = e.key.to_string();
        if !KEYS.contains(&k.as_str()) {
            errs.push(
                e.key.span(),
                format!("unknown key `{k}`; expected one of: {}", KEYS.join(", ")),
            );
            continue;
        }
        if seen.iter().any(|(s, _)| *s == k) {
            errs.push(
                e.key.span(),
                format!("duplicate key `{k}`: each key may appear once"),
            );
            continue;
        }
        seen.push((k.clone(), e.key.span()));
        get.insert(k, &e.value);
    }
    let required = |name: &str, errs: &mut Errors| -> Option<&Expr> {
        let v = get.get(name).copied();
        if v.is_none() {
            errs.push(raw.attr_span, format!("missing key `{name}`"));
        }
        v
    };
    let positive = |name: &str, e: Option<&Expr>, errs: &mut Errors| -> Option<usize> {
        let e = e?;
        let v = int(e, name, errs)?;
        if v == 0 {
            errs.push(
                syn::spanned::Spanned::span(e),
                format!("`{name}` must be at least 1, found 0"),
            );
            return None;
        }
        Some(v)
    };
    let nx = positive("states", required("states", &mut errs), &mut errs);
    let nu = positive("inputs", required("inputs", &mut errs), &mut errs);
    let horizon = positive("horizon", required("horizon", &mut errs), &mut errs);
    if let Some(h) = horizon {
        if h > 1000 {
            errs.push(
                syn::spanned::Spanned::span(get["horizon"]),
                format!("`horizon` = {h} is larger than the supported 1000"),
            );
        }
    }
    let solver = required("solver", &mut errs)
        .and_then(|e| ident(e, "solver", Solver::NAMES, &mut errs))
        .and_then(|id| Solver::from_name(&id.to_string()));
    let scalar = get.get("scalar").map_or(Some(Scalar::F64), |e| {
        ident(e, "scalar", &["f64", "f32"], &mut errs).map(|id| {
            if id == "f32" {
                Scalar::F32
            } else {
                Scalar::F64
            }
        })
    });
    let input_rows = get
        .get("input_rows")
        .map_or(Some(0), |e| int(e, "input_rows", &mut errs));
    let state_rows = get
        .get("state_rows")
        .map_or(Some(0), |e| int(e, "state_rows", &mut errs));
    let full = get
        .get("cost")
        .and_then(|e| ident(e, "cost", &["diagonal", "full"], &mut errs))
        .is_some_and(|id| id == "full");
    let rate_from_previous = match get.get("rate_from_previous") {
        None => false,
        Some(Expr::Lit(ExprLit {
            lit: Lit::Bool(b), ..
        })) => b.value,
        Some(e) => {
            errs.push(
                syn::spanned::Spanned::span(*e),
                "`rate_from_previous` expects `true` or `false`",
            );
            false
        }
    };
    if let (Some(nu), Some(m)) = (nu, input_rows) {
        if m > 0 && nu != 2 {
            errs.push(syn::spanned::Spanned::span(get["input_rows"]), format!("`input_rows` needs `inputs = 2` (the exact projection is planar), found inputs = {nu}"));
        }
    }
    if let (Some(sv), Some(m)) = (solver, state_rows) {
        if m > 0 && !sv.state_rows() {
            errs.push(
                syn::spanned::Spanned::span(get["state_rows"]),
                format!(
                    "`state_rows` needs `solver = dual` or `admm`: `{}` handles input sets only",
                    Solver::NAMES[Solver::ALL.iter().position(|x| *x == sv).unwrap_or(0)]
                ),
            );
        }
    }
    if let (Some(sv), Some(Scalar::F32)) = (solver, scalar) {
        if !sv.any_scalar() {
            errs.push(
                syn::spanned::Spanned::span(get["scalar"]),
                "`scalar = f32` needs another solver: ADMM factorises with faer in f64",
            );
        }
    }
    let mut weights = [None, None, None, None];
    if let (Some(nx), Some(nu)) = (nx, nu) {
        let dims = [
            ("q", nx, "states"),
            ("qf", nx, "states"),
            ("r", nu, "inputs"),
            ("s", nu, "inputs"),
        ];
        for (slot, (key, n, what)) in weights.iter_mut().zip(dims) {
            if let Some(e) = get.get(key) {
                *slot = weight(e, key, n, &format!("{what} = {n}"), full, &mut errs);
            }
        }
        // The condensed Hessian needs R positive definite (it is what makes it invertible
        // whatever the model): a zero or a semidefinite R fails at `new()` otherwise.
        if let (Some(r), Some(e)) = (&weights[2], get.get("r")) {
            if let Some((k, pivot)) = cholesky_failure(r) {
                errs.push(
                    syn::spanned::Spanned::span(*e),
                    format!("`r` must be positive definite: its Cholesky pivot {k} is {pivot:e} (an input weight of 0 leaves the condensed Hessian singular)"),
                );
            }
        }
    }
    if let (Some(nx), Some(nu), Some(h), Some(mi), Some(mx), Some(sv)) =
        (nx, nu, horizon, input_rows, state_rows, solver)
    {
        if let Some(msg) = storage_excess(nx, nu, h, mi, mx, sv) {
            errs.push(Span::call_site(), msg);
        }
    }
    if !raw.item.fields.is_empty() {
        errs.push(
            syn::spanned::Spanned::span(&raw.item.fields),
            "#[condensed_mpc] expects a unit struct, such as `pub struct TrackingQp;`",
        );
    }
    if !raw.item.generics.params.is_empty() {
        errs.push(
            syn::spanned::Spanned::span(&raw.item.generics),
            "#[condensed_mpc] does not take generics",
        );
    }
    if let Some(e) = errs.0 {
        return Err(e);
    }
    let (nx, nu) = (nx.unwrap(), nu.unwrap());
    let eye = |n: usize| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
            .collect()
    };
    let [q, qf, r, s] = weights;
    let q = q.unwrap_or_else(|| eye(nx));
    Ok(Spec {
        item: raw.item,
        nx,
        nu,
        horizon: horizon.unwrap(),
        solver: solver.unwrap(),
        scalar: scalar.unwrap(),
        input_rows: input_rows.unwrap(),
        state_rows: state_rows.unwrap(),
        qf: qf.unwrap_or_else(|| q.clone()),
        q,
        r: r.unwrap_or_else(|| eye(nu)),
        s: s.unwrap_or_else(|| vec![vec![0.0; nu]; nu]),
        rate_from_previous,
    })
}

//! Problem data: weights and input sets.

use super::error::{check_finite, SetupError};
use crate::limits::KinematicLimits;

/// Cost weights of the condensed MPC (`equ:cost`, `equ:MPC_new`).
///
/// `q` weighs the states `x_1..x_{H-1}`, `qf` the terminal state `x_H`, `r` the inputs against
/// their references, `s` the input increments `u_{i+1} - u_i`. With `rate_from_previous` the
/// increment `u_0 - u_prev` of the first input from the one applied last is weighed by `s` too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights<const NX: usize, const NU: usize> {
    /// State weight, `NX x NX`, symmetric positive semidefinite.
    pub q: [[f64; NX]; NX],
    /// Terminal state weight, `NX x NX`, symmetric positive semidefinite.
    pub qf: [[f64; NX]; NX],
    /// Input weight, `NU x NU`, symmetric positive definite.
    pub r: [[f64; NU]; NU],
    /// Input-increment weight, `NU x NU`, symmetric positive semidefinite.
    pub s: [[f64; NU]; NU],
    /// Add `(u_0 - u_prev)' S (u_0 - u_prev)`.
    pub rate_from_previous: bool,
}

impl<const NX: usize, const NU: usize> Weights<NX, NU> {
    /// Diagonal weights from their diagonals; `qf = q`.
    pub fn diagonal(q: [f64; NX], r: [f64; NU], s: [f64; NU]) -> Self {
        let mut w = Self {
            q: [[0.0; NX]; NX],
            qf: [[0.0; NX]; NX],
            r: [[0.0; NU]; NU],
            s: [[0.0; NU]; NU],
            rate_from_previous: false,
        };
        for i in 0..NX {
            w.q[i][i] = q[i];
            w.qf[i][i] = q[i];
        }
        for i in 0..NU {
            w.r[i][i] = r[i];
            w.s[i][i] = s[i];
        }
        w
    }

    /// Checks symmetry and (semi)definiteness of every weight.
    ///
    /// # Errors
    /// [`SetupError::NonFinite`] or [`SetupError::BadWeight`] naming the weight.
    pub fn validate(&self) -> Result<(), SetupError> {
        check_square("q", &self.q, false)?;
        check_square("qf", &self.qf, false)?;
        check_square("r", &self.r, true)?;
        check_square("s", &self.s, false)?;
        Ok(())
    }
}

fn check_square<const N: usize>(
    what: &'static str,
    m: &[[f64; N]; N],
    definite: bool,
) -> Result<(), SetupError> {
    check_finite(what, m.as_flattened())?;
    let scale = m
        .as_flattened()
        .iter()
        .fold(0.0_f64, |a, &x| a.max(x.abs()))
        .max(1e-300);
    for i in 0..N {
        for j in 0..i {
            if (m[i][j] - m[j][i]).abs() > 1e-12 * scale {
                return Err(SetupError::BadWeight {
                    what,
                    detail: format!(
                        "not symmetric: [{i}][{j}] = {} but [{j}][{i}] = {}",
                        m[i][j], m[j][i]
                    ),
                });
            }
        }
    }
    // Cholesky of m + shift I: PSD (shift = tiny) or PD (shift = 0, pivots > 0).
    let shift = if definite { 0.0 } else { 1e-12 * scale };
    let mut l = [[0.0; N]; N];
    for j in 0..N {
        let mut d = m[j][j] + shift;
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d <= 0.0 || !d.is_finite() {
            let kind = if definite {
                "positive definite"
            } else {
                "positive semidefinite"
            };
            return Err(SetupError::BadWeight {
                what,
                detail: format!("not {kind} (pivot {j} = {d:e})"),
            });
        }
        l[j][j] = d.sqrt();
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    Ok(())
}

/// The per-stage input set `lb_i <= u_i <= ub_i`, `G_i u_i <= h_i` (rows acting on one
/// stage's inputs), for every stage of the horizon.
#[derive(Clone, Debug, PartialEq)]
pub struct InputSet<const NU: usize> {
    /// Lower bounds, one array per stage (may be `-inf`).
    pub lb: Vec<[f64; NU]>,
    /// Upper bounds, one array per stage (may be `+inf`).
    pub ub: Vec<[f64; NU]>,
    /// Rows per stage.
    pub rows_per_stage: usize,
    /// Row coefficients `G_i`, `rows_per_stage` rows per stage, stage after stage.
    pub g: Vec<[f64; NU]>,
    /// Right-hand sides `h_i`, stage after stage.
    pub h: Vec<f64>,
}

impl<const NU: usize> InputSet<NU> {
    /// The same box and rows at every one of `horizon` stages.
    pub fn uniform(
        horizon: usize,
        lb: [f64; NU],
        ub: [f64; NU],
        g: &[[f64; NU]],
        h: &[f64],
    ) -> Self {
        let mut gg = Vec::with_capacity(horizon * g.len());
        let mut hh = Vec::with_capacity(horizon * h.len());
        for _ in 0..horizon {
            gg.extend_from_slice(g);
            hh.extend_from_slice(h);
        }
        Self {
            lb: vec![lb; horizon],
            ub: vec![ub; horizon],
            rows_per_stage: g.len(),
            g: gg,
            h: hh,
        }
    }

    /// Number of stages.
    pub fn horizon(&self) -> usize {
        self.lb.len()
    }
}

impl InputSet<2> {
    /// The paper's set for `u = (v, w)`: the box of `limits` and the two diamond rows
    /// `v +- k_vw w <= v_lim` (`equ:constraint_new`).
    pub fn from_limits(horizon: usize, limits: &KinematicLimits) -> Self {
        let (g, h) = limits.diamond_rows();
        Self::uniform(
            horizon,
            [limits.v_min, -limits.w_max],
            [limits.v_max, limits.w_max],
            &g,
            &h,
        )
    }
}

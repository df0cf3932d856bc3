//! Shared fixtures: QPs read from JSON (the anchor and `data/`), a solver built for a QP, the
//! Clarabel reference and independent checks.
#![allow(dead_code)]

use agv_runtime::solver::dual::{Data, DualLayout, DualQp, DualSettings, Info, Kkt};
use agv_runtime::solver::WarmStart;
use serde_json::Value;

pub type Solver = DualQp<f64, Vec<f64>, Vec<u16>>;

/// A condensed QP in the solver's split: bounds, input rows per stage, dense rows.
#[derive(Clone, Debug)]
pub struct Qp {
    pub nu: usize,
    pub stages: usize,
    pub input_rows: usize,
    pub dense_rows: usize,
    /// Column-major (symmetric).
    pub p: Vec<f64>,
    pub q: Vec<f64>,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
    /// Input rows, stage-major, `nu` entries each.
    pub g: Vec<f64>,
    pub h: Vec<f64>,
    /// Dense rows, row-major.
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c0: f64,
    pub u_ref: Option<Vec<f64>>,
    pub j_ref: Option<f64>,
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat_of(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vec_of).collect()
}

impl Qp {
    pub fn n(&self) -> usize {
        self.nu * self.stages
    }

    pub fn layout(&self) -> DualLayout {
        DualLayout::new(self.nu, self.stages, self.input_rows, self.dense_rows)
    }

    /// Reads a QP in the anchors' JSON format (`G` holds the input rows of every stage,
    /// stage-major, then the dense rows). `None` (the caller skips, saying so) when absent.
    pub fn from_json(path: &str, nu: usize, input_rows: usize) -> Option<Qp> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(_) => {
                eprintln!("skipping: {path} is absent");
                return None;
            }
        };
        let v: Value = serde_json::from_str(&text).unwrap();
        let pm = mat_of(&v["P"]);
        let n = pm.len();
        let stages = n / nu;
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                p[j * n + i] = pm[i][j];
            }
        }
        let gm = mat_of(&v["G"]);
        let hv = vec_of(&v["h"]);
        let ni = stages * input_rows;
        let mut g = Vec::new();
        for r in 0..ni {
            let s = r / input_rows;
            for (c, &x) in gm[r].iter().enumerate() {
                if c / nu != s {
                    assert_eq!(x, 0.0, "input row {r} touches another stage");
                }
            }
            g.extend_from_slice(&gm[r][s * nu..(s + 1) * nu]);
        }
        let a: Vec<f64> = gm[ni..].iter().flatten().copied().collect();
        let u_ref = v.get("U_star_DAQP").or(v.get("U_daqp")).map(vec_of);
        let j_ref = v.get("J_star").or(v.get("J_daqp")).and_then(|x| x.as_f64());
        Some(Qp {
            nu,
            stages,
            input_rows,
            dense_rows: gm.len() - ni,
            p,
            q: vec_of(&v["q"]),
            lb: vec_of(&v["lb"]),
            ub: vec_of(&v["ub"]),
            g,
            h: hv[..ni].to_vec(),
            a,
            b: hv[ni..].to_vec(),
            c0: v.get("c0").and_then(|x| x.as_f64()).unwrap_or(0.0),
            u_ref,
            j_ref,
        })
    }

    /// The anchors' tracking QP condensed at horizon `h`, with or without 4 corridor rows
    /// per stage ([`agv_experiments::testing::tracking_qp`]).
    pub fn tracking(h: usize, corridor: bool) -> Option<Qp> {
        let d = agv_experiments::testing::tracking_qp(h, corridor);
        let n = d.n;
        let ni = 2 * h;
        // The input rows come first (stage-major), then the state rows.
        let mut g = Vec::new();
        for r in 0..ni {
            let s = r / 2;
            g.extend_from_slice(&d.g[r][2 * s..2 * s + 2]);
        }
        let a: Vec<f64> = d.g[ni..].iter().flatten().copied().collect();
        Some(Qp {
            nu: 2,
            stages: h,
            input_rows: 2,
            dense_rows: d.g.len() - ni,
            p: d.p,
            q: d.q,
            lb: d.lb,
            ub: d.ub,
            g,
            h: d.h[..ni].to_vec(),
            a,
            b: d.h[ni..].to_vec(),
            c0: d.c0,
            u_ref: None,
            j_ref: None,
        })
        .filter(|q| q.n() == n)
    }

    /// The anchor QP (`../shared/anchors/reference/qp_data.json`), or `None` (skipping,
    /// saying so; failing under `AGV_REQUIRE_SHARED=1`).
    pub fn anchor() -> Option<Qp> {
        let shared = crate::common::shared_dir_or_skip("the dual solver's anchor QP")?;
        Qp::from_json(
            shared.join("anchors/reference/qp_data.json").to_str()?,
            2,
            2,
        )
    }

    pub fn solver_with(&self, settings: DualSettings<f64>) -> Solver {
        let lay = self.layout();
        let mut s = DualQp::new(
            lay,
            settings,
            vec![0.0; lay.real_len()],
            vec![0; lay.index_len()],
        )
        .unwrap();
        s.set_hessian(&self.p).unwrap();
        s.set_input_rows(&self.g).unwrap();
        s.set_dense_rows(&self.a).unwrap();
        s
    }

    pub fn solver(&self) -> Solver {
        self.solver_with(DualSettings::default())
    }

    /// The vectors of a solve ([`DualQp::solve_timed`]).
    pub fn data(&self) -> Data<'_, f64> {
        Data {
            q: &self.q,
            lb: &self.lb,
            ub: &self.ub,
            h: &self.h,
            b: &self.b,
        }
    }

    pub fn solve(&self, s: &mut Solver, start: WarmStart<'_, f64>) -> Info<f64> {
        s.solve(&self.q, &self.lb, &self.ub, &self.h, &self.b, start)
    }

    pub fn kkt(&self, s: &mut Solver) -> Kkt<f64> {
        s.kkt_residual(&self.q, &self.lb, &self.ub, &self.h, &self.b)
    }

    /// `0.5 U'PU + q'U` (without c0).
    pub fn objective(&self, u: &[f64]) -> f64 {
        let n = self.n();
        let mut o = 0.0;
        for j in 0..n {
            let mut pu = 0.0;
            for i in 0..n {
                pu += self.p[j * n + i] * u[i];
            }
            o += u[j] * (0.5 * pu + self.q[j]);
        }
        o
    }

    /// Largest violation of any constraint at `u` (unnormalised).
    pub fn max_violation(&self, u: &[f64]) -> f64 {
        let n = self.n();
        let mut v: f64 = 0.0;
        for j in 0..n {
            v = v.max(u[j] - self.ub[j]).max(self.lb[j] - u[j]);
        }
        for r in 0..self.stages * self.input_rows {
            let s = r / self.input_rows;
            let a: f64 = (0..self.nu)
                .map(|c| self.g[r * self.nu + c] * u[s * self.nu + c])
                .sum();
            v = v.max(a - self.h[r]);
        }
        for k in 0..self.dense_rows {
            let a: f64 = (0..n).map(|j| self.a[k * n + j] * u[j]).sum();
            v = v.max(a - self.b[k]);
        }
        v
    }

    /// Every constraint as a dense row `a'U <= b` (infinite ones left out).
    pub fn all_rows(&self) -> (Vec<Vec<f64>>, Vec<f64>) {
        let n = self.n();
        let (mut rows, mut rhs) = (Vec::new(), Vec::new());
        for j in 0..n {
            if self.ub[j].is_finite() {
                let mut a = vec![0.0; n];
                a[j] = 1.0;
                rows.push(a);
                rhs.push(self.ub[j]);
            }
            if self.lb[j].is_finite() {
                let mut a = vec![0.0; n];
                a[j] = -1.0;
                rows.push(a);
                rhs.push(-self.lb[j]);
            }
        }
        for r in 0..self.stages * self.input_rows {
            if self.h[r].is_finite() {
                let s = r / self.input_rows;
                let mut a = vec![0.0; n];
                a[s * self.nu..(s + 1) * self.nu]
                    .copy_from_slice(&self.g[r * self.nu..(r + 1) * self.nu]);
                rows.push(a);
                rhs.push(self.h[r]);
            }
        }
        for k in 0..self.dense_rows {
            if self.b[k].is_finite() {
                rows.push(self.a[k * n..(k + 1) * n].to_vec());
                rhs.push(self.b[k]);
            }
        }
        (rows, rhs)
    }

    /// Clarabel's answer at tolerances 1e-9: (solved, U, objective without c0).
    pub fn clarabel(&self) -> (bool, Vec<f64>, f64) {
        use clarabel::solver::{IPSolver, SolverStatus};
        let n = self.n();
        let (g, h) = self.all_rows();
        let dense = agv_runtime::solver::DenseQp {
            n,
            p: self.p.clone(),
            q: self.q.clone(),
            c0: 0.0,
            lb: vec![f64::NEG_INFINITY; n],
            ub: vec![f64::INFINITY; n],
            g,
            h,
        };
        let mut s = crate::common::clarabel_dense::clarabel_solver(&dense, 200);
        s.solve();
        let ok = matches!(
            s.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        );
        let x = s.solution.x.clone();
        let obj = self.objective(&x);
        (ok, x, obj)
    }
}

/// Seeded generators of random QPs.
pub mod gen {
    use super::Qp;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    pub fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    pub fn normal(r: &mut ChaCha8Rng) -> f64 {
        let (u1, u2): (f64, f64) = (r.random::<f64>().max(1e-300), r.random());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Bounds around a feasible point `u0` (some infinite, some with `lb = ub = u0`), two
    /// random input rows per stage through or near `u0`, and `q` pulling towards a far point
    /// so that constraints bind.
    fn constrain(r: &mut ChaCha8Rng, qp: &mut Qp, u0: &[f64], fixed: f64) {
        let n = qp.n();
        qp.lb = vec![0.0; n];
        qp.ub = vec![0.0; n];
        for j in 0..n {
            let t: f64 = r.random();
            if t < fixed {
                qp.lb[j] = u0[j];
                qp.ub[j] = u0[j];
                continue;
            }
            qp.lb[j] = if r.random::<f64>() < 0.1 {
                f64::NEG_INFINITY
            } else {
                u0[j] - r.random_range(0.0..0.5)
            };
            qp.ub[j] = if r.random::<f64>() < 0.1 {
                f64::INFINITY
            } else {
                u0[j] + r.random_range(0.0..0.5)
            };
        }
        qp.g = (0..qp.stages * qp.input_rows * qp.nu)
            .map(|_| normal(r))
            .collect();
        qp.h = (0..qp.stages * qp.input_rows)
            .map(|i| {
                let s = i / qp.input_rows;
                let a: f64 = (0..qp.nu)
                    .map(|c| qp.g[i * qp.nu + c] * u0[s * qp.nu + c])
                    .sum();
                a + if r.random::<f64>() < 0.2 {
                    0.0
                } else {
                    r.random_range(0.0..0.3)
                }
            })
            .collect();
        let target: Vec<f64> = (0..n).map(|_| 3.0 * normal(r)).collect();
        qp.q = (0..n)
            .map(|i| -(0..n).map(|j| qp.p[j * n + i] * target[j]).sum::<f64>())
            .collect();
    }

    /// Dense rows `a'U <= a'u0 + slack` (so `u0` stays feasible).
    fn dense(r: &mut ChaCha8Rng, qp: &mut Qp, rows: Vec<Vec<f64>>, u0: &[f64]) {
        qp.dense_rows = rows.len();
        qp.b = rows
            .iter()
            .map(|a| a.iter().zip(u0).map(|(x, y)| x * y).sum::<f64>() + r.random_range(0.0..0.2))
            .collect();
        qp.a = rows.into_iter().flatten().collect();
    }

    fn empty(nu: usize, stages: usize) -> Qp {
        Qp {
            nu,
            stages,
            input_rows: 2,
            dense_rows: 0,
            p: vec![],
            q: vec![],
            lb: vec![],
            ub: vec![],
            g: vec![],
            h: vec![],
            a: vec![],
            b: vec![],
            c0: 0.0,
            u_ref: None,
            j_ref: None,
        }
    }

    /// A condensed random LTV problem (nx = 3, nu = 2): `P = 2 (Gamma' Q Gamma + R + rate
    /// terms)`, with 4 state rows per stage `F x_{i+1} <= f` condensed into dense rows that
    /// touch `u_0..u_i` only.
    pub fn ltv(seed: u64) -> Qp {
        let r = &mut rng(seed);
        let (nx, nu) = (3, 2);
        let stages = r.random_range(3..16);
        let n = nu * stages;
        let mut qp = empty(nu, stages);
        let mut gam = vec![vec![0.0; n]; nx * stages]; // rows of x_1..x_H
        let mut row = vec![vec![0.0; n]; nx];
        for i in 0..stages {
            let a: Vec<Vec<f64>> = (0..nx)
                .map(|p| {
                    (0..nx)
                        .map(|c| if p == c { 1.0 } else { 0.0 } + 0.1 * normal(r))
                        .collect()
                })
                .collect();
            let b: Vec<Vec<f64>> = (0..nx)
                .map(|_| (0..nu).map(|_| 0.2 * normal(r)).collect())
                .collect();
            let mut next = vec![vec![0.0; n]; nx];
            for p in 0..nx {
                for c in 0..n {
                    next[p][c] = (0..nx).map(|t| a[p][t] * row[t][c]).sum();
                }
                for c in 0..nu {
                    next[p][i * nu + c] = b[p][c];
                }
            }
            row = next;
            for p in 0..nx {
                gam[i * nx + p] = row[p].clone();
            }
        }
        let qd: Vec<f64> = (0..nx).map(|_| r.random_range(0.1..2.0)).collect();
        let rd: Vec<f64> = (0..nu).map(|_| r.random_range(0.01..1.0)).collect();
        let sd: Vec<f64> = (0..nu).map(|_| r.random_range(0.0..0.3)).collect();
        let mut p = vec![0.0; n * n];
        for (k, g) in gam.iter().enumerate() {
            let w = qd[k % nx];
            for i in 0..n {
                for j in 0..n {
                    p[j * n + i] += 2.0 * w * g[i] * g[j];
                }
            }
        }
        for j in 0..n {
            p[j * n + j] += 2.0 * rd[j % nu];
        }
        for i in 0..stages.saturating_sub(1) {
            for c in 0..nu {
                let (a, b) = (i * nu + c, (i + 1) * nu + c);
                let w = 2.0 * sd[c];
                p[a * n + a] += w;
                p[b * n + b] += w;
                p[a * n + b] -= w;
                p[b * n + a] -= w;
            }
        }
        qp.p = p;
        let u0: Vec<f64> = (0..n).map(|_| 0.3 * normal(r)).collect();
        constrain(r, &mut qp, &u0, 0.05);
        let mut rows = Vec::new();
        for i in 0..stages {
            for _ in 0..4 {
                let f: Vec<f64> = (0..nx).map(|_| normal(r)).collect();
                rows.push(
                    (0..n)
                        .map(|c| (0..nx).map(|t| f[t] * gam[i * nx + t][c]).sum())
                        .collect(),
                );
            }
        }
        dense(r, &mut qp, rows, &u0);
        qp
    }

    /// A random SPD `P = V diag(s) V'` with condition number `cond`, random dense rows.
    pub fn spd(seed: u64, cond: f64) -> Qp {
        let r = &mut rng(seed);
        let nu = r.random_range(1..4);
        let stages = r.random_range(2..10);
        let n = nu * stages;
        let mut qp = empty(nu, stages);
        // Orthonormal V by Gram-Schmidt (twice, for orthogonality to rounding).
        let mut v: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..n).map(|_| normal(r)).collect())
            .collect();
        for i in 0..n {
            for _ in 0..2 {
                for k in 0..i {
                    let d: f64 = (0..n).map(|t| v[i][t] * v[k][t]).sum();
                    for t in 0..n {
                        v[i][t] -= d * v[k][t];
                    }
                }
            }
            let nrm = v[i].iter().map(|x| x * x).sum::<f64>().sqrt();
            v[i].iter_mut().for_each(|x| *x /= nrm);
        }
        let s: Vec<f64> = (0..n)
            .map(|i| cond.powf(i as f64 / (n - 1).max(1) as f64))
            .collect();
        let scale = r.random_range(0.1..10.0);
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                p[j * n + i] = scale * (0..n).map(|k| v[k][i] * s[k] * v[k][j]).sum::<f64>();
            }
        }
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (p[j * n + i] + p[i * n + j]);
                p[j * n + i] = m;
                p[i * n + j] = m;
            }
        }
        qp.p = p;
        let u0: Vec<f64> = (0..n).map(|_| 0.3 * normal(r)).collect();
        constrain(r, &mut qp, &u0, 0.05);
        let nd = r.random_range(0..2 * n);
        let rows = (0..nd)
            .map(|_| (0..n).map(|_| normal(r)).collect())
            .collect();
        dense(r, &mut qp, rows, &u0);
        qp
    }
}

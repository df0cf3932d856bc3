//! Exact Euclidean projection onto one stage's input set: a box plus linear rows.
//!
//! For two inputs the set is a convex polygon and the projection is exact: the point itself if
//! feasible; else the projection onto the line of a violated constraint if that is feasible
//! (the polygon lies inside that half-plane, so it is then the closest point); else the
//! closest feasible vertex. Without rows, any number of inputs: a clamp.

use super::SetupError;

/// One stage's input set `lo <= u <= hi`, `a_k' u <= b_k` (possibly in scaled coordinates).
#[derive(Clone, Debug, PartialEq)]
pub struct StagePolygon<const NU: usize> {
    lo: [f64; NU],
    hi: [f64; NU],
    rows: Vec<([f64; NU], f64)>,
    /// For two inputs with rows: the polygon's vertices, counter-clockwise, and the edge
    /// vectors `e_k = v_{k+1} - v_k` with `1 / |e_k|^2` (0 for a degenerate edge).
    verts: Vec<[f64; 2]>,
    edges: Vec<([f64; 2], f64)>,
    /// Outward normal `n_k` and offset `n_k' v_k` of every edge (counter-clockwise order).
    normals: Vec<([f64; 2], f64)>,
    scratch: Vec<[f64; 2]>,
}

const FEAS_TOL: f64 = 1e-12;

impl<const NU: usize> StagePolygon<NU> {
    /// The set `lo <= u <= hi`, `g_k' u <= h_k`.
    ///
    /// # Errors
    /// [`SetupError::EmptyInputSet`] when the set is empty (saying which limits conflict), or
    /// rows are given with `NU != 2`.
    pub fn new(
        stage: usize,
        lo: [f64; NU],
        hi: [f64; NU],
        g: &[[f64; NU]],
        h: &[f64],
    ) -> Result<Self, SetupError> {
        for k in 0..NU {
            if lo[k].is_nan()
                || hi[k].is_nan()
                || lo[k] > hi[k]
                || lo[k] == f64::INFINITY
                || hi[k] == f64::NEG_INFINITY
            {
                return Err(SetupError::EmptyInputSet {
                    stage,
                    detail: format!("lb[{k}] = {} > ub[{k}] = {}", lo[k], hi[k]),
                });
            }
        }
        if !g.is_empty() && NU != 2 {
            return Err(SetupError::EmptyInputSet {
                stage,
                detail: format!("linear input rows need exactly 2 inputs, this problem has {NU}"),
            });
        }
        let rows: Vec<([f64; NU], f64)> = g.iter().copied().zip(h.iter().copied()).collect();
        for (k, (a, b)) in rows.iter().enumerate() {
            if a.iter().any(|x| !x.is_finite()) || b.is_nan() || *b == f64::NEG_INFINITY {
                return Err(SetupError::EmptyInputSet {
                    stage,
                    detail: format!("row {k} is not finite"),
                });
            }
            if a.iter().all(|&x| x == 0.0) && *b < 0.0 {
                return Err(SetupError::EmptyInputSet {
                    stage,
                    detail: format!("row {k} reads 0 <= {b}"),
                });
            }
        }
        let cap = 5 + rows.len();
        let mut set = Self {
            lo,
            hi,
            rows,
            verts: Vec::with_capacity(cap),
            edges: Vec::with_capacity(cap),
            normals: Vec::with_capacity(cap),
            scratch: Vec::with_capacity(cap),
        };
        if NU == 2 && !set.rows.is_empty() && set.some_feasible_point().is_none() {
            let detail = set.conflict_description();
            return Err(SetupError::EmptyInputSet { stage, detail });
        }
        set.build_polygon();
        Ok(set)
    }

    /// The same set in the coordinates `y = u / d` (`d > 0` per input).
    pub fn scaled(&self, d: &[f64]) -> Self {
        let mut s = self.clone();
        s.assign_scaled(self, d);
        s
    }

    /// Vertices of the polygon (two inputs with rows): the box clipped by every row
    /// (Sutherland-Hodgman), within the preallocated capacity.
    fn build_polygon(&mut self) {
        self.verts.clear();
        self.edges.clear();
        self.normals.clear();
        if NU != 2 || self.rows.is_empty() {
            return;
        }
        let big = 1e12;
        let (x0, x1) = (self.lo[0].max(-big), self.hi[0].min(big));
        let (y0, y1) = (self.lo[1].max(-big), self.hi[1].min(big));
        self.verts
            .extend_from_slice(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]]);
        for r in 0..self.rows.len() {
            let (a, b) = self.rows[r];
            if !b.is_finite() {
                continue;
            }
            self.scratch.clear();
            let n = self.verts.len();
            for k in 0..n {
                let p = self.verts[k];
                let q = self.verts[(k + 1) % n];
                let fp = a[0] * p[0] + a[1] * p[1] - b;
                let fq = a[0] * q[0] + a[1] * q[1] - b;
                if fp <= 0.0 {
                    self.scratch.push(p);
                }
                if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
                    let t = fp / (fp - fq);
                    self.scratch
                        .push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
                }
            }
            std::mem::swap(&mut self.verts, &mut self.scratch);
        }
        let n = self.verts.len();
        for k in 0..n {
            let p = self.verts[k];
            let q = self.verts[(k + 1) % n];
            let e = [q[0] - p[0], q[1] - p[1]];
            let ee = e[0] * e[0] + e[1] * e[1];
            self.edges.push((e, if ee > 0.0 { 1.0 / ee } else { 0.0 }));
            let nrm = [e[1], -e[0]];
            self.normals.push((nrm, nrm[0] * p[0] + nrm[1] * p[1]));
        }
    }

    /// Overwrites `self` with `src` in the coordinates `y = u / d`, reusing `self`'s storage
    /// (no allocation when `self` has as many rows as `src`).
    pub fn assign_scaled(&mut self, src: &Self, d: &[f64]) {
        for k in 0..NU {
            self.lo[k] = src.lo[k] / d[k];
            self.hi[k] = src.hi[k] / d[k];
        }
        self.rows.clear();
        self.rows.extend(
            src.rows
                .iter()
                .map(|(a, b)| (core::array::from_fn(|k| a[k] * d[k]), *b)),
        );
        self.build_polygon();
    }

    /// Whether `u` lies in the set up to a relative tolerance `tol`.
    pub fn contains(&self, u: &[f64], tol: f64) -> bool {
        for k in 0..NU {
            if u[k] < self.lo[k] - tol * (1.0 + self.lo[k].abs())
                || u[k] > self.hi[k] + tol * (1.0 + self.hi[k].abs())
            {
                return false;
            }
        }
        self.rows
            .iter()
            .all(|(a, b)| dot(a, u) <= b + tol * (1.0 + b.abs()))
    }

    /// Largest violation of any limit at `u` (0 inside).
    pub fn violation(&self, u: &[f64]) -> f64 {
        let mut v = 0.0_f64;
        for k in 0..NU {
            v = v.max(self.lo[k] - u[k]).max(u[k] - self.hi[k]);
        }
        for (a, b) in &self.rows {
            v = v.max(dot(a, u) - b);
        }
        v
    }

    /// Projects `u` (length `NU`) onto the set, in place.
    #[inline]
    pub fn project(&self, u: &mut [f64]) {
        if self.rows.is_empty() || NU != 2 {
            for k in 0..NU {
                u[k] = u[k].clamp(self.lo[k], self.hi[k]);
            }
            return;
        }
        if self.contains(u, FEAS_TOL) {
            return;
        }
        // Outside a convex polygon the projection is the closest point of its boundary, on an
        // edge whose line the point violates (a projection onto a vertex lies in the normal
        // cone of two edges, one of which the point then violates).
        let p = [u[0], u[1]];
        let mut best = [
            p[0].clamp(self.lo[0], self.hi[0]),
            p[1].clamp(self.lo[1], self.hi[1]),
        ];
        let mut best_d = f64::INFINITY;
        for ((v, (e, inv)), (nrm, off)) in self.verts.iter().zip(&self.edges).zip(&self.normals) {
            if nrm[0] * p[0] + nrm[1] * p[1] <= *off && *inv > 0.0 {
                continue;
            }
            let t = (((p[0] - v[0]) * e[0] + (p[1] - v[1]) * e[1]) * inv).clamp(0.0, 1.0);
            let c = [v[0] + t * e[0], v[1] + t * e[1]];
            let d = (c[0] - p[0]) * (c[0] - p[0]) + (c[1] - p[1]) * (c[1] - p[1]);
            if d < best_d {
                best_d = d;
                best = c;
            }
        }
        u[0] = best[0];
        u[1] = best[1];
    }

    /// Half-plane `j` as `a' u <= b` for two inputs: 0..4 the box sides (None if infinite).
    #[inline]
    fn halfplane(&self, j: usize) -> Option<([f64; 2], f64)> {
        match j {
            0 => self.hi[0].is_finite().then_some(([1.0, 0.0], self.hi[0])),
            1 => self.lo[0].is_finite().then_some(([-1.0, 0.0], -self.lo[0])),
            2 => self.hi[1].is_finite().then_some(([0.0, 1.0], self.hi[1])),
            3 => self.lo[1].is_finite().then_some(([0.0, -1.0], -self.lo[1])),
            _ => {
                let (a, b) = &self.rows[j - 4];
                b.is_finite().then_some(([a[0], a[1]], *b))
            }
        }
    }

    fn some_feasible_point(&self) -> Option<[f64; 2]> {
        // A non-empty polygon clipped to a large box has a feasible vertex.
        let big = 1e9;
        let clipped = Self {
            lo: core::array::from_fn(|k| self.lo[k].max(-big)),
            hi: core::array::from_fn(|k| self.hi[k].min(big)),
            rows: self.rows.clone(),
            verts: Vec::new(),
            edges: Vec::new(),
            normals: Vec::new(),
            scratch: Vec::new(),
        };
        let n = 4 + self.rows.len();
        for i in 0..n {
            let Some((ai, bi)) = clipped.halfplane(i) else {
                continue;
            };
            for j in i + 1..n {
                let Some((aj, bj)) = clipped.halfplane(j) else {
                    continue;
                };
                let det = ai[0] * aj[1] - ai[1] * aj[0];
                if det.abs() < 1e-14 {
                    continue;
                }
                let c = [
                    (bi * aj[1] - bj * ai[1]) / det,
                    (ai[0] * bj - aj[0] * bi) / det,
                ];
                if clipped.contains(&c, 1e-9) {
                    return Some(c);
                }
            }
        }
        None
    }

    fn conflict_description(&self) -> String {
        let mut parts = vec![format!(
            "box [{}, {}] x [{}, {}]",
            self.lo[0], self.hi[0], self.lo[1], self.hi[1]
        )];
        for (k, (a, b)) in self.rows.iter().enumerate() {
            parts.push(format!("row {k}: {} u0 + {} u1 <= {}", a[0], a[1], b));
        }
        format!("no input satisfies all of: {}", parts.join("; "))
    }
}

#[inline]
fn dot<const N: usize>(a: &[f64; N], u: &[f64]) -> f64 {
    let mut s = 0.0;
    for k in 0..N {
        s += a[k] * u[k];
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diamond() -> StagePolygon<2> {
        StagePolygon::new(
            0,
            [0.0, -0.4],
            [0.4, 0.4],
            &[[1.0, 0.8], [1.0, -0.8]],
            &[0.6, 0.6],
        )
        .unwrap()
    }

    /// Brute force: the closest of a fine grid of feasible points.
    fn brute(set: &StagePolygon<2>, p: [f64; 2]) -> f64 {
        let mut best = f64::INFINITY;
        let n = 800;
        for i in 0..=n {
            for j in 0..=n {
                let c = [0.4 * i as f64 / n as f64, -0.4 + 0.8 * j as f64 / n as f64];
                if set.contains(&c, 1e-12) {
                    best = best.min(((c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2)).sqrt());
                }
            }
        }
        best
    }

    #[test]
    fn projection_is_exact_against_brute_force() {
        let set = diamond();
        let pts = [
            [1.0, 1.0],
            [0.5, 0.3],
            [-0.2, 0.9],
            [0.3, -0.35],
            [0.2, 0.1],
            [0.45, 0.0],
            [0.0, 2.0],
        ];
        for p in pts {
            let mut u = p;
            set.project(&mut u);
            assert!(set.contains(&u, 1e-9), "{u:?} infeasible");
            let d = ((u[0] - p[0]).powi(2) + (u[1] - p[1]).powi(2)).sqrt();
            let b = brute(&set, p);
            assert!(
                d <= b + 1e-9,
                "p = {p:?}: projection distance {d} > grid {b}"
            );
            assert!(
                d >= b - 1e-3,
                "p = {p:?}: distance {d} below the grid's {b}"
            );
        }
    }

    #[test]
    fn empty_set_is_rejected_with_the_conflict() {
        let e = StagePolygon::new(3, [0.5, -0.4], [0.6, 0.4], &[[1.0, 0.0]], &[0.2]).unwrap_err();
        match e {
            SetupError::EmptyInputSet { stage, detail } => {
                assert_eq!(stage, 3);
                assert!(detail.contains("row 0"), "{detail}");
            }
            other => panic!("{other:?}"),
        }
        assert!(StagePolygon::<2>::new(0, [1.0, 0.0], [0.0, 1.0], &[], &[]).is_err());
    }
}

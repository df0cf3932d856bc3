//! Exact Euclidean projection onto one stage's input set: a box plus linear rows.
//!
//! For two inputs the set is a convex polygon and the projection is exact: the point itself if
//! feasible; else the closest point of the boundary on an edge whose line the point violates
//! (the polygon lies inside that half-plane). Without rows, any number of inputs: a clamp.
//!
//! The polygon of a stage lives in a slice of [`Dims::polygon_len`](super::Dims::polygon_len)
//! scalars: the vertex count, the vertices counter-clockwise, the edges
//! `e_k = v_{k+1} - v_k` with `1 / |e_k|^2` (0 for a degenerate edge), and the outward normals
//! `n_k` with the offsets `n_k' v_k`.

use super::error::{InputConflict, SetupError};
use crate::real::Real;

/// Feasibility tolerance of the projection's early exit.
const FEAS_TOL: f64 = 1e-12;

/// One stage's input set `lo <= u <= hi`, `g_k' u <= h_k`, borrowed, with its polygon (empty
/// without rows).
#[derive(Clone, Copy, Debug)]
pub struct StageSet<'a, const NU: usize, T> {
    /// Lower bounds.
    pub lo: &'a [T; NU],
    /// Upper bounds.
    pub hi: &'a [T; NU],
    /// Row coefficients.
    pub g: &'a [[T; NU]],
    /// Right-hand sides.
    pub h: &'a [T],
    /// The polygon (see the module docs).
    pub(crate) poly: &'a [T],
}

#[inline]
fn dot<const N: usize, T: Real>(a: &[T; N], u: &[T]) -> T {
    let mut s = T::ZERO;
    for k in 0..N {
        s += a[k] * u[k];
    }
    s
}

impl<const NU: usize, T: Real> StageSet<'_, NU, T> {
    /// Whether `u` lies in the set up to a relative tolerance `tol`.
    pub fn contains(&self, u: &[T], tol: T) -> bool {
        for k in 0..NU {
            if u[k] < self.lo[k] - tol * (T::ONE + self.lo[k].abs())
                || u[k] > self.hi[k] + tol * (T::ONE + self.hi[k].abs())
            {
                return false;
            }
        }
        self.g
            .iter()
            .zip(self.h)
            .all(|(a, b)| dot(a, u) <= *b + tol * (T::ONE + b.abs()))
    }

    /// Largest violation of any limit at `u` (0 inside).
    pub fn violation(&self, u: &[T]) -> T {
        let mut v = T::ZERO;
        for k in 0..NU {
            v = v.max(self.lo[k] - u[k]).max(u[k] - self.hi[k]);
        }
        for (a, b) in self.g.iter().zip(self.h) {
            v = v.max(dot(a, u) - *b);
        }
        v
    }

    /// Projects `u` (length `NU`) onto the set, in place.
    ///
    /// # Allocation
    /// None.
    #[inline]
    pub fn project(&self, u: &mut [T]) {
        if self.g.is_empty() || NU != 2 {
            for k in 0..NU {
                u[k] = u[k].clamp(self.lo[k], self.hi[k]);
            }
            return;
        }
        if self.contains(u, T::from_f64(FEAS_TOL)) {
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
        // Squared distances overflow for a point beyond 1e154: then they are compared in
        // units of the point's size (a second pass, so ordinary points keep their rounding).
        let far = p[0].abs().max(p[1].abs()).max(T::ONE);
        for scale in [T::ONE, T::ONE / far] {
            let mut best_d = T::INFINITY;
            let (nv, verts, edges, normals) = split_poly(self.poly);
            for k in 0..nv {
                let v = [verts[2 * k], verts[2 * k + 1]];
                let (e, inv) = ([edges[3 * k], edges[3 * k + 1]], edges[3 * k + 2]);
                let (nrm, off) = ([normals[3 * k], normals[3 * k + 1]], normals[3 * k + 2]);
                if nrm[0] * p[0] + nrm[1] * p[1] <= off && inv > T::ZERO {
                    continue;
                }
                let t =
                    (((p[0] - v[0]) * e[0] + (p[1] - v[1]) * e[1]) * inv).clamp(T::ZERO, T::ONE);
                let c = [v[0] + t * e[0], v[1] + t * e[1]];
                let (dx, dy) = ((c[0] - p[0]) * scale, (c[1] - p[1]) * scale);
                let d = dx * dx + dy * dy;
                if d < best_d {
                    best_d = d;
                    best = c;
                }
            }
            if best_d.is_finite() {
                break;
            }
        }
        u[0] = best[0];
        u[1] = best[1];
    }
}

/// `(count, vertices, edges, normals)` of a polygon slice.
fn split_poly<T: Real>(poly: &[T]) -> (usize, &[T], &[T], &[T]) {
    let cap = (poly.len() - 1) / 8;
    let nv = poly[0].to_f64() as usize;
    let (verts, rest) = poly[1..].split_at(2 * cap);
    let (edges, normals) = rest.split_at(3 * cap);
    (nv, verts, edges, normals)
}

/// Checks one stage's set: bounds in order, finite rows, no row `0 <= negative`, rows only
/// with two inputs, and (with rows) some point satisfying everything.
///
/// # Errors
/// [`SetupError::EmptyInputSet`] naming the stage and the limits that conflict.
pub(crate) fn validate_stage<const NU: usize, T: Real>(
    stage: usize,
    lo: &[T; NU],
    hi: &[T; NU],
    g: &[[T; NU]],
    h: &[T],
) -> Result<(), SetupError> {
    let err = |conflict| Err(SetupError::EmptyInputSet { stage, conflict });
    for k in 0..NU {
        if lo[k].is_nan()
            || hi[k].is_nan()
            || lo[k] > hi[k]
            || lo[k] == T::INFINITY
            || hi[k] == T::NEG_INFINITY
        {
            return err(InputConflict::Bounds {
                input: k,
                lb: lo[k].to_f64(),
                ub: hi[k].to_f64(),
            });
        }
    }
    if !g.is_empty() && NU != 2 {
        return err(InputConflict::RowsNeedTwoInputs { nu: NU });
    }
    for (row, (a, b)) in g.iter().zip(h).enumerate() {
        if a.iter().any(|x| !x.is_finite()) || b.is_nan() || *b == T::NEG_INFINITY {
            return err(InputConflict::RowNotFinite { row });
        }
        // A row of zeros holds where its right-hand side is not below rounding
        // ([`zero_row_tol`]: generated QPs give `h = -3e-17`); beyond that nothing holds.
        if a.iter().all(|&x| x == T::ZERO) && *b < -zero_row_tol::<T>() {
            return err(InputConflict::ZeroRow {
                row,
                rhs: b.to_f64(),
            });
        }
    }
    if NU == 2 && !g.is_empty() && !has_feasible_point(lo, hi, g, h) {
        return err(InputConflict::NoFeasiblePoint {
            lo0: lo[0].to_f64(),
            hi0: hi[0].to_f64(),
            lo1: lo[1].to_f64(),
            hi1: hi[1].to_f64(),
            rows: g.len(),
        });
    }
    Ok(())
}

/// How far below zero the right-hand side of a row of zeros may be and the row still holds
/// (`0 <= b` judged to rounding): `sqrt(eps)` (1.5e-8 in `f64`).
pub fn zero_row_tol<T: Real>() -> T {
    T::EPSILON.sqrt()
}

/// Half-plane `j` as `a' u <= b` of a two-input set: 0..4 the box sides, then the rows
/// (`None` for an infinite right-hand side or a row of zeros, which holds).
#[inline]
fn halfplane<const NU: usize, T: Real>(
    lo: &[T; 2],
    hi: &[T; 2],
    g: &[[T; NU]],
    h: &[T],
    j: usize,
) -> Option<([T; 2], T)> {
    let (o, z) = (T::ONE, T::ZERO);
    match j {
        0 => hi[0].is_finite().then_some(([o, z], hi[0])),
        1 => lo[0].is_finite().then_some(([-o, z], -lo[0])),
        2 => hi[1].is_finite().then_some(([z, o], hi[1])),
        3 => lo[1].is_finite().then_some(([z, -o], -lo[1])),
        _ => {
            let (a, b) = (&g[j - 4], h[j - 4]);
            (b.is_finite() && (a[0] != z || a[1] != z)).then_some(([a[0], a[1]], b))
        }
    }
}

fn has_feasible_point<const NU: usize, T: Real>(
    lo: &[T; NU],
    hi: &[T; NU],
    g: &[[T; NU]],
    h: &[T],
) -> bool {
    // A non-empty polygon clipped to a large box has a feasible vertex.
    let big = T::from_f64(1e9);
    let clo: [T; NU] = core::array::from_fn(|k| lo[k].max(-big));
    let chi: [T; NU] = core::array::from_fn(|k| hi[k].min(big));
    let (lo2, hi2) = ([clo[0], clo[1]], [chi[0], chi[1]]);
    let clipped = StageSet {
        lo: &clo,
        hi: &chi,
        g,
        h,
        poly: &[],
    };
    let n = 4 + g.len();
    for i in 0..n {
        let Some((ai, bi)) = halfplane(&lo2, &hi2, g, h, i) else {
            continue;
        };
        for j in i + 1..n {
            let Some((aj, bj)) = halfplane(&lo2, &hi2, g, h, j) else {
                continue;
            };
            let det = ai[0] * aj[1] - ai[1] * aj[0];
            if det.abs() < T::from_f64(1e-14) {
                continue;
            }
            let mut c = [T::ZERO; NU];
            c[0] = (bi * aj[1] - bj * ai[1]) / det;
            c[1] = (ai[0] * bj - aj[0] * bi) / det;
            if clipped.contains(&c, T::from_f64(1e-9)) {
                return true;
            }
        }
    }
    false
}

/// Builds the polygon of a two-input set into `poly`: the box clipped by every row
/// (Sutherland-Hodgman), with `scratch` (4 capacity scalars) for the vertex lists. Nothing
/// is written without rows or with `NU != 2`.
///
/// # Allocation
/// None.
pub(crate) fn build_polygon<const NU: usize, T: Real>(
    lo: &[T; NU],
    hi: &[T; NU],
    g: &[[T; NU]],
    h: &[T],
    poly: &mut [T],
    scratch: &mut [T],
) {
    if NU != 2 || g.is_empty() {
        return;
    }
    let cap = (poly.len() - 1) / 8;
    let (cur, next) = scratch.split_at_mut(2 * cap);
    let (mut cur, mut next) = (cur, next);
    let big = T::from_f64(1e12);
    let (x0, x1) = (lo[0].max(-big), hi[0].min(big));
    let (y0, y1) = (lo[1].max(-big), hi[1].min(big));
    cur[..8].copy_from_slice(&[x0, y0, x1, y0, x1, y1, x0, y1]);
    let mut n = 4;
    for (a, &b) in g.iter().zip(h) {
        // A row of zeros holds (validated against `zero_row_tol`): nothing to clip.
        if !b.is_finite() || (a[0] == T::ZERO && a[1] == T::ZERO) {
            continue;
        }
        let mut m = 0;
        for k in 0..n {
            let p = [cur[2 * k], cur[2 * k + 1]];
            let kk = (k + 1) % n;
            let q = [cur[2 * kk], cur[2 * kk + 1]];
            let fp = a[0] * p[0] + a[1] * p[1] - b;
            let fq = a[0] * q[0] + a[1] * q[1] - b;
            // A convex polygon gains at most one vertex per clip; the guards only keep a
            // polygon made non-convex by rounding from writing past the capacity.
            if fp <= T::ZERO && m < cap {
                next[2 * m] = p[0];
                next[2 * m + 1] = p[1];
                m += 1;
            }
            if ((fp < T::ZERO && fq > T::ZERO) || (fp > T::ZERO && fq < T::ZERO)) && m < cap {
                let t = fp / (fp - fq);
                next[2 * m] = p[0] + t * (q[0] - p[0]);
                next[2 * m + 1] = p[1] + t * (q[1] - p[1]);
                m += 1;
            }
        }
        core::mem::swap(&mut cur, &mut next);
        n = m;
    }
    poly[0] = T::from_usize(n);
    let (verts, rest) = poly[1..].split_at_mut(2 * cap);
    let (edges, normals) = rest.split_at_mut(3 * cap);
    verts[..2 * n].copy_from_slice(&cur[..2 * n]);
    for k in 0..n {
        let p = [cur[2 * k], cur[2 * k + 1]];
        let kk = (k + 1) % n;
        let q = [cur[2 * kk], cur[2 * kk + 1]];
        let e = [q[0] - p[0], q[1] - p[1]];
        let ee = e[0] * e[0] + e[1] * e[1];
        edges[3 * k] = e[0];
        edges[3 * k + 1] = e[1];
        edges[3 * k + 2] = if ee > T::ZERO { T::ONE / ee } else { T::ZERO };
        let nrm = [e[1], -e[0]];
        normals[3 * k] = nrm[0];
        normals[3 * k + 1] = nrm[1];
        normals[3 * k + 2] = nrm[0] * p[0] + nrm[1] * p[1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::Dims;

    struct Owned {
        lo: [f64; 2],
        hi: [f64; 2],
        g: Vec<[f64; 2]>,
        h: Vec<f64>,
        poly: Vec<f64>,
    }

    impl Owned {
        fn new(lo: [f64; 2], hi: [f64; 2], g: &[[f64; 2]], h: &[f64]) -> Self {
            let d = Dims::new(3, 2, 1, g.len(), 0);
            let mut poly = vec![0.0; d.polygon_len()];
            let mut scratch = vec![0.0; 4 * d.polygon_capacity()];
            build_polygon(&lo, &hi, g, h, &mut poly, &mut scratch);
            Self {
                lo,
                hi,
                g: g.to_vec(),
                h: h.to_vec(),
                poly,
            }
        }

        fn set(&self) -> StageSet<'_, 2, f64> {
            StageSet {
                lo: &self.lo,
                hi: &self.hi,
                g: &self.g,
                h: &self.h,
                poly: &self.poly,
            }
        }
    }

    fn diamond() -> Owned {
        Owned::new(
            [0.0, -0.4],
            [0.4, 0.4],
            &[[1.0, 0.8], [1.0, -0.8]],
            &[0.6, 0.6],
        )
    }

    /// Brute force: the closest of a fine grid of feasible points.
    fn brute(set: &StageSet<'_, 2, f64>, p: [f64; 2]) -> f64 {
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
        let owned = diamond();
        let set = owned.set();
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

    /// A point beyond 1e154 (a gradient step with `u_prev = 1e160`) still lands in the set:
    /// the squared distances that overflow are compared in the point's own units.
    #[test]
    fn far_points_project_into_the_set() {
        let owned = diamond();
        let set = owned.set();
        for p in [
            [1e160, -1e160],
            [-1e300, 1e300],
            [1e200, 3.0],
            [f64::MAX, f64::MAX],
        ] {
            let mut u = p;
            set.project(&mut u);
            assert!(set.contains(&u, 1e-12), "{p:?} -> {u:?} outside the set");
        }
        let mut u = [1e160, -1e160];
        set.project(&mut u);
        assert!(
            (u[0] - 0.28).abs() < 1e-12 && (u[1] + 0.4).abs() < 1e-12,
            "{u:?}"
        );
    }

    /// Issue 22, item 14: a row of zeros holds when its right-hand side is a rounding-level
    /// negative, and is a conflict beyond the tolerance.
    #[test]
    fn zero_rows_are_judged_by_the_tolerance() {
        let (lo, hi) = ([0.0, -0.4], [0.4, 0.4]);
        let g = [[1.0, 0.8], [0.0, 0.0]];
        validate_stage(0, &lo, &hi, &g, &[0.6, -3e-17]).unwrap();
        let owned = Owned::new(lo, hi, &g, &[0.6, -3e-17]);
        let mut u = [1.0, 1.0];
        owned.set().project(&mut u);
        assert!(owned.set().contains(&u, 1e-12), "{u:?}");
        let e = validate_stage(0, &lo, &hi, &g, &[0.6, -1e-3]).unwrap_err();
        assert!(
            matches!(
                e,
                SetupError::EmptyInputSet {
                    conflict: InputConflict::ZeroRow { row: 1, .. },
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn empty_set_is_rejected_with_the_conflict() {
        let e = validate_stage(3, &[0.5, -0.4], &[0.6, 0.4], &[[1.0, 0.0]], &[0.2]).unwrap_err();
        match e {
            SetupError::EmptyInputSet { stage, conflict } => {
                assert_eq!(stage, 3);
                assert!(
                    matches!(conflict, InputConflict::NoFeasiblePoint { rows: 1, .. }),
                    "{conflict:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        assert!(validate_stage::<2, f64>(0, &[1.0, 0.0], &[0.0, 1.0], &[], &[]).is_err());
    }
}

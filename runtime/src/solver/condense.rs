//! Condensing: states eliminated, the QP left in the stacked inputs.
//!
//! Left-hand side (once per model update, [`Condenser::update_model`]): with
//! `G_{i,k} = A_{i-1} ... A_{k+1} B_k` the sensitivity of `x_i` to `u_k`, the Hessian block
//! `P_{j,k} = 2 B_j' W_j` where `W_{H-1} = Q_H G_{H,k}` and `W_{j-1} = Q_j G_{j,k} + A_j' W_j`
//! (acados' backward recursion, `O(H^2 nx^2 nu)`), plus the input and increment weights.
//! Right-hand side (every solve, [`Condenser::gradient`]): the free response
//! `xbar_{i+1} = A_i xbar_i + c_i` from `x_0`, then `lambda_i = Q_i e_i + A_i' lambda_{i+1}` with
//! `e_i = xbar_i - r_i` and `q_{i-1} = 2 (B_{i-1}' lambda_i - R ur_{i-1})`, `O(H nx^2)`.
//!
//! The arithmetic lives in [`CondState`] over a [`CondView`] of storage that either a
//! [`Condenser`] owns or a solver carves from its own buffer.

use super::dims::{Carver, DefaultBuffer, Dims, Part};
use super::error::{check_finite, check_len, SetupError};
use super::kernels::symv;
use super::problem::Weights;
use crate::real::Real;
use crate::setting::BadSetting;

// The stand-alone condenser on its own storage (the benchmarks time condensing alone), and the
// independent faer reference the tests check condensing against.
mod condenser;
#[cfg(feature = "std")]
mod reference;
pub use condenser::Condenser;
#[cfg(feature = "std")]
pub use reference::dense_reference;

/// The condenser's storage, borrowed: every part of [`Dims::core_parts`] up to the
/// second-order shift.
pub(crate) struct CondView<'a, const NX: usize, const NU: usize, T> {
    /// Per-stage multipliers: `q_scale[i-1]` on the state cost of `x_i` (i = 1..H),
    /// `r_scale[i]` on the input cost of `u_i`, `s_scale[i]` on the increment `u_{i+1} - u_i`.
    pub q_scale: &'a mut [T],
    pub r_scale: &'a mut [T],
    pub s_scale: &'a mut [T],
    /// `A_i`, `NX x NX`, H of them.
    pub a: &'a mut [[[T; NX]; NX]],
    /// `B_i`, `NX x NU`, H of them.
    pub b: &'a mut [[[T; NU]; NX]],
    /// `c_i`, H of them.
    pub c: &'a mut [[T; NX]],
    /// `G_{i,k}` for i = 1..H, k = 0..i-1 at index `(i-1) H + k`, `NX x NU` each.
    pub gamma: &'a mut [[[T; NU]; NX]],
    /// Condensed Hessian `P`, column-major `n x n`.
    pub p: &'a mut [T],
    /// Free response `xbar_0..xbar_H`.
    pub xbar: &'a mut [[T; NX]],
    /// Scratch for the backward recursion.
    pub w: &'a mut [[[T; NU]; NX]],
    /// With second-order terms `E` about `U_k`: `E U_k`.
    pub hess_shift: &'a mut [T],
}

impl<'a, const NX: usize, const NU: usize, T: Real> CondView<'a, NX, NU, T> {
    /// Carves the condenser's parts, in the order of [`Dims::core_parts`].
    pub(crate) fn carve(d: &Dims, c: &mut Carver<'a, T>) -> Self {
        let p = d.core_parts();
        let h = d.horizon;
        // The matrix parts are carved by count; their lengths are the table's.
        debug_assert_eq!(p.len(Part::A), h * NX * NX);
        debug_assert_eq!(p.len(Part::B), h * NX * NU);
        debug_assert_eq!(p.len(Part::C), h * NX);
        debug_assert_eq!(p.len(Part::W), h * NX * NU);
        Self {
            q_scale: c.take(p.len(Part::QScale)),
            r_scale: c.take(p.len(Part::RScale)),
            s_scale: c.take(p.len(Part::SScale)),
            a: c.matrices::<NX, NX>(h),
            b: c.matrices::<NX, NU>(h),
            c: c.arrays::<NX>(h),
            gamma: c.matrices::<NX, NU>(h * h),
            p: c.take(p.len(Part::P)),
            xbar: c.arrays::<NX>(h + 1),
            w: c.matrices::<NX, NU>(h),
            hess_shift: c.take(p.len(Part::HessShift)),
        }
    }
}

/// The condenser's scalars: horizon, weights, the constant of the second-order shift, and
/// whether a model is loaded.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CondState<const NX: usize, const NU: usize, T> {
    pub horizon: usize,
    pub weights: Weights<NX, NU, T>,
    /// `U_k' E U_k / 2` of the second-order terms.
    pub hess_shift_c0: T,
    pub model_set: bool,
}

impl<const NX: usize, const NU: usize, T: Real> CondState<NX, NU, T> {
    /// Checks the sizes and weights.
    pub(crate) fn new(horizon: usize, weights: Weights<NX, NU, T>) -> Result<Self, SetupError> {
        if horizon == 0 || NX == 0 || NU == 0 {
            return Err(SetupError::Setting(BadSetting::new(
                "horizon",
                horizon as f64,
                "horizon, NX and NU must be >= 1",
            )));
        }
        weights.validate()?;
        Ok(Self {
            horizon,
            weights,
            hess_shift_c0: T::ZERO,
            model_set: false,
        })
    }

    /// Unit stage scales.
    pub(crate) fn init(&self, v: &mut CondView<'_, NX, NU, T>) {
        v.q_scale.fill(T::ONE);
        v.r_scale.fill(T::ONE);
        v.s_scale.fill(T::ONE);
    }

    pub(crate) fn set_stage_scales(
        &mut self,
        v: &mut CondView<'_, NX, NU, T>,
        q: &[T],
        r: &[T],
        s: &[T],
    ) -> Result<(), SetupError> {
        let h = self.horizon;
        check_len("q_scale", q, h)?;
        check_len("r_scale", r, h)?;
        check_len("s_scale", s, h.saturating_sub(1))?;
        // R must stay positive definite; Q and S may vanish at a stage.
        for (what, vals, zero_allowed) in [
            ("q_scale", q, true),
            ("r_scale", r, false),
            ("s_scale", s, true),
        ] {
            check_finite(what, vals)?;
            let bad = |x: T| x < T::ZERO || (!zero_allowed && x <= T::ZERO);
            if let Some(i) = vals.iter().position(|&x| bad(x)) {
                return Err(SetupError::Setting(BadSetting::new(
                    what,
                    vals[i].to_f64(),
                    "must be >= 0 (r_scale > 0)",
                )));
            }
        }
        v.q_scale.copy_from_slice(q);
        v.r_scale.copy_from_slice(r);
        v.s_scale[..s.len()].copy_from_slice(s);
        Ok(())
    }

    pub(crate) fn update_model(
        &mut self,
        v: &mut CondView<'_, NX, NU, T>,
        a: &[T],
        b: &[T],
        c: &[T],
    ) -> Result<(), SetupError> {
        let h = self.horizon;
        check_len("A", a, h * NX * NX)?;
        check_len("B", b, h * NX * NU)?;
        check_len("c", c, h * NX)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        check_finite("c", c)?;
        for i in 0..h {
            for r in 0..NX {
                for k in 0..NX {
                    v.a[i][r][k] = a[(i * NX + r) * NX + k];
                }
                for k in 0..NU {
                    v.b[i][r][k] = b[(i * NX + r) * NU + k];
                }
                v.c[i][r] = c[i * NX + r];
            }
        }
        self.condense_hessian(v);
        v.hess_shift.fill(T::ZERO);
        self.hess_shift_c0 = T::ZERO;
        self.model_set = true;
        Ok(())
    }

    pub(crate) fn update_model_with_hessian(
        &mut self,
        v: &mut CondView<'_, NX, NU, T>,
        a: &[T],
        b: &[T],
        c: &[T],
        extra: &[T],
        u_lin: &[T],
    ) -> Result<(), SetupError> {
        let n = NU * self.horizon;
        check_len("extra Hessian", extra, n * n)?;
        check_len("linearisation point", u_lin, n)?;
        check_finite("linearisation point", u_lin)?;
        self.update_model(v, a, b, c)?;
        // Finiteness of `extra` checked in the same pass as the addition; on failure the
        // model is left unset.
        let mut bad = false;
        for (p, e) in v.p.iter_mut().zip(extra) {
            *p += *e;
            bad |= !e.is_finite();
        }
        if bad {
            self.model_set = false;
            check_finite("extra Hessian", extra)?;
        }
        symv(extra, u_lin, v.hess_shift);
        let mut s = T::ZERO;
        for (u, e) in u_lin.iter().zip(v.hess_shift.iter()) {
            s += *u * *e;
        }
        self.hess_shift_c0 = T::HALF * s;
        Ok(())
    }

    #[inline]
    fn q_at(&self, v: &CondView<'_, NX, NU, T>, i: usize) -> ([[T; NX]; NX], T) {
        // Weight of x_i, i = 1..H.
        let m = if i == self.horizon {
            self.weights.qf
        } else {
            self.weights.q
        };
        (m, v.q_scale[i - 1])
    }

    fn condense_hessian(&self, v: &mut CondView<'_, NX, NU, T>) {
        let h = self.horizon;
        let n = NU * h;
        // Sensitivities G_{i,k}.
        for k in 0..h {
            v.gamma[k * h + k] = v.b[k];
            for i in k + 1..h {
                let prev = v.gamma[(i - 1) * h + k];
                v.gamma[i * h + k] = mat_mul(&v.a[i], &prev);
            }
        }
        v.p.fill(T::ZERO);
        for k in 0..h {
            // W_{H-1} = Q_H G_{H,k}
            let (qm, qs) = self.q_at(v, h);
            let mut w = scale(&mat_mul(&qm, &v.gamma[(h - 1) * h + k]), qs);
            v.w[h - 1] = w;
            let mut j = h - 1;
            while j > k {
                // W_{j-1} = Q_j G_{j,k} + A_j' W_j
                let (qm, qs) = self.q_at(v, j);
                let qg = scale(&mat_mul(&qm, &v.gamma[(j - 1) * h + k]), qs);
                let atw = mat_tmul(&v.a[j], &w);
                w = add(&qg, &atw);
                v.w[j - 1] = w;
                j -= 1;
            }
            for j in k..h {
                let blk = mat_tmul(&v.b[j], &v.w[j]); // NU x NU
                for r in 0..NU {
                    for cc in 0..NU {
                        let val = T::TWO * blk[r][cc];
                        // P[j*NU + r, k*NU + cc] and its mirror.
                        v.p[(k * NU + cc) * n + j * NU + r] = val;
                        v.p[(j * NU + r) * n + k * NU + cc] = val;
                    }
                }
            }
        }
        let (r, s) = (self.weights.r, self.weights.s);
        for i in 0..h {
            add_block(v.p, n, i, i, &r, T::TWO * v.r_scale[i]);
        }
        for i in 0..h.saturating_sub(1) {
            let f = T::TWO * v.s_scale[i];
            add_block(v.p, n, i, i, &s, f);
            add_block(v.p, n, i + 1, i + 1, &s, f);
            add_block(v.p, n, i, i + 1, &s, -f);
            add_block(v.p, n, i + 1, i, &s, -f);
        }
        if self.weights.rate_from_previous {
            add_block(v.p, n, 0, 0, &s, T::TWO);
        }
    }

    /// The right-hand side: writes `q` and returns `c0` (see [`Condenser::gradient`]).
    pub(crate) fn gradient(
        &self,
        v: &mut CondView<'_, NX, NU, T>,
        x0: &[T],
        refs: &[T],
        u_ref: &[T],
        u_prev: Option<&[T]>,
        q: &mut [T],
    ) -> T {
        let h = self.horizon;
        assert!(
            x0.len() == NX && refs.len() == NX * h && u_ref.len() == NU * h && q.len() == NU * h
        );
        v.xbar[0].copy_from_slice(x0);
        for i in 0..h {
            let ax = mat_vec(&v.a[i], &v.xbar[i]);
            for r in 0..NX {
                v.xbar[i + 1][r] = ax[r] + v.c[i][r];
            }
        }
        let mut c0 = T::ZERO;
        let mut lam = [T::ZERO; NX];
        for i in (1..=h).rev() {
            let mut e = [T::ZERO; NX];
            for r in 0..NX {
                e[r] = v.xbar[i][r] - refs[(i - 1) * NX + r];
            }
            let (qm, qs) = self.q_at(v, i);
            let qe = mat_vec(&qm, &e);
            let atl = mat_tvec(&v.a[i.min(h - 1)], &lam);
            for r in 0..NX {
                c0 += qs * e[r] * qe[r];
                // lambda_i = Q_i e_i + A_i' lambda_{i+1} (lambda_{H+1} = 0)
                lam[r] = qs * qe[r] + if i < h { atl[r] } else { T::ZERO };
            }
            // q_{i-1} = 2 B_{i-1}' lambda_i
            let btl = mat_tvec_b(&v.b[i - 1], &lam);
            for cc in 0..NU {
                q[(i - 1) * NU + cc] = T::TWO * btl[cc];
            }
        }
        for (qj, e) in q.iter_mut().zip(v.hess_shift.iter()) {
            *qj -= *e;
        }
        c0 += self.hess_shift_c0;
        let (r, s) = (self.weights.r, self.weights.s);
        for i in 0..h {
            let ur = &u_ref[i * NU..(i + 1) * NU];
            let rs = v.r_scale[i];
            for a in 0..NU {
                let mut ru = T::ZERO;
                for b in 0..NU {
                    ru += r[a][b] * ur[b];
                }
                q[i * NU + a] -= T::TWO * rs * ru;
                c0 += rs * ur[a] * ru;
            }
        }
        if self.weights.rate_from_previous {
            if let Some(up) = u_prev {
                for a in 0..NU {
                    let mut su = T::ZERO;
                    for b in 0..NU {
                        su += s[a][b] * up[b];
                    }
                    q[a] -= T::TWO * su;
                    c0 += up[a] * su;
                }
            }
        }
        c0
    }
}

/// `G_{i,k}` read from the flat sensitivities.
pub(crate) fn sensitivity_in<const NX: usize, const NU: usize, T: Real>(
    gamma: &[T],
    h: usize,
    i: usize,
    k: usize,
) -> [[T; NU]; NX] {
    let o = ((i - 1) * h + k) * NX * NU;
    core::array::from_fn(|r| core::array::from_fn(|c| gamma[o + r * NU + c]))
}

#[inline(always)]
fn mat_mul<const R: usize, const K: usize, const C: usize, T: Real>(
    x: &[[T; K]; R],
    y: &[[T; C]; K],
) -> [[T; C]; R] {
    let mut o = [[T::ZERO; C]; R];
    for r in 0..R {
        for k in 0..K {
            let xr = x[r][k];
            for c in 0..C {
                o[r][c] += xr * y[k][c];
            }
        }
    }
    o
}

/// `x' y` for `x: K x R`, `y: K x C`.
#[inline(always)]
fn mat_tmul<const R: usize, const K: usize, const C: usize, T: Real>(
    x: &[[T; R]; K],
    y: &[[T; C]; K],
) -> [[T; C]; R] {
    let mut o = [[T::ZERO; C]; R];
    for k in 0..K {
        for r in 0..R {
            let xr = x[k][r];
            for c in 0..C {
                o[r][c] += xr * y[k][c];
            }
        }
    }
    o
}

#[inline(always)]
fn mat_vec<const R: usize, const C: usize, T: Real>(x: &[[T; C]; R], v: &[T; C]) -> [T; R] {
    let mut o = [T::ZERO; R];
    for r in 0..R {
        for c in 0..C {
            o[r] += x[r][c] * v[c];
        }
    }
    o
}

#[inline(always)]
fn mat_tvec<const N: usize, T: Real>(x: &[[T; N]; N], v: &[T; N]) -> [T; N] {
    let mut o = [T::ZERO; N];
    for r in 0..N {
        for c in 0..N {
            o[c] += x[r][c] * v[r];
        }
    }
    o
}

#[inline(always)]
fn mat_tvec_b<const R: usize, const C: usize, T: Real>(x: &[[T; C]; R], v: &[T; R]) -> [T; C] {
    let mut o = [T::ZERO; C];
    for r in 0..R {
        for c in 0..C {
            o[c] += x[r][c] * v[r];
        }
    }
    o
}

#[inline(always)]
fn scale<const R: usize, const C: usize, T: Real>(x: &[[T; C]; R], s: T) -> [[T; C]; R] {
    let mut o = *x;
    for row in o.iter_mut() {
        for v in row.iter_mut() {
            *v *= s;
        }
    }
    o
}

#[inline(always)]
fn add<const R: usize, const C: usize, T: Real>(x: &[[T; C]; R], y: &[[T; C]; R]) -> [[T; C]; R] {
    let mut o = *x;
    for r in 0..R {
        for c in 0..C {
            o[r][c] += y[r][c];
        }
    }
    o
}

fn add_block<const NU: usize, T: Real>(
    p: &mut [T],
    n: usize,
    bi: usize,
    bj: usize,
    m: &[[T; NU]; NU],
    f: T,
) {
    for r in 0..NU {
        for c in 0..NU {
            p[(bj * NU + c) * n + bi * NU + r] += f * m[r][c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn recursion_matches_dense_faer_condensing() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for anchored in [false, true] {
            let h = 7;
            let mut w = Weights::<3, 2>::diagonal([1.0, 2.0, 0.1], [0.5, 0.2], [0.1, 0.05]);
            w.qf[0][0] = 3.0;
            w.q[0][1] = 0.2;
            w.q[1][0] = 0.2;
            w.rate_from_previous = anchored;
            let a: Vec<f64> = (0..h * 9).map(|_| rng.random_range(-1.0..1.0)).collect();
            let b: Vec<f64> = (0..h * 6).map(|_| rng.random_range(-1.0..1.0)).collect();
            let c: Vec<f64> = (0..h * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
            let x0 = [0.3, -0.2, 0.1];
            let refs: Vec<f64> = (0..h * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
            let ur: Vec<f64> = (0..h * 2).map(|_| rng.random_range(-1.0..1.0)).collect();
            let up = [0.2, -0.1];
            let mut cd = Condenser::<3, 2>::new(h, w).unwrap();
            cd.update_model(&a, &b, &c).unwrap();
            let mut q = vec![0.0; 2 * h];
            let c0 = cd.gradient(&x0, &refs, &ur, Some(&up), &mut q);
            let (pd, qd, c0d) =
                dense_reference::<3, 2>(h, &w, &a, &b, &c, &x0, &refs, &ur, Some(&up));
            let err_p = cd
                .hessian()
                .iter()
                .zip(&pd)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let err_q = q
                .iter()
                .zip(&qd)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(err_p < 1e-10, "P differs by {err_p}");
            assert!(err_q < 1e-10, "q differs by {err_q}");
            assert!((c0 - c0d).abs() < 1e-10, "c0 {c0} vs {c0d}");
        }
    }
}

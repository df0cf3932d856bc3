//! An independent dense condensing with faer: the reference the tests check condensing
//! against. `std` only.

use super::*;

/// An independent dense condensing with faer, for tests and benchmarks: stacks
/// `X = Phi x0 + Gamma U + w`, then `P = 2 (Gamma' Qbar Gamma + Rbar + D' Sbar D)` by faer's
/// matrix products. Returns `(P column-major, q, c0)`.
// The stage matrices and weights as the condensed core takes them, one argument each, so
// the reference reads like the equations it checks.
#[allow(clippy::too_many_arguments)]
pub fn dense_reference<const NX: usize, const NU: usize>(
    horizon: usize,
    weights: &Weights<NX, NU>,
    a: &[f64],
    b: &[f64],
    c: &[f64],
    x0: &[f64],
    refs: &[f64],
    u_ref: &[f64],
    u_prev: Option<&[f64]>,
) -> (Vec<f64>, Vec<f64>, f64) {
    use faer::Mat;
    let h = horizon;
    let (nxh, n) = (NX * h, NU * h);
    let am = |i: usize, r: usize, k: usize| a[(i * NX + r) * NX + k];
    let bm = |i: usize, r: usize, k: usize| b[(i * NX + r) * NU + k];
    // Gamma (block row i = state x_{i+1}) and free response w by forward simulation of unit inputs.
    let mut gamma = Mat::<f64>::zeros(nxh, n);
    let mut free = vec![0.0; nxh];
    let mut x = x0.to_vec();
    for i in 0..h {
        let mut xn = vec![0.0; NX];
        for r in 0..NX {
            xn[r] = (0..NX).map(|k| am(i, r, k) * x[k]).sum::<f64>() + c[i * NX + r];
        }
        free[i * NX..(i + 1) * NX].copy_from_slice(&xn);
        x = xn;
    }
    for col in 0..n {
        let (k, cc) = (col / NU, col % NU);
        let mut x = vec![0.0; NX];
        for r in 0..NX {
            x[r] = bm(k, r, cc);
        }
        for i in k..h {
            if i > k {
                let mut xn = vec![0.0; NX];
                for r in 0..NX {
                    xn[r] = (0..NX).map(|kk| am(i, r, kk) * x[kk]).sum();
                }
                x = xn;
            }
            for r in 0..NX {
                gamma[(i * NX + r, col)] = x[r];
            }
        }
    }
    let mut qbar = Mat::<f64>::zeros(nxh, nxh);
    for i in 0..h {
        let m = if i == h - 1 { weights.qf } else { weights.q };
        for r in 0..NX {
            for k in 0..NX {
                qbar[(i * NX + r, i * NX + k)] = m[r][k];
            }
        }
    }
    let mut rbar = Mat::<f64>::zeros(n, n);
    for i in 0..h {
        for r in 0..NU {
            for k in 0..NU {
                rbar[(i * NU + r, i * NU + k)] = weights.r[r][k];
            }
        }
    }
    // D U = stacked increments (u_{i+1} - u_i), plus u_0 when anchored.
    let rows = (h - 1) * NU + if weights.rate_from_previous { NU } else { 0 };
    let mut d = Mat::<f64>::zeros(rows, n);
    let mut sbar = Mat::<f64>::zeros(rows, rows);
    let mut dref = vec![0.0; rows];
    for i in 0..h - 1 {
        for r in 0..NU {
            d[(i * NU + r, (i + 1) * NU + r)] = 1.0;
            d[(i * NU + r, i * NU + r)] = -1.0;
        }
    }
    if weights.rate_from_previous {
        let o = (h - 1) * NU;
        for r in 0..NU {
            d[(o + r, r)] = 1.0;
            dref[o + r] = u_prev.map_or(0.0, |u| u[r]);
        }
    }
    for blk in 0..rows / NU {
        for r in 0..NU {
            for k in 0..NU {
                sbar[(blk * NU + r, blk * NU + k)] = weights.s[r][k];
            }
        }
    }
    let pm: Mat<f64> = (gamma.transpose() * &qbar * &gamma + &rbar + d.transpose() * &sbar * &d)
        * faer::Scale(2.0);
    let e = Mat::<f64>::from_fn(nxh, 1, |i, _| free[i] - refs[i]);
    let urm = Mat::<f64>::from_fn(n, 1, |i, _| u_ref[i]);
    let drm = Mat::<f64>::from_fn(rows, 1, |i, _| dref[i]);
    let qm: Mat<f64> =
        (gamma.transpose() * &qbar * &e - &rbar * &urm - d.transpose() * &sbar * &drm)
            * faer::Scale(2.0);
    let c0m: Mat<f64> = e.transpose() * &qbar * &e
        + urm.transpose() * &rbar * &urm
        + drm.transpose() * &sbar * &drm;
    let mut p = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            p[j * n + i] = pm[(i, j)];
        }
    }
    let q = (0..n).map(|i| qm[(i, 0)]).collect();
    (p, q, c0m[(0, 0)])
}

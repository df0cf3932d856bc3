//! Dense kernels of the hot loops. Column-major storage; written as axpy sweeps so that the
//! compiler vectorises them without reassociating a reduction.

/// `y = P x` for a square column-major `n x n` matrix `p`.
///
/// # Panics
/// When the slice lengths disagree (`p.len() != n * n` with `n = x.len()`).
#[inline]
pub fn symv(p: &[f64], x: &[f64], y: &mut [f64]) {
    let n = x.len();
    assert!(p.len() == n * n && y.len() == n);
    y.fill(0.0);
    for (col, &xj) in p.chunks_exact(n).zip(x) {
        for (yi, &pij) in y.iter_mut().zip(col) {
            *yi += pij * xj;
        }
    }
}

/// `0.5 x'Px + q'x` for a square column-major `p`, using `scratch` (length n) for `P x`.
#[inline]
pub fn quad_form(p: &[f64], q: &[f64], x: &[f64], scratch: &mut [f64]) -> f64 {
    symv(p, x, scratch);
    let mut s = 0.0;
    for i in 0..x.len() {
        s += x[i] * (0.5 * scratch[i] + q[i]);
    }
    s
}

#[inline]
pub(crate) fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, &x| m.max(x.abs()))
}

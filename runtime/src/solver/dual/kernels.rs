//! Dense kernels of the factor and solve paths: dot products, axpy sweeps, the Cholesky
//! factor of the Hessian and the two triangular solves with it.
//!
//! Column-major storage throughout. Inner loops run over contiguous memory so that the
//! compiler vectorises them; reductions keep eight independent accumulators (a fixed order,
//! so results do not depend on the instruction set), axpy sweeps need no reassociation.
//! Every kernel is `#[inline(always)]`: the solver compiles its whole solve and factor paths
//! twice, once for the baseline target and once for AVX2 (chosen at run time behind `std`),
//! and the kernels are inlined into both.

use crate::real::Real;

/// `a b + c`: fused (one rounding) when `F`, which only the AVX2 + FMA build of the solve and
/// factor paths sets (there it is one instruction); plain multiply and add otherwise.
#[inline(always)]
pub(crate) fn madd<T: Real, const F: bool>(a: T, b: T, c: T) -> T {
    #[cfg(feature = "std")]
    {
        if F {
            // f64 -> f64 conversions vanish; f32 goes through f64 (exact products).
            return T::from_f64(a.to_f64().mul_add(b.to_f64(), c.to_f64()));
        }
    }
    a * b + c
}

/// `a . b` over the common length, eight accumulators.
#[inline(always)]
pub(crate) fn dot<T: Real, const F: bool>(a: &[T], b: &[T]) -> T {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut acc = [T::ZERO; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..8 {
            acc[k] = madd::<T, F>(x[k], y[k], acc[k]);
        }
    }
    let mut tail = T::ZERO;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail = madd::<T, F>(*x, *y, tail);
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// `max(0, max_i v_i)` (NaN entries are skipped), eight accumulators so that it vectorises.
#[inline(always)]
pub(crate) fn max0<T: Real>(v: &[T]) -> T {
    let mut acc = [T::ZERO; 8];
    let mut c = v.chunks_exact(8);
    for x in &mut c {
        for k in 0..8 {
            acc[k] = if x[k] > acc[k] { x[k] } else { acc[k] };
        }
    }
    let mut m = T::ZERO;
    for &x in c.remainder().iter().chain(acc.iter()) {
        if x > m {
            m = x;
        }
    }
    m
}

/// `sum |v_i|`, eight accumulators.
#[inline(always)]
pub(crate) fn abs_sum<T: Real>(v: &[T]) -> T {
    let mut acc = [T::ZERO; 8];
    let mut c = v.chunks_exact(8);
    for x in &mut c {
        for k in 0..8 {
            acc[k] += x[k].abs();
        }
    }
    let mut tail = T::ZERO;
    for x in c.remainder() {
        tail += x.abs();
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// `y += alpha x` over the common length.
#[inline(always)]
pub(crate) fn axpy<T: Real, const F: bool>(alpha: T, x: &[T], y: &mut [T]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi = madd::<T, F>(alpha, *xi, *yi);
    }
}

/// Largest absolute value (0 for an empty slice; NaN entries are skipped).
#[inline(always)]
pub(crate) fn inf_norm<T: Real>(v: &[T]) -> T {
    v.iter()
        .fold(T::ZERO, |m, &x| if x.abs() > m { x.abs() } else { m })
}

/// `y -= a0 c0 + a1 c1 + a2 c2 + a3 c3` over the length of `y` (four columns per sweep).
///
/// The columns are separate reference parameters (not an array of slices) so that the
/// compiler knows they do not alias `y` and vectorises without run-time overlap checks.
#[inline(always)]
fn sweep4<T: Real, const F: bool>(y: &mut [T], c0: &[T], c1: &[T], c2: &[T], c3: &[T], a: [T; 4]) {
    let len = y.len();
    let (c0, c1, c2, c3) = (&c0[..len], &c1[..len], &c2[..len], &c3[..len]);
    for i in 0..len {
        let s = madd::<T, F>(
            c3[i],
            a[3],
            madd::<T, F>(c2[i], a[2], madd::<T, F>(c1[i], a[1], c0[i] * a[0])),
        );
        y[i] -= s;
    }
}

/// `y -= sum_t a[t] c_t` over the length of `y` (eight columns per sweep); see [`sweep4`].
// Eight separate column references, not an array of slices: the compiler then knows they do
// not alias `y` and vectorises without run-time overlap checks (the reason for the count).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn sweep8<T: Real, const F: bool>(
    y: &mut [T],
    c0: &[T],
    c1: &[T],
    c2: &[T],
    c3: &[T],
    c4: &[T],
    c5: &[T],
    c6: &[T],
    c7: &[T],
    a: [T; 8],
) {
    let len = y.len();
    let (c0, c1, c2, c3) = (&c0[..len], &c1[..len], &c2[..len], &c3[..len]);
    let (c4, c5, c6, c7) = (&c4[..len], &c5[..len], &c6[..len], &c7[..len]);
    for i in 0..len {
        let s0 = madd::<T, F>(
            c3[i],
            a[3],
            madd::<T, F>(c2[i], a[2], madd::<T, F>(c1[i], a[1], c0[i] * a[0])),
        );
        let s1 = madd::<T, F>(
            c7[i],
            a[7],
            madd::<T, F>(c6[i], a[6], madd::<T, F>(c5[i], a[5], c4[i] * a[4])),
        );
        y[i] -= s0 + s1;
    }
}

/// Cholesky factor `P = L L'` of the `n x n` column-major `p` (its lower triangle is read),
/// written to the lower triangle of the column-major `l` and of the row-major `lr` (the copy
/// that makes `L' x = b` a sequence of sweeps over contiguous rows), with
/// `inv_diag[j] = 1 / L[j, j]`.
///
/// Left-looking: column `j` is `P[j.., j]` minus the columns already done, eight at a time
/// (a matrix-vector sweep that keeps the column in L1 and vectorises).
///
/// Returns `Err((j, pivot))` at the first pivot that is not above `tol` (NaN included).
#[inline(always)]
pub(crate) fn cholesky<T: Real, const F: bool>(
    p: &[T],
    l: &mut [T],
    lr: &mut [T],
    inv_diag: &mut [T],
    n: usize,
    tol: T,
) -> Result<(), (usize, T)> {
    for j in 0..n {
        let (done, rest) = l.split_at_mut(j * n);
        let col = &mut rest[j..n];
        col.copy_from_slice(&p[j * n + j..(j + 1) * n]);
        let lrow = &lr[j * n..j * n + j]; // L[j, ..j], written as the columns were finished
        let mut k = 0;
        while k + 8 <= j {
            let c = |t: usize| &done[(k + t) * n + j..(k + t + 1) * n];
            let a: [T; 8] = core::array::from_fn(|t| lrow[k + t]);
            sweep8::<T, F>(col, c(0), c(1), c(2), c(3), c(4), c(5), c(6), c(7), a);
            k += 8;
        }
        if k + 4 <= j {
            let c = |t: usize| &done[(k + t) * n + j..(k + t + 1) * n];
            let a: [T; 4] = core::array::from_fn(|t| lrow[k + t]);
            sweep4::<T, F>(col, c(0), c(1), c(2), c(3), a);
            k += 4;
        }
        while k < j {
            axpy::<T, F>(-lrow[k], &done[k * n + j..(k + 1) * n], col);
            k += 1;
        }
        let d = col[0];
        if !(d > tol) {
            return Err((j, d));
        }
        let s = d.sqrt();
        let inv = T::ONE / s;
        col[0] = s;
        for x in col[1..].iter_mut() {
            *x *= inv;
        }
        inv_diag[j] = inv;
        for (i, &x) in col.iter().enumerate() {
            lr[(j + i) * n + j] = x;
        }
    }
    Ok(())
}

/// Solves `L x = b` in place for the factor of [`cholesky`], where `b[..start]` is zero (so
/// `x[..start]` is too and is neither read nor written): `(n - start)^2 / 2` multiply-adds,
/// in blocks of four columns (the small triangle, then one sweep over the rest).
#[inline(always)]
pub(crate) fn forward<T: Real, const F: bool>(
    l: &[T],
    inv_diag: &[T],
    n: usize,
    x: &mut [T],
    start: usize,
) {
    let mut j = start;
    while j + 4 <= n {
        // The 4 x 4 diagonal block.
        let c: [&[T]; 4] = core::array::from_fn(|t| &l[(j + t) * n..(j + t + 1) * n]);
        let x0 = x[j] * inv_diag[j];
        let x1 = (x[j + 1] - c[0][j + 1] * x0) * inv_diag[j + 1];
        let x2 = (x[j + 2] - c[0][j + 2] * x0 - c[1][j + 2] * x1) * inv_diag[j + 2];
        let x3 =
            (x[j + 3] - c[0][j + 3] * x0 - c[1][j + 3] * x1 - c[2][j + 3] * x2) * inv_diag[j + 3];
        x[j] = x0;
        x[j + 1] = x1;
        x[j + 2] = x2;
        x[j + 3] = x3;
        let e = j + 4;
        sweep4::<T, F>(
            &mut x[e..n],
            &c[0][e..],
            &c[1][e..],
            &c[2][e..],
            &c[3][e..],
            [x0, x1, x2, x3],
        );
        j = e;
    }
    while j < n {
        let xj = x[j] * inv_diag[j];
        x[j] = xj;
        axpy::<T, F>(-xj, &l[j * n + j + 1..(j + 1) * n], &mut x[j + 1..n]);
        j += 1;
    }
}

/// Solves `L' x = b` in place with the row-major copy `lr` of the factor of [`cholesky`]:
/// `n^2 / 2` multiply-adds, in blocks of four rows from the bottom (the small triangle,
/// then one sweep of four contiguous rows of `L` over the unknowns above). Unlike dot
/// products with the columns, the sweeps carry no horizontal reduction in the chain from
/// one unknown to the next.
#[inline(always)]
pub(crate) fn backward<T: Real, const F: bool>(lr: &[T], inv_diag: &[T], n: usize, x: &mut [T]) {
    let mut e = n;
    while !e.is_multiple_of(4) {
        let j = e - 1;
        let xj = x[j] * inv_diag[j];
        x[j] = xj;
        axpy::<T, F>(-xj, &lr[j * n..j * n + j], &mut x[..j]);
        e -= 1;
    }
    while e >= 4 {
        let j = e - 4;
        let r: [&[T]; 4] = core::array::from_fn(|t| &lr[(j + t) * n..(j + t) * n + j + t]);
        let x3 = x[j + 3] * inv_diag[j + 3];
        let x2 = (x[j + 2] - r[3][j + 2] * x3) * inv_diag[j + 2];
        let x1 = (x[j + 1] - r[3][j + 1] * x3 - r[2][j + 1] * x2) * inv_diag[j + 1];
        let x0 = (x[j] - r[3][j] * x3 - r[2][j] * x2 - r[1][j] * x1) * inv_diag[j];
        x[j] = x0;
        x[j + 1] = x1;
        x[j + 2] = x2;
        x[j + 3] = x3;
        sweep4::<T, F>(
            &mut x[..j],
            &r[0][..j],
            &r[1][..j],
            &r[2][..j],
            &r[3][..j],
            [x0, x1, x2, x3],
        );
        e = j;
    }
}

/// `y = P x` for the symmetric column-major `n x n` matrix `p` of which only the lower
/// triangle is read.
#[inline(always)]
pub(crate) fn symv_lower<T: Real, const F: bool>(p: &[T], n: usize, x: &[T], y: &mut [T]) {
    let y = &mut y[..n];
    y.fill(T::ZERO);
    for j in 0..n {
        let c = &p[j * n + j..(j + 1) * n];
        y[j] += c[0] * x[j] + dot::<T, F>(&c[1..], &x[j + 1..n]);
        axpy::<T, F>(x[j], &c[1..], &mut y[j + 1..]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_solves_invert_a_small_spd_matrix() {
        let n = 5;
        let mut p = [0.0f64; 25];
        for i in 0..n {
            for j in 0..n {
                p[j * n + i] =
                    1.0 / (1.0 + (i as f64 - j as f64).abs()) + if i == j { 2.0 } else { 0.0 };
            }
        }
        let mut l = [0.0; 25];
        let mut lr = [0.0; 25];
        let mut inv = [0.0; 5];
        cholesky::<f64, false>(&p, &mut l, &mut lr, &mut inv, n, 1e-12).unwrap();
        let b = [1.0, -2.0, 0.5, 3.0, -1.0];
        let mut x = b;
        forward::<f64, false>(&l, &inv, n, &mut x, 0);
        backward::<f64, false>(&lr, &inv, n, &mut x);
        let mut px = [0.0; 5];
        symv_lower::<f64, false>(&p, n, &x, &mut px);
        for i in 0..n {
            assert!((px[i] - b[i]).abs() < 1e-13);
        }
        assert!(
            (dot::<f64, false>(&x, &b) - x.iter().zip(&b).map(|(a, b)| a * b).sum::<f64>()).abs()
                < 1e-14
        );
    }

    #[test]
    fn cholesky_reports_the_failing_column() {
        let p = [1.0f64, 2.0, 2.0, 1.0];
        let (mut l, mut lr) = ([0.0; 4], [0.0; 4]);
        let mut inv = [0.0; 2];
        assert_eq!(
            cholesky::<f64, false>(&p, &mut l, &mut lr, &mut inv, 2, 1e-12)
                .unwrap_err()
                .0,
            1
        );
    }
}

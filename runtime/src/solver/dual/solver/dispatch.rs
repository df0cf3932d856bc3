//! The AVX2 + FMA kernels when the CPU has them, the portable ones otherwise.

use super::*;

/// Whether to use the AVX2 kernels: asked for, on x86-64 with `std`, and the CPU has them.
pub(crate) fn detect_simd(wanted: bool) -> bool {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        wanted && std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    {
        let _ = wanted;
        false
    }
}

pub(super) fn factor<T: Real>(
    simd: bool,
    p: &[T],
    l: &mut [T],
    lr: &mut [T],
    linv: &mut [T],
    n: usize,
    tol: T,
) -> Result<(), (usize, T)> {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        if simd {
            // SAFETY: `simd` is only true when the CPU has AVX2 and FMA (detect_simd).
            return unsafe { factor_avx2(p, l, lr, linv, n, tol) };
        }
    }
    let _ = simd;
    kernels::cholesky::<T, false>(p, l, lr, linv, n, tol)
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn factor_avx2<T: Real>(
    p: &[T],
    l: &mut [T],
    lr: &mut [T],
    linv: &mut [T],
    n: usize,
    tol: T,
) -> Result<(), (usize, T)> {
    kernels::cholesky::<T, true>(p, l, lr, linv, n, tol)
}

pub(super) fn run_dispatch<T: Real>(
    simd: bool,
    ctx: &mut Ctx<'_, T>,
    data: &Data<T>,
    start: Start,
    time_up: &mut dyn FnMut() -> bool,
) -> Info<T> {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        if simd {
            // SAFETY: `simd` is only true when the CPU has AVX2 and FMA (detect_simd).
            return unsafe { run_avx2(ctx, data, start, time_up) };
        }
    }
    let _ = simd;
    ctx.run::<false>(data, start, time_up)
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn run_avx2<T: Real>(
    ctx: &mut Ctx<'_, T>,
    data: &Data<T>,
    start: Start,
    time_up: &mut dyn FnMut() -> bool,
) -> Info<T> {
    ctx.run::<true>(data, start, time_up)
}

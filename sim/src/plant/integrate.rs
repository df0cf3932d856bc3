//! Fixed-step integration on stack arrays.

/// One classical fourth-order Runge-Kutta step of `x' = f(t, x)` from `(t, x)` over `dt`.
///
/// # Allocation
/// None.
#[inline]
pub fn rk4_step<const N: usize, F>(t: f64, x: &[f64; N], dt: f64, mut f: F) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let axpy = |a: f64, k: &[f64; N]| -> [f64; N] { core::array::from_fn(|i| x[i] + a * k[i]) };
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * dt, &axpy(0.5 * dt, &k1));
    let k3 = f(t + 0.5 * dt, &axpy(0.5 * dt, &k2));
    let k4 = f(t + dt, &axpy(dt, &k3));
    core::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_is_fourth_order() {
        let err = |n: usize| {
            let dt = 1.0 / n as f64;
            let mut x = [1.0];
            for k in 0..n {
                x = rk4_step(k as f64 * dt, &x, dt, |_, x| [-x[0]]);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(10) / err(20);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}

//! Forward-mode automatic differentiation: the scalar a model is written in ([`Scalar`]),
//! implemented by `f64`, `f32` and the dual number [`Dual`], so that one generic model gives
//! both its values and its Jacobians, differentiated as written.
//!
//! A [`Dual<T, N>`] carries a value and its derivatives along `N` directions at once: seeding
//! the `NX + NU` inputs of a step `x+ = F(x, u)` with the unit directions
//! ([`Dual::variable`]) gives `dF/dx` and `dF/du` from one evaluation ([`jacobian`]). Every
//! operation applies the chain rule to the value's derivative; `no_std`, no allocation.
//!
//! Where a function is not differentiable (`abs` at 0, `min`/`max` at a tie), the derivative
//! of the branch taken is returned, as the subgradient a Gauss-Newton step uses.

use crate::real::Real;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// The scalar a model is written in: arithmetic and the elementary functions, over a base
/// [`Real`] (`f64` or `f32`) whose constants it takes.
pub trait Scalar:
    Copy
    + core::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// The base scalar: the value's type.
    type Base: Real;
    /// A constant (no derivative).
    fn cst(x: Self::Base) -> Self;
    /// The value.
    fn value(self) -> Self::Base;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// `atan2(self, x)`: the angle of the point `(x, self)`.
    fn atan2(self, x: Self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `self^n`.
    fn powi(self, n: i32) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// The larger of two (by value).
    fn max(self, other: Self) -> Self;
    /// The smaller of two (by value).
    fn min(self, other: Self) -> Self;
    /// A constant from an `f64` literal.
    fn lit(x: f64) -> Self {
        Self::cst(Self::Base::from_f64(x))
    }
}

/// `x^n` by repeated squaring (`1 / x^|n|` for a negative `n`), the same in `std` and without.
fn powi_base<T: Real>(x: T, n: i32) -> T {
    let mut r = T::ONE;
    let mut b = x;
    let mut e = n.unsigned_abs();
    while e > 0 {
        if e & 1 == 1 {
            r *= b;
        }
        b *= b;
        e >>= 1;
    }
    if n < 0 {
        T::ONE / r
    } else {
        r
    }
}

macro_rules! scalar_float {
    ($t:ident, $tan:ident, $atan2:ident, $exp:ident) => {
        impl Scalar for $t {
            type Base = $t;
            fn cst(x: $t) -> Self {
                x
            }
            fn value(self) -> $t {
                self
            }
            fn sin(self) -> Self {
                Real::sin(self)
            }
            fn cos(self) -> Self {
                Real::cos(self)
            }
            fn tan(self) -> Self {
                #[cfg(feature = "std")]
                {
                    $t::tan(self)
                }
                #[cfg(not(feature = "std"))]
                {
                    libm::$tan(self)
                }
            }
            fn atan2(self, x: Self) -> Self {
                #[cfg(feature = "std")]
                {
                    $t::atan2(self, x)
                }
                #[cfg(not(feature = "std"))]
                {
                    libm::$atan2(self, x)
                }
            }
            fn sqrt(self) -> Self {
                Real::sqrt(self)
            }
            fn exp(self) -> Self {
                #[cfg(feature = "std")]
                {
                    $t::exp(self)
                }
                #[cfg(not(feature = "std"))]
                {
                    libm::$exp(self)
                }
            }
            fn ln(self) -> Self {
                Real::ln(self)
            }
            fn powi(self, n: i32) -> Self {
                powi_base(self, n)
            }
            fn abs(self) -> Self {
                Real::abs(self)
            }
            fn max(self, other: Self) -> Self {
                Real::max(self, other)
            }
            fn min(self, other: Self) -> Self {
                Real::min(self, other)
            }
        }
    };
}

scalar_float!(f64, tan, atan2, exp);
scalar_float!(f32, tanf, atan2f, expf);

/// A value with its derivatives along `N` directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T, const N: usize> {
    /// The value.
    pub re: T,
    /// Its derivatives.
    pub eps: [T; N],
}

impl<T: Real, const N: usize> Dual<T, N> {
    /// Input `k` of `N` at value `x`: derivative 1 along direction `k`.
    ///
    /// # Panics
    /// When `k >= N`.
    pub fn variable(x: T, k: usize) -> Self {
        let mut eps = [T::ZERO; N];
        eps[k] = T::ONE;
        Self { re: x, eps }
    }

    /// `f(re)` with derivative `df * eps` (the chain rule).
    #[inline]
    fn chain(self, f: T, df: T) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= df;
        }
        Self { re: f, eps }
    }
}

impl<T: Real, const N: usize> Add for Dual<T, N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self += o;
        self
    }
}

impl<T: Real, const N: usize> AddAssign for Dual<T, N> {
    fn add_assign(&mut self, o: Self) {
        self.re += o.re;
        for (a, b) in self.eps.iter_mut().zip(o.eps) {
            *a += b;
        }
    }
}

impl<T: Real, const N: usize> Sub for Dual<T, N> {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self -= o;
        self
    }
}

impl<T: Real, const N: usize> SubAssign for Dual<T, N> {
    fn sub_assign(&mut self, o: Self) {
        self.re -= o.re;
        for (a, b) in self.eps.iter_mut().zip(o.eps) {
            *a -= b;
        }
    }
}

impl<T: Real, const N: usize> Mul for Dual<T, N> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut eps = [T::ZERO; N];
        for k in 0..N {
            eps[k] = self.eps[k] * o.re + self.re * o.eps[k];
        }
        Self {
            re: self.re * o.re,
            eps,
        }
    }
}

impl<T: Real, const N: usize> MulAssign for Dual<T, N> {
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<T: Real, const N: usize> Div for Dual<T, N> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inv = T::ONE / o.re;
        let re = self.re * inv;
        let mut eps = [T::ZERO; N];
        for k in 0..N {
            eps[k] = (self.eps[k] - re * o.eps[k]) * inv;
        }
        Self { re, eps }
    }
}

impl<T: Real, const N: usize> DivAssign for Dual<T, N> {
    fn div_assign(&mut self, o: Self) {
        *self = *self / o;
    }
}

impl<T: Real, const N: usize> Neg for Dual<T, N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.chain(-self.re, -T::ONE)
    }
}

impl<T: Real + Scalar<Base = T>, const N: usize> Scalar for Dual<T, N> {
    type Base = T;
    fn cst(x: T) -> Self {
        Self {
            re: x,
            eps: [T::ZERO; N],
        }
    }
    fn value(self) -> T {
        self.re
    }
    fn sin(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c)
    }
    fn cos(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s)
    }
    fn tan(self) -> Self {
        let t = Scalar::tan(self.re);
        self.chain(t, T::ONE + t * t)
    }
    fn atan2(self, x: Self) -> Self {
        // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2).
        let (y, xv) = (self.re, x.re);
        let inv = T::ONE / (xv * xv + y * y);
        let mut eps = [T::ZERO; N];
        for k in 0..N {
            eps[k] = (xv * self.eps[k] - y * x.eps[k]) * inv;
        }
        Self {
            re: Scalar::atan2(y, xv),
            eps,
        }
    }
    fn sqrt(self) -> Self {
        let r = Real::sqrt(self.re);
        self.chain(r, T::HALF / r)
    }
    fn exp(self) -> Self {
        let e = Scalar::exp(self.re);
        self.chain(e, e)
    }
    fn ln(self) -> Self {
        self.chain(Real::ln(self.re), T::ONE / self.re)
    }
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Self::cst(T::ONE);
        }
        let d = T::from_f64(f64::from(n)) * powi_base(self.re, n - 1);
        self.chain(powi_base(self.re, n), d)
    }
    fn abs(self) -> Self {
        if self.re < T::ZERO {
            -self
        } else {
            self
        }
    }
    fn max(self, other: Self) -> Self {
        if other.re > self.re || self.re.is_nan() {
            other
        } else {
            self
        }
    }
    fn min(self, other: Self) -> Self {
        if other.re < self.re || self.re.is_nan() {
            other
        } else {
            self
        }
    }
}

/// The value `F(x, u)` and the Jacobians `A = dF/dx` (`NX x NX`, row-major: `a[r][c] =
/// dF_r/dx_c`) and `B = dF/du` of a step written generically, from one forward-mode
/// evaluation with `N = NX + NU` directions.
///
/// `N != NX + NU` does not compile.
///
/// # Allocation
/// None.
#[allow(clippy::type_complexity)]
pub fn jacobian<T, const NX: usize, const NU: usize, const N: usize>(
    f: impl Fn(&[Dual<T, N>; NX], &[Dual<T, N>; NU]) -> [Dual<T, N>; NX],
    x: &[T; NX],
    u: &[T; NU],
) -> ([T; NX], [[T; NX]; NX], [[T; NU]; NX])
where
    T: Real + Scalar<Base = T>,
{
    const { assert!(N == NX + NU, "the dual number needs NX + NU directions") };
    let xd: [Dual<T, N>; NX] = core::array::from_fn(|k| Dual::variable(x[k], k));
    let ud: [Dual<T, N>; NU] = core::array::from_fn(|k| Dual::variable(u[k], NX + k));
    let y = f(&xd, &ud);
    let value = core::array::from_fn(|r| y[r].re);
    let a = core::array::from_fn(|r| core::array::from_fn(|c| y[r].eps[c]));
    let b = core::array::from_fn(|r| core::array::from_fn(|c| y[r].eps[NX + c]));
    (value, a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    type D = Dual<f64, 2>;
    /// A function under test: its name, its dual and plain forms, the point.
    type Case = (&'static str, fn(D) -> D, fn(f64) -> f64, f64);

    /// Central differences of `f` at `x` along the first direction.
    fn fd(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-6 * x.abs().max(1.0);
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn each_function_matches_central_differences() {
        let unary: [Case; 9] = [
            ("sin", |x| x.sin(), f64::sin, 0.7),
            ("cos", |x| x.cos(), f64::cos, -1.3),
            ("tan", |x| x.tan(), f64::tan, 0.4),
            ("sqrt", |x| x.sqrt(), f64::sqrt, 2.5),
            ("exp", |x| x.exp(), f64::exp, 0.9),
            ("ln", |x| x.ln(), f64::ln, 3.1),
            ("powi3", |x| x.powi(3), |x| x.powi(3), -1.7),
            ("powi-2", |x| x.powi(-2), |x| x.powi(-2), 1.9),
            ("abs", |x| x.abs(), f64::abs, -0.6),
        ];
        for (name, fdual, fplain, x0) in unary {
            let y = fdual(D::variable(x0, 0));
            assert!(close(y.re, fplain(x0), 4.0 * f64::EPSILON), "{name} value");
            let g = fd(fplain, x0);
            assert!(close(y.eps[0], g, 1e-7), "{name}: {} vs {g}", y.eps[0]);
            assert_eq!(y.eps[1], 0.0, "{name}: the other direction");
        }
        // Binary: the two arguments on the two directions.
        let (y0, x0) = (0.8, -1.1);
        let a = Scalar::atan2(D::variable(y0, 0), D::variable(x0, 1));
        assert_eq!(a.re, f64::atan2(y0, x0));
        assert!(close(a.eps[0], fd(|y| y.atan2(x0), y0), 1e-7));
        assert!(close(a.eps[1], fd(|x| y0.atan2(x), x0), 1e-7));
        let (p, q) = (D::variable(1.5, 0), D::variable(-0.4, 1));
        let r = p * q / (p + q * q) - q;
        let f = |p: f64, q: f64| p * q / (p + q * q) - q;
        assert!(close(r.eps[0], fd(|p| f(p, -0.4), 1.5), 1e-7));
        assert!(close(r.eps[1], fd(|q| f(1.5, q), -0.4), 1e-7));
        assert_eq!(Scalar::max(p, q).eps, [1.0, 0.0]);
        assert_eq!(Scalar::min(p, q).eps, [0.0, 1.0]);
        assert_eq!(D::variable(2.0, 0).powi(0), D::cst(1.0));
    }

    /// The unicycle step `x+ = x + dt (v cos th, v sin th, w)` written once, generically.
    fn unicycle<S: Scalar>(x: &[S; 3], u: &[S; 2], dt: S) -> [S; 3] {
        [
            x[0] + dt * u[0] * x[2].cos(),
            x[1] + dt * u[0] * x[2].sin(),
            x[2] + dt * u[1],
        ]
    }

    #[test]
    fn the_unicycles_jacobian_equals_the_hand_written_one() {
        let (x, u, dt) = ([1.0, -2.0, 0.7], [0.4, -0.3], 0.05);
        let (y, a, b) = jacobian::<f64, 3, 2, 5>(|x, u| unicycle(x, u, Dual::cst(dt)), &x, &u);
        assert_eq!(y, unicycle(&x, &u, dt));
        let (s, c) = x[2].sin_cos();
        let a_hand = [
            [1.0, 0.0, -dt * u[0] * s],
            [0.0, 1.0, dt * u[0] * c],
            [0.0, 0.0, 1.0],
        ];
        let b_hand = [[dt * c, 0.0], [dt * s, 0.0], [0.0, dt]];
        assert_eq!(a, a_hand);
        assert_eq!(b, b_hand);
        // f32 within 1e-5 relative of f64.
        let (xf, uf) = (x.map(|v| v as f32), u.map(|v| v as f32));
        let (_, a32, b32) =
            jacobian::<f32, 3, 2, 5>(|x, u| unicycle(x, u, Dual::cst(dt as f32)), &xf, &uf);
        for r in 0..3 {
            for c in 0..3 {
                assert!(close(f64::from(a32[r][c]), a[r][c], 1e-5));
            }
            for c in 0..2 {
                assert!(close(f64::from(b32[r][c]), b[r][c], 1e-5));
            }
        }
    }
}

//! Forward-mode dual numbers `a + Σ_l b_l ε_l` (`ε_l ε_m = 0`) and the small real-number trait
//! the differentiated fit ([`crate::jacobian`]) is written against.
//!
//! Evaluating a function `f` built from `+ − × ÷`, `sqrt`, `sin`, `cos` and `atan2` at
//! `x + ε d` gives `f(x) + ε f'(x)·d` exactly (to rounding): no step size, no cancellation.
//! Hand-written rather than `num-dual` (0.15 needs Rust 1.89, above this workspace's 1.85, and
//! brings its own nalgebra/simba pair): the fit needs these seven operations only.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The operations the differentiated fit uses, for `f64` and [`Dual`].
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant.
    fn constant(x: f64) -> Self;
    /// The value part.
    fn value(self) -> f64;
    /// `√x`.
    fn sqrt(self) -> Self;
    /// `sin x`.
    fn sin(self) -> Self;
    /// `cos x`.
    fn cos(self) -> Self;
    /// `atan2(self, x)`.
    fn atan2(self, x: Self) -> Self;
}

impl Real for f64 {
    fn constant(x: f64) -> Self {
        x
    }
    fn value(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
}

/// `v + Σ_l d_l ε_l`: a value and its derivatives along `N` directions at once (the value part
/// is computed once for all of them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DualN<const N: usize> {
    /// Value.
    pub v: f64,
    /// Derivatives.
    pub d: [f64; N],
}

impl<const N: usize> DualN<N> {
    fn map(self, v: f64, f: f64) -> Self {
        // Chain rule with derivative factor f: (v, f·d).
        Self {
            v,
            d: self.d.map(|x| f * x),
        }
    }
}

impl<const N: usize> Add for DualN<N> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            d: std::array::from_fn(|l| self.d[l] + o.d[l]),
        }
    }
}
impl<const N: usize> Sub for DualN<N> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self {
            v: self.v - o.v,
            d: std::array::from_fn(|l| self.d[l] - o.d[l]),
        }
    }
}
impl<const N: usize> Mul for DualN<N> {
    type Output = Self;
    // The product rule: the derivative of a product is a sum.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, o: Self) -> Self {
        Self {
            v: self.v * o.v,
            d: std::array::from_fn(|l| self.d[l] * o.v + self.v * o.d[l]),
        }
    }
}
impl<const N: usize> Div for DualN<N> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let inv = 1.0 / o.v;
        Self {
            v: q,
            d: std::array::from_fn(|l| (self.d[l] - q * o.d[l]) * inv),
        }
    }
}
impl<const N: usize> Neg for DualN<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.map(-self.v, -1.0)
    }
}

impl<const N: usize> Real for DualN<N> {
    fn constant(x: f64) -> Self {
        Self { v: x, d: [0.0; N] }
    }
    fn value(self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.map(r, if r > 0.0 { 0.5 / r } else { 0.0 })
    }
    fn sin(self) -> Self {
        self.map(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Self {
        self.map(self.v.cos(), -self.v.sin())
    }
    fn atan2(self, x: Self) -> Self {
        let r2 = self.v * self.v + x.v * x.v;
        let (a, b) = if r2 > 0.0 {
            (x.v / r2, -self.v / r2)
        } else {
            (0.0, 0.0)
        };
        Self {
            v: self.v.atan2(x.v),
            d: std::array::from_fn(|l| a * self.d[l] + b * x.d[l]),
        }
    }
}

/// `a · b` of 3-vectors.
pub(crate) fn dot<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
pub(crate) fn cross<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a − b`.
pub(crate) fn sub<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s a`.
pub(crate) fn scale<T: Real>(a: [T; 3], s: T) -> [T; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `|a|`.
pub(crate) fn norm<T: Real>(a: [T; 3]) -> T {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central difference of `f` at `x`.
    fn numeric(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let e = 1e-6;
        (f(x + e) - f(x - e)) / (2.0 * e)
    }

    #[test]
    fn derivatives_match_central_differences() {
        type D = DualN<1>;
        let x = 0.7;
        let t = D { v: x, d: [1.0] };
        let f = |t: D| (t * t + D::constant(1.0)).sqrt() / t.sin() - t.cos() * t;
        let g = |x: f64| (x * x + 1.0).sqrt() / x.sin() - x.cos() * x;
        assert!((f(t).d[0] - numeric(g, x)).abs() < 1e-8);
        assert_eq!(f(t).v, g(x));
        let a = |t: D| t.atan2(D::constant(0.3) - t);
        let b = |x: f64| x.atan2(0.3 - x);
        assert!((a(t).d[0] - numeric(b, x)).abs() < 1e-8);
    }

    #[test]
    fn lanes_carry_independent_directions() {
        // f(x, y) = sqrt(x² + y) · sin(x) / atan2(y, x): lane 0 is ∂/∂x, lane 1 is ∂/∂y.
        let f = |x: DualN<2>, y: DualN<2>| (x * x + y).sqrt() * x.sin() / y.atan2(x) - x.cos();
        let g = |x: f64, y: f64| (x * x + y).sqrt() * x.sin() / y.atan2(x) - x.cos();
        let (x0, y0) = (0.7, 1.3);
        let r = f(
            DualN {
                v: x0,
                d: [1.0, 0.0],
            },
            DualN {
                v: y0,
                d: [0.0, 1.0],
            },
        );
        assert_eq!(r.v, g(x0, y0));
        assert!((r.d[0] - numeric(|x| g(x, y0), x0)).abs() < 1e-8);
        assert!((r.d[1] - numeric(|y| g(x0, y), y0)).abs() < 1e-8);
    }
}

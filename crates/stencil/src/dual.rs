//! Forward-mode dual numbers `a + b ε` (`ε² = 0`) and the small real-number trait the
//! differentiated fit ([`crate::jacobian`]) is written against.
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

/// `v + d ε`: a value and its derivative along one direction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Dual {
    /// Value.
    pub v: f64,
    /// Derivative.
    pub d: f64,
}

impl Dual {
    /// `v + d ε`.
    pub fn new(v: f64, d: f64) -> Self {
        Self { v, d }
    }
}

impl Add for Dual {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.v + o.v, self.d + o.d)
    }
}
impl Sub for Dual {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.v - o.v, self.d - o.d)
    }
}
impl Mul for Dual {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
}
impl Div for Dual {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        Self::new(q, (self.d - q * o.d) / o.v)
    }
}
impl Neg for Dual {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.v, -self.d)
    }
}

impl Real for Dual {
    fn constant(x: f64) -> Self {
        Self::new(x, 0.0)
    }
    fn value(self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        // d√x = dx / (2√x); a zero value has no derivative (only reached for zero vectors,
        // which the fit never normalizes).
        let d = if r > 0.0 { self.d / (2.0 * r) } else { 0.0 };
        Self::new(r, d)
    }
    fn sin(self) -> Self {
        Self::new(self.v.sin(), self.d * self.v.cos())
    }
    fn cos(self) -> Self {
        Self::new(self.v.cos(), -self.d * self.v.sin())
    }
    fn atan2(self, x: Self) -> Self {
        // d atan2(y, x) = (x dy − y dx) / (x² + y²).
        let r2 = self.v * self.v + x.v * x.v;
        let d = if r2 > 0.0 {
            (x.v * self.d - self.v * x.d) / r2
        } else {
            0.0
        };
        Self::new(self.v.atan2(x.v), d)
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
        let x = 0.7;
        let t = Dual::new(x, 1.0);
        let f = |t: Dual| (t * t + Dual::constant(1.0)).sqrt() / t.sin() - t.cos() * t;
        let g = |x: f64| (x * x + 1.0).sqrt() / x.sin() - x.cos() * x;
        assert!((f(t).d - numeric(g, x)).abs() < 1e-8);
        assert_eq!(f(t).v, g(x));
        let a = |t: Dual| t.atan2(Dual::constant(0.3) - t);
        let b = |x: f64| x.atan2(0.3 - x);
        assert!((a(t).d - numeric(b, x)).abs() < 1e-8);
    }
}

//! Scalars for equations written once: plain `f64`, or forward-mode dual numbers that
//! carry `K` partial derivatives along, so a machine's `M(q)` and `h(q, q')` give their
//! exact Jacobians without hand-derived formulas or finite differences.

#[allow(unused_imports)]
use crate::prelude::*;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A scalar the equations of motion can be evaluated in.
///
/// Mixed arithmetic takes the `f64` on the right (`x * 2.0`), which is all the
/// equations need for their parameters.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (no derivative).
    fn cst(v: f64) -> Self;
    /// The value, without derivatives.
    fn re(self) -> f64;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `(sin x, cos x)` given `(sin, cos)` of the value (the derivatives by the chain rule).
    fn with_sin_cos(self, sin_cos: (f64, f64)) -> (Self, Self);
    /// `(sin x, cos x)` of the machine's angle number `i`, taken from `trig`.
    #[inline(always)]
    fn sin_cos_of(self, i: usize, trig: &mut crate::model::Trig) -> (Self, Self) {
        self.with_sin_cos(trig.sin_cos_outlined(i, self.re()))
    }
    /// `sin x`.
    fn sin(self) -> Self {
        self.sin_cos().0
    }
    /// `cos x`.
    fn cos(self) -> Self {
        self.sin_cos().1
    }
}

impl Real for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        // The same bits on every target (crate::math). An inlined polynomial was tried
        // and is slower where the result feeds a dependent chain (every RK4 stage).
        crate::math::sin_cos(self)
    }
    #[inline(always)]
    fn with_sin_cos(self, sin_cos: (f64, f64)) -> (Self, Self) {
        sin_cos
    }
}

/// A value with its partial derivatives with respect to `K` seeded inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const K: usize> {
    /// The value.
    pub re: f64,
    /// `d value / d input_i`.
    pub du: [f64; K],
}

impl<const K: usize> Dual<K> {
    /// The input number `i` with value `re` (derivative 1 in lane `i`).
    #[inline]
    pub fn seed(re: f64, i: usize) -> Self {
        let mut du = [0.0; K];
        du[i] = 1.0;
        Self { re, du }
    }

    #[inline]
    fn map(self, re: f64, slope: f64) -> Self {
        let mut du = self.du;
        for d in &mut du {
            *d *= slope;
        }
        Self { re, du }
    }
}

impl<const K: usize> Real for Dual<K> {
    #[inline]
    fn cst(v: f64) -> Self {
        Self {
            re: v,
            du: [0.0; K],
        }
    }
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        self.with_sin_cos(crate::math::sin_cos(self.re))
    }
    #[inline(always)]
    fn with_sin_cos(self, (s, c): (f64, f64)) -> (Self, Self) {
        (self.map(s, c), self.map(c, -s))
    }
}

impl<const K: usize> Add for Dual<K> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for (a, b) in self.du.iter_mut().zip(o.du) {
            *a += b;
        }
        self
    }
}

impl<const K: usize> Sub for Dual<K> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for (a, b) in self.du.iter_mut().zip(o.du) {
            *a -= b;
        }
        self
    }
}

impl<const K: usize> Mul for Dual<K> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut du = [0.0; K];
        for i in 0..K {
            du[i] = self.du[i] * o.re + self.re * o.du[i];
        }
        Self {
            re: self.re * o.re,
            du,
        }
    }
}

impl<const K: usize> Div for Dual<K> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let re = self.re * inv;
        let mut du = [0.0; K];
        for i in 0..K {
            du[i] = (self.du[i] - re * o.du[i]) * inv;
        }
        Self { re, du }
    }
}

impl<const K: usize> Neg for Dual<K> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map(-self.re, -1.0)
    }
}

impl<const K: usize> Add<f64> for Dual<K> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}

impl<const K: usize> Sub<f64> for Dual<K> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}

impl<const K: usize> Mul<f64> for Dual<K> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        self.map(self.re * o, o)
    }
}

impl<const K: usize> Div<f64> for Dual<K> {
    type Output = Self;
    #[inline]
    fn div(self, o: f64) -> Self {
        self * (1.0 / o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A function with every operation, in any scalar.
    fn f<T: Real>(x: T, y: T) -> T {
        let (s, c) = x.sin_cos();
        (s * y + c * c * 2.0 - y / (x + 3.0)) / (y * y + 1.0) - (-x) * 0.5 + (y - 1.0) / 4.0
    }

    #[test]
    fn dual_derivatives_match_central_differences() {
        for (x, y) in [(0.3, -1.2), (2.0, 0.7), (-1.1, 3.0)] {
            let d = f(Dual::<2>::seed(x, 0), Dual::<2>::seed(y, 1));
            assert_eq!(d.re, f(x, y));
            let h = 1e-6;
            let fx = (f(x + h, y) - f(x - h, y)) / (2.0 * h);
            let fy = (f(x, y + h) - f(x, y - h)) / (2.0 * h);
            assert!((d.du[0] - fx).abs() < 1e-8, "{} vs {fx}", d.du[0]);
            assert!((d.du[1] - fy).abs() < 1e-8, "{} vs {fy}", d.du[1]);
        }
    }
}

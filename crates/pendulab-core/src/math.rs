//! The transcendental functions of the simulation, from the `libm` crate (a port of
//! musl's), so that they give the same bits on every target: a run in the browser
//! (WebAssembly, whose standard library uses this same code) equals the command line's
//! bit for bit, which a platform's own `libm` (glibc's) would not guarantee.

#[allow(unused_imports)]
use crate::prelude::*;
/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// `|x| <= bound` for a `bound >= 0`, by the bits (false for a NaN): a float comparison is
/// a library call on a board without a double-precision FPU, this is two integer ones.
#[inline(always)]
pub fn abs_le(x: f64, bound: f64) -> bool {
    // Non-negative doubles order as their bit patterns do.
    (x.to_bits() & !(1 << 63)) <= bound.to_bits()
}

/// `sin x`.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// `cos x`.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// The natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// `e^x`.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `x^y`.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// `std`'s methods of `f64` that `core` lacks, for a build without `std`: each gives the
/// bits `std`'s gives (correctly rounded operations, or `libm` where `std` calls the
/// platform's, which the controller's code does not use: it calls [`sin`], [`cos`]...).
#[cfg(not(feature = "std"))]
pub trait F64Ext {
    /// Square root (correctly rounded, as `std`'s).
    fn sqrt(self) -> f64;
    /// Round half away from zero.
    fn round(self) -> f64;
    /// Largest integer not above.
    fn floor(self) -> f64;
    /// Smallest integer not below.
    fn ceil(self) -> f64;
    /// `self^n` by repeated multiplication (as `std`'s for the small `n` used here).
    fn powi(self, n: i32) -> f64;
    /// The least non-negative remainder.
    fn rem_euclid(self, rhs: f64) -> f64;
    /// `(sin, cos)` (drawing only).
    fn sin_cos(self) -> (f64, f64);
    /// `sin` (drawing only).
    fn sin(self) -> f64;
    /// `cos` (drawing only).
    fn cos(self) -> f64;
    /// `e^x`.
    fn exp(self) -> f64;
    /// Natural logarithm.
    fn ln(self) -> f64;
    /// `sqrt(x^2 + y^2)`.
    fn hypot(self, y: f64) -> f64;
    /// `atan2(self, x)`.
    fn atan2(self, x: f64) -> f64;
}

#[cfg(not(feature = "std"))]
impl F64Ext for f64 {
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
    fn round(self) -> f64 {
        libm::round(self)
    }
    fn floor(self) -> f64 {
        libm::floor(self)
    }
    fn ceil(self) -> f64 {
        libm::ceil(self)
    }
    fn powi(self, n: i32) -> f64 {
        // LLVM's powi: square-and-multiply over the bits of |n|.
        let mut base = self;
        let mut e = n.unsigned_abs();
        let mut r = 1.0;
        loop {
            if e & 1 == 1 {
                r *= base;
            }
            e >>= 1;
            if e == 0 {
                break;
            }
            base *= base;
        }
        if n < 0 {
            1.0 / r
        } else {
            r
        }
    }
    fn rem_euclid(self, rhs: f64) -> f64 {
        let r = self % rhs;
        if r < 0.0 {
            r + rhs.abs()
        } else {
            r
        }
    }
    fn sin_cos(self) -> (f64, f64) {
        libm::sincos(self)
    }
    fn sin(self) -> f64 {
        libm::sin(self)
    }
    fn cos(self) -> f64 {
        libm::cos(self)
    }
    fn exp(self) -> f64 {
        libm::exp(self)
    }
    fn ln(self) -> f64 {
        libm::log(self)
    }
    fn hypot(self, y: f64) -> f64 {
        libm::hypot(self, y)
    }
    fn atan2(self, x: f64) -> f64 {
        libm::atan2(self, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn abs_le_is_the_float_comparison(
            x in proptest::prop_oneof![
                proptest::num::f64::ANY,
                proptest::strategy::Just(-0.0),
                proptest::strategy::Just(f64::NAN),
                proptest::strategy::Just(f64::NEG_INFINITY),
                proptest::strategy::Just(0.03),
                proptest::strategy::Just(-0.03),
            ],
            bound in proptest::prop_oneof![
                0.0..1e3f64,
                proptest::strategy::Just(0.0),
                proptest::strategy::Just(0.03),
                proptest::strategy::Just(f64::INFINITY),
                proptest::strategy::Just(f64::MIN_POSITIVE / 4.0),
            ],
        ) {
            proptest::prop_assert_eq!(abs_le(x, bound), x.abs() <= bound, "{} {}", x, bound);
        }
    }

    #[test]
    fn agree_with_the_platform_to_an_ulp_or_two() {
        for k in -2000..2000 {
            let x = k as f64 * 0.00731;
            let (s, c) = sin_cos(x);
            assert!((s - x.sin()).abs() <= 4.0 * f64::EPSILON * s.abs().max(1e-300) + 1e-300);
            assert!((c - x.cos()).abs() <= 4.0 * f64::EPSILON * c.abs().max(1e-300) + 1e-300);
            assert_eq!((s, c), (sin(x), cos(x)));
        }
        assert!((exp(ln(7.5)) - 7.5).abs() < 1e-14);
        assert!((powf(2.0, 10.0) - 1024.0).abs() == 0.0);
    }
}

//! The transcendental functions of the simulation, from the `libm` crate (a port of
//! musl's), so that they give the same bits on every target: a run in the browser
//! (WebAssembly, whose standard library uses this same code) equals the command line's
//! bit for bit, which a platform's own `libm` (glibc's) would not guarantee.

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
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

#[cfg(test)]
mod tests {
    use super::*;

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

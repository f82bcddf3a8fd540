//! Fixed-step explicit integration.

use nalgebra::SVector;

/// One classical Runge-Kutta (RK4) step of `x' = f(x)` over `h`; `f` is autonomous
/// over the step (inputs held, as for a zero-order-hold plant step).
#[inline(always)]
pub fn rk4_step<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (0.5 * h)));
    let k3 = f(&(x + k2 * (0.5 * h)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

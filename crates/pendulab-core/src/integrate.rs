//! Fixed-step explicit integration.

#[allow(unused_imports)]
use crate::prelude::*;
use nalgebra::SVector;

/// One classical Runge-Kutta (RK4) step of `x' = f(x)` over `h`; `f` is autonomous
/// over the step (inputs held, as for a zero-order-hold plant step).
#[inline(always)]
pub fn rk4_step<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    // A loop over the stages, so that `f` has one call site and is inlined once
    // (written out four times, LLVM kept it out of line and called it).
    let mut sum = SVector::<f64, N>::zeros();
    let mut xs = *x;
    for (advance, weight) in [(0.5, 1.0), (0.5, 2.0), (1.0, 2.0), (0.0, 1.0)] {
        let k = f(&xs);
        sum += k * weight;
        xs = x + k * (advance * h);
    }
    x + sum * (h / 6.0)
}

//! The linear-quadratic regulator of the controller model's linearisation at an
//! equilibrium, `u = u_f - K (x - x_f)`, the classic answer the NMPC is compared with.
//!
//! The continuous-time algebraic Riccati equation `A^T P + P A - P B R^-1 B^T P + Q = 0`
//! is solved by the matrix sign function of the Hamiltonian (Newton's iteration with
//! determinant scaling, Roberts 1971 / Byers 1987), then refined by Newton-Kleinman steps
//! (each a Lyapunov equation solved exactly through its Kronecker form), which bring the
//! residual to rounding level. Sizes are at most 6, so dense matrices are cheap; this runs
//! once when a controller is built, never in a hot path.

#[cfg(feature = "std")]
use crate::model::{linearisation_at, Model, Vec3};
use crate::model::{State, STATE_LEN};
#[allow(unused_imports)]
use crate::prelude::*;
use crate::store::Seq;
#[cfg(feature = "std")]
use nalgebra::DMatrix;

/// A solved Riccati equation.
#[cfg(feature = "std")]
#[derive(Clone, Debug)]
pub struct Riccati {
    /// The stabilising solution `P` (symmetric).
    pub p: DMatrix<f64>,
    /// The gain `K = R^-1 B^T P` (one row).
    pub k: DMatrix<f64>,
    /// `|| A^T P + P A - P B R^-1 B^T P + Q ||_F / (1 + ||P||_F)`.
    pub residual: f64,
}

/// Most sweeps of the QR algorithm (nalgebra's default is unbounded: a matrix of
/// non-finite or wildly scaled entries never converges, and the process hung).
#[cfg(feature = "std")]
const MAX_QR_SWEEPS: usize = 10_000;

/// Which setting a failed Riccati solve is due to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LqrCause {
    /// The input weight `R` (too small against the dynamics: `B R^-1 B^T` overflows or
    /// dwarfs everything else).
    InputWeight,
    /// The state weights `Q` (a mode left free, or weights so spread that no solution is
    /// accurate).
    StateWeight,
}

/// A Riccati equation that cannot be solved, with the setting that causes it.
#[cfg(feature = "std")]
#[derive(Clone, Debug, PartialEq)]
pub struct LqrError {
    /// The setting to change.
    pub cause: LqrCause,
    /// Why.
    pub why: String,
}

#[cfg(feature = "std")]
impl core::fmt::Display for LqrError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.why)
    }
}

#[cfg(feature = "std")]
fn fail(cause: LqrCause, why: impl Into<String>) -> LqrError {
    LqrError {
        cause,
        why: why.into(),
    }
}

#[cfg(feature = "std")]
/// The eigenvalues of a square matrix, sorted by real part; `None` if its entries are
/// not finite or the QR algorithm does not converge within its bound of sweeps.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<(f64, f64)>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let schur = nalgebra::Schur::try_new(m.clone(), f64::EPSILON, MAX_QR_SWEEPS)?;
    let mut e: Vec<(f64, f64)> = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    e.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    Some(e)
}

#[cfg(feature = "std")]
fn norm1(m: &DMatrix<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[cfg(feature = "std")]
/// The matrix sign function by the scaled Newton iteration.
fn sign(h: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = h.nrows() as f64;
    let mut z = h.clone();
    for _ in 0..200 {
        let lu = z.clone().lu();
        let inv = lu.try_inverse()?;
        // |det Z|^(1/n) from the LU factors' logarithms, so it neither overflows nor
        // underflows.
        let u = lu.u();
        let log_det: f64 = (0..u.nrows())
            .map(|i| crate::math::ln(u[(i, i)].abs()))
            .sum();
        let c = crate::math::exp(-log_det / n);
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let next = (&z * c + inv / c) * 0.5;
        let change = norm1(&(&next - &z));
        z = next;
        if change <= 1e-13 * norm1(&z) {
            return Some(z);
        }
    }
    Some(z)
}

#[cfg(feature = "std")]
/// Solve `A^T X + X A + C = 0` exactly (Kronecker form).
fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let mut l = DMatrix::<f64>::zeros(n * n, n * n);
    // vec(A^T X + X A) = (I (x) A^T + A^T (x) I) vec(X), column-major vec.
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                // I (x) A^T: block (j, j), entry (i, k) = A^T[i, k] acting on X[k, j].
                l[(j * n + i, j * n + k)] += at[(i, k)];
                // A^T (x) I: block (j, k) = A^T[j, k] times I, acting on X[i, k].
                l[(j * n + i, k * n + i)] += at[(j, k)];
            }
        }
    }
    let rhs = DMatrix::from_iterator(n * n, 1, c.iter().map(|v| -v));
    let x = l.lu().solve(&rhs)?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Some((&x + x.transpose()) * 0.5)
}

#[cfg(feature = "std")]
/// The residual of the Riccati equation for `P`.
fn residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: f64, p: &DMatrix<f64>) -> f64 {
    let res = a.transpose() * p + p * a - p * b * b.transpose() * p / r + q;
    res.norm() / (1.0 + p.norm())
}

/// Largest ratio of `|B R^-1 B^T|` to the rest of the Hamiltonian that leaves its sign
/// function accurate in double precision.
#[cfg(feature = "std")]
const MAX_INPUT_DOMINANCE: f64 = 1e13;

#[cfg(feature = "std")]
/// Solve the continuous-time algebraic Riccati equation for `(A, B, Q, r)`; `Err` names
/// why there is no stabilising solution and which weight causes it. Every iteration is
/// bounded, so no weight, however extreme, keeps it from returning.
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: f64,
) -> Result<Riccati, LqrError> {
    use LqrCause::{InputWeight, StateWeight};
    let n = a.nrows();
    let bb = b * b.transpose() / r;
    let rest = a.norm().max(q.norm()).max(1e-300);
    if !bb.iter().all(|v| v.is_finite()) || bb.norm() > MAX_INPUT_DOMINANCE * rest {
        return Err(fail(
            InputWeight,
            format!(
                "too small: B B^T / R is {} against {:.1e} for A and Q (1/input_limit^2 is the usual weight)",
                crate::fmt::number(bb.norm()),
                rest,
            ),
        ));
    }
    // Past this share the input weight, not the state weights, makes the problem
    // ill-conditioned: a failure from here on is the input weight's.
    let blame = if bb.norm() > 1e6 * rest {
        InputWeight
    } else {
        StateWeight
    };
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&bb));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let w = sign(&h).ok_or_else(|| fail(blame, "the Hamiltonian is singular: a mode stays on the imaginary axis (a coordinate the weights leave free, or one the input cannot reach)"))?;
    let id = DMatrix::<f64>::identity(n, n);
    let mut m = DMatrix::<f64>::zeros(2 * n, n);
    m.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    m.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &id));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + &id)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    if !m.iter().chain(rhs.iter()).all(|v| v.is_finite()) {
        return Err(fail(blame, "the Hamiltonian's sign function did not converge (the weights leave a mode on the imaginary axis)"));
    }
    let svd = m
        .try_svd(true, true, f64::EPSILON, MAX_QR_SWEEPS)
        .ok_or_else(|| {
            fail(
                StateWeight,
                "the Riccati equation has no accurate solution for these weights",
            )
        })?;
    let mut p = svd.solve(&rhs, 1e-14).map_err(|e| {
        fail(
            blame,
            format!("the Riccati equation has no solution here ({e})"),
        )
    })?;
    p = (&p + p.transpose()) * 0.5;
    // Newton-Kleinman: each step solves the Lyapunov equation of the closed loop.
    for _ in 0..6 {
        let k = b.transpose() * &p / r;
        let ac = a - b * &k;
        let c = q + k.transpose() * &k * r;
        let Some(next) = lyapunov(&ac, &c) else {
            break;
        };
        let change = (&next - &p).norm();
        p = next;
        if change <= 1e-14 * (1.0 + p.norm()) {
            break;
        }
    }
    let k = b.transpose() * &p / r;
    let res = residual(a, b, q, r, &p);
    let closed = eigenvalues(&(a - b * &k)).ok_or_else(|| {
        fail(
            blame,
            "the closed loop's eigenvalues cannot be computed: the weights are too far apart for an accurate solution",
        )
    })?;
    if !p.iter().all(|v| v.is_finite()) || closed.iter().any(|e| e.0 >= 0.0) {
        let unstable: Vec<String> = closed
            .iter()
            .filter(|e| e.0 >= 0.0)
            .map(|e| {
                if e.1 == 0.0 {
                    format!("{:.3}", e.0)
                } else {
                    format!("{:.3}{:+.3}i", e.0, e.1)
                }
            })
            .collect();
        let why = if blame == InputWeight {
            "an input weight this small leaves no accurate solution: raise it"
        } else {
            "a mode the input cannot reach, or the weights leave free"
        };
        return Err(fail(
            blame,
            format!(
                "no stabilising gain, the closed loop keeps {} ({why})",
                unstable.join(", ")
            ),
        ));
    }
    if res.is_nan() || res > 1e-6 {
        return Err(fail(blame, format!(
            "the Riccati equation's solution is not accurate at these weights (relative residual {res:.1e}): bring them closer together"
        )));
    }
    Ok(Riccati {
        p,
        k,
        residual: res,
    })
}

/// The LQR controller of a machine at an equilibrium.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Lqr {
    /// The gain on the state (CSV order; entries past `2 dof` are zero).
    pub k: [f64; STATE_LEN],
    /// The equilibrium state.
    pub x_f: State,
    /// The input that holds the equilibrium.
    pub u_f: f64,
    /// Entries of the state.
    pub n: usize,
    /// Eigenvalues of the closed-loop linearisation `A - B K`.
    pub eigenvalues: Seq<(f64, f64), STATE_LEN>,
    /// The Riccati equation's relative residual.
    pub residual: f64,
}

impl Lqr {
    #[cfg(feature = "std")]
    /// The LQR of `model` at `x_f` (an equilibrium) with `Q = diag(q)` (CSV order) and
    /// `R = r`. With `cyclic` the actuated position is left out: only its rate matters
    /// (a wheel), so its gain is zero and its drift is no unstabilisable mode.
    pub fn new(
        model: &dyn Model,
        x_f: &State,
        q: &[f64],
        r: f64,
        cyclic: bool,
    ) -> Result<Self, LqrError> {
        let n = 2 * model.dof();
        let u_f = equilibrium_input(model, x_f).map_err(|e| fail(LqrCause::StateWeight, e))?;
        let (a6, b6) = linearisation_at(model, x_f, u_f);
        let keep: Vec<usize> = (0..n).filter(|&i| !(cyclic && i == 0)).collect();
        let m = keep.len();
        let a = DMatrix::from_fn(m, m, |i, j| a6[(keep[i], keep[j])]);
        let b = DMatrix::from_fn(m, 1, |i, _| b6[keep[i]]);
        let qm = DMatrix::from_fn(m, m, |i, j| if i == j { q[keep[i]] } else { 0.0 });
        let sol = solve_care(&a, &b, &qm, r)?;
        let mut k = [0.0; STATE_LEN];
        for (i, &j) in keep.iter().enumerate() {
            k[j] = sol.k[(0, i)];
        }
        let eigenvalues = eigenvalues(&(&a - &b * &sol.k)).unwrap_or_default();
        Ok(Self {
            k,
            x_f: *x_f,
            u_f,
            n,
            eigenvalues,
            residual: sol.residual,
        })
    }

    /// The input for the measured state (before saturation).
    pub fn input(&self, x: &State) -> f64 {
        let mut u = self.u_f;
        for i in 0..self.n {
            u -= self.k[i] * (x[i] - self.x_f[i]);
        }
        u
    }
}

#[cfg(feature = "std")]
/// The input that holds `x_f` still, if `x_f` is an equilibrium (its accelerations then
/// vanish); `Err` says why not.
pub fn equilibrium_input(model: &dyn Model, x_f: &State) -> Result<f64, String> {
    let h = model.bias(x_f);
    let u = h[0];
    let a = model.acceleration(x_f, u, &Vec3::zeros());
    let scale = 1.0 + h.amax();
    for j in 0..model.dof() {
        if a[j].abs() > 1e-9 * scale {
            return Err(format!(
                "the state {:?} is not an equilibrium: with the input that holds the actuated coordinate, coordinate {} still accelerates at {:.3e}",
                &x_f.as_slice()[..2 * model.dof()],
                j,
                a[j]
            ));
        }
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_double_integrator_has_its_closed_form_gain() {
        // x'' = u, Q = diag(q1, q2), R = r: K = [sqrt(q1/r), sqrt(q2/r + 2 sqrt(q1/r))].
        for (q1, q2, r) in [(1.0, 0.0, 1.0), (4.0, 1.0, 0.5), (100.0, 3.0, 2.0)] {
            let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
            let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
            let q = DMatrix::from_row_slice(2, 2, &[q1, 0.0, 0.0, q2]);
            let s = solve_care(&a, &b, &q, r).unwrap();
            let k1 = (q1 / r).sqrt();
            let k2 = (q2 / r + 2.0 * k1).sqrt();
            assert!(
                (s.k[(0, 0)] - k1).abs() < 1e-10 * (1.0 + k1),
                "{} vs {k1}",
                s.k[(0, 0)]
            );
            assert!(
                (s.k[(0, 1)] - k2).abs() < 1e-10 * (1.0 + k2),
                "{} vs {k2}",
                s.k[(0, 1)]
            );
            assert!(s.residual < 1e-12, "{}", s.residual);
        }
    }

    #[test]
    fn a_scalar_unstable_plant_has_its_closed_form_riccati_solution() {
        // x' = a x + b u: P = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
        let (a, b, q, r) = (3.0, 0.5, 2.0, 0.1);
        let s = solve_care(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            r,
        )
        .unwrap();
        let p = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!((s.p[(0, 0)] - p).abs() < 1e-10 * p);
    }

    #[test]
    fn an_unreachable_unstable_mode_is_refused() {
        // x1 is unstable and the input cannot reach it.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::<f64>::identity(2, 2);
        assert!(solve_care(&a, &b, &q, 1.0).is_err());
    }
}

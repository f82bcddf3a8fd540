//! Under-actuated Lagrangian plants `M(q) q'' + N(q, q') q' + G(q) + D q' = S u`.
//!
//! pendulab's plants have two degrees of freedom and one actuator, ordered
//! `q = (q_a, q_na)` with `S = (1, 0)^T` (the collocated convention of the paper):
//! the ECP 505 (`q = (s, theta)`), and equally a cart-pole or an acrobot. The state is
//! `x = (q_a, q_a', q_na, q_na')`, i.e. `(xi, eta)`: actuated sub-state first.

mod ecp505;

pub use ecp505::{Ecp505, Ecp505Params};

use nalgebra::{SMatrix, SVector};

/// Full state `(q_a, q_a', q_na, q_na')` = `(xi, eta)`; for the ECP 505 `(s, s', theta, theta')`.
pub type State = SVector<f64, 4>;
/// A 2-vector (generalised coordinates, velocities, forces, or a sub-state).
pub type Vec2 = SVector<f64, 2>;
/// A 2x2 matrix (mass matrix, Coriolis matrix).
pub type Mat2 = SMatrix<f64, 2, 2>;

/// Generalised coordinates `q = (q_a, q_na)` of a state.
#[inline]
pub fn coordinates(x: &State) -> Vec2 {
    Vec2::new(x[0], x[2])
}

/// Generalised velocities `q' = (q_a', q_na')` of a state.
#[inline]
pub fn velocities(x: &State) -> Vec2 {
    Vec2::new(x[1], x[3])
}

/// Actuated sub-state `xi = (q_a, q_a')`.
#[inline]
pub fn xi(x: &State) -> Vec2 {
    Vec2::new(x[0], x[1])
}

/// Unactuated sub-state `eta = (q_na, q_na')`.
#[inline]
pub fn eta(x: &State) -> Vec2 {
    Vec2::new(x[2], x[3])
}

/// Partial derivatives of the unactuated acceleration `Z` under `q_a'' = v`, with
/// respect to `(q_a, q_a', q_na, q_na', v)`.
pub type ZJacobian = [f64; 5];

/// A two-degree-of-freedom Lagrangian system with one actuated coordinate.
///
/// Implementors give `M`, `N`, `G`, friction and the potential energy; the partial
/// feedback linearisation and the accelerations have generic default implementations
/// that a model may override with faster closed forms (tests check they agree).
pub trait UnderactuatedSystem: Clone + Send + Sync + 'static {
    /// Short name of the machine, e.g. "ECP 505".
    fn name(&self) -> &'static str;

    /// Inertia matrix `M(q)`, symmetric positive definite.
    fn mass_matrix(&self, q: &Vec2) -> Mat2;

    /// Coriolis and centrifugal matrix `N(q, q')`.
    fn coriolis(&self, q: &Vec2, qd: &Vec2) -> Mat2;

    /// Gravity vector `G(q) = dV/dq`.
    fn gravity(&self, q: &Vec2) -> Vec2;

    /// Viscous friction forces `D q'` (zero by default).
    fn friction(&self, _qd: &Vec2) -> Vec2 {
        Vec2::zeros()
    }

    /// Input map `S` (collocated: the input acts on the first coordinate).
    fn input_map(&self) -> Vec2 {
        Vec2::new(1.0, 0.0)
    }

    /// Potential energy `V(q)`.
    fn potential_energy(&self, q: &Vec2) -> f64;

    /// Kinetic energy `T = q'^T M(q) q' / 2`.
    fn kinetic_energy(&self, q: &Vec2, qd: &Vec2) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Total mechanical energy `T + V` of a state.
    fn energy(&self, x: &State) -> f64 {
        let (q, qd) = (coordinates(x), velocities(x));
        self.kinetic_energy(&q, &qd) + self.potential_energy(&q)
    }

    /// Bias forces `h(q, q') = N(q, q') q' + G(q) + D q'`.
    fn bias(&self, q: &Vec2, qd: &Vec2) -> Vec2 {
        self.coriolis(q, qd) * qd + self.gravity(q) + self.friction(qd)
    }

    /// Accelerations `q''` under input `u` and external generalised forces `ext`.
    fn acceleration(&self, x: &State, u: f64, ext: &Vec2) -> Vec2 {
        let (q, qd) = (coordinates(x), velocities(x));
        let m = self.mass_matrix(&q);
        let rhs = self.input_map() * u + ext - self.bias(&q, &qd);
        solve2(&m, &rhs)
    }

    /// State derivative `x'` under input `u` and external generalised forces `ext`.
    fn state_derivative(&self, x: &State, u: f64, ext: &Vec2) -> State {
        let a = self.acceleration(x, u, ext);
        State::new(x[1], a[0], x[3], a[1])
    }

    /// Unactuated acceleration `Z = q_na''` when the actuated coordinate follows `q_a'' = v`.
    fn unactuated_acceleration(&self, x: &State, v: f64) -> f64 {
        let (q, qd) = (coordinates(x), velocities(x));
        let m = self.mass_matrix(&q);
        let h = self.bias(&q, &qd);
        -(m[(1, 0)] * v + h[1]) / m[(1, 1)]
    }

    /// `Z` and its partial derivatives; by default central differences, which a model
    /// should override with its closed form (the NMPC's prediction calls this in its loop).
    fn unactuated_acceleration_jacobian(&self, x: &State, v: f64) -> (f64, ZJacobian) {
        let z = self.unactuated_acceleration(x, v);
        let mut jac = [0.0; 5];
        for (i, d) in jac.iter_mut().enumerate() {
            let scale = if i < 4 { x[i].abs() } else { v.abs() };
            let h = 1e-6 * (1.0 + scale);
            let (mut xp, mut xm, mut vp, mut vm) = (*x, *x, v, v);
            if i < 4 {
                xp[i] += h;
                xm[i] -= h;
            } else {
                vp += h;
                vm -= h;
            }
            *d = (self.unactuated_acceleration(&xp, vp) - self.unactuated_acceleration(&xm, vm))
                / (2.0 * h);
        }
        (z, jac)
    }

    /// `Z`, its partial derivatives and the input `Psi(x, v)` from one evaluation (the
    /// prediction needs all three at each node).
    fn unactuated_jacobian_and_input(&self, x: &State, v: f64) -> (f64, ZJacobian, f64) {
        let (z, jac) = self.unactuated_acceleration_jacobian(x, v);
        (z, jac, self.input_for(x, v, z))
    }

    /// The collocated partial feedback linearisation `u = Psi(x, v)`: the input that gives
    /// `q_a'' = v` exactly.
    fn pfl_input(&self, x: &State, v: f64) -> f64 {
        self.input_for(x, v, self.unactuated_acceleration(x, v))
    }

    /// The input that gives `q_a'' = v` when `z = Z(x, v)` is already known (the
    /// actuated row of the equations of motion).
    fn input_for(&self, x: &State, v: f64, z: f64) -> f64 {
        let (q, qd) = (coordinates(x), velocities(x));
        let m = self.mass_matrix(&q);
        let h = self.bias(&q, &qd);
        m[(0, 0)] * v + m[(0, 1)] * z + h[0]
    }
}

/// Solve the 2x2 system `m y = b` by Cramer's rule (m is an SPD inertia matrix).
#[inline]
pub fn solve2(m: &Mat2, b: &Vec2) -> Vec2 {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    Vec2::new(
        (m[(1, 1)] * b[0] - m[(0, 1)] * b[1]) / det,
        (m[(0, 0)] * b[1] - m[(1, 0)] * b[0]) / det,
    )
}

//! The ECP 505 model against the physics it must obey.

use nalgebra::SMatrix;
use pendulab_core::integrate::rk4_step;
use pendulab_core::model::{
    coordinates, velocities, Ecp505, Ecp505Params, State, UnderactuatedSystem, Vec2,
};
use proptest::prelude::*;

fn free_run(model: &Ecp505, x0: State, steps: usize, dt: f64) -> Vec<State> {
    let mut out = Vec::with_capacity(steps + 1);
    let mut x = x0;
    out.push(x);
    for _ in 0..steps {
        x = rk4_step(&x, dt, |y| model.state_derivative(y, 0.0, &Vec2::zeros()));
        out.push(x);
    }
    out
}

#[test]
fn energy_is_conserved_with_no_input_and_no_friction() {
    let model = Ecp505::nominal();
    for x0 in [
        State::new(0.0, 0.0, 0.3, 0.0),
        State::new(0.05, -0.2, -0.1, 0.5),
        State::new(0.0, 0.0, 3.0, 0.0),
    ] {
        let traj = free_run(&model, x0, 5000, 1e-3);
        let e0 = model.energy(&x0);
        let max_t = traj
            .iter()
            .map(|x| model.kinetic_energy(&coordinates(x), &velocities(x)))
            .fold(0.0, f64::max);
        // The free slide runs away, so the motion is large: energy moves between T and V
        // by far more than E0, which makes the check sharp.
        assert!(
            max_t > 10.0 * e0.abs(),
            "the run must exercise the dynamics (max T = {max_t})"
        );
        for x in &traj {
            let err = (model.energy(x) - e0).abs();
            assert!(err <= 1e-6 * e0.abs(), "|dE| = {err:e} against E0 = {e0}");
            assert!(
                err <= 1e-6 * max_t,
                "|dE| = {err:e} against max T = {max_t}"
            );
        }
    }
}

#[test]
fn friction_dissipates_energy() {
    let model = Ecp505::new(Ecp505Params {
        friction_s: 0.5,
        friction_theta: 0.01,
        ..Ecp505Params::NOMINAL
    });
    // Hanging down and swinging: with friction, energy only decreases.
    let x0 = State::new(0.0, 0.0, 3.0, 0.5);
    let traj = free_run(&model, x0, 2000, 1e-3);
    for w in traj.windows(2) {
        assert!(model.energy(&w[1]) <= model.energy(&w[0]) + 1e-12);
    }
    assert!(model.energy(traj.last().unwrap()) < model.energy(&x0) - 1e-4);
}

#[test]
fn upright_equilibrium_stays_put() {
    let model = Ecp505::nominal();
    let x0 = State::zeros();
    assert_eq!(
        model.state_derivative(&x0, 0.0, &Vec2::zeros()),
        State::zeros()
    );
    let traj = free_run(&model, x0, 5000, 1e-3);
    assert_eq!(*traj.last().unwrap(), State::zeros());
}

fn numeric_jacobian(model: &Ecp505) -> SMatrix<f64, 4, 4> {
    let mut a = SMatrix::<f64, 4, 4>::zeros();
    let h = 1e-7;
    for j in 0..4 {
        let mut xp = State::zeros();
        let mut xm = State::zeros();
        xp[j] = h;
        xm[j] = -h;
        let col = (model.state_derivative(&xp, 0.0, &Vec2::zeros())
            - model.state_derivative(&xm, 0.0, &Vec2::zeros()))
            / (2.0 * h);
        a.set_column(j, &col);
    }
    a
}

#[test]
fn linearisation_poles_match_the_model_notes() {
    let params = Ecp505Params::NOMINAL;
    let (lambda, omega) = params
        .linear_poles()
        .expect("nominal upright is a saddle-centre");
    // The figures quoted in the model notes.
    assert!((lambda - 3.83).abs() < 0.01, "unstable pole {lambda}");
    assert!((omega - 11.99).abs() < 0.01, "oscillatory pole {omega}");

    let a = numeric_jacobian(&Ecp505::new(params));
    let eig = a.complex_eigenvalues();
    let mut real: Vec<f64> = eig
        .iter()
        .filter(|z| z.im.abs() < 1e-6)
        .map(|z| z.re)
        .collect();
    real.sort_by(f64::total_cmp);
    let imag: Vec<f64> = eig
        .iter()
        .filter(|z| z.im.abs() >= 1e-6)
        .map(|z| z.im.abs())
        .collect();
    assert_eq!(real.len(), 2, "eigenvalues {eig:?}");
    assert_eq!(imag.len(), 2, "eigenvalues {eig:?}");
    assert!(
        (real[0] + lambda).abs() < 1e-5 && (real[1] - lambda).abs() < 1e-5,
        "{real:?}"
    );
    for w in imag {
        assert!((w - omega).abs() < 1e-5, "{w} vs {omega}");
    }
}

#[test]
fn transmission_zero_is_at_sqrt_g_over_l0() {
    // theta/F vanishes at s = sqrt(g/l0): there, a force that drives the slide as
    // e^{zt} leaves the pendulum at rest. Check on the linearised equations:
    // the pendulum row gives m1 l0 z^2 S - m1 g S = 0 for theta = 0.
    let p = Ecp505Params::NOMINAL;
    let z = (p.g / p.l0).sqrt();
    assert!((z - 5.45).abs() < 0.01);
    let model = Ecp505::new(p);
    // With theta = theta' = 0, s small and s'' = z^2 s, the unactuated acceleration is zero.
    let s = 1e-6;
    let x = State::new(s, 0.0, 0.0, 0.0);
    let theta_dd = model.unactuated_acceleration(&x, z * z * s);
    assert!(theta_dd.abs() < 1e-12 * 1e6 * s, "theta'' = {theta_dd}");
}

fn any_params() -> impl Strategy<Value = Ecp505Params> {
    (
        0.05..1.0f64,
        0.5..3.0f64,
        0.1..0.6f64,
        -0.1..0.1f64,
        0.001..0.01f64,
        0.001..0.01f64,
        0.0..0.5f64,
        0.0..0.05f64,
    )
        .prop_map(|(m1, m2, l0, lc, j1, j2, fs, ft)| Ecp505Params {
            m1,
            m2,
            l0,
            lc,
            j1,
            j2,
            g: 9.81,
            friction_s: fs,
            friction_theta: ft,
        })
}

fn any_state() -> impl Strategy<Value = State> {
    (-0.15..0.15f64, -1.0..1.0f64, -1.0..1.0f64, -3.0..3.0f64)
        .prop_map(|(a, b, c, d)| State::new(a, b, c, d))
}

/// The same model through the trait's generic default methods only.
#[derive(Clone)]
struct Generic(Ecp505);

impl UnderactuatedSystem for Generic {
    fn name(&self) -> &'static str {
        "generic"
    }
    fn mass_matrix(&self, q: &Vec2) -> pendulab_core::Mat2 {
        self.0.mass_matrix(q)
    }
    fn coriolis(&self, q: &Vec2, qd: &Vec2) -> pendulab_core::Mat2 {
        self.0.coriolis(q, qd)
    }
    fn gravity(&self, q: &Vec2) -> Vec2 {
        self.0.gravity(q)
    }
    fn friction(&self, qd: &Vec2) -> Vec2 {
        self.0.friction(qd)
    }
    fn potential_energy(&self, q: &Vec2) -> f64 {
        self.0.potential_energy(q)
    }
}

proptest! {
    #[test]
    fn collocated_linearisation_is_exact(params in any_params(), x in any_state(), v in -50.0..50.0f64) {
        let model = Ecp505::new(params);
        let u = model.pfl_input(&x, v);
        let acc = model.acceleration(&x, u, &Vec2::zeros());
        prop_assert!((acc[0] - v).abs() <= 1e-9 * (1.0 + v.abs()), "s'' = {} for v = {}", acc[0], v);
        let z = model.unactuated_acceleration(&x, v);
        prop_assert!((acc[1] - z).abs() <= 1e-9 * (1.0 + z.abs()));
    }

    #[test]
    fn closed_forms_agree_with_the_generic_lagrangian(params in any_params(), x in any_state(), u in -10.0..10.0f64, v in -50.0..50.0f64) {
        let model = Ecp505::new(params);
        let generic = Generic(model);
        let ext = Vec2::new(0.1, -0.2);
        let a = model.acceleration(&x, u, &ext);
        let b = generic.acceleration(&x, u, &ext);
        prop_assert!((a - b).norm() <= 1e-9 * (1.0 + a.norm()));
        let fa = model.pfl_input(&x, v);
        let fb = generic.pfl_input(&x, v);
        prop_assert!((fa - fb).abs() <= 1e-9 * (1.0 + fa.abs()));
        let (za, ja) = model.unactuated_acceleration_jacobian(&x, v);
        let (zb, jb) = generic.unactuated_acceleration_jacobian(&x, v);
        prop_assert!((za - zb).abs() <= 1e-9 * (1.0 + za.abs()));
        for i in 0..5 {
            prop_assert!((ja[i] - jb[i]).abs() <= 1e-5 * (1.0 + ja[i].abs()), "d/dx{}: {} vs {}", i, ja[i], jb[i]);
        }
        let (zc, jc, uc) = model.unactuated_jacobian_and_input(&x, v);
        prop_assert_eq!(zc, za);
        prop_assert_eq!(jc, ja);
        prop_assert!((uc - fb).abs() <= 1e-9 * (1.0 + fb.abs()));
    }

    #[test]
    fn mass_matrix_is_positive_definite_and_coriolis_is_passive(params in any_params(), x in any_state()) {
        let model = Ecp505::new(params);
        let q = coordinates(&x);
        let qd = velocities(&x);
        let m = model.mass_matrix(&q);
        prop_assert!(m[(0, 0)] > 0.0 && m.determinant() > 0.0);
        // M' - 2N is skew-symmetric (the property energy conservation rests on).
        let h = 1e-7;
        let mdot = (model.mass_matrix(&(q + qd * h)) - model.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let s = mdot - model.coriolis(&q, &qd) * 2.0;
        prop_assert!((s + s.transpose()).norm() < 1e-6);
        // And G is the gradient of V.
        let g = model.gravity(&q);
        for i in 0..2 {
            let mut e = Vec2::zeros();
            e[i] = 1e-6;
            let dv = (model.potential_energy(&(q + e)) - model.potential_energy(&(q - e))) / 2e-6;
            prop_assert!((dv - g[i]).abs() < 1e-6);
        }
    }
}

//! Every machine against the physics it must obey and the figures of the notes
//! (`shared/ecp505-model.md`, `shared/machines.md`).

use nalgebra::{DMatrix, SMatrix};
use pendulab_core::integrate::rk4_step;
use pendulab_core::machine::{by_id, MachineSpec, MACHINES};
use pendulab_core::model::{
    generic_acceleration, generic_pfl_jacobian, linearisation, state, DoubleCartPole, Ecp505,
    Ecp505Params, Furuta, Model, Pendubot, PflJacobian, State, Trig, TwoLinkParams,
    UnderactuatedSystem, Vec3, STATE_LEN,
};
use proptest::prelude::*;

/// The machine's nominal parameters with every friction set to zero.
fn frictionless(m: &MachineSpec) -> Vec<f64> {
    m.params
        .iter()
        .map(|p| {
            if p.name.starts_with("friction") || p.name == "b1" || p.name == "b2" {
                0.0
            } else {
                p.default
            }
        })
        .collect()
}

fn nominal(id: &str) -> Box<dyn Model> {
    let m = by_id(id).unwrap();
    m.model(&m.default_plant()[..m.params.len()])
}

fn free_run(model: &dyn Model, x0: State, steps: usize, dt: f64) -> Vec<State> {
    let mut out = vec![x0];
    let mut x = x0;
    for _ in 0..steps {
        x = rk4_step(&x, dt, |y| model.derivative(y, 0.0, &Vec3::zeros()));
        out.push(x);
    }
    out
}

/// A tilted start that makes the machine fall and swing.
fn tilted(m: &MachineSpec) -> State {
    let mut x = State::zeros();
    for j in 1..m.dof() {
        x[2 * j] = 0.3 / j as f64;
    }
    x[1] = 0.1;
    x
}

#[test]
fn energy_is_conserved_with_no_input_and_no_friction_on_every_machine() {
    for m in MACHINES {
        let model = m.model(&frictionless(m));
        let x0 = tilted(m);
        let traj = free_run(model.as_ref(), x0, 5000, 1e-3);
        let e0 = model.energy(&x0);
        let max_t = traj
            .iter()
            .map(|x| model.kinetic_energy(x))
            .fold(0.0, f64::max);
        let scale = e0.abs().max(max_t);
        // The machine falls: energy moves between T and V by far more than its error.
        assert!(
            max_t > 10.0 * model.kinetic_energy(&x0),
            "{}: the run must exercise the dynamics (max T = {max_t})",
            m.id
        );
        for x in &traj {
            let err = (model.energy(x) - e0).abs();
            assert!(
                err <= 1e-6 * scale,
                "{}: |dE| = {err:e} against {scale}",
                m.id
            );
        }
    }
}

#[test]
fn friction_only_dissipates() {
    for m in MACHINES {
        let mut v = frictionless(m);
        for (i, p) in m.params.iter().enumerate() {
            if p.name.starts_with("friction") || p.name == "b1" || p.name == "b2" {
                v[i] = 0.05;
            }
        }
        if v == frictionless(m) {
            continue; // the double cart-pole has no friction parameters
        }
        let model = m.model(&v);
        let traj = free_run(model.as_ref(), tilted(m), 2000, 1e-3);
        for w in traj.windows(2) {
            assert!(
                model.energy(&w[1]) <= model.energy(&w[0]) + 1e-12,
                "{}",
                m.id
            );
        }
    }
}

#[test]
fn the_upright_is_an_equilibrium() {
    for m in MACHINES {
        let model = nominal(m.id);
        assert_eq!(
            model.derivative(&State::zeros(), 0.0, &Vec3::zeros()),
            State::zeros(),
            "{}",
            m.id
        );
    }
}

/// Eigenvalues of `A` restricted to the first `n` states.
fn eigenvalues(a: &SMatrix<f64, STATE_LEN, STATE_LEN>, n: usize) -> Vec<(f64, f64)> {
    let d = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let mut e: Vec<(f64, f64)> = d
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    e.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    e
}

/// Eigenvalues with the actuated coordinate held at rest (`q_a'' = 0`): the PFL's zero
/// dynamics, `eta' = (q_na', Z(0, 0, eta, 0))`.
fn held_eigenvalues(model: &dyn Model) -> Vec<(f64, f64)> {
    let n_eta = 2 * (model.dof() - 1);
    let j = model.pfl_jacobian(&State::zeros(), 0.0);
    let mut a = SMatrix::<f64, STATE_LEN, STATE_LEN>::zeros();
    for c in 0..n_eta / 2 {
        a[(2 * c, 2 * c + 1)] = 1.0;
        for e in 0..n_eta {
            a[(2 * c + 1, e)] = j.dz_dx[c][2 + e];
        }
    }
    eigenvalues(&a, n_eta)
}

fn assert_real_pairs(id: &str, what: &str, eig: &[(f64, f64)], expected: &[f64], tol: f64) {
    let mut got: Vec<f64> = eig.iter().map(|e| e.0).collect();
    got.sort_by(f64::total_cmp);
    let mut want = expected.to_vec();
    want.sort_by(f64::total_cmp);
    assert!(
        eig.iter().all(|e| e.1.abs() < 1e-6),
        "{id} {what}: complex {eig:?}"
    );
    assert_eq!(got.len(), want.len(), "{id} {what}: {got:?}");
    for (g, w) in got.iter().zip(&want) {
        assert!(
            (g - w).abs() <= tol,
            "{id} {what}: {got:?} vs the notes' {want:?}"
        );
    }
}

/// (machine, eigenvalues at the upright, tolerance, with `q_a` held, tolerance).
type Notes = (&'static str, &'static [f64], f64, &'static [f64], f64);

#[test]
fn eigenvalues_at_the_upright_match_the_notes() {
    // (machine, frictionless eigenvalues, tolerance, held eigenvalues, tolerance), from
    // shared/machines.md.
    let notes: [Notes; 6] = [
        (
            "cart-pole",
            &[3.97, -3.97, 0.0, 0.0],
            0.01,
            &[3.83, -3.83],
            0.01,
        ),
        (
            "double-cart-pole",
            &[4.10, -4.10, 10.38, -10.38, 0.0, 0.0],
            0.01,
            &[3.39, -3.39, 9.73, -9.73],
            0.01,
        ),
        (
            "reaction-wheel",
            &[9.97, -9.97, 0.0, 0.0],
            0.01,
            &[9.4, -9.4],
            0.06,
        ),
        ("furuta", &[16.2, -16.2, 0.0, 0.0], 0.06, &[], 0.0),
        (
            "acrobot",
            &[2.24, -2.24, 6.10, -6.10],
            0.01,
            &[2.29, -2.29],
            0.01,
        ),
        (
            "pendubot",
            &[4.65, -4.65, 9.35, -9.35],
            0.01,
            &[5.55, -5.55],
            0.01,
        ),
    ];
    for (id, free, tol, held, tol_held) in notes {
        let m = by_id(id).unwrap();
        let model = m.model(&frictionless(m));
        let (a, _) = linearisation(model.as_ref(), &State::zeros());
        assert_real_pairs(id, "upright", &eigenvalues(&a, 2 * m.dof()), free, tol);
        if !held.is_empty() {
            assert_real_pairs(
                id,
                "held",
                &held_eigenvalues(model.as_ref()),
                held,
                tol_held,
            );
        }
    }
    // The Furuta pendulum with its friction: 10.67, -5.57, -28.6, 0.
    let furuta = nominal("furuta");
    let (a, _) = linearisation(furuta.as_ref(), &State::zeros());
    assert_real_pairs(
        "furuta",
        "with friction",
        &eigenvalues(&a, 4),
        &[10.67, -5.57, -28.6, 0.0],
        0.06,
    );
}

#[test]
fn ecp505_poles_and_zero_match_the_model_notes() {
    let params = Ecp505Params::NOMINAL;
    let (lambda, omega) = params
        .linear_poles()
        .expect("nominal upright is a saddle-centre");
    assert!((lambda - 3.83).abs() < 0.01, "unstable pole {lambda}");
    assert!((omega - 11.99).abs() < 0.01, "oscillatory pole {omega}");
    let (a, _) = linearisation(&Ecp505::new(params), &State::zeros());
    let eig = eigenvalues(&a, 4);
    let real: Vec<f64> = eig
        .iter()
        .filter(|z| z.1.abs() < 1e-6)
        .map(|z| z.0)
        .collect();
    let imag: Vec<f64> = eig
        .iter()
        .filter(|z| z.1.abs() >= 1e-6)
        .map(|z| z.1.abs())
        .collect();
    assert_eq!(real.len(), 2, "{eig:?}");
    assert!(
        (real[0] + lambda).abs() < 1e-4 && (real[1] - lambda).abs() < 1e-4,
        "{real:?}"
    );
    for w in imag {
        assert!((w - omega).abs() < 1e-4, "{w} vs {omega}");
    }
    // theta/F vanishes at s = sqrt(g/l0): driving the slide as e^{zt} from the upright
    // leaves the pendulum unaccelerated.
    let z = (params.g / params.l0).sqrt();
    assert!((z - 5.45).abs() < 0.01);
    let s = 1e-6;
    let model = Ecp505::new(params);
    let theta_dd = model.pfl(&state(&[s, 0.0, 0.0, 0.0]), z * z * s).z[0];
    assert!(theta_dd.abs() < 1e-12 * 1e6 * s, "theta'' = {theta_dd}");
}

/// `h(q, q')` without friction from `M` and `V` alone: gravity as the gradient of `V`,
/// the Coriolis and centrifugal terms from the Christoffel symbols of `M` (central
/// differences). An independent check of each machine's `h` against its `M` and `V`.
fn bias_from_mass_matrix(model: &dyn Model, x: &State) -> Vec3 {
    let n = model.dof();
    let qd = |j: usize| x[2 * j + 1];
    let dm = |k: usize| {
        let h = 1e-6;
        let (mut a, mut b) = (*x, *x);
        a[2 * k] += h;
        b[2 * k] -= h;
        (model.mass_matrix(&a) - model.mass_matrix(&b)) / (2.0 * h)
    };
    let dms: Vec<_> = (0..n).map(dm).collect();
    let mut h = Vec3::zeros();
    for i in 0..n {
        let mut c = 0.0;
        for j in 0..n {
            for k in 0..n {
                c += (dms[k][(i, j)] - 0.5 * dms[i][(j, k)]) * qd(j) * qd(k);
            }
        }
        let (mut a, mut b) = (*x, *x);
        a[2 * i] += 1e-6;
        b[2 * i] -= 1e-6;
        let g = (model.potential_energy(&a) - model.potential_energy(&b)) / 2e-6;
        h[i] = c + g;
    }
    h
}

fn any_machine() -> impl Strategy<Value = &'static MachineSpec> {
    (0..MACHINES.len()).prop_map(|i| MACHINES[i])
}

fn any_state_of(m: &MachineSpec) -> impl Strategy<Value = State> {
    let n = 2 * m.dof();
    prop::collection::vec(-1.0..1.0f64, n).prop_map(move |v| {
        let mut x = state(&v);
        for i in (1..n).step_by(2) {
            x[i] *= 3.0;
        }
        x[0] *= 0.1;
        x
    })
}

proptest! {
    #[test]
    fn collocated_linearisation_is_exact((m, x) in any_machine().prop_flat_map(|m| (Just(m), any_state_of(m))), v in -50.0..50.0f64) {
        let model = nominal(m.id);
        let p = model.pfl(&x, v);
        let acc = model.acceleration(&x, p.u, &Vec3::zeros());
        prop_assert!((acc[0] - v).abs() <= 1e-9 * (1.0 + v.abs()), "{}: q_a'' = {} for v = {}", m.id, acc[0], v);
        for i in 0..m.dof() - 1 {
            prop_assert!((acc[1 + i] - p.z[i]).abs() <= 1e-9 * (1.0 + p.z[i].abs()), "{}: Z", m.id);
        }
    }

    #[test]
    fn bias_forces_follow_from_the_mass_matrix_and_the_potential((m, x) in any_machine().prop_flat_map(|m| (Just(m), any_state_of(m)))) {
        let model = m.model(&frictionless(m));
        let h = model.bias(&x);
        let want = bias_from_mass_matrix(model.as_ref(), &x);
        for i in 0..m.dof() {
            prop_assert!((h[i] - want[i]).abs() <= 1e-5 * (1.0 + want[i].abs()), "{} row {}: {} vs {}", m.id, i, h[i], want[i]);
        }
        let mm = model.mass_matrix(&x);
        prop_assert!(mm.cholesky().is_some(), "{}: M is positive definite", m.id);
    }

    #[test]
    fn pfl_jacobians_match_central_differences((m, x) in any_machine().prop_flat_map(|m| (Just(m), any_state_of(m))), v in -20.0..20.0f64) {
        // With friction on every joint (most machines' nominal has none), so that a rate
        // the equations use has a derivative to find (a machine's `UNUSED` claims skip
        // lanes: a wrong one shows here as a zero column).
        let mut values = m.default_plant()[..m.params.len()].to_vec();
        for (value, param) in values.iter_mut().zip(m.params) {
            if param.name.starts_with("friction") {
                *value += 0.1;
            }
        }
        let model = m.model(&values);
        let j = model.pfl_jacobian(&x, v);
        let p = model.pfl(&x, v);
        prop_assert!((j.u - p.u).abs() <= 1e-9 * (1.0 + p.u.abs()));
        // The Z-only Jacobian of the prediction's inner stages is the same Z.
        let jz = model.pfl_z_jacobian(&x, v);
        for i in 0..m.dof() - 1 {
            prop_assert!((jz.z[i] - j.z[i]).abs() <= 1e-12 * (1.0 + j.z[i].abs()));
            prop_assert!((jz.dz_dv[i] - j.dz_dv[i]).abs() <= 1e-12 * (1.0 + j.dz_dv[i].abs()));
            for col in 0..2 * m.dof() {
                prop_assert!((jz.dz_dx[i][col] - j.dz_dx[i][col]).abs() <= 1e-12 * (1.0 + j.dz_dx[i][col].abs()));
            }
            prop_assert!((p.z[i] - j.z[i]).abs() <= 1e-12 * (1.0 + j.z[i].abs()));
        }
        let n = 2 * m.dof();
        for col in 0..=n {
            let h = 1e-6;
            let (mut a, mut b, mut va, mut vb) = (x, x, v, v);
            if col < n { a[col] += h; b[col] -= h; } else { va += h; vb -= h; }
            let (pa, pb) = (model.pfl(&a, va), model.pfl(&b, vb));
            for i in 0..m.dof() - 1 {
                let fd = (pa.z[i] - pb.z[i]) / (2.0 * h);
                let got = if col < n { j.dz_dx[i][col] } else { j.dz_dv[i] };
                prop_assert!((got - fd).abs() <= 1e-5 * (1.0 + fd.abs()), "{} dZ{}/d{}: {} vs {}", m.id, i, col, got, fd);
            }
            let fd = (pa.u - pb.u) / (2.0 * h);
            let got = if col < n { j.du_dx[col] } else { j.du_dv };
            prop_assert!((got - fd).abs() <= 1e-5 * (1.0 + fd.abs()), "{} du/d{}: {} vs {}", m.id, col, got, fd);
        }
    }

    #[test]
    fn the_closed_forms_agree_with_the_dual_numbers(
        xf in any_state_of(by_id("furuta").unwrap()),
        xp in any_state_of(by_id("pendubot").unwrap()),
        xd in any_state_of(by_id("double-cart-pole").unwrap()),
        v in -50.0..50.0f64,
        scale in 0.5..2.0f64,
        friction in 0.0..0.05f64,
    ) {
        // Parameters away from the nominal ones (every mass and length scaled, friction on
        // each joint), so that a term dropped or misplaced shows.
        let params = |id: &str| -> Vec<f64> {
            let m = by_id(id).unwrap();
            m.params.iter().map(|p| {
                if p.name.starts_with("friction") || p.name == "b1" || p.name == "b2" {
                    friction + 0.01
                } else if p.name == "g" {
                    p.default
                } else {
                    p.default * scale
                }
            }).collect()
        };
        let furuta = Furuta::from_values(&params("furuta"));
        let pendubot = Pendubot(TwoLinkParams::from_values(&params("pendubot")));
        check_closed_forms(&furuta, &xf, v)?;
        check_closed_forms(&pendubot, &xp, v)?;
        check_closed_forms(&DoubleCartPole::from_values(&params("double-cart-pole")), &xd, v)?;
    }

    #[test]
    fn ecp505_closed_forms_agree_with_the_generic_lagrangian(x in any_state_of(by_id("ecp505").unwrap()), u in -10.0..10.0f64, v in -50.0..50.0f64, m1 in 0.05..1.0f64, lc in -0.1..0.1f64, ft in 0.0..0.05f64) {
        let model = Ecp505::new(Ecp505Params { m1, lc, friction_theta: ft, friction_s: 0.2, ..Ecp505Params::NOMINAL });
        let ext = Vec3::new(0.1, -0.2, 0.0);
        let a = model.acceleration(&x, u, &ext);
        let b = generic_acceleration(&model, &x, u, &ext, &mut Trig::exact());
        prop_assert!((a - b).norm() <= 1e-9 * (1.0 + a.norm()));
        let ja = model.pfl_jacobian(&x, v);
        let jb = generic_pfl_jacobian(&model, &x, v, &mut Trig::exact());
        prop_assert!((ja.z[0] - jb.z[0]).abs() <= 1e-9 * (1.0 + ja.z[0].abs()));
        prop_assert!((ja.u - jb.u).abs() <= 1e-9 * (1.0 + ja.u.abs()));
        for i in 0..4 {
            prop_assert!((ja.dz_dx[0][i] - jb.dz_dx[0][i]).abs() <= 1e-9 * (1.0 + ja.dz_dx[0][i].abs()), "dZ/dx{}", i);
            prop_assert!((ja.du_dx[i] - jb.du_dx[i]).abs() <= 1e-9 * (1.0 + ja.du_dx[i].abs()), "du/dx{}", i);
        }
        prop_assert!((ja.dz_dv[0] - jb.dz_dv[0]).abs() <= 1e-12);
        prop_assert!((ja.du_dv - jb.du_dv).abs() <= 1e-12);
    }
}

/// A machine's closed-form PFL Jacobian (`Model::pfl_jacobian`, and the `Z`-only one)
/// entry by entry against its equations in dual numbers.
fn check_closed_forms<S: UnderactuatedSystem>(
    model: &S,
    x: &State,
    v: f64,
) -> Result<(), TestCaseError> {
    let got: PflJacobian = Model::pfl_jacobian(model, x, v);
    let z_only = Model::pfl_z_jacobian(model, x, v);
    let want = generic_pfl_jacobian(model, x, v, &mut Trig::exact());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
    let n = 2 * S::DOF;
    prop_assert!(close(got.u, want.u), "u: {} vs {}", got.u, want.u);
    prop_assert!(
        close(got.du_dv, want.du_dv),
        "du/dv: {} vs {}",
        got.du_dv,
        want.du_dv
    );
    for i in 0..n {
        prop_assert!(
            close(got.du_dx[i], want.du_dx[i]),
            "du/dx{}: {} vs {}",
            i,
            got.du_dx[i],
            want.du_dx[i]
        );
    }
    for c in 0..S::DOF - 1 {
        prop_assert!(
            close(got.z[c], want.z[c]),
            "Z{}: {} vs {}",
            c,
            got.z[c],
            want.z[c]
        );
        prop_assert!(
            close(got.dz_dv[c], want.dz_dv[c]),
            "dZ{}/dv: {} vs {}",
            c,
            got.dz_dv[c],
            want.dz_dv[c]
        );
        for i in 0..n {
            prop_assert!(
                close(got.dz_dx[c][i], want.dz_dx[c][i]),
                "dZ{}/dx{}: {} vs {}",
                c,
                i,
                got.dz_dx[c][i],
                want.dz_dx[c][i]
            );
            prop_assert_eq!(z_only.dz_dx[c][i].to_bits(), got.dz_dx[c][i].to_bits());
        }
        prop_assert_eq!(z_only.z[c].to_bits(), got.z[c].to_bits());
    }
    Ok(())
}

#[test]
fn the_trig_anchor_matches_sin_cos_to_an_ulp_along_a_chain_of_nodes() {
    use pendulab_core::model::TrigAnchor;
    // A prediction's angle moves by at most REACH between node and stage (a plant
    // step's by less than TINY): walk one through 2000 nodes (many re-anchorings, some
    // jumps past the reach), checking every node and stages near it against the
    // library's sin_cos.
    let mut trig = TrigAnchor::default();
    let mut angle = 0.3_f64;
    let mut worst: f64 = 0.0;
    for i in 0..2000 {
        let step = 0.02 * ((i as f64) * 0.37).sin() + if i % 97 == 0 { 0.5 } else { 0.0 };
        angle += step;
        let (s, c) = trig.advance(angle);
        let (se, ce) = angle.sin_cos();
        worst = worst.max((s - se).abs()).max((c - ce).abs());
        // Both series: the long one out to REACH, the short one within TINY (a plant
        // step's stages), each at its edge too.
        for a in [
            angle + 0.3 * TrigAnchor::REACH,
            angle - 0.7 * TrigAnchor::REACH,
            angle - TrigAnchor::REACH,
            angle + TrigAnchor::TINY,
            angle - 0.4 * TrigAnchor::TINY,
        ] {
            let (s, c) = trig.near(a);
            let (se, ce) = a.sin_cos();
            worst = worst.max((s - se).abs()).max((c - ce).abs());
        }
    }
    assert!(worst <= 1e-15, "worst error {worst:e}");
    // Far from the anchor it falls back to sin_cos exactly.
    let far = angle + 1.0;
    assert_eq!(trig.near(far), far.sin_cos());
}

#[test]
fn the_equations_along_an_integration_match_the_exact_ones_on_every_machine() {
    // A prediction's nodes advance every angle's anchor and its stages are near them; the
    // tracking input's half step ahead is near the measured state. Walk each machine's
    // state through nodes and stages as an RK4 prediction of h = 12.5 ms does (offsets
    // within the anchor's reach, a jump past it now and then), and compare the PFL and
    // its Jacobian with the exact ones, entry by entry.
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-13 * (1.0 + b.abs()),
            "{what}: {a} vs {b}"
        );
    };
    for m in MACHINES {
        let model = nominal(m.id);
        let n = 2 * m.dof();
        let mut trig = Trig::anchored();
        let mut x = tilted(m);
        // The first node's angles are computed exactly: the same bits.
        let first = model.pfl_jacobian_along(&x, 0.3, true, &mut trig);
        assert_eq!(first, model.pfl_jacobian(&x, 0.3), "{}", m.id);
        for i in 0..400 {
            let node = i % 4 == 0;
            for k in 0..n {
                let jump = if i % 61 == 0 { 0.2 } else { 0.0 };
                x[k] += 0.004 * ((i * (k + 3)) as f64 * 0.37).sin() + jump;
            }
            let v = 0.5 * (i as f64 * 0.21).cos();
            let (got, want) = (
                model.pfl_jacobian_along(&x, v, node, &mut trig),
                model.pfl_jacobian(&x, v),
            );
            let what = |s: &str| format!("{} {s} at {i}", m.id);
            for c in 0..m.dof() - 1 {
                close(got.z[c], want.z[c], &what("Z"));
                close(got.dz_dv[c], want.dz_dv[c], &what("dZ/dv"));
                for k in 0..n {
                    close(
                        got.dz_dx[c][k],
                        want.dz_dx[c][k],
                        &what(&format!("dZ/dx{k}")),
                    );
                }
            }
            if node {
                close(got.u, want.u, &what("u"));
                for k in 0..n {
                    close(got.du_dx[k], want.du_dx[k], &what(&format!("du/dx{k}")));
                }
            }
            let (p, e) = (model.pfl_at_stage(&x, v, node, &mut trig), model.pfl(&x, v));
            close(p.u, e.u, &what("u at a stage"));
            close(p.z[0], e.z[0], &what("Z at a stage"));
        }
        // Exact is exact: the same bits as the plain calls.
        let mut exact = Trig::exact();
        assert_eq!(
            model.pfl_at_stage(&x, 0.1, false, &mut exact),
            model.pfl(&x, 0.1)
        );
    }
}

#[test]
fn a_plant_step_is_the_rk4_step_of_the_derivative_on_every_machine() {
    // Model::step runs the stages statically, the angles' sines and cosines carried from
    // the first stage: the same step to rounding.
    for m in MACHINES {
        let model = nominal(m.id);
        let mut x = tilted(m);
        let ext = Vec3::new(0.0, 0.05, 0.0);
        for i in 0..500 {
            let u = 0.2 * (i as f64 * 0.1).sin();
            let want = rk4_step(&x, 1e-3, |y| model.derivative(y, u, &ext));
            let got = model.step(&x, u, &ext, 1e-3);
            for k in 0..2 * m.dof() {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-14 * (1.0 + want[k].abs()),
                    "{} step {i} entry {k}: {} vs {}",
                    m.id,
                    got[k],
                    want[k]
                );
            }
            x = got;
        }
    }
}

#[test]
fn the_exact_linearisation_agrees_with_central_differences_on_every_machine() {
    use pendulab_core::model::linearisation_at;
    for m in pendulab_core::machine::MACHINES {
        let preset = pendulab_core::preset::Preset::nominal(m);
        let model = preset.plant_model();
        let n = 2 * model.dof();
        let mut x = pendulab_core::State::zeros();
        for i in 0..n {
            x[i] = 0.1 + 0.07 * i as f64;
        }
        let (a, b) = model.linearisation_exact(&x, 0.4);
        let (fa, fb) = linearisation_at(model.as_ref(), &x, 0.4);
        for i in 0..n {
            for j in 0..n {
                let tol = 1e-6 * (1.0 + fa[(i, j)].abs());
                assert!(
                    (a[(i, j)] - fa[(i, j)]).abs() < tol,
                    "{} A[{i},{j}]: {} vs {}",
                    m.id,
                    a[(i, j)],
                    fa[(i, j)]
                );
            }
            assert!(
                (b[i] - fb[i]).abs() < 1e-6 * (1.0 + fb[i].abs()),
                "{} B[{i}]",
                m.id
            );
        }
        // Position rows are exactly the rates.
        assert_eq!(a[(0, 1)], 1.0);
        assert_eq!(b[0], 0.0);
    }
}

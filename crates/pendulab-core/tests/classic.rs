//! The classic controllers beside the NMPC: the LQR (checked against an independent
//! solution of its Riccati equation) and the energy swing-up with its catch.

mod common;

use common::try_load;
use nalgebra::DMatrix;
use pendulab_core::control::{solve_care, wrap_angle};
use pendulab_core::machine::MACHINES;
use pendulab_core::model::{linearisation_at, CartPole, Model};
use pendulab_core::preset::{ControllerKind, Preset};
use pendulab_core::simulation::{Records, Summary};

/// `X` with `F X + X F^T = -C` (dense Kronecker solve written here, not the library's).
fn lyap(f: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let n = f.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let big = id.kronecker(f) + f.kronecker(&id);
    let rhs = DMatrix::from_column_slice(n * n, 1, (-c).as_slice());
    let x = big
        .lu()
        .solve(&rhs)
        .expect("a Lyapunov equation with a Hurwitz F");
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    (&x + x.transpose()) * 0.5
}

/// The stabilising Riccati solution by another route than the library's sign function:
/// a stabilising start from Bass's method (`K0 = B^T X^-1 / 2` with
/// `(A + b I) X + X (A + b I)^T = 2 B B^T`, `b` past every open-loop pole), then
/// Newton-Kleinman iterations to convergence.
fn riccati_independent(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: f64,
) -> DMatrix<f64> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let beta = 1.0
        + a.complex_eigenvalues()
            .iter()
            .map(|z| z.re.abs())
            .fold(0.0, f64::max);
    let shifted = a + &id * beta;
    let x = lyap(&-&shifted, &(b * b.transpose() * 2.0));
    let mut k = b.transpose() * x.try_inverse().unwrap();
    let mut p = DMatrix::<f64>::zeros(n, n);
    for _ in 0..100 {
        let ac = a - b * &k;
        assert!(
            ac.complex_eigenvalues().iter().all(|z| z.re < 0.0),
            "not stabilising"
        );
        let next = lyap(&ac.transpose(), &(q + k.transpose() * &k * r));
        let change = (&next - &p).norm();
        p = next;
        k = b.transpose() * &p / r;
        if change <= 1e-13 * (1.0 + p.norm()) {
            break;
        }
    }
    p
}

/// `A^T P + P A - P B R^-1 B^T P + Q`, computed here, not by the library.
fn residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: f64, p: &DMatrix<f64>) -> f64 {
    let res = a.transpose() * p + p * a - p * b * b.transpose() * p / r + q;
    res.norm() / (1.0 + p.norm())
}

/// The model's linearisation at the LQR's equilibrium, reduced as the LQR reduces it.
fn reduced(preset: &Preset) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64, Vec<usize>) {
    let lqr = preset.build_lqr().unwrap();
    let model = preset.controller_model();
    let (a6, b6) = linearisation_at(model.as_ref(), &lqr.x_f, lqr.u_f);
    let n = 2 * model.dof();
    let cyclic = preset.machine.actuated().cyclic;
    let keep: Vec<usize> = (0..n).filter(|&i| !(cyclic && i == 0)).collect();
    let m = keep.len();
    let (q, r) = preset.lqr_weights();
    (
        DMatrix::from_fn(m, m, |i, j| a6[(keep[i], keep[j])]),
        DMatrix::from_fn(m, 1, |i, _| b6[keep[i]]),
        DMatrix::from_fn(m, m, |i, j| if i == j { q[keep[i]] } else { 0.0 }),
        r,
        keep,
    )
}

#[test]
fn the_lqr_gain_of_every_machine_solves_its_riccati_equation() {
    for machine in MACHINES {
        let preset = try_load(machine.default_preset, &["controller.kind=lqr"]).unwrap();
        let lqr = preset.build_lqr().unwrap();
        let (a, b, q, r, keep) = reduced(&preset);
        let p = riccati_independent(&a, &b, &q, r);
        assert!(
            residual(&a, &b, &q, r, &p) < 1e-9,
            "{}: the independent P",
            machine.id
        );
        let k_ref = b.transpose() * &p / r;
        for (i, &j) in keep.iter().enumerate() {
            let k = lqr.k[j];
            assert!(
                (k - k_ref[(0, i)]).abs() <= 1e-6 * (1.0 + k_ref.amax()),
                "{}: K[{j}] = {k}, independent {}",
                machine.id,
                k_ref[(0, i)]
            );
        }
        // The library's own P also solves the equation to 1e-9, and A - B K is Hurwitz.
        let own = solve_care(&a, &b, &q, r).unwrap();
        assert!(residual(&a, &b, &q, r, &own.p) < 1e-9, "{}", machine.id);
        assert!(
            lqr.eigenvalues.iter().all(|e| e.0 < 0.0),
            "{}: {:?}",
            machine.id,
            lqr.eigenvalues
        );
        let closed = &a - &b * &k_ref;
        assert!(
            closed.complex_eigenvalues().iter().all(|z| z.re < 0.0),
            "{}",
            machine.id
        );
    }
}

#[test]
fn the_cart_pole_lqr_matches_the_linearisation_by_hand() {
    // At the upright (theta = 0) with M = [[mc + mp, mp l], [mp l, 4/3 mp l^2]] and
    // G = (0, -mp g l theta): x'' and theta'' are linear in (theta, F).
    let (mc, mp, l, g): (f64, f64, f64, f64) = (1.0, 0.1, 0.5, 9.8);
    let det = (mc + mp) * 4.0 / 3.0 * mp * l * l - (mp * l).powi(2);
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            -(mp * l) * (mp * g * l) / det,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            (mc + mp) * (mp * g * l) / det,
            0.0,
        ],
    );
    let b = DMatrix::from_row_slice(
        4,
        1,
        &[0.0, 4.0 / 3.0 * mp * l * l / det, 0.0, -(mp * l) / det],
    );
    // The notes' open-loop eigenvalues: +-3.97 and a double zero.
    let open: Vec<f64> = a.complex_eigenvalues().iter().map(|z| z.re).collect();
    assert!(open.iter().any(|e| (e - 3.97).abs() < 0.01), "{open:?}");
    let preset = try_load("cart-pole-stabilize", &["controller.kind=lqr"]).unwrap();
    let (q, r) = preset.lqr_weights();
    let qm = DMatrix::from_fn(4, 4, |i, j| if i == j { q[i] } else { 0.0 });
    let p = riccati_independent(&a, &b, &qm, r);
    let k = b.transpose() * &p / r;
    let lqr = preset.build_lqr().unwrap();
    for i in 0..4 {
        assert!(
            (lqr.k[i] - k[(0, i)]).abs() < 1e-5 * (1.0 + k.amax()),
            "K[{i}] {} vs {}",
            lqr.k[i],
            k[(0, i)]
        );
    }
    // And the model itself is the one of the notes.
    let model = CartPole::from_values(&[mc, mp, l, g, 0.0, 0.0]);
    assert!((model.mass_matrix(&lqr.x_f)[(0, 1)] - mp * l).abs() < 1e-15);
}

#[test]
fn the_lqr_balances_every_machine_from_its_stabilise_offset_within_the_input_limit() {
    for machine in MACHINES {
        let preset = try_load(machine.default_preset, &["controller.kind=lqr"]).unwrap();
        let mut sim = preset.build();
        let mut rec = Records::default();
        sim.run_to_end(&mut rec, |_| true);
        let summary = Summary::new(&sim, preset.simulation.tolerance);
        assert_eq!(summary.status, "completed", "{}", machine.id);
        assert!(
            summary.converged,
            "{}: {:?}",
            machine.id, summary.final_eta_error_q
        );
        let lim = preset.limits().input;
        assert!(
            rec.trajectory.iter().all(|s| s.input.abs() <= lim),
            "{}",
            machine.id
        );
        let last = rec.trajectory.last().unwrap();
        for i in 0..preset.machine.n_eta() {
            assert!(
                last.state[2 + i].abs() < 1e-2,
                "{}: eta[{i}] = {}",
                machine.id,
                last.state[2 + i]
            );
        }
        let lqr = summary.lqr.expect("the summary reports the LQR");
        assert_eq!(lqr.k.len(), 2 * machine.dof());
        assert!(lqr.residual < 1e-9);
    }
}

#[test]
fn the_lqr_input_is_saturated_at_the_limit_and_held_over_each_step() {
    // From 0.1 rad the cart-pole's LQR asks for more than 10 N at first.
    let preset = try_load("cart-pole-stabilize", &["controller.kind=lqr"]).unwrap();
    let lqr = preset.build_lqr().unwrap();
    assert!(
        lqr.input(&preset.initial).abs() > 10.0,
        "{}",
        lqr.input(&preset.initial)
    );
    let mut sim = preset.build();
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let first = &rec.trajectory[0];
    assert_eq!(first.input.abs(), 10.0);
    for s in &rec.trajectory {
        assert!(s.input.abs() <= 10.0);
        // u = u_f - K (x - x_f) at the state the step starts from, then clamped.
        assert_eq!(s.input, lqr.input(&s.state).clamp(-10.0, 10.0));
    }
    assert!(sim.status().is_finished() && !sim.status().is_failure());
}

#[test]
fn lqr_presets_that_cannot_be_are_refused_with_the_reason() {
    // A tilted target is no equilibrium.
    let err = try_load(
        "cart-pole-stabilize",
        &[
            "controller.kind=lqr",
            "controller.targets=[{xi_f = [0.0, 0.0], eta_f = [0.2, 0.0]}]",
        ],
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("controller.targets[0]") && text.contains("not an equilibrium"),
        "{text}"
    );
    // A moving target is none either (a cart cannot hold a speed at rest).
    let err = try_load(
        "cart-pole-stabilize",
        &[
            "controller.kind=lqr",
            "controller.targets=[{xi_f = [0.0, 0.5], eta_f = [0.0, 0.0]}]",
        ],
    )
    .unwrap_err();
    assert!(err.to_string().contains("x_dot = 0.5"), "{err}");
    // But a spinning wheel is an equilibrium of the reaction wheel.
    try_load(
        "reaction-wheel-stabilize",
        &[
            "controller.kind=lqr",
            "controller.targets=[{xi_f = [0.0, 20.0], eta_f = [0.0, 0.0]}]",
        ],
    )
    .unwrap();
    for (set, field) in [
        ("controller.lqr_q=[1.0, 1.0]", "controller.lqr_q"),
        (
            "controller.lqr_q=[1.0, 1.0, -1.0, 1.0]",
            "controller.lqr_q[2]",
        ),
        ("controller.lqr_r=0.0", "controller.lqr_r"),
        ("controller.lqr_r=nan", "controller.lqr_r"),
    ] {
        let err = try_load("cart-pole-stabilize", &["controller.kind=lqr", set]).unwrap_err();
        assert!(err.to_string().contains(field), "{set}: {err}");
    }
    // No weight on the cart leaves its double integrator on the imaginary axis: there
    // is no stabilising solution, and the refusal says so.
    let err = try_load(
        "cart-pole-stabilize",
        &[
            "controller.kind=lqr",
            "controller.lqr_q=[0.0, 0.0, 0.0, 0.0]",
        ],
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("controller.lqr_q") && err.to_string().contains("imaginary axis"),
        "{err}"
    );
}

/// Run a swing-up preset and check its last `tail` seconds are upright and balanced.
fn swings_up_and_stays(name: &str, tail: f64) -> Summary {
    let preset = try_load(name, &[]).unwrap();
    assert_eq!(preset.controller.kind, ControllerKind::SwingUp);
    let mut sim = preset.build();
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let summary = Summary::new(&sim, preset.simulation.tolerance);
    assert_eq!(summary.status, "completed", "{name}");
    let lim = preset.limits().input;
    let t_end = sim.time();
    let m = preset.machine;
    let mut tail_samples = 0;
    for s in &rec.trajectory {
        assert!(s.input.abs() <= lim, "{name}: input {} at {}", s.input, s.t);
        if s.t < t_end - tail {
            continue;
        }
        tail_samples += 1;
        for j in 1..m.dof() {
            let a = wrap_angle(s.state[2 * j]);
            assert!(
                a.abs() < 0.05,
                "{name}: {} = {a} at {}",
                m.coordinates[j].name,
                s.t
            );
        }
    }
    assert!(tail_samples as f64 >= tail / preset.simulation.dt - 1.0);
    // It started hanging, turned through at least half a turn, and the catch is on record.
    assert!(wrap_angle(preset.initial[2]).abs() > 3.0 || wrap_angle(preset.initial[0]).abs() > 3.0);
    let catch = summary
        .catch_at
        .unwrap_or_else(|| panic!("{name}: no catch"));
    assert!(
        catch > 0.0 && catch < t_end - tail,
        "{name}: caught at {catch}"
    );
    assert_eq!(summary.switches[0].t, catch);
    summary
}

#[test]
fn every_swing_up_preset_reaches_the_upright_and_stays_balanced() {
    let names: Vec<&str> = pendulab_core::preset::SHIPPED
        .iter()
        .map(|p| p.name)
        .filter(|n| n.ends_with("-swing-up"))
        .collect();
    assert!(names.len() >= 3, "{names:?}");
    for name in ["cart-pole-swing-up", "furuta-swing-up"] {
        assert!(names.contains(&name));
    }
    for name in names {
        let summary = swings_up_and_stays(name, 2.0);
        // The catch held: one switch, to the catch controller.
        assert_eq!(summary.switch_count, 1, "{name}: {:?}", summary.switches);
    }
}

#[test]
fn the_swing_up_pumps_energy_towards_the_upright() {
    // Before the catch, the energy error shrinks swing after swing.
    let preset = try_load("cart-pole-swing-up", &["controller.catch_region=1e-9"]).unwrap();
    let Some(sw) = preset
        .build_controller()
        .swing_up()
        .map(|s| s.target_energy())
    else {
        unreachable!()
    };
    let mut sim = preset.build();
    let mut rec = Records::default();
    sim.run_until(2.0, &mut rec);
    let ctl = sim.controller.swing_up().unwrap();
    let first = (ctl.energy(&rec.trajectory[0].state) - sw).abs();
    let later = (ctl.energy(&sim.state()) - sw).abs();
    assert!(later < 0.2 * first, "{first} -> {later}");
}

#[test]
fn swing_up_angles_are_unbounded_and_machines_that_cannot_swing_up_are_refused() {
    let preset = try_load("cart-pole-swing-up", &[]).unwrap();
    assert!(!preset.limits().angles_bounded);
    let err = try_load("ecp505-stabilize", &["controller.kind=\"swing-up\""]).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("controller.kind") && text.contains("cart-pole"),
        "{text}"
    );
    for (set, field) in [
        ("controller.swing_gain=0.0", "controller.swing_gain"),
        ("controller.swing_accel=-1.0", "controller.swing_accel"),
        ("controller.swing_kd=inf", "controller.swing_kd"),
        ("controller.catch_region=0.0", "controller.catch_region"),
        ("controller.catch=\"pid\"", "controller.catch"),
    ] {
        let err = try_load("cart-pole-swing-up", &[set]).unwrap_err();
        assert!(err.to_string().contains(field), "{set}: {err}");
    }
}

#[test]
fn the_swing_up_stays_on_a_short_track() {
    // Without the brake the cart-pole's swing runs 1.42 m out: on shorter tracks the law
    // brakes in time and the NMPC catches within the stroke.
    for track in ["1.0", "0.6"] {
        let preset = try_load(
            "cart-pole-swing-up",
            &[
                &format!("plant.track_limit={track}"),
                "simulation.duration=20.0",
            ],
        )
        .unwrap();
        let mut sim = preset.build();
        let mut rec = Records::default();
        sim.run_to_end(&mut rec, |_| true);
        let summary = Summary::new(&sim, preset.simulation.tolerance);
        let limit: f64 = track.parse().unwrap();
        assert_eq!(summary.status, "completed", "track {track}");
        assert!(
            summary.peaks.actuated < limit,
            "track {track}: {}",
            summary.peaks.actuated
        );
        assert!(summary.converged, "track {track}");
    }
}

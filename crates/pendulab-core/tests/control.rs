//! The NMPC: prediction, optimisation, and the closed loops of the shipped presets.

mod common;

use common::run;

use pendulab_core::control::{Controller, Nmpc, NmpcConfig, Target};
use pendulab_core::family::HermiteBump;
use pendulab_core::integrate::rk4_step;
use pendulab_core::model::{state, DoubleCartPole, Ecp505, Model, State, Vec2, Vec3};
use pendulab_core::preset::Preset;
use pendulab_core::simulation::{Records, RunStatus};

fn nmpc(np: usize, prediction_steps: usize) -> Nmpc<Ecp505> {
    common::ecp505_nmpc(NmpcConfig {
        n_params: np,
        prediction_steps,
        ..NmpcConfig::default()
    })
}

/// Integrate the real closed loop of plant + PFL with the force re-evaluated at every
/// RK4 stage (continuous exact tracking of `s_ref`), independently of the predictor.
fn exact_tracking(
    model: &Ecp505,
    ctl: &Nmpc<Ecp505>,
    x0: &State,
    target: &Target,
    p: &[f64],
) -> State {
    let fam = HermiteBump::new(p.len()).unwrap();
    use pendulab_core::family::TrajectoryFamily;
    let tau_c = ctl.config.tau_c;
    let n = 20_000;
    let h = tau_c / n as f64;
    let mut x = *x0;
    for i in 0..n {
        let t0 = i as f64 * h;
        let mut stage = 0;
        x = rk4_step(&x, h, |y| {
            let tau = t0 + [0.0, 0.5, 0.5, 1.0][stage] * h;
            stage += 1;
            let r = fam.eval(&Vec2::new(x0[0], x0[1]), &target.xi(), p, tau_c, tau);
            let u = model.pfl_input(y, r.acc);
            model.derivative(y, u, &Vec3::zeros())
        });
    }
    x
}

#[test]
fn prediction_matches_the_plant_under_exact_tracking() {
    let model = Ecp505::nominal();
    for np in 1..=3 {
        let ctl = nmpc(np, 400);
        let target = Target::ORIGIN;
        for (x0, p) in [
            (state(&[0.0, 0.0, 0.1, 0.0]), [0.02, -0.01, 0.005]),
            (state(&[0.03, -0.1, -0.2, 0.4]), [-0.05, 0.03, 0.0]),
        ] {
            let pred = ctl.predict(&x0, &target, &p[..np]);
            let x1 = exact_tracking(&model, &ctl, &x0, &target, &p[..np]);
            // The slide ends on its target and eta where the predictor said.
            assert!(
                x1[0].abs() < 1e-9 && x1[1].abs() < 1e-9,
                "xi(tau_c) = {:?}",
                (x1[0], x1[1])
            );
            assert!(
                (pred.eta[0] - x1[2]).abs() < 1e-7,
                "theta {} vs {}",
                pred.eta[0],
                x1[2]
            );
            assert!(
                (pred.eta[1] - x1[3]).abs() < 1e-6,
                "theta' {} vs {}",
                pred.eta[1],
                x1[3]
            );
        }
    }
}

#[test]
fn sensitivities_match_finite_differences() {
    for np in 1..=3 {
        let ctl = nmpc(np, 40);
        let x0 = state(&[0.01, 0.05, 0.15, -0.3]);
        let p = [0.03, -0.02, 0.01];
        let pred = ctl.predict(&x0, &Target::ORIGIN, &p[..np]);
        for k in 0..np {
            let h = 1e-6;
            let mut pp = p;
            pp[k] += h;
            let a = ctl.predict(&x0, &Target::ORIGIN, &pp[..np]).eta;
            pp[k] -= 2.0 * h;
            let b = ctl.predict(&x0, &Target::ORIGIN, &pp[..np]).eta;
            let fd = (a - b) / (2.0 * h);
            for r in 0..2 {
                let s = pred.sensitivity[(r, k)];
                assert!(
                    (s - fd[r]).abs() < 1e-6 * (1.0 + s.abs()),
                    "np {np} d eta{r}/dp{k}: {s} vs {}",
                    fd[r]
                );
            }
        }
    }
}

/// The double cart-pole at `np = 4` (16 sensitivity entries) integrates its
/// sensitivities in single precision: they hold to the finite differences of its
/// double-precision eta within 4 n f32 epsilons (each of the 4 n RK4 stages rounds once,
/// a factor 2 of room), while a term wrong or left out would be off by far more; and eta
/// itself is the double-precision prediction's (the same bits whatever `p`'s step).
#[test]
fn the_double_cart_poles_single_precision_sensitivities_match_finite_differences() {
    let machine = pendulab_core::machine::by_id("double-cart-pole").unwrap();
    let values: Vec<f64> = machine.params.iter().map(|p| p.default).collect();
    let steps = 40;
    let ctl = Nmpc::new(
        DoubleCartPole::from_values(&values),
        Box::new(HermiteBump::new(4).unwrap()),
        NmpcConfig {
            tau_c: 0.5,
            n_params: 4,
            p_bound: 1.0,
            q: [1.0, 0.01, 1.0, 0.01],
            targets: vec![Target::origin(4)],
            stroke_limit: None,
            input_limit: 1e6,
            prediction_steps: steps,
            ..NmpcConfig::default()
        },
    );
    let x0 = state(&[0.01, -0.05, 0.05, 0.1, -0.02, 0.2]);
    let p = [0.03, -0.02, 0.01, 0.05];
    let pred = ctl.predict(&x0, &Target::origin(4), &p);
    let tolerance = 2.0 * 4.0 * steps as f64 * f64::from(f32::EPSILON);
    let mut worst: f64 = 0.0;
    for k in 0..4 {
        let h = 1e-6;
        let mut pp = p;
        pp[k] += h;
        let a = ctl.predict(&x0, &Target::origin(4), &pp).eta;
        pp[k] -= 2.0 * h;
        let b = ctl.predict(&x0, &Target::origin(4), &pp).eta;
        let fd = (a - b) / (2.0 * h);
        for r in 0..4 {
            let s = pred.sensitivity[(r, k)];
            let error = (s - fd[r]).abs() / (1.0 + s.abs());
            worst = worst.max(error);
            assert!(error < tolerance, "d eta{r}/dp{k}: {s} vs {}", fd[r]);
        }
    }
    // Single precision is what it is: some entry is off by more than a double's rounding.
    assert!(
        worst > 1e-12,
        "the sensitivities are double precision: {worst:e}"
    );
}

/// Deterministic pseudo-random states near the upright.
fn sample_states(n: usize) -> Vec<State> {
    let mut rng = pendulab_core::rng::Rng::new(42);
    (0..n)
        .map(|_| {
            state(&[
                0.06 * (2.0 * rng.uniform() - 1.0),
                0.2 * (2.0 * rng.uniform() - 1.0),
                0.35 * (2.0 * rng.uniform() - 1.0),
                1.0 * (2.0 * rng.uniform() - 1.0),
            ])
        })
        .collect()
}

#[test]
fn np1_optimiser_finds_the_minimiser_on_the_box() {
    let ctl = nmpc(1, 40);
    let bound = ctl.config.p_bound;
    for x in sample_states(25) {
        let report = ctl.optimize(&x, &Target::ORIGIN, &[0.0]);
        assert!(report.p[0].abs() <= bound);
        // Dense grid of the whole box.
        let n = 3001;
        let grid_min = (0..n)
            .map(|i| -bound + 2.0 * bound * i as f64 / (n - 1) as f64)
            .map(|p| ctl.predict(&x, &Target::ORIGIN, &[p]).cost)
            .fold(f64::INFINITY, f64::min);
        assert!(
            report.cost <= grid_min + 1e-9 * (1.0 + grid_min),
            "state {x:?}: optimiser {} at p = {} vs grid {}",
            report.cost,
            report.p[0],
            grid_min
        );
    }
}

#[test]
fn np2_optimiser_finds_the_minimiser_on_the_box() {
    let ctl = nmpc(2, 40);
    for x in sample_states(8) {
        let report = ctl.optimize(&x, &Target::ORIGIN, &[0.0, 0.0]);
        let grid_min = common::box_grid_min_np2(&ctl, &x, 121);
        assert!(
            report.cost <= grid_min + 1e-9,
            "{x:?}: {} vs grid {grid_min}",
            report.cost
        );
    }
}

#[test]
fn optimiser_is_deterministic_and_warm_start_saves_work() {
    let ctl = nmpc(2, 40);
    let x = state(&[0.0, 0.0, 0.1, 0.0]);
    let a = ctl.optimize(&x, &Target::ORIGIN, &[0.0, 0.0]);
    let b = ctl.optimize(&x, &Target::ORIGIN, &[0.0, 0.0]);
    assert_eq!(a.p, b.p);
    assert_eq!(a.cost, b.cost);
    let warm = ctl.optimize(&x, &Target::ORIGIN, &a.p[..2]);
    assert!(
        warm.evaluations < a.evaluations,
        "{} vs {}",
        warm.evaluations,
        a.evaluations
    );
    assert!((warm.p[0] - a.p[0]).abs() < 1e-9 && (warm.p[1] - a.p[1]).abs() < 1e-9);
}

#[test]
fn stroke_limit_is_respected_along_the_prediction() {
    // A big tilt wants a big stroke: the optimum must stay inside slide_limit - margin.
    let ctl = nmpc(1, 40);
    let x = state(&[0.0, 0.0, 0.3, 1.2]);
    let free = common::ecp505_nmpc(NmpcConfig {
        stroke_limit: Some(10.0),
        ..NmpcConfig::default()
    });
    let unconstrained = free.optimize(&x, &Target::ORIGIN, &[0.0]);
    assert!(
        unconstrained.max_abs_qa_pred > 0.15,
        "the case must need the limit: {}",
        unconstrained.max_abs_qa_pred
    );
    let r = ctl.optimize(&x, &Target::ORIGIN, &[0.0]);
    let stroke = ctl.config.stroke_limit.unwrap() - ctl.config.stroke_margin;
    assert!(
        r.max_abs_qa_pred <= stroke + 1e-6,
        "{} > {stroke}",
        r.max_abs_qa_pred
    );
}

#[test]
fn stabilise_preset_converges_monotonically_on_the_section() {
    let (preset, sim, rec) = run("ecp505-stabilize", &[]);
    assert_eq!(sim.status(), RunStatus::Completed);
    assert_eq!(preset.controller.n_params, 1);
    assert_eq!(rec.section[0].state[2], 0.3);
    let settled = rec
        .section
        .iter()
        .find(|p| p.state[2].abs() < 1e-3)
        .expect("theta(t_k) gets below 1e-3 rad");
    assert!(settled.t <= 5.0, "settled at {}", settled.t);
    for w in rec.section.windows(2) {
        assert!(
            w[1].eta_error_q < w[0].eta_error_q,
            "not monotone at k = {}",
            w[1].k
        );
    }
}

#[test]
fn deadbeat_with_np2_reaches_the_upright_in_four_decisions() {
    let (_, _, rec) = run("ecp505-deadbeat", &["initial.theta=0.1"]);
    assert_eq!(rec.section[0].state[2], 0.1);
    assert!(
        rec.section[..=4].iter().any(|p| p.state[2].abs() < 1e-6),
        "{:?}",
        rec.section[..=4]
            .iter()
            .map(|p| p.state[2])
            .collect::<Vec<_>>()
    );
    assert!(rec.section[4].state[2].abs() < 1e-6);
}

#[test]
fn robust_preset_balances_a_lighter_slide_than_modelled() {
    let (preset, sim, rec) = run("ecp505-robust", &[]);
    assert_eq!(preset.plant_value("m1"), Some(0.18));
    assert_eq!(preset.model_params()[0], 0.2);
    assert_eq!(sim.status(), RunStatus::Completed);
    let settled = rec
        .section
        .iter()
        .find(|p| p.state[2].abs() < 1e-3)
        .expect("settles");
    assert!(settled.t <= 5.0);
    // And the model error is real: with the true m1 the loop behaves differently.
    let (_, _, exact) = run("ecp505-robust", &["model.m1=0.18"]);
    assert_ne!(exact.section[2].state, rec.section[2].state);
}

#[test]
fn limit_cycle_section_converges_to_its_target_sequence() {
    let (preset, sim, rec) = run("ecp505-limit-cycle", &[]);
    assert_eq!(sim.status(), RunStatus::Completed);
    let targets = &preset.controller.targets;
    assert!(targets.len() >= 2);
    let q = preset.controller.q;
    let size = targets
        .iter()
        .map(|t| (q[0] * t.eta_f[0].powi(2) + q[1] * t.eta_f[1].powi(2)).sqrt())
        .fold(0.0, f64::max);
    assert!(size > 0.1, "the cycle must be visible");
    let m = targets.len();
    // After a few cycles every section point sits on the target its interval aimed at.
    for p in rec.section.iter().skip(2 * m) {
        assert!(
            p.eta_error_q < 0.02 * size,
            "k = {}: error {} vs size {size}",
            p.k,
            p.eta_error_q
        );
    }
    // The oscillation is real: consecutive section points differ by the targets' spread.
    let last = &rec.section[rec.section.len() - 2..];
    assert!((last[0].state[3] - last[1].state[3]).abs() > 0.5);
}

/// The shipped presets that show a failure on purpose (their descriptions say so).
const FAILURES: [&str; 3] = [
    "cart-pole-short-tau-c",
    "double-cart-pole-np2",
    "acrobot-too-far",
];

#[test]
fn no_shipped_preset_exceeds_its_limits_and_only_the_failures_fail() {
    use pendulab_core::simulation::BoundKind;
    for shipped in pendulab_core::preset::SHIPPED {
        let (preset, sim, rec) = run(shipped.name, &[]);
        let lim = preset.limits();
        let closed_loop = preset.controller.kind != pendulab_core::preset::ControllerKind::None;
        for s in &rec.trajectory {
            assert!(
                s.input.abs() <= lim.input,
                "{}: input {}",
                shipped.name,
                s.input
            );
            if let (true, Some(b)) = (closed_loop, lim.actuated) {
                let v = match b.kind {
                    BoundKind::Stroke => s.state[0],
                    BoundKind::Speed => s.state[1],
                };
                assert!(v.abs() < b.value, "{}: {} = {v}", shipped.name, b.name);
            }
        }
        if closed_loop {
            let failure = FAILURES.contains(&shipped.name);
            assert_eq!(
                sim.status().is_failure(),
                failure,
                "{}: {:?}",
                shipped.name,
                sim.status()
            );
        }
    }
}

#[test]
fn open_loop_runs_end_on_a_limit_with_their_status() {
    let (_, sim, rec) = run("ecp505-open-loop", &[]);
    assert!(matches!(
        sim.status(),
        RunStatus::Limit { .. } | RunStatus::Fell { .. }
    ));
    assert!(rec.trajectory.iter().all(|s| s.input == 0.0));
    assert!(rec.section.iter().all(|p| p.decision.is_none()));
    // With the slide far from its stops the pendulum falls instead.
    let (_, sim, _) = run("ecp505-open-loop", &["plant.slide_limit=100.0"]);
    assert!(
        matches!(sim.status(), RunStatus::Fell { .. }),
        "{:?}",
        sim.status()
    );
}

#[test]
fn controller_changes_take_effect_at_the_next_decision_instant() {
    let preset = Preset::load("ecp505-stabilize", &[]).unwrap();
    let mut sim = preset.build();
    let mut rec = Records::default();
    sim.run_until(0.2, &mut rec);
    let mut cfg = preset.nmpc_config();
    cfg.tau_c = 0.3;
    sim.set_pending_controller(None, cfg, Box::new(HermiteBump::new(1).unwrap()));
    assert_eq!(
        sim.controller.tau_c(),
        0.5,
        "not before the decision instant"
    );
    sim.run_until(2.0, &mut rec);
    let times: Vec<f64> = rec
        .section
        .iter()
        .map(|p| (p.t * 1000.0).round() / 1000.0)
        .collect();
    assert_eq!(times[..5], [0.0, 0.5, 0.8, 1.1, 1.4]);
    if let Controller::Nmpc(n) = &sim.controller {
        assert_eq!(n.config().tau_c, 0.3);
    }
}

#[test]
fn a_diverging_plant_ends_diverged_with_its_reason_and_no_non_finite_output() {
    // The largest pivot friction the rules accept on a light pendulum makes the plant
    // far too stiff for a 50 ms RK4 step: with no limit to end the run first (as when a
    // controller may swing through), the state blows up.
    let preset = Preset::load(
        "ecp505-open-loop",
        &[
            "plant.friction_theta=1000".into(),
            "simulation.dt=0.05".into(),
            "controller.tau_c=0.5".into(),
            "simulation.duration=5".into(),
        ],
    )
    .unwrap();
    let mut sim = preset.build();
    sim.limits.actuated = None;
    sim.limits.angles_bounded = false;
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let RunStatus::Diverged { t, reason } = sim.status() else {
        panic!("{:?}", sim.status())
    };
    assert!(t > 0.0 && t < 5.0, "t = {t}");
    assert!(reason.contains("state"), "{reason}");
    assert!(sim.state().iter().all(|v| v.is_finite()));
    assert!(rec
        .trajectory
        .iter()
        .all(|s| s.state.iter().all(|v| v.is_finite()) && s.input.is_finite()));
}

#[test]
fn a_controller_with_no_finite_decision_ends_the_run_diverged() {
    // The controller's model is built with parameters no plant could have (the rules
    // refuse them in presets; here the NMPC is built by hand): every prediction is NaN.
    let model = Ecp505::new(pendulab_core::Ecp505Params {
        j1: f64::NAN,
        ..pendulab_core::Ecp505Params::NOMINAL
    });
    let ctl = Nmpc::new(
        model,
        Box::new(HermiteBump::new(1).unwrap()),
        NmpcConfig::default(),
    );
    let report = ctl.optimize(&state(&[0.0, 0.0, 0.1, 0.0]), &Target::ORIGIN, &[0.0]);
    assert_eq!(report.status, pendulab_core::SolveStatus::NotFinite);
    assert!(!report.is_finite());

    let preset = Preset::load("ecp505-stabilize", &[]).unwrap();
    let mut sim = preset.build();
    sim.controller = Controller::Nmpc(Box::new(ctl));
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let RunStatus::Diverged { t, reason } = sim.status() else {
        panic!("{:?}", sim.status())
    };
    assert_eq!(t, 0.0);
    assert!(reason.contains("no finite decision"), "{reason}");
    // Nothing non-finite was recorded, and the input never silently became 0.
    assert!(rec.section.is_empty() && rec.trajectory.is_empty());
    let summary = pendulab_core::simulation::Summary::new(&sim, 1e-3);
    assert_eq!(summary.status, "diverged");
    assert!(!summary.converged);
    assert_eq!(summary.reason, Some(reason));
}

#[test]
fn noisy_runs_are_reproducible_for_a_seed() {
    let sets = [
        "disturbance.0.kind=force_noise",
        "disturbance.0.magnitude=0.05",
        "disturbance.0.length=0",
        "disturbance.1.kind=sensor_noise",
        "disturbance.1.std=[1e-4, 1e-3, 1e-4, 1e-3]",
        "disturbance.1.length=0",
    ];
    let (_, _, a) = run("ecp505-stabilize", &sets);
    let (_, _, b) = run("ecp505-stabilize", &sets);
    let mut other: Vec<&str> = sets.to_vec();
    other.push("simulation.seed=2");
    let (_, _, c) = run("ecp505-stabilize", &other);
    assert_eq!(a.trajectory, b.trajectory);
    assert_ne!(a.trajectory, c.trajectory);
    // Noise does act: the force differs from the noiseless run.
    let (_, _, clean) = run("ecp505-stabilize", &[]);
    assert_ne!(a.trajectory[10].input, clean.trajectory[10].input);
}

#[test]
fn impulse_disturbances_are_rejected() {
    let (preset, sim, rec) = run("ecp505-disturbance", &[]);
    assert_eq!(sim.status(), RunStatus::Completed);
    let d0 = &preset.disturbances[0];
    // The impulse moved the pendulum, and the loop brought it back.
    let during = rec.trajectory.iter().find(|s| s.t > d0.at + 0.3).unwrap();
    assert!(during.state[2].abs() > 0.05);
    let impulse = rec.trajectory.iter().filter(|s| s.push != 0.0).count();
    assert_eq!(impulse, 100, "two 50 ms impulses at 1 ms steps");
    assert!(rec.section.last().unwrap().eta_error_q < 1e-3);
}

#[test]
fn a_live_change_of_tau_c_leaves_the_reference_in_force_its_own_end() {
    // The GUI replaces the settings between decisions: until the next one, the plan in
    // force is the old interval's, held at its end past it (not its polynomial carried
    // on past x = 1, nor the same plan stretched over the new tau_c).
    use pendulab_core::control::NmpcControl;
    let mut ctl = nmpc(2, 40);
    let (t0, tau_c) = (1.0, ctl.config.tau_c);
    let x = state(&[0.02, -0.1, 0.05, 0.3]);
    ctl.decide(&x, t0);
    let end = ctl.reference(t0 + tau_c);
    let config = NmpcConfig {
        tau_c: 2.0 * tau_c,
        ..ctl.config.clone()
    };
    NmpcControl::replace(
        &mut ctl,
        None,
        config,
        Box::new(HermiteBump::new(2).unwrap()),
    );
    for tau in [0.5 * tau_c, tau_c] {
        let mut fresh = nmpc(2, 40);
        fresh.decide(&x, t0);
        assert_eq!(
            ctl.reference(t0 + tau),
            fresh.reference(t0 + tau),
            "tau {tau}"
        );
    }
    for tau in [1.2 * tau_c, 1.9 * tau_c] {
        assert_eq!(
            ctl.reference(t0 + tau),
            end,
            "held at the old end at tau {tau}"
        );
    }
}

#[test]
fn the_tracked_reference_is_the_familys_on_and_off_the_plant_grid() {
    // The tracking law reads the interval's polynomial in x = 2 tau / tau_c - 1 at any
    // time, on the plant's half-step grid or not, and holds its end past tau_c: it is
    // the family's reference.
    use pendulab_core::family::TrajectoryFamily;
    for np in [1, 2, 4] {
        let mut ctl = nmpc(np, 40);
        let (t0, dt, tau_c) = (1.5, ctl.config.dt, ctl.config.tau_c);
        let x = state(&[0.02, -0.1, 0.05, 0.3]);
        let report = ctl.decide(&x, t0);
        let fam = HermiteBump::new(np).unwrap();
        let (xi0, xi_f) = (Vec2::new(x[0], x[1]), Vec2::zeros());
        let steps = (tau_c / dt).round() as usize;
        for j in (0..=2 * steps).step_by(7).chain([2 * steps, 2 * steps + 3]) {
            for off in [0.0, 0.123] {
                let tau = (j as f64 + off) * 0.5 * dt;
                let got = ctl.reference(t0 + tau);
                let want = fam.eval(&xi0, &xi_f, &report.p[..np], tau_c, tau.min(tau_c));
                for (a, b, scale) in [
                    (got.pos, want.pos, 1.0),
                    (got.vel, want.vel, 1.0 / tau_c),
                    (got.acc, want.acc, 1.0 / (tau_c * tau_c)),
                ] {
                    assert!(
                        (a - b).abs() <= 1e-13 * scale,
                        "np {np}, tau {tau}: {a} vs {b}"
                    );
                }
            }
        }
    }
}

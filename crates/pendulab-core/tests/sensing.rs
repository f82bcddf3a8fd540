//! Sensors, actuator and estimators: the measurement contract, the noise, the lag, the
//! filters against independent references, and the balance goals.

use nalgebra::DMatrix;
use pendulab_core::model::{linearisation_at, Model, STATE_LEN};
use pendulab_core::preset::Preset;
use pendulab_core::rng::Rng;
use pendulab_core::sensing::estimator::{discretise, Prior};
use pendulab_core::sensing::{
    quantise, Actuator, ActuatorConfig, Channel, Estimator, Sensors, SensorsConfig,
};
use pendulab_core::simulation::Records;

fn run(name: &str, set: &[String]) -> (Preset, Records, pendulab_core::simulation::Summary) {
    let p = Preset::load(name, set).unwrap();
    let mut sim = p.build();
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let summary = pendulab_core::simulation::Summary::new(&sim, p.simulation.tolerance);
    (p, rec, summary)
}

fn sets(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

#[test]
fn with_noise_off_a_measurement_is_the_rounded_truth_of_its_sample_instant() {
    let encoder = std::f64::consts::TAU / 4096.0;
    let set = sets(&[
        "sensors.rate=0.003",
        "sensors.delay=0.005",
        "sensors.s.resolution=1e-4",
        &format!("sensors.theta.resolution={encoder}"),
        "estimator.kind=\"exact\"",
        "simulation.duration=2.0",
    ]);
    let (_, rec, _) = run("ecp505-stabilize", &set);
    let (every, delay) = (3usize, 5usize);
    let mut checked = 0;
    for (k, row) in rec.trajectory.iter().enumerate() {
        // The latest sample instant at or before k - delay (the initial state before).
        let j = if k >= delay {
            (k - delay) / every * every
        } else {
            0
        };
        let truth = rec.trajectory[j].state;
        let seen = rec.seen[k];
        assert_eq!(seen.measured[0], quantise(truth[0], 1e-4), "s at row {k}");
        assert_eq!(
            seen.measured[2],
            quantise(truth[2], encoder),
            "theta at row {k}"
        );
        // An exact estimator hands the controller the truth of this very step.
        assert_eq!(seen.estimate, row.state);
        checked += 1;
    }
    assert!(checked > 1900);
    // Quantisation really happened: a measured theta is a whole number of counts.
    assert_eq!(rec.seen.len(), rec.trajectory.len());
    let theta = rec.seen[700].measured[2];
    assert_eq!((theta / encoder).round() * encoder, theta);
    assert_ne!(theta, rec.trajectory[700].state[2]);
}

#[test]
fn sensor_noise_has_the_asked_deviation_and_its_own_seed() {
    let sigma = 0.01;
    let mut channels = [None; STATE_LEN];
    channels[2] = Some(Channel {
        resolution: 0.0,
        noise: sigma,
    });
    let draw = |seed: u64| {
        let config = SensorsConfig {
            seed,
            channels,
            ..Default::default()
        };
        let x = pendulab_core::model::state(&[0.0, 0.0, 0.25, 0.0]);
        let mut s = Sensors::new(config, 1e-3, &x);
        (0..10_000u64)
            .map(|k| {
                assert!(s.step(k, &x));
                s.measurement()[2] - 0.25
            })
            .collect::<Vec<f64>>()
    };
    let a = draw(7);
    let n = a.len() as f64;
    let mean = a.iter().sum::<f64>() / n;
    let sd = (a.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!((sd / sigma - 1.0).abs() < 0.03, "sample sd {sd}");
    assert!(mean.abs() < 4.0 * sigma / n.sqrt(), "mean {mean}");
    let b = draw(7);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    let c = draw(8);
    assert!(a.iter().zip(&c).filter(|(x, y)| x != y).count() > 9_990);
}

#[test]
fn sensors_with_the_exact_estimator_leave_the_run_and_the_disturbances_draws_alone() {
    let noise = sets(&[
        "disturbance=[{ kind = \"force_noise\", at = 0.0, length = 0.0, magnitude = 0.2 }]",
        "simulation.duration=3.0",
    ]);
    let (_, plain, _) = run("ecp505-stabilize", &noise);
    let mut sensed = noise.clone();
    sensed.extend(sets(&[
        "sensors.theta.noise=0.01",
        "sensors.seed=99",
        "estimator.kind=\"exact\"",
    ]));
    let (_, with, _) = run("ecp505-stabilize", &sensed);
    assert_eq!(plain.trajectory.len(), with.trajectory.len());
    for (a, b) in plain.trajectory.iter().zip(&with.trajectory) {
        assert_eq!((a.state, a.input), (b.state, b.input), "t = {}", a.t);
    }
    assert!(plain.seen.is_empty() && with.seen.len() == with.trajectory.len());
}

#[test]
fn the_actuators_lag_and_delay_follow_their_closed_form() {
    let (lag, dt, c) = (0.05, 1e-3, 2.5);
    let mut a = Actuator::new(
        &ActuatorConfig {
            lag,
            delay: 0.0,
            resolution: 0.0,
        },
        dt,
    );
    for k in 0..400 {
        let u = a.step(c);
        let exact = c * (1.0 - (-(k as f64) * dt / lag).exp());
        assert!((u - exact).abs() <= 1e-12 * c, "step {k}: {u} vs {exact}");
    }
    let mut late = Actuator::new(
        &ActuatorConfig {
            lag: 0.0,
            delay: 0.004,
            resolution: 0.5,
        },
        dt,
    );
    let out: Vec<f64> = [1.2, 1.3, 1.4, 1.6, 1.8, 2.1]
        .iter()
        .map(|&u| late.step(late.quantise(u)))
        .collect();
    assert_eq!(out, [0.0, 0.0, 0.0, 0.0, 1.0, 1.5]);
}

/// The cart-pole at its upright with encoders on both coordinates.
fn cart_pole_sensors() -> (Preset, SensorsConfig) {
    let p = Preset::load(
        "cart-pole-noisy",
        &sets(&["estimator.kind=\"kalman\"", "sensors.delay=0"]),
    )
    .unwrap();
    (p.clone(), p.sensing.sensors.unwrap())
}

#[test]
fn the_kalman_filters_steady_gain_is_the_discrete_riccati_equations() {
    let (p, sensors) = cart_pole_sensors();
    let dt = p.simulation.dt;
    let model = p.controller_model();
    let n = 2 * model.dof();
    let x_f = p.lqr_target_state();
    let u_f = pendulab_core::control::equilibrium_input(model.as_ref(), &x_f).unwrap();
    let q = p.sensing.process_noise(n);
    let mut est = Estimator::filter(
        model.clone(),
        Some((x_f, u_f)),
        &sensors,
        dt,
        &q,
        Prior {
            mean: x_f,
            variance: [1.0; STATE_LEN],
        },
    );
    let mut s = Sensors::new(sensors, dt, &x_f);
    for k in 0..20_000u64 {
        let arrived = s.step(k, &x_f);
        est.estimate(k, &x_f, Some(&s), arrived);
        est.applied(u_f);
    }
    let (_, p_post, _) = est.filter_state().unwrap();

    // The reference: A by central differences, exp by nalgebra's Pade, and the Riccati
    // recursion in its matrix form, iterated to its fixed point.
    let (a, b) = linearisation_at(model.as_ref(), &x_f, u_f);
    let mut aug = DMatrix::<f64>::zeros(n + 1, n + 1);
    for i in 0..n {
        for j in 0..n {
            aug[(i, j)] = a[(i, j)] * dt;
        }
        aug[(i, n)] = b[i] * dt;
    }
    let phi = aug.exp().view((0, 0), (n, n)).into_owned();
    let measured: Vec<usize> = sensors.measured().collect();
    let mut h = DMatrix::<f64>::zeros(measured.len(), n);
    let mut r = DMatrix::<f64>::zeros(measured.len(), measured.len());
    for (row, &i) in measured.iter().enumerate() {
        h[(row, i)] = 1.0;
        r[(row, row)] = sensors.channels[i].unwrap().variance();
    }
    let qd = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        n,
        (0..n).map(|i| q[i] * q[i] * dt),
    ));
    let mut prior = DMatrix::<f64>::identity(n, n);
    let mut post = prior.clone();
    for _ in 0..200_000 {
        let s = &h * &prior * h.transpose() + &r;
        let k = &prior * h.transpose() * s.try_inverse().unwrap();
        post = (DMatrix::identity(n, n) - &k * &h) * &prior;
        let next = &phi * &post * phi.transpose() + &qd;
        let change = (&next - &prior).abs().max() / prior.abs().max();
        prior = next;
        if change < 1e-15 {
            break;
        }
    }
    // The steady gain K = P+ H' R^-1, from each.
    let r_inv = r.try_inverse().unwrap();
    let k_ref = &post * h.transpose() * &r_inv;
    let p_filter = DMatrix::from_fn(n, n, |i, j| p_post[(i, j)]);
    let k_filter = &p_filter * h.transpose() * &r_inv;
    let scale = k_ref.abs().max();
    let worst = (&k_filter - &k_ref).abs().max() / scale;
    assert!(
        worst < 1e-5,
        "gain differs by {worst:e} of its largest entry\n{k_filter}\n{k_ref}"
    );
}

/// The 2.5 % and 97.5 % quantiles of chi-square with `k` degrees of freedom
/// (Wilson-Hilferty, within 0.1 % at k = 200).
fn chi_square_band(k: f64) -> (f64, f64) {
    let z = 1.959_963_984_540_054;
    let c = 2.0 / (9.0 * k);
    let q = |z: f64| k * (1.0 - c + z * c.sqrt()).powi(3);
    (q(-z), q(z))
}

#[test]
fn the_ekfs_normalised_estimation_error_is_inside_its_chi_square_band() {
    // The ECP 505 near the upright, the filter's own model of it driven by exactly the
    // process noise the filter assumes, measured with Gaussian noise: a consistent
    // filter's NEES averaged over 50 seeds lies in chi2(50 n) / 50's 95 % band.
    let p = Preset::load("ecp505-stabilize", &[]).unwrap();
    let model = p.controller_model();
    let n = 2 * model.dof();
    let dt = 1e-3;
    let pn = [0.05; STATE_LEN];
    let mut channels = [None; STATE_LEN];
    channels[0] = Some(Channel {
        resolution: 0.0,
        noise: 1e-4,
    });
    channels[2] = Some(Channel {
        resolution: 0.0,
        noise: 1e-3,
    });
    let p0: [f64; STATE_LEN] = [1e-6, 1e-4, 1e-6, 1e-4, 0.0, 0.0];
    let mean0 = pendulab_core::model::state(&[0.0, 0.0, 0.01, 0.0]);
    let seeds = 50;
    let checks: Vec<u64> = (1..=10).map(|i| i * 100).collect();
    let mut nees = vec![0.0; checks.len()];
    for seed in 0..seeds {
        let mut rng = Rng::new(1000 + seed);
        let mut x = mean0;
        for i in 0..n {
            x[i] += p0[i].sqrt() * rng.normal();
        }
        let config = SensorsConfig {
            seed: 5000 + seed,
            channels,
            ..Default::default()
        };
        let mut sensors = Sensors::new(config, dt, &x);
        let mut est = Estimator::filter(
            model.clone(),
            None,
            &config,
            dt,
            &pn,
            Prior {
                mean: mean0,
                variance: p0,
            },
        );
        for k in 0..=*checks.last().unwrap() {
            let arrived = sensors.step(k, &x);
            est.estimate(k, &x, Some(&sensors), arrived);
            if let Some(c) = checks.iter().position(|&c| c == k) {
                let (xe, pe, at) = est.filter_state().unwrap();
                assert_eq!(at, k);
                let e = DMatrix::from_fn(n, 1, |i, _| x[i] - xe[i]);
                let pm = DMatrix::from_fn(n, n, |i, j| pe[(i, j)]);
                nees[c] += (e.transpose() * pm.try_inverse().unwrap() * &e)[(0, 0)];
            }
            let u = 0.0;
            est.applied(u);
            x = model.step(&x, u, &pendulab_core::model::Vec3::zeros(), dt);
            for i in 0..n {
                x[i] += pn[i] * dt.sqrt() * rng.normal();
            }
        }
    }
    let (lo, hi) = chi_square_band((seeds as usize * n) as f64);
    let (lo, hi) = (lo / seeds as f64, hi / seeds as f64);
    let averaged: Vec<f64> = nees.iter().map(|v| v / seeds as f64).collect();
    let inside = averaged.iter().filter(|v| (lo..=hi).contains(*v)).count();
    assert!(inside >= 9, "NEES {averaged:?} against [{lo}, {hi}]");
    let overall = averaged.iter().sum::<f64>() / averaged.len() as f64;
    assert!((lo..=hi).contains(&overall), "mean NEES {overall}");
}

#[test]
fn the_discretisation_is_the_exponential() {
    let p = Preset::load("cart-pole-stabilize", &[]).unwrap();
    let model = p.controller_model();
    let x_f = p.lqr_target_state();
    let (a, b) = model.linearisation_exact(&x_f, 0.0);
    for dt in [1e-3, 0.05, 0.4] {
        let (ad, bd) = discretise(&a, &b, dt);
        let mut aug = DMatrix::<f64>::zeros(STATE_LEN + 1, STATE_LEN + 1);
        for i in 0..STATE_LEN {
            for j in 0..STATE_LEN {
                aug[(i, j)] = a[(i, j)] * dt;
            }
            aug[(i, STATE_LEN)] = b[i] * dt;
        }
        let e = aug.exp();
        for i in 0..STATE_LEN {
            for j in 0..STATE_LEN {
                assert!((ad[(i, j)] - e[(i, j)]).abs() < 1e-10 * (1.0 + e[(i, j)].abs()));
            }
            assert!((bd[i] - e[(i, STATE_LEN)]).abs() < 1e-10 * (1.0 + e[(i, STATE_LEN)].abs()));
        }
    }
}

/// Of ten seeds, how many complete and end within `within` rad of upright, and the
/// mean `theta_dot` error.
fn balance(preset: &str, extra: &[&str], within: f64) -> (usize, f64) {
    let mut ok = 0;
    let mut err = 0.0;
    for seed in 1..=10 {
        let mut set = vec![format!("sensors.seed={seed}")];
        set.extend(extra.iter().map(|s| s.to_string()));
        let (p, _, s) = run(preset, &set);
        let n = 2 * p.machine.dof();
        let fallen = (2..n).step_by(2).any(|i| s.final_state[i].abs() >= within);
        if s.status == "completed" && !fallen {
            ok += 1;
        }
        err += s.estimation.unwrap().rms[3] / 10.0;
    }
    (ok, err)
}

#[test]
fn the_ecp505_with_encoders_balances_under_the_ekf_and_falls_on_differences() {
    let (ok, ekf) = balance("ecp505-encoders", &[], 0.01);
    assert!(ok >= 9, "{ok} of 10 seeds balanced");
    let (ok_d, diff) = balance("ecp505-encoders", &["estimator.kind=\"difference\""], 0.01);
    assert!(ekf < diff, "theta_dot error: ekf {ekf}, difference {diff}");
    assert!(ok_d < ok, "{ok_d} balanced on differences");
}

#[test]
fn the_noisy_cart_pole_balances_under_the_kalman_filter() {
    let (ok, kalman) = balance("cart-pole-noisy", &[], 0.01);
    assert!(ok >= 9, "{ok} of 10 seeds balanced");
    let (_, diff) = balance("cart-pole-noisy", &["estimator.kind=\"difference\""], 0.01);
    let (_, ekf) = balance("cart-pole-noisy", &["estimator.kind=\"ekf\""], 0.01);
    assert!(
        kalman * 10.0 < diff && ekf * 10.0 < diff,
        "{kalman} {ekf} {diff}"
    );
}

#[test]
fn sensing_settings_are_refused_with_their_field_and_rule() {
    let cases: &[(&[&str], &str)] = &[
        (&["sensors.rate=0.0015"], "sensors.rate"),
        (
            &["sensors.delay=-1", "sensors.theta.noise=0"],
            "sensors.delay",
        ),
        (&["sensors.phi.noise=0.1"], "sensors.phi"),
        (&["sensors.theta.noise=-1"], "sensors.theta.noise"),
        (&["sensors.theta.wobble=1"], "sensors.theta.wobble"),
        (&["sensors.seed=3"], "sensors"),
        (&["estimator.kind=\"kalman\""], "estimator.kind"),
        (&["estimator.kind=\"magic\""], "estimator.kind"),
        (&["sensors.theta.noise=0.001"], "estimator.kind"),
        (
            &[
                "sensors.theta.noise=0.001",
                "sensors.s.noise=0",
                "estimator.process_noise=[1, 2]",
            ],
            "estimator.process_noise",
        ),
        (&["actuator.lag=-0.1"], "actuator.lag"),
        (&["actuator.delay=0.0005"], "actuator.delay"),
        (&["actuator.speed=1"], "actuator.speed"),
    ];
    for (set, field) in cases {
        let e = Preset::load("ecp505-stabilize", &sets(set))
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{set:?}: {e}");
        assert!(e.len() <= 200 && !e.contains('\n'), "{e}");
    }
}

#[test]
fn a_preset_with_sensing_reads_back_what_it_wrote() {
    for name in ["ecp505-encoders", "cart-pole-noisy", "reaction-wheel-imu"] {
        let p = Preset::load(
            name,
            &sets(&[
                "actuator.lag=0.01",
                "estimator.process_noise=[0.1, 0.2, 0.3, 0.4]",
            ]),
        )
        .unwrap();
        let again = Preset::from_toml(&p.to_toml(), name, &[]).unwrap();
        assert_eq!(again, p, "{name}");
    }
    let _: &dyn Model = Preset::default().controller_model().as_ref();
}

#[test]
fn the_inspector_predicts_the_decisions_plan_from_the_true_state_beside_the_estimate() {
    use pendulab_core::analysis::{inspect_run, InspectOptions};
    let p = Preset::load("ecp505-encoders", &sets(&["estimator.kind=\"difference\""])).unwrap();
    let (ins, _) = inspect_run(&p, 2, &InspectOptions::default()).unwrap();
    let from_truth = ins.true_path.as_ref().expect("decided from an estimate");
    assert_eq!(from_truth.len(), ins.path.len());
    // Both start where their states are, and part by the estimate's error.
    let (a, b) = (&ins.path[0], &from_truth[0]);
    assert_eq!(a.eta[0], ins.decision.measured[2]);
    assert_eq!(b.eta[0], ins.decision.state[2]);
    let end = |path: &[pendulab_core::control::PathNode]| path.last().unwrap().eta[0];
    assert!((end(&ins.path) - end(from_truth)).abs() > 1e-4);
    let exact = Preset::load("ecp505-stabilize", &[]).unwrap();
    let (ins, _) = inspect_run(&exact, 2, &InspectOptions::default()).unwrap();
    assert!(ins.true_path.is_none(), "the exact state: one prediction");
}

#[test]
fn a_robustness_map_varies_sensing_settings_by_percent_with_a_seed_per_case() {
    use pendulab_core::analysis::{robustness_grid, run_case, Progress, RobustnessGridOptions};
    let base = Preset::load("ecp505-encoders", &sets(&["simulation.duration=2.0"])).unwrap();
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let report = |_: usize, _: usize| {};
    let opts = RobustnessGridOptions {
        x: "sensors.theta.noise".into(),
        y: "sensors.delay".into(),
        span_percent: 50.0,
        n: 3,
    };
    let grid = robustness_grid(&base, &opts, &Progress::new(&cancel, &report)).unwrap();
    let noise = base.sensing.sensors.unwrap().channels[2].unwrap().noise;
    // Cell (i, j) = (2, 0): noise 1.5 times, delay 2 ms halved to 1 ms (whole steps),
    // its own seed 1 + case index 2; the same run built by --set gives the same figures.
    let c = grid.cell(2, 0);
    assert_eq!((c.x, c.y), (50.0, -50.0));
    let direct = Preset::load(
        "ecp505-encoders",
        &[
            "simulation.duration=2.0".to_string(),
            format!("sensors.theta.noise={:?}", noise * 1.5),
            "sensors.delay=0.001".into(),
            "sensors.seed=3".into(),
        ],
    )
    .unwrap();
    let mut frozen = direct.clone();
    frozen.model = direct.model_params().into_iter().map(Some).collect();
    assert_eq!(c.result, run_case(&frozen, 2.0));
    // Other cells drew other noise: no two cells of the same delay agree.
    assert_ne!(grid.cell(0, 1).result, grid.cell(1, 1).result);
    // A name the preset cannot vary is refused with what it can.
    let bad = RobustnessGridOptions {
        x: "sensors.theta_dot.noise".into(),
        ..opts
    };
    let e = robustness_grid(&base, &bad, &Progress::new(&cancel, &report)).unwrap_err();
    assert!(e.to_string().contains("sensors.theta.noise"), "{e}");
}

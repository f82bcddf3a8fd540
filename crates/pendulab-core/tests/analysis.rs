//! The analyses: contraction test, basin, robustness, disturbance margins, threads, cancel.

mod common;

use common::Quiet;
use pendulab_core::analysis::*;
use pendulab_core::preset::Preset;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn preset(sets: &[&str]) -> Preset {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Preset::load("ecp505-stabilize", &sets).unwrap()
}

const SMALL: ContractionOptions = ContractionOptions {
    k0: 2,
    radii: 4,
    r_max: Some(0.02),
    angles: 16,
};

#[test]
fn stabilise_preset_contracts_on_a_small_radius() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    let r = contraction(&preset(&[]), SMALL, &progress).unwrap();
    let mu = r.mu.unwrap();
    assert!(mu < 1.0, "mu = {mu}");
    assert_eq!(r.rho, Some(0.02));
    for row in &r.rows {
        assert!(row.psi < row.r, "Psi({}) = {:?}", row.r, row.psi);
        assert!(row.psi <= mu * row.r * (1.0 + 1e-12));
        assert_eq!((row.failed, row.failure.clone()), (0, None));
    }
    // The sup is the sup: no sampled point of the ellipse exceeds it.
    let q = [1.0, 0.1];
    let r0 = r.rows[0].r;
    for k in 0..64 {
        let a = k as f64 / 64.0 * std::f64::consts::TAU;
        let eta = [(r0 / q[0]).sqrt() * a.cos(), (r0 / q[1]).sqrt() * a.sin()];
        let e = section_map(&preset(&[]), &eta, 2).unwrap();
        let v = q[0] * e[0] * e[0] + q[1] * e[1] * e[1];
        assert!(v <= r.rows[0].psi * (1.0 + 1e-9), "angle {a}: {v} > Psi");
    }
}

#[test]
fn a_failing_setup_reports_no_contraction() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    // The controller believes the pendulum is a third heavier than it is.
    let r = contraction(&preset(&["model.m2=2.4"]), SMALL, &progress).unwrap();
    assert!(r.rho.is_none(), "rho = {:?}", r.rho);
    assert!(r.mu.is_none_or(|mu| mu >= 1.0), "mu = {:?}", r.mu);
}

#[test]
fn basin_holds_a_neighbourhood_of_the_origin_and_is_symmetric() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    let opts = BasinOptions {
        n_theta: 9,
        n_theta_dot: 7,
        theta_max: 0.8,
        theta_dot_max: 3.0,
        s0: 0.0,
        decisions: 12,
    };
    let g = basin(&preset(&[]), opts, &progress).unwrap();
    assert_eq!(g.cells.len(), 63);
    // The centre and its neighbours converge.
    for (i, j) in [(4, 3), (3, 3), (5, 3), (4, 2), (4, 4)] {
        assert_eq!(
            g.cell(i, j).result.outcome,
            Outcome::Converged,
            "cell {i},{j}"
        );
    }
    // Not everything converges at these ranges: the map has an edge.
    assert!(g.converged_fraction() < 1.0);
    for c in &g.cells {
        let m = g.cell(8 - c.i, 6 - c.j);
        assert_eq!(
            c.result.outcome, m.result.outcome,
            "({}, {}) vs its mirror",
            c.x, c.y
        );
    }
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let quiet = Quiet::new();
            let progress = quiet.progress();
            let opts = BasinOptions {
                n_theta: 5,
                n_theta_dot: 5,
                decisions: 6,
                ..BasinOptions::default()
            };
            let b = basin(&preset(&[]), opts, &progress).unwrap();
            let mc = monte_carlo(
                &preset(&[]),
                &["m2".into(), "lc".into()],
                20.0,
                6,
                7,
                &progress,
            )
            .unwrap();
            (b, mc)
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn cancel_stops_promptly() {
    let cancel = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let report = |d: usize, _n: usize| {
        done.fetch_max(d, Ordering::Relaxed);
        if d >= 5 {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    let progress = Progress {
        cancel: &cancel,
        report: &report,
        slices: None,
        shard: None,
    };
    let opts = BasinOptions {
        n_theta: 30,
        n_theta_dot: 30,
        ..BasinOptions::default()
    };
    let r = basin(&preset(&[]), opts, &progress);
    assert_eq!(r, Err(AnalysisError::Cancelled));
    assert!(
        done.load(Ordering::Relaxed) < 20,
        "{} runs after cancel",
        done.load(Ordering::Relaxed)
    );
}

#[test]
fn zero_error_cell_reproduces_the_nominal_run_exactly() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    let p = preset(&["simulation.duration=5"]);
    let opts = RobustnessGridOptions {
        x: "m2".into(),
        y: "lc".into(),
        span_percent: 30.0,
        n: 3,
    };
    let g = robustness_grid(&p, &opts, &progress).unwrap();
    let centre = g.cell(1, 1);
    assert_eq!((centre.x, centre.y), (0.0, 0.0));
    assert_eq!(centre.result, run_case(&p, 5.0));
    // And the errors are real: the corners differ.
    assert_ne!(g.cell(0, 0).result, centre.result);
    // The controller kept its nominal model while the plant moved.
    let off = perturbed(&p, &["m2"], &[10.0]);
    assert!((off.plant_value("m2").unwrap() - 1.98).abs() < 1e-12);
    assert_eq!(off.model_params()[1], 1.8);
}

#[test]
fn disturbance_margins_grow_to_a_limit() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    let opts = DisturbanceOptions {
        max_magnitude: 2.0,
        magnitudes: 8,
        phases: 2,
        ..DisturbanceOptions::default()
    };
    let m = disturbance(&preset(&["initial.theta=0.0"]), opts, &progress).unwrap();
    assert_eq!(m.len(), 2);
    for margin in &m {
        assert!(margin.max_recovered >= 0.25, "{margin:?}");
        assert!(
            margin.max_recovered < 2.0,
            "some impulse must be too much: {margin:?}"
        );
    }
}

#[test]
fn bad_options_are_refused() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    let bad = ContractionOptions { k0: 0, ..SMALL };
    assert!(matches!(
        contraction(&preset(&[]), bad, &progress),
        Err(AnalysisError::Invalid { .. })
    ));
    let opts = RobustnessGridOptions {
        x: "mass".into(),
        y: "lc".into(),
        span_percent: 10.0,
        n: 3,
    };
    let e = robustness_grid(&preset(&[]), &opts, &progress).unwrap_err();
    assert!(
        e.to_string().contains("mass") && e.to_string().contains("m1"),
        "{e}"
    );
    let open = Preset::load("ecp505-open-loop", &[]).unwrap();
    assert!(basin(&open, BasinOptions::default(), &progress).is_err());
}

fn rule_of(e: AnalysisError) -> (String, String) {
    match e {
        AnalysisError::Invalid { option, rule, .. } => (option, rule),
        other => panic!("{other}"),
    }
}

#[test]
fn options_that_make_no_study_are_refused_with_the_reason() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    let p = preset(&[]);
    let same = RobustnessGridOptions {
        x: "m2".into(),
        y: "m2".into(),
        span_percent: 10.0,
        n: 3,
    };
    let (o, r) = rule_of(robustness_grid(&p, &same, &progress).unwrap_err());
    assert_eq!(o, "y");
    assert!(r.contains("must differ from x"), "{r}");
    let twice = monte_carlo(&p, &["m1".into(), "m1".into()], 10.0, 4, 1, &progress).unwrap_err();
    let (o, r) = rule_of(twice);
    assert_eq!(o, "params");
    assert!(r.contains("named twice"), "{r}");
    let wide = BasinOptions {
        theta_max: 5.0,
        ..BasinOptions::default()
    };
    let (o, r) = rule_of(basin(&p, wide, &progress).unwrap_err());
    assert_eq!(o, "theta_max");
    assert!(r.contains("angle_limit"), "{r}");
    let huge = ContractionOptions {
        r_max: Some(1e308),
        ..SMALL
    };
    let (o, _) = rule_of(contraction(&p, huge, &progress).unwrap_err());
    assert_eq!(o, "r_max");
    // An ellipse that starts beyond the fall angle is refused too.
    let beyond = ContractionOptions {
        r_max: Some(1.5),
        ..SMALL
    };
    let (_, r) = rule_of(contraction(&p, beyond, &progress).unwrap_err());
    assert!(r.contains("fall angle"), "{r}");
    let strong = DisturbanceOptions {
        max_magnitude: 1e308,
        ..DisturbanceOptions::default()
    };
    let (o, _) = rule_of(disturbance(&p, strong, &progress).unwrap_err());
    assert_eq!(o, "max_magnitude");
}

#[test]
fn the_studies_run_on_every_machine_over_its_own_parameters() {
    let quiet = Quiet::new();
    let progress = quiet.progress();
    for m in pendulab_core::machine::MACHINES {
        let p = Preset::load(m.default_preset, &["simulation.duration=4".into()]).unwrap();
        let names = parameters(&p);
        assert_eq!(names, m.params.iter().map(|q| q.name).collect::<Vec<_>>());
        let opts = RobustnessGridOptions {
            x: m.robustness_axes[0].into(),
            y: m.robustness_axes[1].into(),
            span_percent: 5.0,
            n: 3,
        };
        let g = robustness_grid(&p, &opts, &progress).unwrap();
        assert_eq!(g.cells.len(), 9, "{}", m.id);
        assert!(g.x_name.starts_with(m.robustness_axes[0]));
        // The nominal cell is the preset's own run.
        assert_eq!(g.cell(1, 1).result, run_case(&p, 4.0), "{}", m.id);
        // A parameter of another machine is refused, naming this machine's.
        let foreign = RobustnessGridOptions {
            x: if m.id == "ecp505" {
                "mc".into()
            } else {
                "l0".into()
            },
            ..opts.clone()
        };
        let (_, r) = rule_of(robustness_grid(&p, &foreign, &progress).unwrap_err());
        assert!(r.contains(m.id), "{r}");
        let b = basin(
            &p,
            BasinOptions {
                n_theta: 3,
                n_theta_dot: 1,
                theta_max: 0.02,
                theta_dot_max: 0.01,
                decisions: 4,
                ..BasinOptions::default()
            },
            &progress,
        )
        .unwrap();
        assert!(b.x_name.starts_with(m.unactuated()[0].name), "{}", b.x_name);
        assert_eq!(b.cell(1, 0).result.outcome, Outcome::Converged, "{}", m.id);
    }
}

#[test]
fn a_shards_bytes_are_checked_before_anything_is_taken_from_them() {
    let batches = vec![ShardBatch {
        n: 4,
        whole: false,
        cases: vec![(1, vec![7, 8, 9]), (3, vec![1])],
    }];
    let bytes = Sharding::encode(&batches);
    assert_eq!(Sharding::decode(&bytes).unwrap(), batches);
    // A length that claims more than the bytes hold: refused, nothing allocated for it.
    for claim in [1u64 << 32, 1 << 40, u64::MAX] {
        let mut b = bytes.clone();
        b[..8].copy_from_slice(&claim.to_le_bytes());
        assert!(Sharding::decode(&b).is_err(), "{claim}");
        // The inner lists' lengths too: the cases, and a case's bytes.
        let mut b = bytes.clone();
        b[17..25].copy_from_slice(&claim.to_le_bytes());
        assert!(Sharding::decode(&b).is_err(), "cases {claim}");
    }
    // Every truncation and a trailing byte are refused.
    for n in 0..bytes.len() {
        assert!(Sharding::decode(&bytes[..n]).is_err(), "truncated to {n}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(Sharding::decode(&longer).is_err());
    // A batch too large for any study, a case outside its batch or out of order.
    let huge = vec![ShardBatch {
        n: MAX_BATCH_CASES + 1,
        whole: false,
        cases: vec![],
    }];
    assert!(Sharding::decode(&Sharding::encode(&huge)).is_err());
    for cases in [
        vec![(4, vec![])],
        vec![(2, vec![]), (1, vec![])],
        vec![(1, vec![]), (1, vec![])],
    ] {
        let b = Sharding::encode(&[ShardBatch {
            n: 4,
            whole: false,
            cases,
        }]);
        assert!(Sharding::decode(&b).is_err());
    }
    // Merged: a case given twice, or missing, is named; a batch's claimed size does not
    // size an allocation.
    let other = vec![ShardBatch {
        n: 4,
        whole: false,
        cases: vec![(0, vec![]), (2, vec![])],
    }];
    assert_eq!(
        Sharding::merge(&[batches.clone(), other.clone()]).unwrap()[0]
            .cases
            .len(),
        4
    );
    assert!(Sharding::merge(&[batches.clone(), batches.clone()])
        .unwrap_err()
        .contains("in two parts"));
    assert!(Sharding::merge(&[batches])
        .unwrap_err()
        .contains("in no part"));
}

//! The inspector: a decision seen from inside is the decision the run took, its
//! landscape is the optimiser's own cost, and its prediction is the controller's.

mod common;

use common::{load, stabilize_presets};
use pendulab_core::analysis::{inspect_run, InspectOptions, Inspection, WhatHappened};
use pendulab_core::preset::Preset;
use pendulab_core::simulation::Records;

fn look(preset: &Preset, k: u64, grid: Option<usize>) -> (Inspection, WhatHappened) {
    let options = InspectOptions {
        grid,
        ..InspectOptions::default()
    };
    inspect_run(preset, k, &options).unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

#[test]
fn every_stabilize_preset_is_inspected_as_its_run_decided() {
    for name in stabilize_presets() {
        let preset = load(name, &[]);
        let mut records = Records::default();
        preset
            .build()
            .run_until(3.5 * preset.controller.tau_c, &mut records);
        for k in [0u64, 1, 2] {
            let (ins, happened) = look(&preset, k, Some(9));
            let taken = records.section[k as usize].decision.unwrap();
            let d = &ins.decision;
            assert_eq!(d.k, k);
            assert_eq!(d.t, records.section[k as usize].t);
            assert_eq!(d.report.p, taken.p, "{name} decision {k}: the run's p");
            assert_eq!(d.report.cost.to_bits(), taken.cost.to_bits(), "{name}");
            assert_eq!(
                d.iterates.len(),
                taken.evaluations,
                "{name} decision {k}: one iterate per prediction the decision made"
            );
            // The landscape's cost at the answer is the decision's: exactly the cost of
            // its last prediction when the optimiser predicted there; otherwise the
            // decision's cost is its last Gauss-Newton step's estimate, whose error is
            // that of the step's local model.
            if ins.answer_predicted {
                assert!(
                    close(ins.answer_cost, taken.cost, 1e-12),
                    "{name} {k}: {} vs {}",
                    ins.answer_cost,
                    taken.cost
                );
            } else {
                let scale = d.iterates.iter().map(|i| i.cost).fold(0.0, f64::max);
                assert!(
                    (ins.answer_cost - taken.cost).abs() <= 1e-6 * scale + 1e-20,
                    "{name} {k}: free step estimate {} vs {}",
                    taken.cost,
                    ins.answer_cost
                );
            }
            // The interval's measured end and the prediction's error are there.
            let end = happened.end.expect("the interval ends inside the run");
            assert_eq!(end, records.section[k as usize + 1].state);
            assert!(ins.prediction_error(&end).is_finite());
            assert_eq!(happened.samples.first().unwrap().t, d.t);
            assert_eq!(
                happened.samples.last().unwrap().t,
                records.section[k as usize + 1].t
            );
        }
    }
}

#[test]
fn every_iterate_lies_on_the_landscape_and_the_path_ends_on_a_fresh_prediction() {
    let limited = ["plant.force_limit=0.6", "controller.n_params=2"];
    let mut penalised = 0;
    let cases = stabilize_presets()
        .into_iter()
        .map(|n| (n, &[][..]))
        .chain([("ecp505-stabilize", &limited[..])]);
    for (name, sets) in cases {
        let preset = load(name, sets);
        let (ins, _) = look(&preset, 1, Some(5));
        penalised += ins
            .decision
            .iterates
            .iter()
            .filter(|i| i.penalty > 0.0)
            .count();
        // A controller built anew from the preset: the inspection used the decision's
        // own state and settings.
        let fresh = preset.build_controller();
        let nmpc = fresh.nmpc().unwrap();
        let np = ins.n_params;
        let x = &ins.decision.measured;
        for it in &ins.decision.iterates {
            let pred = nmpc.predict(x, &ins.target, &it.p[..np]);
            assert!(
                close(pred.cost, it.cost, 1e-12) && close(pred.penalty, it.penalty, 1e-12),
                "{name}: iterate at {:?} (weight {}): {} / {} vs the landscape's {} / {}",
                it.p,
                it.weight,
                it.cost,
                it.penalty,
                pred.cost,
                pred.penalty
            );
        }
        let end = nmpc.predict(x, &ins.target, &ins.answer()[..np]);
        let last = ins.path.last().unwrap();
        assert_eq!(&last.eta[..], end.eta.as_slice(), "{name}");
        assert_eq!(ins.path.len(), preset.controller.prediction_steps + 1);
        assert!((last.tau - ins.tau_c).abs() < 1e-12);
        if ins.answer_predicted {
            assert_eq!(last.eta, ins.decision.report.predicted_eta, "{name}");
        }
        // The predicted input peaks where the decision says it does.
        let peak = ins.path.iter().map(|n| n.input.abs()).fold(0.0, f64::max);
        assert!(close(peak, end.max_abs_input, 1e-12), "{name}");
    }
    assert!(
        penalised > 0,
        "no iterate met a limit: the penalty went untested"
    );
}

#[test]
fn a_dense_grid_finds_nothing_below_the_answer() {
    for (name, grid) in [
        ("ecp505-stabilize", 256),
        ("reaction-wheel-stabilize", 256),
        ("cart-pole-stabilize", 64),
        ("furuta-stabilize", 64),
        ("double-cart-pole-stabilize", 48),
    ] {
        for k in [0, 3] {
            let (ins, _) = look(&load(name, &[]), k, Some(grid));
            let (at, min) = ins.landscape.min().unwrap();
            assert_eq!(
                ins.landscape.cost.len(),
                grid.pow(ins.landscape.axes.len() as u32)
            );
            // The grid cannot go below the box's minimum; the answer is that minimum to
            // the optimiser's tolerance (a relative step of 1e-4 costs 1e-8 of J).
            assert!(
                min >= ins.answer_cost * (1.0 - 1e-6) - 1e-15,
                "{name} {k}: grid point {:?} costs {min:e} < the answer's {:e}",
                ins.landscape.point(at),
                ins.answer_cost
            );
        }
    }
}

#[test]
fn the_answer_member_is_the_reference_the_run_tracked() {
    let preset = load("ecp505-stabilize", &[]);
    let mut records = Records::default();
    preset.build().run_until(2.0, &mut records);
    let (ins, _) = look(&preset, 2, Some(5));
    let dt = preset.simulation.dt;
    let start = (ins.decision.t / dt).round() as usize;
    let answer = &ins.family[0];
    assert_eq!(answer.moved, None);
    let mut compared = 0;
    for (node, q) in ins.path.iter().zip(&answer.q_a_ref) {
        let steps = node.tau / dt;
        if (steps - steps.round()).abs() < 1e-9 && node.tau < ins.tau_c - 0.5 * dt {
            let sample = records.trajectory[start + steps.round() as usize];
            assert!(
                (sample.reference - q).abs() < 1e-12,
                "{} vs {q}",
                sample.reference
            );
            compared += 1;
        }
    }
    assert!(compared >= 4, "{compared} nodes on the plant's grid");
    // The fan moves each parameter across the box, the others at the answer.
    assert_eq!(ins.family.len(), 1 + ins.n_params * 5);
    let b = ins.p_bound;
    assert_eq!(ins.family[1].p[0], -b);
    assert_eq!(ins.family[5].p[0], b);
    // All start at the measured q_a; the members differ inside the interval.
    for m in &ins.family {
        assert!((m.q_a_ref[0] - ins.decision.measured[0]).abs() < 1e-12);
    }
    let mid = ins.path.len() / 2;
    assert!((ins.family[1].q_a_ref[mid] - ins.family[5].q_a_ref[mid]).abs() > 1e-3);
}

#[test]
fn inspect_refuses_what_it_cannot_show() {
    let preset = load("ecp505-stabilize", &["simulation.duration=2"]);
    let err = inspect_run(&preset, 4, &InspectOptions::default())
        .unwrap_err()
        .to_string();
    assert_eq!(err, "`decision` = 4: the run has 4 decisions (0 to 3)");
    let lqr = load("ecp505-stabilize", &["controller.kind=lqr"]);
    let err = inspect_run(&lqr, 0, &InspectOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("`controller.kind` = lqr: only the NMPC"),
        "{err}"
    );
    for (grid, np) in [(2, 1), (257, 1), (65, 2)] {
        let p = load("ecp505-stabilize", &[&format!("controller.n_params={np}")]);
        let options = InspectOptions {
            grid: Some(grid),
            ..InspectOptions::default()
        };
        let err = inspect_run(&p, 0, &options).unwrap_err().to_string();
        assert!(err.starts_with(&format!("`grid` = {grid}: ")), "{err}");
    }
    let p = load("double-cart-pole-stabilize", &[]);
    let options = InspectOptions {
        slice: [1, 1],
        ..InspectOptions::default()
    };
    let err = inspect_run(&p, 0, &options).unwrap_err().to_string();
    assert_eq!(
        err,
        "`slice` = 2,2: two different parameters between 1 and 4"
    );
}

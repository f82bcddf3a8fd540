//! What a decision costs, counted in predictions (not timed), and what its shortcuts
//! (the linear first iterate, the unpredicted last step, the re-weighted penalty
//! stages, the limit's wall) leave of the answer.

mod common;

use pendulab_core::control::{Controller, NmpcConfig, NmpcControl, Target};
use pendulab_core::machine::MACHINES;
use pendulab_core::model::{state, State};
use pendulab_core::preset::Preset;
use pendulab_core::simulation::Records;

/// Predictions paid by each decision of a preset's whole run.
fn predictions_per_decision(name: &str) -> Vec<usize> {
    let (_, counts) = pendulab_core::analysis::prediction_counts(&Preset::load(name, &[]).unwrap());
    assert!(counts.len() >= 5, "{name}: only {} decisions", counts.len());
    counts
}

fn mean(v: &[usize]) -> f64 {
    v.iter().sum::<usize>() as f64 / v.len() as f64
}

#[test]
fn ecp505_stabilise_averages_at_most_1_3_predictions_per_decision() {
    let counts = predictions_per_decision("ecp505-stabilize");
    assert!(mean(&counts) <= 1.3, "{counts:?}");
    // Once the section has settled the linear first iterate is the answer: one
    // prediction confirms it.
    assert!(counts[5..].iter().all(|&c| c == 1), "{counts:?}");
}

#[test]
fn every_stabilise_decision_is_within_two_predictions_of_the_floor() {
    for m in MACHINES {
        let counts = predictions_per_decision(m.default_preset);
        let worst = counts.iter().copied().max().unwrap();
        assert!(worst <= 3, "{}: {counts:?}", m.default_preset);
    }
    for name in ["ecp505-deadbeat", "ecp505-robust", "ecp505-limit-cycle"] {
        let counts = predictions_per_decision(name);
        assert!(counts.iter().all(|&c| c <= 3), "{name}: {counts:?}");
        assert!(mean(&counts) <= 1.3, "{name}: {counts:?}");
    }
}

#[test]
fn double_cart_pole_decisions_on_the_input_limit_cost_three_predictions() {
    // From theta1 = 0.05 rad the section map grows like e^{5.2} per interval and the
    // 100 N limit binds on the first three decisions: the first iterate minimises a
    // linear model that knows the limit, one solve at the final weight follows, and a
    // limit that barely binds enters the step one-sided (the fourth decision, whose
    // answer leaves it: dead-beat on a Jacobian of condition 2e4).
    let preset = Preset::load("double-cart-pole-stabilize", &[]).unwrap();
    let limit = preset.limits().input;
    let mut sim = preset.build();
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let decisions: Vec<_> = rec.section.iter().filter_map(|s| s.decision).collect();
    for d in &decisions[..3] {
        assert!(
            (d.max_abs_input_pred - limit).abs() <= 1e-3 * limit,
            "the limit must bind: {d:?}"
        );
    }
    let counts: Vec<usize> = decisions.iter().map(|d| d.evaluations).collect();
    assert!(counts.iter().all(|&c| c <= 3), "{counts:?}");
    assert!(mean(&counts) <= 2.5, "{counts:?}");
}

/// The controller a preset builds.
fn controller(name: &str, sets: &[&str]) -> (Preset, Box<dyn NmpcControl>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let preset = Preset::load(name, &sets).unwrap();
    let Controller::Nmpc(ctl) = preset.build_controller() else {
        panic!("{name} is not an NMPC preset")
    };
    (preset, ctl)
}

#[test]
fn the_reported_p_is_a_minimiser_and_its_cost_agrees_with_a_prediction() {
    // A last step taken without a prediction reports the local model's cost: it must
    // agree with a real prediction at that p, and the p must be a minimiser to within
    // the optimiser's tolerance (no neighbour 1e-3 |p| away along any axis is lower).
    for m in MACHINES {
        let (preset, ctl) = controller(m.default_preset, &[]);
        let mut sim = preset.build();
        let mut rec = Records::default();
        sim.run_to_end(&mut rec, |_| true);
        let target = preset.targets()[0];
        let bound = preset.controller.p_bound;
        for s in &rec.section {
            let Some(d) = s.decision else { continue };
            let np = d.n_params;
            let real = ctl.predict(&s.state, &target, &d.p[..np]).cost;
            assert!(
                (real - d.cost).abs() <= 1e-5 * real + 1e-12,
                "{} k = {}: reported {} vs {}",
                m.default_preset,
                s.k,
                d.cost,
                real
            );
            for k in 0..np {
                for sign in [-1.0, 1.0] {
                    let mut q = d.p;
                    q[k] = (q[k] + sign * 1e-3 * d.p[k].abs().max(1e-6)).clamp(-bound, bound);
                    let near = ctl.predict(&s.state, &target, &q[..np]).cost;
                    assert!(
                        real <= near + 1e-9 * real + 1e-15,
                        "{} k = {}: p{k} {sign:+} is lower ({near} < {real})",
                        m.default_preset,
                        s.k
                    );
                }
            }
        }
    }
}

#[test]
fn the_first_iterate_solves_the_linearised_section_map_near_the_target() {
    // Close to the target the section map is nearly linear: the first iterate is then
    // within a small fraction of the answer, and the answer costs one prediction.
    let ctl = common::ecp505_nmpc(NmpcConfig {
        n_params: 2,
        ..NmpcConfig::default()
    });
    for theta in [1e-4, -3e-4, 1e-3] {
        let x = state(&[0.0, 0.0, theta, 0.0]);
        let first = ctl.first_iterate(&x, 0).p;
        let report = ctl.optimize(&x, &Target::ORIGIN, &first[..2]);
        let size = report.p[0].abs().max(report.p[1].abs());
        for k in 0..2 {
            assert!(
                (first[k] - report.p[k]).abs() <= 1e-2 * size,
                "theta {theta}: first {first:?} vs {:?}",
                report.p
            );
        }
        assert_eq!(report.evaluations, 1, "theta {theta}");
        // From zero instead, the optimiser needs more.
        let cold = ctl.optimize(&x, &Target::ORIGIN, &[0.0, 0.0]);
        assert!(cold.evaluations > 1);
        assert!((cold.cost - report.cost).abs() <= 1e-12 + 1e-6 * report.cost);
    }
}

#[test]
fn the_first_iterate_knows_the_input_limit() {
    // Where the limit binds, the least-squares p of the linear model alone asks for
    // far more than the limit (on the double cart-pole p4 = 2.64 against an answer of
    // 0.18); the model's limited minimiser puts the predicted input at the limit.
    let (preset, dcp) = controller("double-cart-pole-stabilize", &[]);
    let first = dcp.first_iterate(&preset.initial, 0);
    assert!(first.on_limit);
    let at = dcp.predict(&preset.initial, &preset.targets()[0], &first.p[..4]);
    let limit = preset.limits().input;
    assert!(
        (at.max_abs_input - limit).abs() <= 0.01 * limit,
        "{} N",
        at.max_abs_input
    );
    let ecp = ecp505_with_a_2_n_limit();
    let mut on_limit = 0;
    for x in limited_states() {
        let first = ecp.first_iterate(&x, 0);
        let at = ecp.predict(&x, &Target::ORIGIN, &first.p[..2]);
        if first.on_limit {
            on_limit += 1;
            // Within 2 %: the input is nonlinear in p, the model linear.
            assert!((at.max_abs_input - 2.0).abs() <= 0.04, "{x:?}: {at:?}");
        } else {
            assert!(at.max_abs_input < 2.0, "{x:?}: {at:?}");
        }
    }
    assert!(
        on_limit >= 4,
        "the model must see the limit on four of these states"
    );
}

/// The ECP 505's NMPC with `np = 2` and a 2 N input limit (10 N nominal).
fn ecp505_with_a_2_n_limit() -> pendulab_core::control::Nmpc<pendulab_core::model::Ecp505> {
    common::ecp505_nmpc(NmpcConfig {
        n_params: 2,
        input_limit: 2.0,
        ..NmpcConfig::default()
    })
}

/// States from which a 2 N input limit binds on the ECP 505.
fn limited_states() -> Vec<State> {
    [
        [0.0, 0.0, 0.12, 0.0],
        [0.0, 0.0, -0.1, -0.2],
        [0.02, 0.1, 0.09, 0.3],
        [-0.05, 0.0, 0.15, 0.0],
        [0.03, -0.2, -0.08, -0.3],
    ]
    .iter()
    .map(|v| state(v))
    .collect()
}

#[test]
fn with_the_input_limit_binding_the_answer_is_the_box_minimum() {
    // The penalty stages (re-weighted without predictions, skipped when the limit
    // barely binds) and the wall learned from trials must still end at the minimum
    // of the whole penalised cost on the box.
    let ctl = ecp505_with_a_2_n_limit();
    let mut binding = 0;
    for x in limited_states() {
        let grid_min = common::box_grid_min_np2(&ctl, &x, 161);
        // The staged solve from the first iterate, and the decision itself (which
        // starts at the final weight when the first iterate lies on a limit).
        let staged = ctl.optimize(&x, &Target::ORIGIN, &ctl.first_iterate(&x, 0).p[..2]);
        for report in [staged, ctl.decision(&x, 0)] {
            assert!(
                report.cost <= grid_min + 1e-9 * (1.0 + grid_min),
                "{x:?}: {} vs grid {grid_min}",
                report.cost
            );
        }
        let at = ctl.predict(&x, &Target::ORIGIN, &staged.p[..2]);
        if at.penalty > 0.0 || staged.max_abs_input_pred >= 2.0 - 1e-6 {
            binding += 1;
        }
    }
    assert!(binding >= 4, "the limit must bind on four of these states");
}

#[test]
fn controllers_with_the_same_settings_share_one_linearisation_and_others_do_not() {
    let (_, a) = controller("ecp505-stabilize", &[]);
    let (_, b) = controller("ecp505-stabilize", &[]);
    let fresh = common::ecp505_nmpc(Preset::load("ecp505-stabilize", &[]).unwrap().nmpc_config());
    assert_eq!(a.linearisation(), b.linearisation());
    // The cached one is what a controller computes for itself.
    assert_eq!(a.linearisation(), NmpcControl::linearisation(&fresh));
    assert!(a.linearisation()[0].is_some());
    // Another model parameter or another tau_c is another section map.
    let (_, heavier) = controller("ecp505-stabilize", &["model.m2=1.9"]);
    assert_ne!(a.linearisation(), heavier.linearisation());
    let (_, slower) = controller("ecp505-stabilize", &["controller.tau_c=0.6"]);
    assert_ne!(a.linearisation(), slower.linearisation());
}

#[test]
fn a_decision_from_a_state_underflowing_to_denormals_stays_at_rest() {
    // A stabilised run decays geometrically: the ECP 505's state is ~1e-310 after 300 s,
    // where the cost underflows to zero and `J'` has no reliable sign. The decision
    // must cost one prediction and keep `p` at the state's scale (it once wandered over
    // the box for 31 predictions, ending at p ~ 1e-10).
    let (_, ctl) = controller("ecp505-stabilize", &[]);
    let x = state(&[-9.2e-314, -6.3e-313, 5.8e-310, -1.35e-309]);
    let d = ctl.decision(&x, 0);
    assert!(d.cost <= 1e-30, "{d:?}");
    assert!(d.p[0].abs() <= 1e-300, "{d:?}");
    assert_eq!(d.evaluations, 1, "{d:?}");
}

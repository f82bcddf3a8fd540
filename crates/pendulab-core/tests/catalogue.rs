//! The catalogue's closed loops, as the notes and the presets' descriptions say they
//! behave (`shared/machines.md`): every `-stabilize` preset balances within its input
//! limit, and the presets that teach a failure fail the way they say.

mod common;

use common::run;
use pendulab_core::machine::MACHINES;
use pendulab_core::simulation::{Records, RunStatus};

/// `|eta(t_k)|` (Euclidean) at each decision instant.
fn eta_norms(rec: &Records, n_eta: usize) -> Vec<f64> {
    rec.section
        .iter()
        .map(|p| {
            p.state.as_slice()[2..2 + n_eta]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

fn max_input(rec: &Records) -> f64 {
    rec.trajectory
        .iter()
        .map(|s| s.input.abs())
        .fold(0.0, f64::max)
}

#[test]
fn every_stabilise_preset_balances_within_ten_decisions_and_its_input_limit() {
    for m in MACHINES {
        let (preset, sim, rec) = run(m.default_preset, &[]);
        let norms = eta_norms(&rec, m.n_eta());
        let first = norms[0];
        assert!(first > 0.0, "{}: starts off the upright", m.id);
        let k = norms.iter().position(|e| *e < 1e-3 * first);
        assert!(
            k.is_some_and(|k| k <= 10),
            "{}: |eta(t_k)| = {:?}",
            m.default_preset,
            &norms[..norms.len().min(12)]
        );
        let limit = preset.limits().input;
        assert!(
            max_input(&rec) <= limit,
            "{}: |u| = {} > {limit}",
            m.id,
            max_input(&rec)
        );
        assert_eq!(sim.status(), RunStatus::Completed, "{}", m.default_preset);
        if let Some(b) = preset.limits().actuated {
            let peak = sim.peaks();
            let reach = match b.kind {
                pendulab_core::simulation::BoundKind::Stroke => peak.actuated,
                pendulab_core::simulation::BoundKind::Speed => rec
                    .trajectory
                    .iter()
                    .map(|s| s.state[1].abs())
                    .fold(0.0, f64::max),
            };
            assert!(reach < b.value, "{}: {} reached", m.id, b.name);
        }
    }
}

#[test]
fn cart_pole_section_shrinks_a_hundred_thousand_fold_in_six_decisions_within_ten_newtons() {
    let (preset, _, rec) = run("cart-pole-stabilize", &[]);
    assert_eq!(preset.controller.n_params, 2);
    assert_eq!(preset.controller.tau_c, 1.3);
    assert_eq!(rec.section[0].state[2], 0.1);
    let e0 = rec.section[0].eta_error_q;
    assert!(
        rec.section[6].eta_error_q < 1e-5 * e0,
        "{:?}",
        rec.section
            .iter()
            .map(|p| p.eta_error_q)
            .collect::<Vec<_>>()
    );
    assert!(max_input(&rec) <= 10.0);
    // The notes' worked example: |eta| 0.1, 9.8e-3, 4.7e-4 at the first decisions, max
    // |x| 0.16 m, max |F| 8 N.
    let norms = eta_norms(&rec, 2);
    assert!((norms[1] / 9.8e-3 - 1.0).abs() < 0.05, "{}", norms[1]);
    let peak_x = rec
        .trajectory
        .iter()
        .map(|s| s.state[0].abs())
        .fold(0.0, f64::max);
    assert!((peak_x - 0.16).abs() < 0.005, "{peak_x}");
    assert!((max_input(&rec) - 8.0).abs() < 0.05, "{}", max_input(&rec));
}

#[test]
fn cart_pole_with_a_short_tau_c_needs_more_than_its_force_limit_and_falls() {
    let (_, sim, rec) = run("cart-pole-short-tau-c", &[]);
    assert!(
        matches!(sim.status(), RunStatus::Fell { .. }),
        "{:?}",
        sim.status()
    );
    assert!(max_input(&rec) >= 10.0 - 1e-9, "saturated");
    // With the limit lifted, the plan asks for tens of newtons (the notes: 86 N).
    let (_, _, free) = run("cart-pole-short-tau-c", &["plant.force_limit=1000"]);
    let need = free.section[0].decision.unwrap().max_abs_input_pred;
    assert!(need > 50.0, "{need}");
}

#[test]
fn double_cart_pole_needs_four_parameters() {
    let (_, sim, rec) = run("double-cart-pole-stabilize", &[]);
    assert_eq!(sim.status(), RunStatus::Completed);
    assert_eq!(rec.section[0].state[2], 0.05);
    let settled = rec.section.iter().take(11).any(|p| p.eta_error_q < 1e-3);
    assert!(settled, "balanced within 10 decisions");
    assert!(max_input(&rec) <= 100.0);
    // np = 2 does not contract: the section grows until the links fall.
    let (_, sim, rec) = run("double-cart-pole-np2", &[]);
    assert!(
        matches!(sim.status(), RunStatus::Fell { .. }),
        "{:?}",
        sim.status()
    );
    let e: Vec<f64> = rec.section.iter().map(|p| p.eta_error_q).collect();
    assert!(e.last().unwrap() > &e[0], "{e:?}");
    // np = 3 contracts, slowly.
    let (_, _, rec) = run("double-cart-pole-np2", &["controller.n_params=3"]);
    let e: Vec<f64> = rec.section.iter().map(|p| p.eta_error_q).collect();
    assert!(e.last().unwrap() < &(1e-2 * e[0]), "{e:?}");
}

#[test]
fn acrobot_balances_from_three_hundredths_but_not_from_a_tenth() {
    let (_, sim, rec) = run("acrobot-stabilize", &[]);
    assert_eq!(sim.status(), RunStatus::Completed);
    assert!(rec.section.last().unwrap().eta_error_q < 1e-6);
    // The notes' example: about 5.7 N m at the first decision.
    assert!((max_input(&rec) - 5.7).abs() < 0.1, "{}", max_input(&rec));
    // The honest failure: the decision saturates at 10 N m and the run does not converge.
    let (preset, sim, rec) = run("acrobot-too-far", &[]);
    assert_eq!(rec.section[0].state[2], 0.1);
    let summary = pendulab_core::simulation::Summary::new(&sim, preset.simulation.tolerance);
    assert!(!summary.converged);
    assert_eq!(summary.status, "fell");
    assert!(
        (max_input(&rec) - 10.0).abs() < 1e-9,
        "saturated: {}",
        max_input(&rec)
    );
    assert!(rec.section[0].decision.unwrap().max_abs_input_pred >= 10.0);
}

#[test]
fn furuta_zoh_compensation_makes_the_prediction_land() {
    let (_, _, with) = run("furuta-stabilize", &[]);
    let (_, _, without) = run("furuta-no-zoh", &[]);
    let e1 = |r: &Records| eta_norms(r, 2)[1];
    // The notes: error after one interval 0.23 without, about 1e-3 with.
    assert!(e1(&with) < 3e-3, "{}", e1(&with));
    assert!((e1(&without) - 0.23).abs() < 0.02, "{}", e1(&without));
    // On the section: two decisions with, many more without.
    let settle = |r: &Records| r.section.iter().position(|p| p.eta_error_q < 1e-3).unwrap();
    assert!(settle(&with) <= 2, "{}", settle(&with));
    assert!(settle(&without) >= 4, "{}", settle(&without));
}

#[test]
fn pendubot_one_parameter_contracts_two_are_dead_beat() {
    let (_, _, two) = run("pendubot-stabilize", &[]);
    let (_, _, one) = run("pendubot-np1", &[]);
    let e = |r: &Records, k: usize| r.section[k].eta_error_q;
    assert!(e(&two, 2) < 1e-5 * e(&two, 0));
    let ratios: Vec<f64> = (1..6).map(|k| e(&one, k) / e(&one, k - 1)).collect();
    assert!(
        ratios.iter().all(|r| *r < 1.0 && *r > 0.05),
        "geometric: {ratios:?}"
    );
    assert!(
        e(&one, 2) > 1e-3 * e(&one, 0),
        "not dead-beat: {}",
        e(&one, 2)
    );
}

#[test]
fn reaction_wheel_speed_builds_up_and_the_body_stays_upright() {
    let (preset, sim, rec) = run("reaction-wheel-speed", &[]);
    assert_eq!(sim.status(), RunStatus::Completed);
    let speeds: Vec<f64> = rec.trajectory.iter().map(|s| s.state[1]).collect();
    let top = speeds.iter().copied().fold(0.0, f64::max);
    assert!(
        top > 290.0 && top < preset.limits().actuated.unwrap().value,
        "{top}"
    );
    // The body swings out within each interval and is upright again at each t_k.
    let lean = rec
        .trajectory
        .iter()
        .map(|s| s.state[2].abs())
        .fold(0.0, f64::max);
    assert!(lean < 0.15, "{lean}");
    assert!(rec.section.iter().all(|p| p.eta_error_q < 0.01));
    // The stabilise preset: the notes' 2.75 rad of wheel travel and 0.18 N m.
    let (_, sim, rec) = run("reaction-wheel-stabilize", &[]);
    assert!(
        (sim.peaks().actuated - 2.75).abs() < 0.05,
        "{}",
        sim.peaks().actuated
    );
    assert!((max_input(&rec) - 0.18).abs() < 0.01);
}

//! Hostile values of every field of every machine, through `--set` as a user gives them:
//! each is refused in one short line naming the field, or accepted and then simulated
//! without a panic, a hang or a non-finite result. Every case runs under a watchdog, so
//! a value that hangs a solver fails the test instead of stalling the suite.

use pendulab_core::machine::MACHINES;
use pendulab_core::preset::Preset;
use pendulab_core::Records;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The values tried on every numeric field.
const HOSTILE: &[&str] = &[
    "0", "-0.0", "5e-324", "-5e-324", "1e-300", "1e300", "-1e300", "1e308", "nan", "inf", "-inf",
    "-1", "1e9", "3",
];

/// The outcome of one case: its refusal, or `None` if it was accepted and simulated.
fn case(preset: &str, set: &[String]) -> Option<String> {
    match Preset::load(preset, set) {
        Err(e) => Some(e.to_string()),
        Ok(p) => {
            let mut p = p;
            p.simulation.duration = p.simulation.duration.min(0.5);
            let mut sim = p.build();
            let mut rec = Records::default();
            sim.run_until(p.start_time + 0.5, &mut rec);
            let s = sim.state();
            assert!(
                sim.status().is_finished() || s.iter().all(|v| v.is_finite()),
                "{preset} {set:?}: non-finite state {s:?} while running"
            );
            assert!(
                rec.trajectory.iter().all(|r| r.input.is_finite()),
                "{preset} {set:?}: a non-finite input was applied"
            );
            None
        }
    }
}

/// Run `f` with a time limit; a hang is a failure naming the case.
fn within<T: Send + 'static>(
    limit: Duration,
    what: String,
    f: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(limit) {
        Ok(v) => v,
        Err(_) => panic!("{what}: no answer within {limit:?} (a hang)"),
    }
}

fn check(preset: &'static str, key: String, value: &str) {
    let set = vec![format!("{key}={value}")];
    let what = format!("{preset} --set {key}={value}");
    let start = Instant::now();
    let refusal = within(Duration::from_secs(20), what.clone(), move || {
        case(preset, &set)
    });
    if let Some(msg) = refusal {
        assert_eq!(msg.lines().count(), 1, "{what}: {msg}");
        assert!(msg.len() <= 200, "{what}: {} characters: {msg}", msg.len());
        let field = key.replace(".0", "[0]");
        assert!(
            msg.contains(&key)
                || msg.contains(&field)
                || msg.contains(key.rsplit('.').next().unwrap()),
            "{what}: the refusal does not name the field: {msg}"
        );
    }
    assert!(start.elapsed() < Duration::from_secs(20), "{what}");
}

#[test]
fn extreme_values_of_every_plant_and_model_parameter_of_every_machine() {
    for m in MACHINES {
        let preset = m.default_preset;
        for p in m.plant_fields() {
            for v in HOSTILE {
                check(preset, format!("plant.{}", p.name), v);
            }
        }
        for p in m.params {
            for v in ["0", "5e-324", "1e300", "nan", "-1"] {
                check(preset, format!("model.{}", p.name), v);
            }
        }
    }
}

#[test]
fn extreme_lqr_weights_are_refused_naming_the_weight_or_balance_the_machine() {
    for m in MACHINES {
        let preset = m.default_preset;
        for v in HOSTILE.iter().chain(&["1e-12", "1e-30", "1e-9"]) {
            let key = "controller.lqr_r".to_string();
            let set = vec!["controller.kind=lqr".to_string(), format!("{key}={v}")];
            let what = format!("{preset} lqr_r={v}");
            let refusal = within(Duration::from_secs(20), what.clone(), move || {
                case(preset, &set)
            });
            if let Some(msg) = refusal {
                assert!(
                    msg.contains("controller.lqr_r"),
                    "{what}: blames another field: {msg}"
                );
                assert!(
                    msg.len() <= 200 && msg.lines().count() == 1,
                    "{what}: {msg}"
                );
            }
        }
        let n = 2 * m.dof();
        for v in ["0", "5e-324", "1e300", "1e9", "nan"] {
            let q = vec![v; n].join(",");
            let set = vec![
                "controller.kind=lqr".to_string(),
                format!("controller.lqr_q=[{q}]"),
            ];
            let what = format!("{preset} lqr_q=[{q}]");
            let refusal = within(Duration::from_secs(20), what.clone(), move || {
                case(preset, &set)
            });
            if let Some(msg) = refusal {
                assert!(
                    msg.contains("controller.lqr_q"),
                    "{what}: blames another field: {msg}"
                );
                assert!(
                    msg.len() <= 200 && msg.lines().count() == 1,
                    "{what}: {msg}"
                );
            }
        }
    }
}

#[test]
fn the_reported_hangs_are_refused_at_once_naming_the_input_weight() {
    for (preset, r) in [
        ("ecp505-stabilize", "1e-300"),
        ("double-cart-pole-stabilize", "5e-324"),
        ("furuta-stabilize", "5e-324"),
        ("pendubot-stabilize", "5e-324"),
    ] {
        let set = vec![
            "controller.kind=lqr".to_string(),
            format!("controller.lqr_r={r}"),
        ];
        let what = format!("{preset} lqr_r={r}");
        let start = Instant::now();
        let e = within(Duration::from_secs(10), what.clone(), move || {
            Preset::load(preset, &set)
                .map(|_| ())
                .unwrap_err()
                .to_string()
        });
        assert!(
            start.elapsed() < Duration::from_secs(2),
            "{what}: {:?}",
            start.elapsed()
        );
        assert!(e.contains("controller.lqr_r"), "{what}: {e}");
        assert!(!e.contains("controller.lqr_q"), "{what}: {e}");
        assert!(e.len() <= 200, "{what}: {e}");
    }
}

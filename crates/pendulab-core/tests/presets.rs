//! Presets: shipped ones load, overrides apply, every bad input names field, value and rule.

use pendulab_core::preset::{ControllerKind, Preset, PresetError, SHIPPED};

#[test]
fn every_shipped_preset_loads_validates_and_round_trips() {
    assert!(SHIPPED.len() >= 6);
    for name in [
        "ecp505-stabilize",
        "ecp505-deadbeat",
        "ecp505-robust",
        "ecp505-disturbance",
        "ecp505-limit-cycle",
        "ecp505-open-loop",
    ] {
        let p = Preset::load(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!p.description.is_empty(), "{name} needs a description");
        let again = Preset::from_toml(&p.to_toml(), "round trip", &[]).unwrap();
        assert_eq!(p, again, "{name} survives Save and Open");
    }
    let open = Preset::load("ecp505-open-loop", &[]).unwrap();
    assert_eq!(open.controller.kind, ControllerKind::None);
}

#[test]
fn overrides_set_any_field_by_dotted_path() {
    let p = Preset::load(
        "ecp505-stabilize",
        &[
            "plant.m2=1.7".into(),
            "controller.tau_c=0.4".into(),
            "initial.theta=0.2".into(),
            "controller.kind=none".into(),
            "model.lc=-0.02".into(),
            "controller.targets.0.eta_f=[0.0, 0.1]".into(),
            "disturbance.0.kind=impulse".into(),
            "disturbance.0.magnitude=0.3".into(),
        ],
    )
    .unwrap();
    assert_eq!(p.plant_value("m2"), Some(1.7));
    assert_eq!(p.controller.tau_c, 0.4);
    assert_eq!(p.initial_value("theta"), Some(0.2));
    assert_eq!(p.controller.kind, ControllerKind::None);
    assert_eq!(p.model[3], Some(-0.02));
    assert_eq!(p.model_params()[3], -0.02);
    assert_eq!(p.plant_params()[3], -0.03);
    assert_eq!(p.controller.targets[0].eta_f[..2], [0.0, 0.1]);
    assert_eq!(p.disturbances[0].magnitude, 0.3);
}

fn invalid(sets: &[&str]) -> PresetError {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Preset::load("ecp505-stabilize", &sets).expect_err("must be refused")
}

#[test]
fn bad_values_name_the_field_the_value_and_the_rule() {
    for (set, field, value, rule) in [
        ("plant.m1=-0.2", "plant.m1", "-0.2", "mass"),
        ("plant.m2=0", "plant.m2", "0", "mass"),
        ("plant.j1=-1e-3", "plant.j1", "-0.001", "inertia"),
        ("model.j2=0", "model.j2", "0", "inertia"),
        (
            "controller.tau_c=0.002",
            "controller.tau_c",
            "0.002",
            "two plant steps",
        ),
        (
            "controller.tau_c=0.5005",
            "controller.tau_c",
            "0.5005",
            "whole number",
        ),
        ("simulation.dt=0", "simulation.dt", "0", "(0, 0.05]"),
        (
            "simulation.dt=-0.001",
            "simulation.dt",
            "-0.001",
            "(0, 0.05]",
        ),
        (
            "controller.q=[1.0, -0.1]",
            "controller.q[1]",
            "-0.1",
            "positive definite",
        ),
        (
            "controller.n_params=0",
            "controller.n_params",
            "0",
            "between 1 and 4",
        ),
        (
            "controller.n_params=5",
            "controller.n_params",
            "5",
            "between 1 and 4",
        ),
        ("plant.lc=nan", "plant.lc", "NaN", "finite"),
        ("initial.theta=inf", "initial.theta", "inf", "finite"),
        ("initial.s=0.2", "initial.s", "0.2", "travel"),
        (
            "controller.family=\"spline\"",
            "controller.family",
            "spline",
            "unknown trajectory family",
        ),
        (
            "controller.targets=[]",
            "controller.targets",
            "[]",
            "at least one",
        ),
    ] {
        match invalid(&[set]) {
            PresetError::Invalid {
                field: f,
                value: v,
                rule: r,
            } => {
                assert_eq!(f, field, "{set}");
                assert!(v.contains(value), "{set}: value {v}");
                assert!(r.contains(rule), "{set}: rule {r}");
            }
            other => panic!("{set}: {other}"),
        }
    }
}

#[test]
fn unknown_and_mistyped_fields_are_named_with_their_path() {
    match invalid(&["plant.m3=1.0"]) {
        PresetError::Field { field, message, .. } => {
            assert_eq!(field, "plant.m3");
            assert!(
                message.contains("unknown field of machine `ecp505`") && message.contains("m1, m2"),
                "{message}"
            );
        }
        other => panic!("{other}"),
    }
    match invalid(&["plant.m1=heavy"]) {
        PresetError::Field { field, message, .. } => {
            assert_eq!(field, "plant.m1");
            assert!(message.contains("expected a number"), "{message}");
        }
        other => panic!("{other}"),
    }
    assert!(matches!(
        invalid(&["no-equals-sign"]),
        PresetError::Override { .. }
    ));
    assert!(matches!(
        invalid(&["disturbance.5.magnitude=1"]),
        PresetError::Override { .. }
    ));
}

#[test]
fn errors_in_a_file_give_its_line() {
    let text = "name = \"x\"\n[plant]\nm1 = 0.2\nmass = 3\n";
    match Preset::from_toml(text, "bad.toml", &[]).unwrap_err() {
        PresetError::Field {
            source_name,
            field,
            line,
            ..
        } => {
            assert_eq!(source_name, "bad.toml");
            assert_eq!(field, "plant.mass");
            assert_eq!(line, Some(4));
        }
        other => panic!("{other}"),
    }
    let syntax = Preset::from_toml("name = \"x\"\n[plant\n", "broken.toml", &[]).unwrap_err();
    assert!(matches!(syntax, PresetError::Syntax { .. }));
    assert!(syntax.to_string().starts_with("broken.toml:2:"), "{syntax}");
    assert_eq!(syntax.to_string().lines().count(), 1, "{syntax}");
}

#[test]
fn unknown_preset_lists_the_shipped_ones() {
    let e = Preset::load("ecp505-nope", &[]).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("ecp505-nope") && text.contains("ecp505-stabilize"),
        "{text}"
    );
}

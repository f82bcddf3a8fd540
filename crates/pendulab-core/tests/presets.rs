//! Presets: shipped ones load, overrides apply, every bad input names field, value and rule.

use pendulab_core::preset::{ControllerKind, Preset, PresetError, SHIPPED};

#[test]
fn every_shipped_preset_loads_validates_and_round_trips() {
    assert!(SHIPPED.len() >= 18);
    // Every machine has its default preset and at least one that teaches something.
    for m in pendulab_core::machine::MACHINES {
        let own = SHIPPED
            .iter()
            .filter(|p| Preset::load(p.name, &[]).unwrap().machine.id == m.id)
            .count();
        assert!(own >= 2, "{}: {own} presets", m.id);
        assert_eq!(
            Preset::load(m.default_preset, &[]).unwrap().machine.id,
            m.id
        );
    }
    for name in SHIPPED.iter().map(|p| p.name) {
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
fn unknown_preset_suggests_the_nearest_shipped_ones() {
    let e = Preset::load("ecp505-nope", &[]).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("ecp505-nope") && text.contains("ecp505-") && text.contains("did you mean"),
        "{text}"
    );
    assert!(
        text.contains("`pendulab presets`") && text.len() <= 200,
        "{text}"
    );
}

fn refused(name: &str, sets: &[&str]) -> (String, String, String) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match Preset::load(name, &sets).expect_err("must be refused") {
        PresetError::Invalid { field, value, rule } => (field, value, rule),
        other => panic!("{sets:?}: {other}"),
    }
}

#[test]
fn values_that_would_overflow_are_refused_with_their_range() {
    // Each of these used to be accepted and wrote NaN costs or infinities.
    for (set, field) in [
        ("plant.m1=1e308", "plant.m1"),
        ("model.m1=1e308", "model.m1"),
        ("plant.friction_theta=1e9", "plant.friction_theta"),
        ("initial.theta_dot=1e308", "initial.theta_dot"),
        (
            "controller.targets.0.eta_f=[0.0, 1e308]",
            "controller.targets[0].eta_f[1]",
        ),
        (
            "controller.targets.0.xi_f=[0.0, 1e308]",
            "controller.targets[0].xi_f[1]",
        ),
        ("controller.p_bound=1e308", "controller.p_bound"),
        ("controller.q=[1e308, 1.0]", "controller.q[0]"),
        ("controller.kp=1e308", "controller.kp"),
        ("plant.force_limit=1e308", "plant.force_limit"),
        ("controller.tau_c=1e6", "controller.tau_c"),
    ] {
        let (f, v, rule) = refused("ecp505-stabilize", &[set]);
        assert_eq!(f, field, "{set}");
        assert!(
            v.contains("e308") || v.contains("1000000000") || v.contains("1000000"),
            "{set}: {v}"
        );
        assert!(
            rule.contains('[') || rule.contains('('),
            "{set}: the rule gives the range: {rule}"
        );
    }
    let (f, _, rule) = refused(
        "ecp505-stabilize",
        &[
            "disturbance.0.kind=sensor_noise",
            "disturbance.0.magnitude=1e300",
        ],
    );
    assert_eq!(f, "disturbance[0].magnitude");
    assert!(rule.contains("[0, 10]"), "{rule}");
    let (f, _, rule) = refused(
        "ecp505-stabilize",
        &[
            "disturbance.0.kind=sensor_noise",
            "disturbance.0.std=[0.0, 0.0, 1e300, 0.0]",
        ],
    );
    assert_eq!(f, "disturbance[0].std[2]");
    assert!(rule.contains("[0, 10]"), "{rule}");
}

#[test]
fn a_standard_deviation_on_anything_but_sensor_noise_is_refused() {
    let (f, _, rule) = refused(
        "ecp505-stabilize",
        &[
            "disturbance.0.kind=impulse",
            "disturbance.0.magnitude=0.1",
            "disturbance.0.std=[0.1, 0.1, 0.1, 0.1]",
        ],
    );
    assert_eq!(f, "disturbance[0].std");
    assert!(rule.contains("only a sensor_noise"), "{rule}");
    // Sensor noise needs one entry per state entry of its machine.
    let (f, _, rule) = refused(
        "double-cart-pole-stabilize",
        &[
            "disturbance.0.kind=sensor_noise",
            "disturbance.0.std=[0.1, 0.1, 0.1, 0.1]",
        ],
    );
    assert_eq!(f, "disturbance[0].std");
    assert!(rule.contains("6 entries"), "{rule}");
}

#[test]
fn fields_follow_the_machine() {
    // The cart-pole's fields are its own; the ECP 505's are not.
    let p = Preset::load(
        "cart-pole-stabilize",
        &["plant.mp=0.2".into(), "initial.x=0.5".into()],
    )
    .unwrap();
    assert_eq!(p.plant_value("mp"), Some(0.2));
    assert_eq!(p.initial_value("x"), Some(0.5));
    match Preset::load("cart-pole-stabilize", &["plant.m1=0.2".into()]).unwrap_err() {
        PresetError::Field { field, message, .. } => {
            assert_eq!(field, "plant.m1");
            assert!(
                message.contains("cart-pole") && message.contains("mc, mp, l"),
                "{message}"
            );
        }
        other => panic!("{other}"),
    }
    match Preset::load("ecp505-stabilize", &["initial.x=0.1".into()]).unwrap_err() {
        PresetError::Field { field, message, .. } => {
            assert_eq!(field, "initial.x");
            assert!(message.contains("s, s_dot, theta, theta_dot"), "{message}");
        }
        other => panic!("{other}"),
    }
    match Preset::load("ecp505-stabilize", &["plant.machine=segway".into()]).unwrap_err() {
        PresetError::Field { field, message, .. } => {
            assert_eq!(field, "plant.machine");
            assert!(
                message.contains("cart-pole") && message.contains("pendubot"),
                "{message}"
            );
        }
        other => panic!("{other}"),
    }
    // Switching machine on the command line: the rest of [plant] must then fit it.
    let p = Preset::load("ecp505-open-loop", &["plant.machine=cart-pole".into()]);
    assert!(p.is_ok(), "{p:?}");
    // eta_f and Q follow the number of unactuated coordinates.
    let (f, _, rule) = refused(
        "double-cart-pole-stabilize",
        &["controller.targets=[{ xi_f = [0.0, 0.0], eta_f = [0.0, 0.0] }]"],
    );
    assert_eq!(f, "controller.targets[0].eta_f");
    assert!(
        rule.contains("4 entries") && rule.contains("theta2_dot"),
        "{rule}"
    );
    let (f, _, rule) = refused(
        "double-cart-pole-stabilize",
        &["controller.q=[1.0, 0.1, 1.0]"],
    );
    assert_eq!(f, "controller.q");
    assert!(rule.contains("two weights"), "{rule}");
    let p = Preset::load(
        "double-cart-pole-stabilize",
        &["controller.q=[1.0, 0.1, 2.0, 0.2]".into()],
    )
    .unwrap();
    assert_eq!(p.eta_q(), [1.0, 0.1, 2.0, 0.2]);
    let p = Preset::load(
        "double-cart-pole-stabilize",
        &["controller.q=[1.0, 0.1]".into()],
    )
    .unwrap();
    assert_eq!(p.eta_q(), [1.0, 0.1, 1.0, 0.1]);
    // Parameters that make no physical machine are refused by the machine's own rule.
    let (f, _, rule) = refused("acrobot-stabilize", &["plant.i1=0.1"]);
    assert_eq!(f, "plant");
    assert!(rule.contains("i1") && rule.contains("m1 lc1^2"), "{rule}");
}

#[test]
fn preset_files_must_be_small_regular_files() {
    let e = Preset::load("/dev/zero", &[]).unwrap_err();
    assert!(matches!(e, PresetError::File { .. }), "{e}");
    assert!(e.to_string().contains("not a regular file"), "{e}");
    let dir = std::env::temp_dir().join(format!("pendulab-big-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("big.toml");
    std::fs::write(&big, vec![b'#'; (1 << 20) + 1]).unwrap();
    let e = Preset::load(big.to_str().unwrap(), &[]).unwrap_err();
    assert!(e.to_string().contains("larger than a preset can be"), "{e}");
    let e = Preset::load(dir.to_str().unwrap(), &[]).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn syntax_errors_are_one_line_with_file_line_and_column() {
    let e = Preset::from_toml("name = \"x\"\n[plant]\nm1 = = 2\n", "bad.toml", &[]).unwrap_err();
    let text = e.to_string();
    assert!(text.starts_with("bad.toml:3:"), "{text}");
    assert_eq!(text.lines().count(), 1, "{text}");
    let PresetError::Syntax { line, column, .. } = e else {
        panic!("{e}")
    };
    assert_eq!(line, 3);
    assert!(column > 1);
}

/// A preset on every machine where setting `s` is read.
fn reading(s: &pendulab_core::preset::settings::Setting) -> Vec<Preset> {
    use pendulab_core::preset::settings::Uses;
    let kind = match s.uses {
        Uses::Lqr => Some("controller.kind=lqr"),
        Uses::SwingUp => Some("controller.kind=swing-up"),
        _ => None,
    };
    pendulab_core::machine::MACHINES
        .iter()
        .filter(|m| s.uses != Uses::SwingUp || m.can_swing_up())
        .map(|m| {
            let mut sets: Vec<String> = kind.iter().map(|k| k.to_string()).collect();
            if s.uses == Uses::Sensing {
                // Every table present, every position measured (the default estimator's need).
                let names = m.state_names();
                for j in 0..m.dof() {
                    sets.push(format!("sensors.{}.noise=0", names[2 * j]));
                }
                sets.extend(["actuator.lag=0".into(), "estimator.cutoff=50".into()]);
            }
            let p = Preset::load(m.default_preset, &sets).unwrap();
            assert!(s.uses.applies(&p), "{} on {}", s.key, m.id);
            p
        })
        .collect()
}

#[test]
fn validation_refuses_just_outside_every_described_range_and_names_the_key() {
    use pendulab_core::preset::settings::{Domain, SETTINGS};
    let mut checked = 0;
    for s in SETTINGS {
        let (lo, lo_open, hi, whole) = match s.domain {
            Domain::Number { lo, lo_open, hi } => (lo, lo_open, hi, false),
            Domain::Numbers {
                lo, lo_open, hi, ..
            } => (lo, lo_open, hi, false),
            Domain::Whole { lo, hi } => (lo as f64, false, hi as f64, true),
            _ => continue,
        };
        let list = matches!(s.domain, Domain::Numbers { .. });
        for base in reading(s) {
            let n = match s.key {
                "controller.q" => base.controller.q.len(),
                _ => 2 * base.machine.dof(),
            };
            let mut outside = Vec::new();
            if hi < 1e300 && (!whole || hi < u64::MAX as f64) {
                outside.push(if whole { hi + 1.0 } else { hi * 1.5 + 1.0 });
            }
            if lo_open {
                outside.push(lo);
            } else if lo > 0.0 || !whole {
                outside.push(if whole { lo - 1.0 } else { lo - 1.0 - lo.abs() });
            }
            for v in outside {
                if whole && v < 0.0 {
                    continue;
                }
                let value = if whole {
                    format!("{}", v as u64)
                } else {
                    format!("{v:?}")
                };
                let value = if list {
                    let mut entries = vec!["1.0".to_string(); n];
                    entries[0] = value;
                    format!("[{}]", entries.join(","))
                } else {
                    value
                };
                let set = format!("{}={value}", s.key);
                let p = base.to_toml();
                match Preset::from_toml(&p, "range test", std::slice::from_ref(&set)) {
                    Err(PresetError::Invalid { field, rule, .. }) => {
                        let want = if list {
                            format!("{}[0]", s.key)
                        } else {
                            s.key.to_string()
                        };
                        assert_eq!(field, want, "{set} on {}: {rule}", base.machine.id);
                    }
                    // A whole number too large for its field is refused as a type error.
                    Err(PresetError::Field { field, .. }) if whole => {
                        assert_eq!(field, s.key, "{set}")
                    }
                    other => panic!("{set} on {}: {other:?}", base.machine.id),
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked} refusals checked");
}

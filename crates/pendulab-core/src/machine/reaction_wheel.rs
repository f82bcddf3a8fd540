//! The reaction-wheel pendulum (nominal values in the range of the 1-D Cubli).

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
use super::draw::{along, torque_arc, DrawInput, Role, Scene, Shape, View};
use super::{
    ActuatedLimit, Builders, CoordKind, Coordinate, FromParams, Input, MachineSpec, Param,
    SwingDefaults,
};
use crate::model::ReactionWheel;

impl FromParams for ReactionWheel {
    fn from_params(values: &[f64]) -> Self {
        ReactionWheel::from_values(values)
    }
}

/// The reaction-wheel pendulum.
pub const SPEC: MachineSpec = MachineSpec {
    id: "reaction-wheel",
    order: 3,
    name: "reaction-wheel pendulum",
    about: "A pendulum body on a pivot (phi, unactuated) carrying a wheel spun by a motor on the body; psi is the wheel's angle relative to the body (actuated, cyclic: only its speed matters).",
    source: "pendulab's nominal values in the range of the one-dimensional Cubli prototype (Gajamohan et al., IROS 2012); not maker figures.",
    coordinates: &[
        Coordinate {
            name: "psi",
            label: "wheel",
            kind: CoordKind::Angle,
            cyclic: true,
        },
        Coordinate {
            name: "phi",
            label: "body",
            kind: CoordKind::Angle,
            cyclic: false,
        },
    ],
    input: Input {
        name: "torque",
        symbol: "tau",
        unit: "N m",
    },
    push_column: "disturbance_torque",
    params: &[
        Param::mass("mb", 0.419, "Body mass."),
        Param::mass("mw", 0.204, "Wheel mass."),
        Param::length("l", 0.085, "Pivot to the wheel's axis."),
        Param::length("lb", 0.075, "Pivot to the body's centre of mass."),
        Param::inertia("jb", 3.34e-3, "Body inertia about the pivot."),
        Param::inertia("jw", 0.57e-3, "Wheel inertia about its axis."),
        Param::friction("friction_body", "N m s", 1.02e-3, "Viscous friction on the pivot."),
        Param::friction("friction_wheel", "N m s", 0.05e-3, "Viscous friction on the wheel's bearing."),
        Param::gravity(9.81),
    ],
    actuated_limit: ActuatedLimit::Speed(Param::new(
        "speed_limit",
        "rad/s",
        400.0,
        (0.0, true, 1e5),
        "Largest wheel speed |psi'| of the motor: reaching it ends the run.",
    )),
    input_limit: Param::new(
        "torque_limit",
        "N m",
        0.25,
        (0.0, true, 1e5),
        "Largest motor torque: tau is saturated there.",
    ),
    angle_limit: Param::angle_limit(1.0),
    #[cfg(feature = "std")]
    check: |v| {
        let p = ReactionWheel::from_values(v);
        if p.jb < p.mb * p.lb * p.lb {
            return Err(format!(
                "jb = {} is below mb lb^2 = {}: the body's inertia about the pivot includes its mass at lb",
                p.jb,
                p.mb * p.lb * p.lb
            ));
        }
        Ok(())
    },
    builders: Builders::of::<ReactionWheel>(),
    #[cfg(feature = "std")]
    draw,
    default_preset: "reaction-wheel-stabilize",
    robustness_axes: ["mw", "jb"],
    push_scale: 0.05,
    swing_up: Some(SwingDefaults { gain: 5.0, accel: 200.0, kp: 0.0, kd: 0.2, catch_region: 0.5, actuated: crate::control::CatchActuated::Return }),
};

#[cfg(feature = "std")]
fn draw(d: &DrawInput<'_>) -> Scene {
    let p = ReactionWheel::from_values(d.params);
    let (psi, phi) = (d.x[0], d.x[2]);
    let rw = (2.0 * p.jw / p.mw).sqrt().clamp(0.2 * p.l, 2.0 * p.l);
    let o = [0.0, 0.0];
    let axis = along(o, phi, p.l);
    let s = p.l + rw;
    let mut shapes = vec![Shape::Polygon {
        points: vec![
            [-0.15 * s, -0.05 * s],
            [0.15 * s, -0.05 * s],
            [0.3 * s, -0.25 * s],
            [-0.3 * s, -0.25 * s],
        ],
        role: Role::Frame,
    }];
    shapes.push(Shape::Line {
        a: along(o, phi, -0.1 * p.l),
        b: axis,
        width: 0.25 * rw,
        role: Role::Link,
    });
    shapes.push(Shape::Circle {
        c: along(o, phi, p.lb),
        r: 0.12 * rw,
        filled: true,
        role: Role::Weight,
    });
    shapes.push(Shape::Circle {
        c: axis,
        r: rw,
        filled: false,
        role: Role::Actuated,
    });
    for k in 0..4 {
        let a = phi + psi + k as f64 * core::f64::consts::FRAC_PI_2;
        shapes.push(Shape::Line {
            a: axis,
            b: along(axis, a, rw),
            width: 0.06 * rw,
            role: Role::Body,
        });
    }
    if let Some(r) = d.reference {
        shapes.push(Shape::Line {
            a: axis,
            b: along(axis, phi + r, rw * 1.1),
            width: 0.03 * rw,
            role: Role::Reference,
        });
    }
    shapes.push(Shape::Circle {
        c: o,
        r: 0.06 * s,
        filled: true,
        role: Role::Joint,
    });
    if let Some(arc) = torque_arc(d, axis, rw * 1.25) {
        shapes.push(arc);
    }
    shapes.push(Shape::Text {
        at: [
            along(o, phi, 0.5 * p.l)[0] + 0.12 * s,
            along(o, phi, 0.5 * p.l)[1],
        ],
        text: "body, phi (unactuated)".into(),
        role: Role::Label,
    });
    shapes.push(Shape::Text {
        at: [axis[0] + rw * 0.8, axis[1] - rw * 1.25],
        text: "wheel, psi (actuated by tau)".into(),
        role: Role::Label,
    });
    let limit = d.limits.actuated.map_or(1.0, |b| b.value);
    let frac = (d.x[1] / limit).clamp(-1.0, 1.0);
    let gauge = vec![
        Shape::Line {
            a: [-1.0, 0.0],
            b: [1.0, 0.0],
            width: 0.12,
            role: Role::Track,
        },
        Shape::Line {
            a: [0.0, 0.0],
            b: [frac, 0.0],
            width: 0.12,
            role: if frac.abs() > 0.9 {
                Role::InputAtLimit
            } else {
                Role::Actuated
            },
        },
        Shape::Line {
            a: [-1.0, -0.15],
            b: [-1.0, 0.15],
            width: 0.03,
            role: Role::Limit,
        },
        Shape::Line {
            a: [1.0, -0.15],
            b: [1.0, 0.15],
            width: 0.03,
            role: Role::Limit,
        },
        Shape::Text {
            at: [-1.0, -0.35],
            text: format!("psi' = {:+.1} of +-{limit} rad/s", d.x[1]),
            role: Role::Label,
        },
    ];
    let e = 1.45 * s;
    Scene {
        views: vec![
            View {
                title: "",
                extent: [-e, -0.3 * s, e, 1.35 * s],
                shapes,
            },
            View {
                title: "wheel speed",
                extent: [-1.1, -0.5, 1.1, 0.3],
                shapes: gauge,
            },
        ],
        grab: along(axis, phi, rw),
    }
}

//! The Furuta (rotary) pendulum, Quanser QUBE-Servo 2.

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
use super::draw::{DrawInput, Role, Scene, Shape, View};
use super::{
    ActuatedLimit, Builders, CoordKind, Coordinate, FromParams, Input, MachineSpec, Param,
    SwingDefaults,
};
use crate::model::Furuta;

impl FromParams for Furuta {
    fn from_params(values: &[f64]) -> Self {
        Furuta::from_values(values)
    }
}

/// The Furuta pendulum.
pub const SPEC: MachineSpec = MachineSpec {
    id: "furuta",
    order: 4,
    name: "Furuta pendulum",
    about: "A horizontal arm driven by a motor (theta, torque tau) with a pendulum (alpha, unactuated) hinged at its tip, swinging in the plane perpendicular to the arm.",
    source: "Quanser QUBE-Servo 2 (arm 95 g, 85 mm; pendulum 24 g, 129 mm); torque limit 0.05 N m is the stall torque at 10 V, back-EMF ignored; the Ja sin^2 term Quanser's workbook drops is kept.",
    coordinates: &[
        Coordinate {
            name: "theta",
            label: "arm",
            kind: CoordKind::Angle,
            cyclic: false,
        },
        Coordinate {
            name: "alpha",
            label: "pendulum",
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
        Param::mass("mr", 0.095, "Arm mass (inertia mr lr^2 / 12 about the motor axis)."),
        Param::length("lr", 0.085, "Arm length."),
        Param::mass("mp", 0.024, "Pendulum mass."),
        Param::length("lp", 0.129, "Pendulum length (centre of mass at half length)."),
        Param::friction("friction_arm", "N m s", 0.0015, "Viscous friction on the arm."),
        Param::friction("friction_pendulum", "N m s", 0.0005, "Viscous friction on the pendulum's hinge."),
        Param::gravity(9.81),
    ],
    actuated_limit: ActuatedLimit::None,
    input_limit: Param::new(
        "torque_limit",
        "N m",
        0.05,
        (0.0, true, 1e5),
        "Largest motor torque: tau is saturated there.",
    ),
    angle_limit: Param::angle_limit(1.0),
    #[cfg(feature = "std")]
    check: |_| Ok(()),
    builders: Builders::of::<Furuta>(),
    #[cfg(feature = "std")]
    draw,
    default_preset: "furuta-stabilize",
    robustness_axes: ["mp", "lp"],
    push_scale: 0.005,
    swing_up: Some(SwingDefaults { gain: 5.0, accel: 1000.0, kp: 0.0, kd: 0.0, catch_region: 0.5, actuated: crate::control::CatchActuated::HoldWhereCaught }),
};

#[cfg(feature = "std")]
/// Oblique projection of `(x, y, z)` (z up): seen from 30 degrees in azimuth, 20 up.
fn project(p: [f64; 3]) -> [f64; 2] {
    let (sa, ca) = (30f64.to_radians()).sin_cos();
    let (se, ce) = (20f64.to_radians()).sin_cos();
    let depth = p[0] * sa + p[1] * ca;
    [p[0] * ca - p[1] * sa, p[2] * ce + depth * se]
}

#[cfg(feature = "std")]
fn draw(d: &DrawInput<'_>) -> Scene {
    let p = Furuta::from_values(d.params);
    let (theta, alpha) = (d.x[0], d.x[2]);
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    let tip = [p.lr() * ct, p.lr() * st, 0.0];
    let tangent = [-st, ct, 0.0];
    let bob = [
        tip[0] + p.lp() * sa * tangent[0],
        tip[1] + p.lp() * sa * tangent[1],
        p.lp() * ca,
    ];
    let r = p.lr() + p.lp();
    let base_h = 0.6 * p.lp();
    let mut shapes = Vec::new();
    // The motor housing under the arm, and the arm's sweep circle.
    shapes.push(Shape::Polygon {
        points: [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
            .iter()
            .map(|c| project([c[0] * r, c[1] * r, -base_h]))
            .collect(),
        role: Role::Frame,
    });
    shapes.push(Shape::Line {
        a: project([0.0, 0.0, -base_h]),
        b: project([0.0, 0.0, 0.0]),
        width: 0.12 * p.lr(),
        role: Role::Frame,
    });
    let ring: Vec<[f64; 2]> = (0..=48)
        .map(|k| {
            let a = k as f64 / 48.0 * core::f64::consts::TAU;
            project([p.lr() * a.cos(), p.lr() * a.sin(), 0.0])
        })
        .collect();
    for w in ring.windows(2) {
        shapes.push(Shape::Line {
            a: w[0],
            b: w[1],
            width: 0.01 * p.lr(),
            role: Role::Track,
        });
    }
    if let Some(rf) = d.reference {
        shapes.push(Shape::Line {
            a: project([0.0, 0.0, 0.0]),
            b: project([p.lr() * rf.cos(), p.lr() * rf.sin(), 0.0]),
            width: 0.03 * p.lr(),
            role: Role::Reference,
        });
    }
    shapes.push(Shape::Line {
        a: project([0.0, 0.0, 0.0]),
        b: project(tip),
        width: 0.16 * p.lr(),
        role: Role::Actuated,
    });
    shapes.push(Shape::Line {
        a: project(tip),
        b: project(bob),
        width: 0.12 * p.lr(),
        role: Role::Link,
    });
    shapes.push(Shape::Circle {
        c: project(tip),
        r: 0.07 * p.lr(),
        filled: true,
        role: Role::Joint,
    });
    let f = d.input_fraction();
    if f.abs() > 1e-3 {
        // The torque as an arrow along the arm's tangent at half its length.
        let mid = [0.5 * tip[0], 0.5 * tip[1], 0.0];
        let len = 0.8 * p.lr() * f;
        let head = project([mid[0] + len * tangent[0], mid[1] + len * tangent[1], 0.0]);
        let from = project(mid);
        shapes.push(Shape::Arrow {
            from,
            vector: [head[0] - from[0], head[1] - from[1]],
            role: d.input_role(),
        });
    }
    let b = project(bob);
    shapes.push(Shape::Text {
        at: [b[0] - 0.95 * r, b[1]],
        text: "pendulum, alpha (unactuated)".into(),
        role: Role::Label,
    });
    let t2 = project([-0.7 * p.lr() * ct, -0.7 * p.lr() * st, -0.3 * base_h]);
    shapes.push(Shape::Text {
        at: [t2[0], t2[1] - 0.1 * r],
        text: "arm, theta (actuated by tau)".into(),
        role: Role::Label,
    });
    // From above: the arm's angle.
    let mut top = vec![Shape::Circle {
        c: [0.0, 0.0],
        r: 1.0,
        filled: false,
        role: Role::Track,
    }];
    top.push(Shape::Line {
        a: [0.0, 0.0],
        b: [ct, st],
        width: 0.08,
        role: Role::Actuated,
    });
    if let Some(rf) = d.reference {
        top.push(Shape::Line {
            a: [0.0, 0.0],
            b: [rf.cos(), rf.sin()],
            width: 0.04,
            role: Role::Reference,
        });
    }
    top.push(Shape::Circle {
        c: [ct + sa * 0.5 * -st, st + sa * 0.5 * ct],
        r: 0.08,
        filled: true,
        role: Role::Link,
    });
    Scene {
        views: vec![
            View {
                title: "",
                extent: [-1.05 * r, -0.75 * r, 1.05 * r, 1.05 * r],
                shapes,
            },
            View {
                title: "arm from above",
                extent: [-1.3, -1.3, 1.3, 1.3],
                shapes: top,
            },
        ],
        grab: b,
    }
}

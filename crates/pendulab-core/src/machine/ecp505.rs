//! The ECP 505 inverted pendulum (`shared/ecp505-model.md`).

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
use super::draw::{along, DrawInput, Role, Scene, Shape, View};
use super::{
    ActuatedLimit, Builders, CoordKind, Coordinate, FromParams, Input, MachineSpec, Param,
};
use crate::model::{Ecp505, Ecp505Params};

impl FromParams for Ecp505 {
    fn from_params(values: &[f64]) -> Self {
        Ecp505::new(Ecp505Params::from_values(values))
    }
}

/// The ECP 505.
pub const SPEC: MachineSpec = MachineSpec {
    id: "ecp505",
    order: 0,
    name: "ECP 505",
    about: "A vertical pendulum (theta, unactuated) with a rod sliding on its top (s), pushed by the force F: the paper's example.",
    source: "Equations from the maker's fact sheet checked by a Lagrangian derivation (shared/ecp505-model.md); the numbers are pendulab's nominal plant, not maker figures.",
    coordinates: &[
        Coordinate {
            name: "s",
            label: "slide",
            kind: CoordKind::Linear,
            cyclic: false,
        },
        Coordinate {
            name: "theta",
            label: "pendulum",
            kind: CoordKind::Angle,
            cyclic: false,
        },
    ],
    input: Input {
        name: "force",
        symbol: "F",
        unit: "N",
    },
    push_column: "torque",
    params: &[
        Param::mass("m1", 0.2, "Mass of the sliding balance rod with its end weights."),
        Param::mass("m2", 1.8, "Mass of the pendulum rod with its counterweights."),
        Param::length("l0", 0.33, "Pivot to the sliding rod's axis, along the pendulum."),
        Param::new(
            "lc",
            "m",
            -0.03,
            (-100.0, false, 100.0),
            "Pivot to the pendulum rod's centre of mass, positive upward (negative: below the pivot).",
        ),
        Param::inertia("j1", 0.004, "Inertia of the sliding rod about its own centre."),
        Param::inertia("j2", 0.0035, "Inertia of the pendulum rod about its own centre."),
        Param::gravity(9.81),
        Param::friction("friction_s", "N s/m", 0.0, "Viscous friction on the slide."),
        Param::friction("friction_theta", "N m s/rad", 0.0, "Viscous friction on the pivot."),
    ],
    actuated_limit: ActuatedLimit::Stroke(Param::new(
        "slide_limit",
        "m",
        0.15,
        (0.0, true, 100.0),
        "Travel of the slide: the limit switches stop the run there.",
    )),
    input_limit: Param::new(
        "force_limit",
        "N",
        10.0,
        (0.0, true, 1e6),
        "Largest force of the actuator: F is saturated there.",
    ),
    angle_limit: Param::angle_limit(1.0),
    #[cfg(feature = "std")]
    check: |_| Ok(()),
    builders: Builders::of::<Ecp505>(),
    #[cfg(feature = "std")]
    draw,
    default_preset: "ecp505-stabilize",
    robustness_axes: ["m2", "lc"],
    push_scale: 0.2,
    swing_up: None,
};

#[cfg(feature = "std")]
/// Drawn length of the sliding rod (m): the real rod is longer than its travel.
const ROD_LENGTH: f64 = 0.24;

#[cfg(feature = "std")]
fn draw(d: &DrawInput<'_>) -> Scene {
    let p = Ecp505Params::from_values(d.params);
    let slide = d.limits.actuated.map_or(0.15, |b| b.value);
    let (s, theta) = (d.x[0], d.x[2]);
    let (sn, cs) = theta.sin_cos();
    let o = [0.0, 0.0];
    let perp = |q: f64| [p.l0 * sn + q * cs, p.l0 * cs - q * sn];
    let normal = [sn * 0.025, cs * 0.025];
    let off = |a: [f64; 2], k: f64| [a[0] + normal[0] * k, a[1] + normal[1] * k];
    let mut shapes = vec![Shape::Polygon {
        points: vec![[-0.03, -0.02], [0.03, -0.02], [0.09, -0.12], [-0.09, -0.12]],
        role: Role::Frame,
    }];
    shapes.push(Shape::Line {
        a: along(o, theta, p.lc.min(-0.04)),
        b: along(o, theta, p.l0),
        width: 0.012,
        role: Role::Link,
    });
    // Counterweights at lc (the rod's centre of mass), across the rod.
    let cw = along(o, theta, p.lc);
    let (hx, hy) = (0.03, 0.015);
    let corner = |a: f64, b: f64| [cw[0] + a * cs + b * sn, cw[1] - a * sn + b * cs];
    shapes.push(Shape::Polygon {
        points: vec![
            corner(-hx, -hy),
            corner(hx, -hy),
            corner(hx, hy),
            corner(-hx, hy),
        ],
        role: Role::Weight,
    });
    shapes.push(Shape::Circle {
        c: o,
        r: 0.012,
        filled: true,
        role: Role::Joint,
    });
    shapes.push(Shape::Line {
        a: perp(-slide),
        b: perp(slide),
        width: 0.02,
        role: Role::Track,
    });
    for lim in [-slide, slide] {
        let c = perp(lim);
        shapes.push(Shape::Line {
            a: off(c, -1.0),
            b: off(c, 1.0),
            width: 0.004,
            role: Role::Limit,
        });
    }
    if let Some(r) = d.reference {
        shapes.push(Shape::Circle {
            c: perp(r.clamp(-1.5 * slide, 1.5 * slide)),
            r: 0.018,
            filled: false,
            role: Role::Reference,
        });
    }
    let (a, b) = (perp(s - ROD_LENGTH / 2.0), perp(s + ROD_LENGTH / 2.0));
    shapes.push(Shape::Line {
        a,
        b,
        width: 0.008,
        role: Role::Actuated,
    });
    for end in [a, b] {
        shapes.push(Shape::Circle {
            c: end,
            r: 0.022,
            filled: true,
            role: Role::Weight,
        });
    }
    let centre = perp(s);
    shapes.push(Shape::Circle {
        c: centre,
        r: 0.01,
        filled: true,
        role: Role::Actuated,
    });
    let f = d.input_fraction();
    if f.abs() > 1e-3 {
        let len = (0.2 * f.abs()).max(0.02) * f.signum();
        shapes.push(Shape::Arrow {
            from: off(centre, -2.2),
            vector: [cs * len, -sn * len],
            role: d.input_role(),
        });
    }
    let label = |at: [f64; 2], text: &str| Shape::Text {
        at,
        text: text.into(),
        role: Role::Label,
    };
    shapes.push(label([0.04, 0.0], "pivot"));
    shapes.push(label(
        [
            along(o, theta, p.l0 * 0.55)[0] + 0.02,
            along(o, theta, p.l0 * 0.55)[1],
        ],
        "pendulum, theta (unactuated)",
    ));
    let end = perp(slide);
    shapes.push(label(
        [end[0] + 0.02, end[1] + 0.03],
        "sliding rod, s (actuated by F)",
    ));
    shapes.push(label([cw[0] + 0.04, cw[1] - 0.02], "counterweights at lc"));
    let half = (slide + ROD_LENGTH / 2.0 + 0.03).max(p.l0 + 0.05);
    Scene {
        views: vec![View {
            title: "",
            extent: [-half, -((-p.lc).max(0.0) + 0.13), half, p.l0 + 0.08],
            shapes,
        }],
        grab: along(o, theta, p.l0),
    }
}

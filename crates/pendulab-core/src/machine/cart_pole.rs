//! The cart-pole (OpenAI gym CartPole-v1, after Barto, Sutton & Anderson 1983).

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
use super::draw::{along, DrawInput, Role, Scene, Shape, View};
use super::{
    ActuatedLimit, Builders, CoordKind, Coordinate, FromParams, Input, MachineSpec, Param,
    SwingDefaults,
};
use crate::model::CartPole;

impl FromParams for CartPole {
    fn from_params(values: &[f64]) -> Self {
        CartPole::from_values(values)
    }
}

/// The cart-pole.
pub const SPEC: MachineSpec = MachineSpec {
    id: "cart-pole",
    order: 1,
    name: "cart-pole",
    about: "A cart on a track (x, pushed by F) carrying a uniform pole (theta, unactuated) hinged on it.",
    source: "OpenAI gym CartPole-v1 after Barto, Sutton & Anderson (1983): mc = 1 kg, mp = 0.1 kg, l = 0.5 m (half the pole), 10 N, track +-2.4 m.",
    coordinates: &[
        Coordinate {
            name: "x",
            label: "cart",
            kind: CoordKind::Linear,
            cyclic: false,
        },
        Coordinate {
            name: "theta",
            label: "pole",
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
        Param::mass("mc", 1.0, "Cart mass."),
        Param::mass("mp", 0.1, "Pole mass."),
        Param::length("l", 0.5, "Half the pole length: hinge to the pole's centre of mass (pole inertia about the hinge 4/3 mp l^2)."),
        Param::gravity(9.8),
        Param::friction("friction_x", "N s/m", 0.0, "Viscous friction on the cart."),
        Param::friction("friction_theta", "N m s/rad", 0.0, "Viscous friction on the hinge."),
    ],
    actuated_limit: ActuatedLimit::Stroke(Param::new(
        "track_limit",
        "m",
        2.4,
        (0.0, true, 100.0),
        "Half the track: reaching |x| = track_limit ends the run.",
    )),
    input_limit: Param::new(
        "force_limit",
        "N",
        10.0,
        (0.0, true, 1e6),
        "Largest force on the cart: F is saturated there.",
    ),
    angle_limit: Param::angle_limit(1.0),
    #[cfg(feature = "std")]
    check: |_| Ok(()),
    builders: Builders::of::<CartPole>(),
    #[cfg(feature = "std")]
    draw,
    default_preset: "cart-pole-stabilize",
    robustness_axes: ["mp", "l"],
    push_scale: 0.1,
    swing_up: Some(SwingDefaults { gain: 5.0, accel: 8.0, kp: 2.0, kd: 2.0, catch_region: 0.5, actuated: crate::control::CatchActuated::Return }),
};

#[cfg(feature = "std")]
/// Draw a cart on its track with a chain of links (angles absolute, from upright).
pub(super) fn draw_cart(d: &DrawInput<'_>, links: &[(f64, f64)], names: [&str; 2]) -> Scene {
    let track = d.limits.actuated.map_or(1.0, |b| b.value);
    let reach: f64 = links.iter().map(|l| l.0).sum();
    let w = (0.3 * reach).clamp(0.1, 0.6);
    let h = 0.5 * w;
    let x = d.x[0];
    let mut shapes = vec![Shape::Line {
        a: [-track - w, 0.0],
        b: [track + w, 0.0],
        width: 0.01 * reach.max(0.3),
        role: Role::Track,
    }];
    for lim in [-track, track] {
        shapes.push(Shape::Line {
            a: [lim, -0.08 * reach],
            b: [lim, 0.08 * reach],
            width: 0.01 * reach,
            role: Role::Limit,
        });
    }
    if let Some(r) = d.reference {
        shapes.push(Shape::Circle {
            c: [r.clamp(-1.5 * track, 1.5 * track), h * 0.5],
            r: 0.25 * h,
            filled: false,
            role: Role::Reference,
        });
    }
    shapes.push(Shape::Polygon {
        points: vec![
            [x - w / 2.0, 0.0],
            [x + w / 2.0, 0.0],
            [x + w / 2.0, h],
            [x - w / 2.0, h],
        ],
        role: Role::Actuated,
    });
    let mut joint = [x, h];
    for (i, (len, angle)) in links.iter().enumerate() {
        let end = along(joint, *angle, *len);
        shapes.push(Shape::Line {
            a: joint,
            b: end,
            width: 0.04 * reach.max(0.3) / links.len() as f64,
            role: Role::Link,
        });
        shapes.push(Shape::Circle {
            c: joint,
            r: 0.025 * reach.max(0.3),
            filled: true,
            role: Role::Joint,
        });
        shapes.push(Shape::Text {
            at: [
                0.5 * (joint[0] + end[0]) + 0.04 * reach,
                0.5 * (joint[1] + end[1]),
            ],
            text: names[i.min(1)].into(),
            role: Role::Label,
        });
        joint = end;
    }
    let f = d.input_fraction();
    if f.abs() > 1e-3 {
        let len = (0.6 * w * f.abs()).max(0.05 * w) * f.signum();
        let side = if f > 0.0 {
            x - w / 2.0 - len.abs() - 0.02
        } else {
            x + w / 2.0 + len.abs() + 0.02
        };
        shapes.push(Shape::Arrow {
            from: [side, h * 0.5],
            vector: [len, 0.0],
            role: d.input_role(),
        });
    }
    shapes.push(Shape::Text {
        at: [track * 0.55, -0.1 * reach],
        text: "track, x (actuated by F)".into(),
        role: Role::Label,
    });
    let half = track + w + 0.05;
    Scene {
        views: vec![View {
            title: "",
            extent: [-half, -0.2 * reach, half, h + reach * 1.08],
            shapes,
        }],
        grab: joint,
    }
}

#[cfg(feature = "std")]
fn draw(d: &DrawInput<'_>) -> Scene {
    let p = CartPole::from_values(d.params);
    draw_cart(d, &[(2.0 * p.l, d.x[2])], ["pole, theta (unactuated)", ""])
}

//! The double inverted pendulum on a cart (A. Bogdanov, OGI report CSE-04-006, 2004).

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
use super::cart_pole::draw_cart;
#[cfg(feature = "std")]
use super::draw::{DrawInput, Scene};
use super::{
    ActuatedLimit, Builders, CoordKind, Coordinate, FromParams, Input, MachineSpec, Param,
};
use crate::model::DoubleCartPole;

impl FromParams for DoubleCartPole {
    fn from_params(values: &[f64]) -> Self {
        DoubleCartPole::from_values(values)
    }
}

/// The double cart-pole.
pub const SPEC: MachineSpec = MachineSpec {
    id: "double-cart-pole",
    order: 2,
    name: "double cart-pole",
    about: "A cart (x, pushed by F) carrying two uniform links in a chain; both angles theta1, theta2 are absolute. Two degrees of under-actuation.",
    source: "A. Bogdanov, Optimal control of a double inverted pendulum on a cart, OGI report CSE-04-006 (2004); the limits (100 N, 1 m) are pendulab's.",
    coordinates: &[
        Coordinate {
            name: "x",
            label: "cart",
            kind: CoordKind::Linear,
            cyclic: false,
        },
        Coordinate {
            name: "theta1",
            label: "lower link",
            kind: CoordKind::Angle,
            cyclic: false,
        },
        Coordinate {
            name: "theta2",
            label: "upper link",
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
        Param::mass("m0", 1.5, "Cart mass."),
        Param::mass("m1", 0.5, "Lower link mass."),
        Param::mass("m2", 0.75, "Upper link mass."),
        Param::length("l1", 0.5, "Lower link length (centre of mass at half length, inertia m1 l1^2 / 12 about it)."),
        Param::length("l2", 0.75, "Upper link length (centre of mass at half length, inertia m2 l2^2 / 12 about it)."),
        Param::gravity(9.8),
    ],
    actuated_limit: ActuatedLimit::Stroke(Param::new(
        "track_limit",
        "m",
        1.0,
        (0.0, true, 100.0),
        "Half the track: reaching |x| = track_limit ends the run.",
    )),
    input_limit: Param::new(
        "force_limit",
        "N",
        100.0,
        (0.0, true, 1e6),
        "Largest force on the cart: F is saturated there.",
    ),
    angle_limit: Param::angle_limit(1.0),
    #[cfg(feature = "std")]
    check: |_| Ok(()),
    builders: Builders::of::<DoubleCartPole>(),
    #[cfg(feature = "std")]
    draw,
    default_preset: "double-cart-pole-stabilize",
    robustness_axes: ["m1", "m2"],
    push_scale: 2.0,
    swing_up: None,
};

#[cfg(feature = "std")]
fn draw(d: &DrawInput<'_>) -> Scene {
    let p = DoubleCartPole::from_values(d.params);
    draw_cart(
        d,
        &[(p.l1(), d.x[2]), (p.l2(), d.x[4])],
        ["theta1 (unactuated)", "theta2 (unactuated)"],
    )
}

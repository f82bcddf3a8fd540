//! How a machine looks: each machine turns its parameters and state into plain 2-D
//! shapes in metres (y up), which any front end can paint. The core knows no GUI; the
//! app maps [`Role`]s to colours and metres to pixels.

#[allow(unused_imports)]
use crate::prelude::*;
/// What a shape is, so a front end can colour it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Fixed frame: base, mounts.
    Frame,
    /// The track, bearing or sweep the actuated part moves along.
    Track,
    /// A travel limit.
    Limit,
    /// A moving body (cart, pendulum body, wheel rim).
    Body,
    /// A link or rod.
    Link,
    /// Brass weights, counterweights.
    Weight,
    /// A joint or pivot.
    Joint,
    /// The actuated joint or part (drawn so it stands out).
    Actuated,
    /// The input (force arrow, torque arc) below its limit.
    Input,
    /// The input at its limit.
    InputAtLimit,
    /// The reference the controller tracks.
    Reference,
    /// An external push (disturbance, mouse drag).
    Push,
    /// Explanatory text and marks.
    Label,
}

/// One primitive, in metres.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A segment of physical width `width` (m).
    Line {
        /// Start.
        a: [f64; 2],
        /// End.
        b: [f64; 2],
        /// Width (m); front ends draw at least a pixel or two.
        width: f64,
        /// What it is.
        role: Role,
    },
    /// A disc or ring.
    Circle {
        /// Centre.
        c: [f64; 2],
        /// Radius (m).
        r: f64,
        /// Filled (disc) or outline (ring).
        filled: bool,
        /// What it is.
        role: Role,
    },
    /// A filled convex polygon.
    Polygon {
        /// Corners in order.
        points: Vec<[f64; 2]>,
        /// What it is.
        role: Role,
    },
    /// An arrow from `from` along `vector` (its length is already to scale).
    Arrow {
        /// Tail.
        from: [f64; 2],
        /// Tail to head.
        vector: [f64; 2],
        /// What it is.
        role: Role,
    },
    /// A circular arc with an arrow head at its end (a torque).
    Arc {
        /// Centre.
        c: [f64; 2],
        /// Radius (m).
        r: f64,
        /// Start angle (rad, counter-clockwise from +x).
        start: f64,
        /// Signed sweep (rad).
        sweep: f64,
        /// What it is.
        role: Role,
    },
    /// A text anchored at its left centre.
    Text {
        /// Anchor.
        at: [f64; 2],
        /// The text.
        text: String,
        /// What it is.
        role: Role,
    },
}

/// One drawing area: the machine, or an inset such as a view from above.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// A short title (empty for the main view).
    pub title: &'static str,
    /// The region to fit, `[x_min, y_min, x_max, y_max]` (m); it depends on the
    /// parameters only, so the picture does not zoom as the machine moves.
    pub extent: [f64; 4],
    /// The shapes, painted in order.
    pub shapes: Vec<Shape>,
}

/// A machine's picture at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The main view first, then insets.
    pub views: Vec<View>,
    /// The point of the main view a mouse drag pushes (the unactuated body's tip).
    pub grab: [f64; 2],
}

/// What a machine's drawing needs.
#[derive(Clone, Copy, Debug)]
pub struct DrawInput<'a> {
    /// The plant's physical parameters, in the order of the description.
    pub params: &'a [f64],
    /// The limits in force.
    pub limits: &'a crate::limits::Limits,
    /// The state.
    pub x: &'a crate::model::State,
    /// The input applied (N or N m).
    pub u: f64,
    /// The reference the controller tracks for `q_a`, if any.
    pub reference: Option<f64>,
    /// The external torque on the first unactuated joint (N m).
    pub push: f64,
}

impl DrawInput<'_> {
    /// The input as a fraction of its limit, in `[-1, 1]`.
    pub fn input_fraction(&self) -> f64 {
        (self.u / self.limits.input).clamp(-1.0, 1.0)
    }

    /// The input's role: at its limit or not.
    pub fn input_role(&self) -> Role {
        if self.u.abs() >= 0.98 * self.limits.input {
            Role::InputAtLimit
        } else {
            Role::Input
        }
    }
}

/// `p + d (sin a, cos a)`: a point at distance `d` along angle `a` from the upright.
#[inline]
pub fn along(p: [f64; 2], a: f64, d: f64) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [p[0] + d * s, p[1] + d * c]
}

/// A torque arc of the input around `c`, sized by its fraction of the limit.
pub fn torque_arc(input: &DrawInput<'_>, c: [f64; 2], r: f64) -> Option<Shape> {
    let f = input.input_fraction();
    (f.abs() > 1e-3).then(|| Shape::Arc {
        c,
        r,
        start: core::f64::consts::FRAC_PI_2,
        // Positive torque turns the angle positive, i.e. clockwise on screen.
        sweep: -f * 1.5 * core::f64::consts::PI,
        role: input.input_role(),
    })
}

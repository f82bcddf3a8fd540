//! The acrobot and the pendubot: two links in a vertical plane.

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
use super::draw::{along, torque_arc, DrawInput, Role, Scene, Shape, View};
use super::{
    ActuatedLimit, Builders, CoordKind, Coordinate, FromParams, Input, MachineSpec, Param,
    SwingDefaults,
};
use crate::model::{Acrobot, Pendubot, TwoLinkParams};

impl FromParams for Acrobot {
    fn from_params(values: &[f64]) -> Self {
        Acrobot(TwoLinkParams::from_values(values))
    }
}

impl FromParams for Pendubot {
    fn from_params(values: &[f64]) -> Self {
        Pendubot(TwoLinkParams::from_values(values))
    }
}

/// The two-link parameters with these nominal values.
const fn params(v: [f64; 11]) -> [Param; 11] {
    [
        Param::mass("m1", v[0], "Mass of link 1 (shoulder to elbow)."),
        Param::mass("m2", v[1], "Mass of link 2."),
        Param::length("l1", v[2], "Length of link 1."),
        Param::length(
            "l2",
            v[3],
            "Length of link 2 (drawing only: the dynamics need lc2).",
        ),
        Param::length("lc1", v[4], "Shoulder to link 1's centre of mass."),
        Param::length("lc2", v[5], "Elbow to link 2's centre of mass."),
        Param::inertia("i1", v[6], "Inertia of link 1 about the shoulder."),
        Param::inertia("i2", v[7], "Inertia of link 2 about the elbow."),
        Param::friction("b1", "N m s", v[8], "Viscous friction at the shoulder."),
        Param::friction("b2", "N m s", v[9], "Viscous friction at the elbow."),
        Param::gravity(v[10]),
    ]
}

const ACROBOT_PARAMS: [Param; 11] =
    params([1.0, 1.0, 1.0, 2.0, 0.5, 1.0, 0.333, 1.33, 0.0, 0.0, 9.81]);
const PENDUBOT_PARAMS: [Param; 11] = params([
    0.5234602, 0.6255677, 0.2, 0.3, 0.2, 0.2556931, 0.0318872, 0.0508698, 0.0, 0.0, 9.81,
]);

#[cfg(feature = "std")]
fn check(v: &[f64]) -> Result<(), String> {
    let p = TwoLinkParams::from_values(v);
    if p.i1() < p.m1() * p.lc1() * p.lc1() {
        return Err(format!(
            "i1 = {} is below m1 lc1^2 = {}: the inertia about the shoulder includes the mass at lc1",
            p.i1(),
            p.m1() * p.lc1() * p.lc1()
        ));
    }
    if p.i2() < p.m2() * p.lc2() * p.lc2() {
        return Err(format!(
            "i2 = {} is below m2 lc2^2 = {}: the inertia about the elbow includes the mass at lc2",
            p.i2(),
            p.m2() * p.lc2() * p.lc2()
        ));
    }
    Ok(())
}

const SHOULDER: Coordinate = Coordinate {
    name: "q1",
    label: "shoulder",
    kind: CoordKind::Angle,
    cyclic: false,
};
const ELBOW: Coordinate = Coordinate {
    name: "q2",
    label: "elbow",
    kind: CoordKind::Angle,
    cyclic: false,
};
const TORQUE: Input = Input {
    name: "torque",
    symbol: "tau",
    unit: "N m",
};

/// The acrobot (actuated at the elbow).
pub const ACROBOT: MachineSpec = MachineSpec {
    id: "acrobot",
    order: 5,
    name: "acrobot",
    about: "Two links in a vertical plane, actuated at the elbow (q2); the shoulder (q1) is a free pivot. The elbow's leverage on the shoulder is weak.",
    source: "Spong's acrobot with Drake's parameters: m1 = m2 = 1 kg, l1 = 1 m, l2 = 2 m, lc1 = 0.5 m, lc2 = 1 m, centre inertias 0.083 and 0.33 kg m^2; torque limit 10 N m.",
    coordinates: &[ELBOW, SHOULDER],
    input: TORQUE,
    push_column: "disturbance_torque",
    params: &ACROBOT_PARAMS,
    actuated_limit: ActuatedLimit::None,
    input_limit: Param::new(
        "torque_limit",
        "N m",
        10.0,
        (0.0, true, 1e5),
        "Largest elbow torque: tau is saturated there.",
    ),
    angle_limit: Param::angle_limit(1.0),
    #[cfg(feature = "std")]
    check,
    builders: Builders::of::<Acrobot>(),
    #[cfg(feature = "std")]
    draw: draw_acrobot,
    default_preset: "acrobot-stabilize",
    robustness_axes: ["m2", "lc2"],
    push_scale: 1.0,
    swing_up: Some(SwingDefaults { gain: 5.0, accel: 60.0, kp: 30.0, kd: 5.0, catch_region: 0.5, actuated: crate::control::CatchActuated::PartOfUpright }),
};

/// The pendubot (actuated at the shoulder).
pub const PENDUBOT: MachineSpec = MachineSpec {
    id: "pendubot",
    order: 6,
    name: "pendubot",
    about: "Two links in a vertical plane, actuated at the shoulder (q1); the elbow (q2) is a free joint.",
    source: "DFKI RealAIGym double pendulum, design C.1, model 1.0; torque limit 6 N m.",
    coordinates: &[SHOULDER, ELBOW],
    input: TORQUE,
    push_column: "disturbance_torque",
    params: &PENDUBOT_PARAMS,
    actuated_limit: ActuatedLimit::None,
    input_limit: Param::new(
        "torque_limit",
        "N m",
        6.0,
        (0.0, true, 1e5),
        "Largest shoulder torque: tau is saturated there.",
    ),
    angle_limit: Param::angle_limit(1.0),
    #[cfg(feature = "std")]
    check,
    builders: Builders::of::<Pendubot>(),
    #[cfg(feature = "std")]
    draw: draw_pendubot,
    default_preset: "pendubot-stabilize",
    robustness_axes: ["m2", "lc2"],
    push_scale: 0.5,
    swing_up: Some(SwingDefaults { gain: 5.0, accel: 60.0, kp: 20.0, kd: 5.0, catch_region: 0.5, actuated: crate::control::CatchActuated::PartOfUpright }),
};

#[cfg(feature = "std")]
/// Draw the two links; `elbow_actuated` marks which joint has the motor.
fn draw_links(d: &DrawInput<'_>, q1: f64, q2: f64, elbow_actuated: bool) -> Scene {
    let p = TwoLinkParams::from_values(d.params);
    let o = [0.0, 0.0];
    let elbow = along(o, q1, p.l1());
    let hand = along(elbow, q1 + q2, p.l2());
    let reach = p.l1() + p.l2();
    let w = 0.03 * reach;
    let mut shapes = vec![Shape::Polygon {
        points: vec![
            [-0.04 * reach, 0.0],
            [0.04 * reach, 0.0],
            [0.1 * reach, -0.1 * reach],
            [-0.1 * reach, -0.1 * reach],
        ],
        role: Role::Frame,
    }];
    if let Some(r) = d.reference {
        // The actuated joint's reference angle as a ghost of the link it turns.
        let (a, b) = if elbow_actuated {
            (elbow, along(elbow, q1 + r, p.l2()))
        } else {
            (o, along(o, r, p.l1()))
        };
        shapes.push(Shape::Line {
            a,
            b,
            width: 0.5 * w,
            role: Role::Reference,
        });
    }
    shapes.push(Shape::Line {
        a: o,
        b: elbow,
        width: w,
        role: if elbow_actuated {
            Role::Link
        } else {
            Role::Actuated
        },
    });
    shapes.push(Shape::Line {
        a: elbow,
        b: hand,
        width: w,
        role: if elbow_actuated {
            Role::Actuated
        } else {
            Role::Link
        },
    });
    shapes.push(Shape::Circle {
        c: along(o, q1, p.lc1()),
        r: 0.8 * w,
        filled: true,
        role: Role::Weight,
    });
    shapes.push(Shape::Circle {
        c: along(elbow, q1 + q2, p.lc2()),
        r: 0.8 * w,
        filled: true,
        role: Role::Weight,
    });
    let (motor, free) = if elbow_actuated {
        (elbow, o)
    } else {
        (o, elbow)
    };
    shapes.push(Shape::Circle {
        c: free,
        r: 0.9 * w,
        filled: true,
        role: Role::Joint,
    });
    shapes.push(Shape::Circle {
        c: motor,
        r: 1.4 * w,
        filled: true,
        role: Role::Actuated,
    });
    if let Some(arc) = torque_arc(d, motor, 3.0 * w) {
        shapes.push(arc);
    }
    let (motor_name, free_name) = if elbow_actuated {
        ("elbow, q2 (actuated by tau)", "shoulder, q1 (free pivot)")
    } else {
        ("shoulder, q1 (actuated by tau)", "elbow, q2 (free joint)")
    };
    shapes.push(Shape::Text {
        at: [motor[0] + 2.0 * w, motor[1] - 1.5 * w],
        text: motor_name.into(),
        role: Role::Label,
    });
    shapes.push(Shape::Text {
        at: [free[0] + 2.0 * w, free[1] + 1.5 * w],
        text: free_name.into(),
        role: Role::Label,
    });
    let e = 1.05 * reach;
    Scene {
        views: vec![View {
            title: "",
            extent: [-e, -0.15 * reach, e, e],
            shapes,
        }],
        grab: hand,
    }
}

#[cfg(feature = "std")]
fn draw_acrobot(d: &DrawInput<'_>) -> Scene {
    draw_links(d, d.x[2], d.x[0], true)
}

#[cfg(feature = "std")]
fn draw_pendubot(d: &DrawInput<'_>) -> Scene {
    draw_links(d, d.x[0], d.x[2], false)
}

//! The machine's physical limits, as the plant and the controller both read them.

/// What the actuated coordinate's limit bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundKind {
    /// `|q_a|` (a stroke or a track).
    Stroke,
    /// `|q_a'|` (a wheel's speed).
    Speed,
}

/// The limit on the actuated coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatedBound {
    /// Position or speed.
    pub kind: BoundKind,
    /// The limit's name (`slide_limit`, `track_limit`, `speed_limit`): the status of a
    /// run that reaches it.
    pub name: &'static str,
    /// The bound.
    pub value: f64,
}

/// Physical limits of the machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// The actuated coordinate's limit, if any: reaching it ends the run.
    pub actuated: Option<ActuatedBound>,
    /// The input `|u| <= input` is saturated there.
    pub input: f64,
    /// The run counts as fallen beyond `|q_na| > angle` on an unactuated angle.
    pub angle: f64,
    /// Does the angle limit end the run (off when a controller may swing through)?
    pub angles_bounded: bool,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            actuated: Some(ActuatedBound {
                kind: BoundKind::Stroke,
                name: "slide_limit",
                value: 0.15,
            }),
            input: 10.0,
            angle: 1.0,
            angles_bounded: true,
        }
    }
}

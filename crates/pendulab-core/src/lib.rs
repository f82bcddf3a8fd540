//! pendulab-core: the simulation and control core of pendulab.
//!
//! Data flows one way: a [`preset::Preset`] builds a [`simulation::Simulation`],
//! whose steps hand records to a [`simulation::RecordSink`] that front ends (CLI, GUI,
//! analyses) only read. Nothing here knows about a GUI.
//!
//! - [`machine`]: each machine as data ([`machine::MachineSpec`]): coordinates,
//!   parameters with units and ranges, limits, input, how to draw it;
//! - [`model`]: their Lagrangian equations behind [`model::UnderactuatedSystem`], with
//!   the partial feedback linearisation and its exact Jacobian ([`real`]'s dual numbers);
//! - [`integrate`]: the fixed-step RK4 integrator;
//! - [`family`]: P-families of admissible trajectories behind [`family::TrajectoryFamily`];
//!   the default is [`family::HermiteBump`];
//! - [`control`]: the low-dimensional NMPC of Chemori & Alamir ([`control::Nmpc`]);
//! - [`disturbance`]: impulses, steps and seeded noise;
//! - [`sensing`]: sensors, actuator and the estimators between the plant and the controller;
//! - [`simulation`]: plant + controller + disturbances, stepped as plain data;
//! - [`stats`]: the convergence rule and the median every front end shares;
//! - [`preset`]: the TOML preset schema, its validation and the shipped presets;
//! - [`analysis`]: the stability and robustness studies.

//!
//! Without the `std` feature the crate is the controller alone (no presets, simulation
//! or analyses): what a board runs, with the same code the desktop runs
//! ([`onboard`], [`link`]), and no heap: [`store`] holds what the controller owns (the
//! heap with `std`, a static region a board hands in without).

#![cfg_attr(not(feature = "std"), no_std)]
// Index loops mirror the maths (p_i, S_ij) more plainly than iterator chains here.
#![allow(clippy::needless_range_loop)]

/// What `std`'s prelude gives that `core`'s does not, for the modules a board builds
/// too (a board has no heap: [`store`] holds what the controller owns).
#[allow(unused_imports)]
mod prelude {
    #[cfg(not(feature = "std"))]
    pub use crate::math::F64Ext;
}

#[cfg(feature = "std")]
pub mod analysis;
pub mod control;
#[cfg(feature = "std")]
pub mod disturbance;
pub mod family;
#[cfg(feature = "std")]
pub mod fmt;
pub mod integrate;
pub mod limits;
pub mod link;
pub mod machine;
pub mod math;
pub mod model;
pub mod onboard;
#[cfg(feature = "std")]
pub mod preset;
pub mod real;
pub mod rng;
pub mod sensing;
#[cfg(feature = "std")]
pub mod simulation;
#[cfg(feature = "std")]
pub mod stats;
pub mod store;

pub use control::{Controller, DecisionReport, Nmpc, NmpcConfig, SolveStatus, Target};
pub use family::{HermiteBump, Polynomial, RefPoint, TrajectoryFamily};
pub use machine::MachineSpec;
pub use model::{Ecp505, Ecp505Params, Model, State, UnderactuatedSystem, Vec2};
#[cfg(feature = "std")]
pub use preset::{Preset, PresetError};
#[cfg(feature = "std")]
pub use simulation::{Limits, Records, RunStatus, SectionPoint, Simulation, TrajectorySample};

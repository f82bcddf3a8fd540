//! pendulab-core: the simulation and control core of pendulab.
//!
//! Data flows one way: a [`preset::Preset`] builds a [`simulation::Simulation`],
//! whose steps produce [`simulation::Records`] that front ends (CLI, GUI, analyses)
//! only read. Nothing here knows about a GUI.
//!
//! - [`model`]: under-actuated Lagrangian plants behind [`model::UnderactuatedSystem`];
//!   the ECP 505 is [`model::Ecp505`].
//! - [`integrate`]: the fixed-step RK4 integrator.
//! - [`family`]: P-families of admissible trajectories behind [`family::TrajectoryFamily`];
//!   the default is [`family::HermiteBump`].
//! - [`control`]: the low-dimensional NMPC of Chemori & Alamir ([`control::Nmpc`]).
//! - [`disturbance`]: impulses, steps and seeded noise.
//! - [`simulation`]: plant + controller + disturbances, stepped as plain data.
//! - [`preset`]: the TOML preset schema, its validation and the shipped presets.

// Index loops mirror the maths (p_i, S_ij) more plainly than iterator chains here.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod control;
pub mod disturbance;
pub mod family;
pub mod integrate;
pub mod model;
pub mod preset;
pub mod rng;
pub mod simulation;

pub use control::{Controller, DecisionReport, Nmpc, NmpcConfig, SolveStatus, Target};
pub use family::{HermiteBump, RefPoint, TrajectoryFamily};
pub use model::{Ecp505, Ecp505Params, Mat2, State, UnderactuatedSystem, Vec2};
pub use preset::{Preset, PresetError};
pub use simulation::{Limits, Records, RunStatus, SectionPoint, Simulation, TrajectorySample};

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

// Index loops mirror the maths (p_i, S_ij) more plainly than iterator chains here.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod control;
pub mod disturbance;
pub mod family;
pub mod fmt;
pub mod integrate;
pub mod machine;
pub mod math;
pub mod model;
pub mod preset;
pub mod real;
pub mod rng;
pub mod sensing;
pub mod simulation;
pub mod stats;

pub use control::{Controller, DecisionReport, Nmpc, NmpcConfig, SolveStatus, Target};
pub use family::{HermiteBump, RefPoint, TrajectoryFamily};
pub use machine::MachineSpec;
pub use model::{Ecp505, Ecp505Params, Model, State, UnderactuatedSystem, Vec2};
pub use preset::{Preset, PresetError};
pub use simulation::{Limits, Records, RunStatus, SectionPoint, Simulation, TrajectorySample};

//! pendulab: front ends (command line, desktop app, headless renderer) over
//! [`pendulab_core`], which holds the model, the controller and the simulation.

pub mod analyze;
pub mod app;
pub mod cli;
pub mod output;
pub mod screenshot;

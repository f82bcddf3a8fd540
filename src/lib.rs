//! pendulab: front ends (command line, desktop app, headless renderer) over
//! [`pendulab_core`], which holds the machines, the controller and the simulation.
//!
//! Layers, each using only those below it: [`input`] (parsing and the user's errors),
//! [`output`] (result sets and run files), [`render`] (offscreen PNG), [`plot_axes`] and
//! [`study`] (analysis results as files and plots), [`video`] (recordings), [`lesson`]
//! (lesson files and their checks), then [`app`]
//! (the egui app), then [`cli`] (the commands, which drive the app for `app`,
//! `screenshot` and `record`).

//!
//! The same library builds for the browser (`wasm32`): the app and what it needs; the
//! command line, files and the offscreen renderer are the desktop's.

pub mod app;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
pub mod input;
pub mod lesson;
pub mod link;
#[cfg(not(target_arch = "wasm32"))]
pub mod output;
pub mod plot_axes;
pub mod records;
#[cfg(not(target_arch = "wasm32"))]
pub mod render;
pub mod study;
pub mod video;

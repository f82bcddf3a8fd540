//! pendulab: the front ends (the desktop app, the command line, the headless renderer)
//! over [`pendulab_core`] (the machines, the controller, the simulation) and
//! [`pendulab_lab`] (everything the front ends share that needs no window: input, run
//! files, studies, inspections, lessons, links).
//!
//! Layers, each using only those below it: [`palette`] (colours every view shares),
//! [`plot_axes`] (axes of the plots), [`render`] (offscreen PNG), [`study_plot`] (the
//! studies drawn), [`video`] (recordings), then [`app`] (the egui app), then [`cli`]
//! (the commands, which drive the app for `app`, `screenshot` and `record`).
//!
//! The same library builds for the browser (`wasm32`): the app and what it needs; the
//! command line and the offscreen renderer are the desktop's.

pub mod app;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
pub mod palette;
pub mod plot_axes;
#[cfg(not(target_arch = "wasm32"))]
pub mod render;
pub mod study_plot;
pub mod video;

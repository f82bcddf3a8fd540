//! pendulab-lab: everything the command line, the app and Python share that needs no
//! window, over [`pendulab_core`]. It depends on no GUI crate and installs no
//! process-wide handler: signals, progress bars and exit statuses belong to the
//! command line's `main`.
//!
//! Layers, each using only those below it: [`input`] (the user's input and errors),
//! [`records`] (the rows of the CSV files), [`output`] (result sets written whole, run
//! files), [`run`] (a run into its files), [`study`] (studies' results as files),
//! [`studies`] (a study from typed options), [`shards`] (a study's parts on disk),
//! [`inspect`] (a decision's files),
//! [`lesson`] (lesson files and their checks), [`link`] (the web app's links).
//!
//! The same library builds for the browser (`wasm32`) without the files: the app there
//! downloads what the desktop writes.

pub mod input;
#[cfg(not(target_arch = "wasm32"))]
pub mod inspect;
pub mod lesson;
pub mod link;
#[cfg(not(target_arch = "wasm32"))]
pub mod output;
#[cfg(unix)]
pub mod pil;
pub mod records;
#[cfg(not(target_arch = "wasm32"))]
pub mod run;
#[cfg(not(target_arch = "wasm32"))]
pub mod shards;
pub mod studies;
pub mod study;

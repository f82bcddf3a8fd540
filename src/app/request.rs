//! What the app's parts ask of the app: each part draws itself from what it reads and
//! hands back requests, which the app carries out after the frame's drawing (so no part
//! reaches into another).

use super::files::FileAction;
use super::keys::Action;
use super::params::Change;
use super::worker::{Command, Speed};
use pendulab_core::preset::Preset;
use pendulab_lab::lesson::Lesson;
use std::path::PathBuf;

/// A request of a part.
pub enum Request {
    /// Carry out a key's action (the buttons ask for the same).
    Act(Action),
    /// Make this preset the settings in force, as a fresh run (labelled `label`).
    Load(Box<Preset>, String),
    /// A preset's text to load (a file opened, a shipped preset), named `label`.
    LoadText {
        /// The TOML text.
        text: String,
        /// Where it came from.
        label: String,
    },
    /// Open a file opened before (the Preset menu's recent files).
    OpenRecent(PathBuf),
    /// The Parameters panel's changes.
    Edit(Vec<Change>),
    /// A command for the simulation as it is (kicks, drags, the inspector's asks).
    Run(Command),
    /// Change the speed.
    Speed(Speed),
    /// A file action: the host saves, exports or asks for a file.
    File(FileAction),
    /// Show the run at this time (pausing it).
    ScrubTo(f64),
    /// A fresh run from the scrubbed moment.
    ContinueHere,
    /// Run a second controller beside the first with these overrides.
    CompareWith(Vec<String>),
    /// Stop the comparison.
    StopComparing,
    /// Offer a lesson (a file opened) in the Lessons window.
    AddLesson(Box<Lesson>),
    /// Open a link's fragment (the page API's `load`).
    OpenLink(String),
    /// A message for the message line (text, is it an error).
    Message(String, bool),
}

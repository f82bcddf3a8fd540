//! The host: what differs between the desktop and the browser, declared once. The
//! desktop writes files where a path window says (and reads them from there), encodes
//! recordings on its own threads and reaches the system's clipboard; the browser
//! downloads, opens its file picker, encodes a GIF in memory and publishes the state the
//! page API reads. The app asks its host and never asks which one it has.

use super::files::FileAction;
use super::request::Request;
use pendulab_core::machine::MachineSpec;
use pendulab_lab::study::AnalysisResult;
use std::path::PathBuf;

/// Something the user asked to save or export.
pub enum Offer {
    /// A preset's text (Save, Save as preset), with a file name for it.
    Preset {
        /// A name for the file (the browser's download).
        name: String,
        /// The preset as TOML.
        text: String,
        /// What the message says was saved (`the settings and the state at t = 1 s`;
        /// `None`: just the path).
        what: Option<String>,
    },
    /// The history as `trajectory.csv` and `section.csv`.
    Csv {
        /// `trajectory.csv`.
        trajectory: Vec<u8>,
        /// `section.csv`.
        section: Vec<u8>,
    },
    /// A study's result (its files, and on the desktop its plot).
    Study {
        /// The result.
        result: Box<AnalysisResult>,
        /// Its machine (names the columns).
        machine: &'static MachineSpec,
    },
}

/// A message for the message line: its text, and whether it is an error.
pub type Message = (String, bool);

/// What the desktop and the browser each do their own way.
pub trait Host {
    /// Offer what the user asked to save or export: the desktop asks where (a path
    /// window), the browser downloads it.
    fn offer(&mut self, action: FileAction, offer: Offer) -> Option<Message>;

    /// Ask the user for a file to read (`Open`, `OpenLesson`); it arrives later as a
    /// request from [`Host::ui`].
    fn pick(&mut self, action: FileAction) -> Option<Message>;

    /// Save a screenshot of the window (`stem` names it where the host names files).
    fn screenshot(&mut self, ctx: &egui::Context, stem: &str) -> Option<Message>;

    /// Start the live recording at simulated time `t`, or stop it there (and save or
    /// download it).
    fn toggle_recording(&mut self, t: f64, scene_only: bool, stem: &str) -> Option<Message>;

    /// Frames the running recording has taken, if one is running.
    fn recording_frames(&self) -> Option<usize>;

    /// Give the running recording its frame for simulated time `t` (`crop`: the scene,
    /// in pixels, when only the scene is recorded).
    fn tick_recording(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>);

    /// Put `text` on the clipboard; an error says why it could not be.
    fn copy(&mut self, ctx: &egui::Context, text: String) -> Result<(), String>;

    /// The address the web app's links start with, if it is known.
    fn link_base(&self) -> Option<String>;

    /// Files opened lately (the Preset menu offers them again).
    fn recent(&self) -> &[PathBuf];

    /// Open a file opened before: what it holds comes back as requests.
    fn open_recent(&mut self, path: &std::path::Path) -> Vec<Request>;

    /// Restore the files opened lately (a stored session).
    fn set_recent(&mut self, recent: Vec<PathBuf>);

    /// Is one of the host's windows asking the user something (it takes the keys)?
    fn asking(&self) -> bool;

    /// Draw the host's own windows and hand over what arrived since the last frame
    /// (files read, recordings saved, messages).
    fn ui(&mut self, ctx: &egui::Context) -> Vec<Request>;

    /// Is work of the host still going on in the background (a recording saved)?
    fn busy(&self) -> bool;

    /// Publish the app's state where the page reads it (the browser).
    fn publish(&mut self, _state: &serde_json::Value) {}

    /// Does the host keep an address bar in step with the experiment (the browser)?
    fn follows_address(&self) -> bool {
        false
    }

    /// Show this link's fragment as the address (without a new history entry).
    fn follow_address(&mut self, _fragment: &str) {}
}

/// A live recording as the hosts keep one: running or stopped, its frames so far, and
/// its frame for a moment of the run.
pub trait LiveRecording {
    /// Is it still taking frames?
    fn is_running(&self) -> bool;
    /// Frames taken so far.
    fn frames(&self) -> usize;
    /// Ask for a frame if simulated time `t` has reached the next one (`crop`: the
    /// scene, in pixels, when only the scene is recorded).
    fn tick(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>);
}

/// [`Host::recording_frames`] of a host that keeps `recording`.
pub fn running_frames<R: LiveRecording>(recording: &Option<R>) -> Option<usize> {
    recording
        .as_ref()
        .filter(|r| r.is_running())
        .map(|r| r.frames())
}

/// [`Host::tick_recording`] of a host that keeps `recording`.
pub fn tick_running<R: LiveRecording>(
    recording: &mut Option<R>,
    ctx: &egui::Context,
    t: f64,
    crop: Option<egui::Rect>,
) {
    if let Some(r) = recording.as_mut().filter(|r| r.is_running()) {
        r.tick(ctx, t, crop);
        ctx.request_repaint();
    }
}

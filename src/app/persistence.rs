//! What the app remembers between sessions (eframe persistence): the settings in
//! force, the speed (never "max": a lecture must not restart at full speed), the plot
//! window, recent files and the kick size. Stored state that no longer parses is
//! ignored with a log line.

use super::plots::Window;
use super::worker::Speed;
use pendulab_core::preset::Preset;
use std::path::PathBuf;

/// Key of the app's state in eframe's storage.
pub const STORAGE_KEY: &str = "pendulab";

/// What is restored on the next start.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Persisted {
    /// The preset in force, as TOML.
    pub preset_toml: String,
    /// Where it came from.
    pub preset_label: String,
    /// The speed.
    pub speed: Speed,
    /// The plot window.
    pub window: Window,
    /// Recently opened files.
    pub recent: Vec<PathBuf>,
    /// Kick size (N m).
    pub kick: f64,
    /// Lesson steps done, by lesson source (absent in sessions stored before lessons).
    #[serde(default)]
    pub lessons_done: std::collections::BTreeMap<String, Vec<usize>>,
}

impl Persisted {
    /// The speed to start with: the stored one unless it was "max".
    pub fn start_speed(&self) -> Speed {
        match self.speed {
            Speed::Max => Speed::Times(1.0),
            s => s,
        }
    }
}

/// The stored session, if it still parses (otherwise a log line, and `None`).
pub fn restore(text: &str) -> Option<(Preset, Persisted)> {
    let stored = match serde_json::from_str::<Persisted>(text) {
        Ok(p) => p,
        Err(e) => {
            log::warn!("ignoring the stored session: {e}");
            return None;
        }
    };
    match Preset::from_toml(&stored.preset_toml, "stored session", &[]) {
        Ok(preset) => Some((preset, stored)),
        Err(e) => {
            log::warn!("ignoring the stored session's preset: {e}");
            None
        }
    }
}

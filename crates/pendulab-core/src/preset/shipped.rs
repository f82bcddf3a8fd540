//! The presets shipped with pendulab (embedded in the binary), and reading preset files.

use super::PresetError;

/// Largest preset file read (presets are a few hundred bytes; this refuses device files
/// and mistakes such as a CSV of results before reading them into memory).
pub const MAX_PRESET_BYTES: u64 = 1 << 20;

/// A preset shipped with pendulab (embedded in the binary).
#[derive(Clone, Copy, Debug)]
pub struct ShippedPreset {
    /// Name used on the command line and in the app.
    pub name: &'static str,
    /// TOML text.
    pub text: &'static str,
}

macro_rules! shipped {
    ($($name:literal),* $(,)?) => {
        &[$(ShippedPreset { name: $name, text: include_str!(concat!("../../../../presets/", $name, ".toml")) }),*]
    };
}

/// Every shipped preset, grouped by machine; the first is the app's default.
pub const SHIPPED: &[ShippedPreset] = shipped!(
    "ecp505-stabilize",
    "ecp505-deadbeat",
    "ecp505-robust",
    "ecp505-disturbance",
    "ecp505-limit-cycle",
    "ecp505-open-loop",
    "cart-pole-stabilize",
    "cart-pole-short-tau-c",
    "cart-pole-swing-up",
    "double-cart-pole-stabilize",
    "double-cart-pole-np2",
    "reaction-wheel-stabilize",
    "reaction-wheel-speed",
    "reaction-wheel-swing-up",
    "furuta-stabilize",
    "furuta-no-zoh",
    "furuta-swing-up",
    "acrobot-stabilize",
    "acrobot-too-far",
    "pendubot-stabilize",
    "pendubot-np1",
    "pendubot-swing-up",
);

/// The shipped preset of this name.
pub fn shipped(name: &str) -> Option<&'static ShippedPreset> {
    SHIPPED.iter().find(|p| p.name == name)
}

/// The text of a shipped preset or of a preset file, and the name to report it by.
///
/// A file must be a regular file of at most [`MAX_PRESET_BYTES`] and valid UTF-8.
pub fn read(name_or_path: &str) -> Result<(String, String), PresetError> {
    if let Some(p) = shipped(name_or_path) {
        return Ok((p.text.to_string(), p.name.to_string()));
    }
    let unknown = |reason: String| PresetError::Unknown {
        name: name_or_path.into(),
        shipped: SHIPPED
            .iter()
            .map(|p| p.name)
            .collect::<Vec<_>>()
            .join(", "),
        reason,
    };
    let file = |reason: String| PresetError::File {
        path: name_or_path.into(),
        reason,
    };
    let meta = std::fs::metadata(name_or_path).map_err(|e| unknown(e.to_string()))?;
    if !meta.is_file() {
        return Err(file("not a regular file (a preset is a TOML file)".into()));
    }
    if meta.len() > MAX_PRESET_BYTES {
        return Err(file(format!(
            "{} bytes is larger than a preset can be (at most {MAX_PRESET_BYTES} bytes)",
            meta.len()
        )));
    }
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(name_or_path)
        .and_then(|f| f.take(MAX_PRESET_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| file(format!("cannot be read as UTF-8 text: {e}")))?;
    Ok((text, name_or_path.to_string()))
}

//! User input at the edges: parsing flags and fields, loading presets, the errors that
//! are the user's, and printing user text safely. The command line, the app and Python
//! all use it (the command line turns the errors into its exit statuses).

use anyhow::Result;
use pendulab_core::preset::Preset;
use std::path::{Path, PathBuf};

/// An error that is the user's input (the command line's exit status 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// A file or folder that could not be read or written, naming the path.
///
/// The system's reason is part of the message and not a separate cause, so that a
/// chain of causes never prints it twice.
#[derive(Debug, thiserror::Error)]
#[error("{}: {what}: {}", shown_path(.path), io_reason(.reason))]
pub struct IoFailure {
    /// The path.
    pub path: PathBuf,
    /// What was being done.
    pub what: String,
    /// The system's reason.
    pub reason: std::io::Error,
}

/// An I/O error's words without a repeated inner error (`Broken pipe (os error 32)`).
fn io_reason(e: &std::io::Error) -> String {
    let text = e.to_string();
    match std::error::Error::source(e).map(|s| s.to_string()) {
        Some(inner) if text.contains(&inner) => text,
        Some(inner) => format!("{text}: {inner}"),
        None => text,
    }
}

/// The error and its causes on one line, each said once: a cause whose words are
/// already in the message (an `IoFailure` wrapped with context) is not repeated.
pub fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if s.is_empty() || out.contains(&s) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&s);
    }
    out
}

impl IoFailure {
    /// Wrap an I/O error with the path and the operation.
    pub fn new(path: &Path, what: &str, reason: std::io::Error) -> Self {
        Self {
            path: path.to_path_buf(),
            what: what.into(),
            reason,
        }
    }
}

/// The run was interrupted by SIGINT or SIGTERM.
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;

/// Parse a finite number in `[lo, hi]` given for `flag`.
pub fn parse_number(flag: &str, text: &str, lo: f64, hi: f64) -> Result<f64> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| BadInput(format!("{flag} = {}: not a number", escape(text))))?;
    if !v.is_finite() || v < lo || v > hi {
        return Err(BadInput(format!(
            "{flag} = {}: must be in [{}, {}]",
            escape(text),
            pendulab_core::fmt::number(lo),
            pendulab_core::fmt::number(hi)
        ))
        .into());
    }
    Ok(v)
}

/// Parse a positive finite number given for `flag`.
pub fn parse_positive(flag: &str, text: &str) -> Result<f64> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| BadInput(format!("{flag} = {}: not a number", escape(text))))?;
    if !v.is_finite() || v <= 0.0 {
        return Err(BadInput(format!(
            "{flag} = {}: must be a positive finite number",
            escape(text)
        ))
        .into());
    }
    Ok(v)
}

/// Smallest and largest window side accepted by `--size` (pixels).
pub const SIZE_RANGE: (u32, u32) = (200, 4096);

/// Parse `WIDTHxHEIGHT` for `flag`, each side in [`SIZE_RANGE`].
pub fn parse_size(flag: &str, text: &str) -> Result<(u32, u32)> {
    let (lo, hi) = SIZE_RANGE;
    let bad = || {
        BadInput(format!(
            "{flag} {}: expected WIDTHxHEIGHT in pixels, each between {lo} and {hi}, e.g. 1280x800",
            escape(text)
        ))
    };
    let (w, h) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(lo..=hi).contains(&w) || !(lo..=hi).contains(&h) {
        return Err(bad().into());
    }
    Ok((w, h))
}

/// Load a shipped preset or a file with `--set` overrides, validated.
pub fn load_preset(name: &str, sets: &[String]) -> Result<Preset> {
    Ok(Preset::load(name, sets)?)
}

/// Text from a user or a file, safe to print on a terminal: control characters are
/// shown escaped (`\u{1b}`), so a preset's name cannot drive the terminal.
pub fn escape(s: &str) -> String {
    s.chars()
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect()
}

/// Most characters of a value a message echoes (a path, a number, a list).
pub const SHOWN: usize = 72;

/// Text from a user as a message shows it: control characters escaped, and when long,
/// its start and its end with how long it was (`a/very/lo... (300 characters) ...name`),
/// so a message stays one short line.
pub fn shown(s: &str) -> String {
    let e = escape(s);
    let n = e.chars().count();
    if n <= SHOWN {
        return e;
    }
    let head: String = e.chars().take(SHOWN / 2).collect();
    let tail: String = e.chars().skip(n - SHOWN / 4).collect();
    format!("{head}...{tail} ({} characters)", s.chars().count())
}

/// A path as a message shows it ([`shown`]).
pub fn shown_path(p: &Path) -> String {
    shown(&p.display().to_string())
}

/// The file's extension in lower case, if it has one.
pub fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// The folder a file would be written into (`.` for a bare name).
pub fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Refuse an output file whose folder does not exist or that is itself a folder.
pub fn check_output_file(flag: &str, path: &Path) -> Result<()> {
    let parent = parent_dir(path);
    if !parent.is_dir() {
        return Err(BadInput(format!(
            "{flag} {}: {}",
            shown_path(path),
            missing_folder(parent)
        ))
        .into());
    }
    if path.is_dir() {
        return Err(BadInput(format!("{flag} {}: is a folder", shown_path(path))).into());
    }
    Ok(())
}

/// Why `folder` (which is not a folder) cannot hold what is written: the first of it and
/// the folders above it that exists is a file, or it does not exist.
pub fn missing_folder(folder: &Path) -> String {
    let file = folder
        .ancestors()
        .find(|a| !a.as_os_str().is_empty() && a.exists());
    match file {
        Some(f) if !f.is_dir() => format!("{} is not a folder", shown_path(f)),
        _ => format!("the folder {} does not exist", shown_path(folder)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_text_is_kept() {
        assert_eq!(escape("ECP 505: stabilise"), "ECP 505: stabilise");
        assert_eq!(escape("a\u{1b}[31mred\u{7}"), "a\\u{1b}[31mred\\u{7}");
        assert_eq!(escape("two\nlines"), "two\\nlines");
    }

    #[test]
    fn sizes_are_parsed_within_their_range() {
        assert_eq!(parse_size("--size", "1280x800").unwrap(), (1280, 800));
        assert_eq!(parse_size("--size", " 300X200 ").unwrap(), (300, 200));
        for bad in ["1280", "x800", "100x800", "5000x800", "axb", "1280x"] {
            assert!(parse_size("--size", bad).is_err(), "{bad}");
        }
    }
}

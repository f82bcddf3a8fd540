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

/// Every shipped preset (`presets/*.toml`, embedded), by machine in catalogue order, the
/// machine's default preset first, then by name; the first is the app's default. The
/// build script lists the folder: a preset added there is shipped.
pub const SHIPPED: &[ShippedPreset] = include!(concat!(env!("OUT_DIR"), "/presets.rs"));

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
    let file = |reason: String| PresetError::File {
        path: name_or_path.into(),
        reason,
    };
    let meta = match std::fs::metadata(name_or_path) {
        Ok(m) => m,
        Err(e) if looks_like_a_path(name_or_path) => {
            let reason = if e.kind() == std::io::ErrorKind::NotFound {
                "no such file".to_string()
            } else {
                format!("cannot be read: {e}")
            };
            return Err(file(reason));
        }
        Err(_) => {
            return Err(PresetError::Unknown {
                name: name_or_path.into(),
                suggestion: suggestion(name_or_path),
                count: SHIPPED.len(),
            })
        }
    };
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

/// Is `s` meant as a file (a folder in it, or a preset's extension), not a name?
fn looks_like_a_path(s: &str) -> bool {
    s.contains('/') || s.contains(std::path::MAIN_SEPARATOR) || s.ends_with(".toml")
}

/// Edit distance (insertions, deletions, substitutions) between `a` and `b`.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (prev + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// "did you mean `a` or `b`? " for the shipped names nearest `name` (at most three,
/// within a third of its length), or "" when none is near.
pub fn suggestion(name: &str) -> String {
    let limit = (name.chars().count() / 3).max(2);
    let mut near: Vec<(usize, &str)> = SHIPPED
        .iter()
        .map(|p| {
            // A name that contains what was typed (a machine's name) is near too.
            let d = if p.name.contains(name) && !name.is_empty() {
                1
            } else {
                distance(name, p.name)
            };
            (d, p.name)
        })
        .filter(|(d, _)| *d <= limit)
        .collect();
    if near.is_empty() {
        // "ecp505-nope": the presets of the machine it names.
        near = SHIPPED
            .iter()
            .filter(|p| {
                let machine = p.name.rsplit_once('-').map_or(p.name, |(m, _)| m);
                name.starts_with(machine)
                    || name
                        .split('-')
                        .next()
                        .is_some_and(|first| p.name.starts_with(first) && first.len() >= 4)
            })
            .map(|p| (distance(name, p.name), p.name))
            .collect();
    }
    near.sort();
    let names: Vec<String> = near.iter().take(3).map(|(_, n)| format!("`{n}`")).collect();
    match names.len() {
        0 => String::new(),
        1 => format!("did you mean {}? ", names[0]),
        _ => format!(
            "did you mean {} or {}? ",
            names[..names.len() - 1].join(", "),
            names[names.len() - 1]
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mistyped_name_gets_the_nearest_shipped_ones_and_a_missing_file_says_so() {
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(
            suggestion("ecp505-stabilise"),
            "did you mean `ecp505-stabilize`? "
        );
        assert!(suggestion("cart-pole").contains("`cart-pole-stabilize`"));
        assert_eq!(suggestion("zzzzzzzzzzzz"), "");
        let e = read("ecp505-stabilise").unwrap_err().to_string();
        assert!(
            e.starts_with("unknown preset `ecp505-stabilise`: did you mean `ecp505-stabilize`?"),
            "{e}"
        );
        assert!(e.contains("`pendulab presets`") && e.len() < 200, "{e}");
        let e = read("presets/missing.toml").unwrap_err().to_string();
        assert_eq!(e, "presets/missing.toml: no such file");
    }
}

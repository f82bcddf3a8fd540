//! `--set KEY=VALUE`: override any field of a preset by its dotted TOML path; numeric
//! segments index arrays (`controller.targets.0.eta_f=[0.0,0.1]`).

use super::PresetError;

/// Split `KEY=VALUE[,KEY=VALUE]...` at the commas between overrides (not those inside
/// an array, an inline table or a quoted string).
pub fn split_list(spec: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut start = 0;
    for (i, c) in spec.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth <= 0 => {
                out.push(spec[start..i].trim().to_string());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(spec[start..].trim().to_string());
    out.retain(|s| !s.is_empty());
    out
}

/// A short name for a variant given by overrides: `controller.kind=lqr` is `lqr`,
/// `controller.tau_c=0.8` is `tau_c=0.8`, several are joined by spaces.
pub fn variant_label(overrides: &[String]) -> String {
    let parts: Vec<String> = overrides
        .iter()
        .map(|o| {
            let (k, v) = o.split_once('=').unwrap_or((o, ""));
            let (k, v) = (k.trim(), v.trim().trim_matches('"'));
            match k {
                "controller.kind" => v.to_string(),
                _ => format!("{}={v}", k.strip_prefix("controller.").unwrap_or(k)),
            }
        })
        .collect();
    if parts.is_empty() {
        "same".into()
    } else {
        parts.join(" ")
    }
}

/// Longest key of an override (characters): the deepest field's path is a few dozen.
pub const MAX_KEY_LEN: usize = 128;
/// Most segments of a key (`controller.targets.0.eta_f.3` has five).
pub const MAX_KEY_DEPTH: usize = 8;
/// Longest value of an override (characters).
pub const MAX_VALUE_LEN: usize = 16 * 1024;
/// Deepest nesting of brackets and braces in a value (a target list is three deep).
pub const MAX_VALUE_NESTING: usize = 8;

/// The override as it may be shown in a message: control characters escaped, cut to a
/// readable length.
fn shown(spec: &str) -> String {
    let escaped: String = spec.chars().flat_map(char::escape_default).collect();
    if escaped.chars().count() > 80 {
        let head: String = escaped.chars().take(60).collect();
        format!("{head}... ({} characters)", spec.chars().count())
    } else {
        escaped
    }
}

/// Apply one `KEY=VALUE` override (dotted TOML path; numeric segments index arrays).
/// The key's length and depth and the value's length and nesting are bounded before
/// anything is parsed, and a control character (a newline would smuggle a second line
/// of TOML in) is refused.
pub fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), PresetError> {
    let err = |message: String| PresetError::Override {
        spec: shown(spec),
        message,
    };
    if let Some(c) = spec.chars().find(|c| c.is_control()) {
        return Err(err(format!(
            "contains the control character {}: an override is one line of text",
            c.escape_default()
        )));
    }
    let (key, raw) = spec
        .split_once('=')
        .ok_or_else(|| err("expected KEY=VALUE, e.g. plant.m2=1.7".into()))?;
    let (key, raw) = (key.trim(), raw.trim());
    if key.chars().count() > MAX_KEY_LEN || key.split('.').count() > MAX_KEY_DEPTH {
        return Err(err(format!(
            "the key is longer than any field's path (at most {MAX_KEY_LEN} characters and {MAX_KEY_DEPTH} dotted parts)"
        )));
    }
    if raw.chars().count() > MAX_VALUE_LEN {
        return Err(err(format!(
            "the value is longer than any field takes (at most {MAX_VALUE_LEN} characters)"
        )));
    }
    let mut depth = 0usize;
    let mut deepest = 0usize;
    for c in raw.chars() {
        match c {
            '[' | '{' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    if deepest > MAX_VALUE_NESTING {
        return Err(err(format!(
            "the value nests {deepest} deep, more than any field (at most {MAX_VALUE_NESTING})"
        )));
    }
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(err(
            "the key must be a dotted path such as controller.tau_c".into(),
        ));
    }
    // A TOML literal if it parses as one (numbers, booleans, arrays, inline tables),
    // otherwise a bare string (so `controller.kind=none` works).
    // A whole number too big for TOML's integers (`1000...0`) is the number it reads as.
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("just parsed"),
        Err(_) => match raw.trim().parse::<f64>() {
            Ok(v)
                if raw
                    .trim()
                    .bytes()
                    .all(|b| b.is_ascii_digit() || b == b'-' || b == b'+') =>
            {
                toml::Value::Float(v)
            }
            _ => toml::Value::String(raw.to_string()),
        },
    };
    let segments: Vec<&str> = key.split('.').collect();
    let mut node = table;
    for (i, seg) in segments.iter().enumerate() {
        let last = i + 1 == segments.len();
        let next_is_index = !last && segments[i + 1].parse::<usize>().is_ok();
        if last {
            node.insert((*seg).to_string(), value);
            return Ok(());
        }
        let entry = node.entry(seg.to_string()).or_insert_with(|| {
            if next_is_index {
                toml::Value::Array(Vec::new())
            } else {
                toml::Value::Table(toml::Table::new())
            }
        });
        if next_is_index {
            let idx: usize = segments[i + 1].parse().expect("checked above");
            let toml::Value::Array(arr) = entry else {
                return Err(err(format!(
                    "`{}` is not an array",
                    segments[..=i].join(".")
                )));
            };
            if idx > arr.len() {
                return Err(err(format!(
                    "index {idx} is past the end of `{}` (length {})",
                    segments[..=i].join("."),
                    arr.len()
                )));
            }
            if idx == arr.len() {
                arr.push(toml::Value::Table(toml::Table::new()));
            }
            if i + 2 == segments.len() {
                arr[idx] = value;
                return Ok(());
            }
            let toml::Value::Table(t) = &mut arr[idx] else {
                return Err(err(format!(
                    "`{}` is not a table",
                    segments[..=i + 1].join(".")
                )));
            };
            // Continue below the indexed element: skip the index segment.
            return apply_rest(t, &segments[i + 2..], value, spec);
        }
        let toml::Value::Table(t) = entry else {
            return Err(err(format!(
                "`{}` is not a table",
                segments[..=i].join(".")
            )));
        };
        node = t;
    }
    Ok(())
}

/// The rest of an override path below an array element.
fn apply_rest(
    table: &mut toml::Table,
    rest: &[&str],
    value: toml::Value,
    spec: &str,
) -> Result<(), PresetError> {
    let key = rest.join(".");
    let raw = toml::to_string(&toml::Table::from_iter([("v".to_string(), value)]))
        .expect("a value serialises");
    let raw = raw.trim_start_matches("v = ").trim_end();
    apply_override(table, &format!("{key}={raw}")).map_err(|e| match e {
        PresetError::Override { message, .. } => PresetError::Override {
            spec: spec.into(),
            message,
        },
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_split_at_top_level_commas_only() {
        assert_eq!(
            split_list("controller.kind=lqr, controller.lqr_q=[1.0, 2.0], controller.targets=[{xi_f = [0.0, 0.0], eta_f = [0.1, 0.0]}]"),
            vec![
                "controller.kind=lqr",
                "controller.lqr_q=[1.0, 2.0]",
                "controller.targets=[{xi_f = [0.0, 0.0], eta_f = [0.1, 0.0]}]"
            ]
        );
        assert_eq!(
            split_list("name=\"a, b\",x=1"),
            vec!["name=\"a, b\"", "x=1"]
        );
        assert!(split_list(" , ").is_empty());
        assert_eq!(
            variant_label(&["controller.kind=lqr".into(), "controller.tau_c=0.8".into()]),
            "lqr tau_c=0.8"
        );
    }

    #[test]
    fn keys_and_values_out_of_all_proportion_are_refused_at_once_and_shown_short() {
        let mut t = toml::Table::new();
        let deep = format!("{}=1", vec!["a"; 10_000].join("."));
        let start = std::time::Instant::now();
        let e = apply_override(&mut t, &deep).unwrap_err().to_string();
        assert!(start.elapsed() < std::time::Duration::from_millis(50));
        assert!(
            e.contains("longer than any field's path") && e.len() < 200,
            "{e}"
        );
        let nested = format!("controller.q={}", "[".repeat(5000));
        let e = apply_override(&mut t, &nested).unwrap_err().to_string();
        assert!(e.contains("nests") && e.len() < 200, "{e}");
        let e = apply_override(&mut t, "plant.m1=0.2\n[plant]\nm2=5")
            .unwrap_err()
            .to_string();
        assert!(e.contains("control character \\n"), "{e}");
        assert!(t.is_empty(), "nothing was applied");
        // Real paths pass.
        apply_override(&mut t, "controller.targets.0.eta_f=[0.0, 0.1]").unwrap();
    }
}

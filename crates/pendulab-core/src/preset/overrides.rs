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

/// Apply one `KEY=VALUE` override (dotted TOML path; numeric segments index arrays).
pub fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), PresetError> {
    let err = |message: String| PresetError::Override {
        spec: spec.into(),
        message,
    };
    let (key, raw) = spec
        .split_once('=')
        .ok_or_else(|| err("expected KEY=VALUE, e.g. plant.m2=1.7".into()))?;
    let (key, raw) = (key.trim(), raw.trim());
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(err(
            "the key must be a dotted path such as controller.tau_c".into(),
        ));
    }
    // A TOML literal if it parses as one (numbers, booleans, arrays, inline tables),
    // otherwise a bare string (so `controller.kind=none` works).
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("just parsed"),
        Err(_) => toml::Value::String(raw.to_string()),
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
}

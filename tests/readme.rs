//! The README says what the code does: its settings table is the one the settings'
//! description writes.

const README: &str = include_str!("../README.md");

#[test]
fn the_readme_settings_rows_are_the_described_settings_in_order() {
    let rows = pendulab_core::preset::settings::markdown_rows();
    let table: Vec<&str> = README
        .lines()
        .filter(|l| {
            [
                "controller.",
                "simulation.",
                "sensors.",
                "actuator.",
                "estimator.",
            ]
            .iter()
            .any(|t| l.starts_with(&format!("| `{t}")) && !l.starts_with("| `sensors.<"))
        })
        .collect();
    let missing: Vec<&String> = rows
        .iter()
        .filter(|r| !table.contains(&r.as_str()))
        .collect();
    let extra: Vec<&&str> = table
        .iter()
        .filter(|l| !rows.iter().any(|r| r == *l))
        .collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "README rows to add (generated): {missing:#?}\nREADME rows that no setting writes: {extra:#?}"
    );
    let order: Vec<&String> = rows
        .iter()
        .filter(|r| table.contains(&r.as_str()))
        .collect();
    assert_eq!(order.len(), table.len());
    for (r, t) in order.iter().zip(&table) {
        assert_eq!(
            r.as_str(),
            *t,
            "the README's rows follow the description's order"
        );
    }
}

/// The cells of the README's row that starts with `start`.
fn row(start: &str) -> Option<Vec<String>> {
    let line = README.lines().find(|l| l.starts_with(start))?;
    Some(
        line.trim_matches('|')
            .split(" | ")
            .map(|c| c.trim().to_string())
            .collect(),
    )
}

#[test]
fn the_decisions_by_machine_table_says_what_the_code_counts_on_every_machine() {
    let section = README
        .split("### Decisions by machine")
        .nth(1)
        .expect("the README has a table *Decisions by machine*");
    assert!(
        section.contains("cargo run --release --example figures"),
        "the table says how it is made"
    );
    let time = |c: &str| {
        c.strip_suffix(" us")
            .and_then(|v| v.parse::<f64>().ok())
            .is_some_and(|v| v > 0.0)
    };
    for m in pendulab_core::machine::MACHINES {
        let preset = pendulab_core::Preset::load(m.default_preset, &[]).unwrap();
        let (first, along) = pendulab_core::analysis::prediction_counts(&preset);
        let cells = row(&format!("| `{}` | `{}` (", m.id, m.default_preset))
            .unwrap_or_else(|| panic!("no row for the {} (run the figures example)", m.id));
        assert_eq!(cells.len(), 7, "{cells:?}");
        assert!(
            time(&cells[2]) && time(&cells[4]) && time(&cells[6]),
            "{cells:?}"
        );
        assert_eq!(
            cells[3],
            first.to_string(),
            "{}: the first decision's predictions",
            m.id
        );
        let head: Vec<String> = along.iter().take(6).map(|c| c.to_string()).collect();
        let mean = along.iter().sum::<usize>() as f64 / along.len() as f64;
        let want = format!(
            "{}, ... ({} decisions, mean {mean:.2})",
            head.join(", "),
            along.len()
        );
        assert_eq!(cells[5], want, "{}: the predictions along its run", m.id);
    }
}

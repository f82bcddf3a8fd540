//! The README says what the code does: its settings table is the one the settings'
//! description writes.

const README: &str = include_str!("../README.md");

#[test]
fn the_readme_settings_rows_are_the_described_settings_in_order() {
    let rows = pendulab_core::preset::settings::markdown_rows();
    let table: Vec<&str> = README
        .lines()
        .filter(|l| l.starts_with("| `controller.") || l.starts_with("| `simulation."))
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

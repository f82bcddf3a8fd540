//! The README's table *Decisions by machine*, written from the benchmarks' own output:
//!
//! ```sh
//! cargo bench -p pendulab-core --bench core -- ": "   # criterion's medians, per machine
//! cargo run --release --example figures               # the table, from target/criterion
//! ```
//!
//! The times are criterion's medians; the counts (predictions, decisions) are the code's
//! own, and `tests/readme.rs` checks that the README's table still says them.

use pendulab_core::machine::MACHINES;
use pendulab_core::preset::Preset;
use std::path::Path;

/// Criterion's median of benchmark `id`, in microseconds.
fn median_us(root: &Path, id: &str) -> Option<f64> {
    // Criterion's folder name for an id: these characters become `_`.
    let dir: String = id
        .chars()
        .map(|c| if "?\"/\\*<>:|^".contains(c) { '_' } else { c })
        .collect();
    let text = std::fs::read_to_string(root.join(dir).join("new/estimates.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some(v["median"]["point_estimate"].as_f64()? / 1e3)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/criterion");
    let us = |id: &str| {
        median_us(&root, id).map_or("(not measured)".to_string(), |v| {
            if v < 10.0 {
                format!("{v:.1} us")
            } else {
                format!("{v:.0} us")
            }
        })
    };
    println!("| machine | preset (`np`) | first decision | its predictions | decisions along the run: mean time | predictions each (mean) | one prediction |");
    println!("|---|---|---|---|---|---|---|");
    for m in MACHINES {
        let name = m.default_preset;
        let preset = Preset::load(name, &[]).expect("shipped presets are valid");
        let np = preset.controller.n_params;
        let (first, along) = pendulab_core::analysis::prediction_counts(&preset);
        let n = along.len();
        let run = median_us(&root, &format!("{name}: the run's {n} decisions"))
            .map_or("(not measured)".to_string(), |v| {
                format!("{:.1} us", v / n as f64)
            });
        let head: Vec<String> = along.iter().take(6).map(|c| c.to_string()).collect();
        let mean = along.iter().sum::<usize>() as f64 / n.max(1) as f64;
        println!(
            "| `{}` | `{name}` ({np}) | {} | {first} | {run} | {}, ... ({n} decisions, mean {mean:.2}) | {} |",
            m.id,
            us(&format!("{name}: decision np={np}")),
            head.join(", "),
            us(&format!("{name}: prediction np={np}")),
        );
    }
}

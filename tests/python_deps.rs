//! The Python extension is built on the library without the window: its dependency tree
//! (normal and build dependencies, as maturin compiles them) holds no GUI crate, and
//! stays small. A GUI crate that comes in fails here, by name and by the path it came
//! through.

use std::process::Command;

/// Crates of the window, the renderer, the file dialogs and the UI tests.
const GUI: &[&str] = &[
    "eframe",
    "egui",
    "egui-winit",
    "egui-wgpu",
    "egui_kittest",
    "egui_plot",
    "winit",
    "wgpu",
    "glow",
    "rfd",
    "ctrlc",
    "indicatif",
    "clap",
];

/// Most crates the extension may compile (it had 375 with the whole application).
const MAX_CRATES: usize = 150;

fn tree(extra: &[&str]) -> String {
    let o = Command::new(env!("CARGO"))
        .args([
            "tree",
            "-p",
            "pendulab-python",
            "-e",
            "normal,build",
            "--offline",
        ])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(
        o.status.success(),
        "cargo tree: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn the_python_extension_compiles_no_gui_crate_and_few_crates() {
    let flat = tree(&["--prefix", "none"]);
    let crates: std::collections::BTreeSet<&str> = flat
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            Some((w.next()?, w.next()?))
        })
        .map(|(name, _)| name)
        .collect();
    for gui in GUI {
        if crates.contains(gui) {
            let path = tree(&["-i", gui]);
            panic!("the Python extension depends on {gui}:\n{path}");
        }
    }
    // Name and version: two versions of one crate are two crates to compile.
    let versions: std::collections::BTreeSet<String> = flat
        .lines()
        .map(|l| l.split_whitespace().take(2).collect::<Vec<_>>().join(" "))
        .filter(|l| !l.is_empty())
        .collect();
    assert!(
        versions.len() <= MAX_CRATES,
        "{} crates (at most {MAX_CRATES}): {versions:?}",
        versions.len()
    );
}

//! The catalogue from its files: every model file in `src/model/` and every machine
//! description in `src/machine/` becomes a module, every `pub const NAME: MachineSpec`
//! of a description joins `MACHINES` (in the order of its `order` field), and every
//! preset in `presets/` is shipped (by machine in that order, the machine's default
//! preset first, then by file name). Adding a machine is its model file, its
//! description file and its presets: nothing here or elsewhere lists them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The `.rs` files of `dir` but `skip`, by name.
fn sources(dir: &Path, skip: &[&str]) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .filter(|p| !skip.iter().any(|s| p.file_name().is_some_and(|n| n == *s)))
        .collect();
    v.sort();
    v
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

/// The string literal after `field: ` in `block`, if it has one.
fn field_str(block: &str, field: &str) -> Option<String> {
    let at = block.find(&format!("\n    {field}: \""))?;
    let rest = &block[at + field.len() + 8..];
    Some(rest[..rest.find('"')?].to_string())
}

/// A machine description found in a file.
struct Spec {
    module: String,
    name: String,
    id: String,
    order: u32,
    default_preset: String,
}

fn specs(path: &Path) -> Vec<Spec> {
    let text = std::fs::read_to_string(path).unwrap();
    let marker = ": MachineSpec = MachineSpec {";
    let starts: Vec<usize> = text.match_indices(marker).map(|(i, _)| i).collect();
    let mut out = Vec::new();
    for (k, &at) in starts.iter().enumerate() {
        let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        let decl = &text[line_start..at];
        let name = decl
            .strip_prefix("pub const ")
            .unwrap_or_else(|| {
                panic!(
                    "{}: a machine description is `pub const NAME: MachineSpec = MachineSpec {{`",
                    path.display()
                )
            })
            .trim()
            .to_string();
        let end = starts.get(k + 1).copied().unwrap_or(text.len());
        let block = &text[at..end];
        let get = |f: &str| {
            field_str(block, f).unwrap_or_else(|| {
                panic!("{}: {name} needs a literal `{f}: \"...\"`", path.display())
            })
        };
        let order = block
            .find("\n    order: ")
            .and_then(|i| {
                let rest = &block[i + 12..];
                rest[..rest.find(',')?].trim().parse().ok()
            })
            .unwrap_or_else(|| panic!("{}: {name} needs `order: N,`", path.display()));
        out.push(Spec {
            module: stem(path),
            id: get("id"),
            default_preset: get("default_preset"),
            name,
            order,
        });
    }
    out
}

/// The machine a preset's text names (`[plant] machine = "..."`; the default's id when
/// it names none).
fn preset_machine(text: &str, default: &str) -> String {
    let mut in_plant = false;
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            in_plant = l == "[plant]";
            continue;
        }
        if let Some((k, v)) = l.split_once('=') {
            if (in_plant && k.trim() == "machine") || k.trim() == "plant.machine" {
                return v.trim().trim_matches('"').to_string();
            }
        }
    }
    default.to_string()
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let src = root.join("src");
    let presets_dir = root.join("../../presets");
    for d in [src.join("model"), src.join("machine"), presets_dir.clone()] {
        println!("cargo:rerun-if-changed={}", d.display());
    }

    let mut models = String::new();
    for p in sources(&src.join("model"), &["mod.rs"]) {
        let m = stem(&p);
        let _ = writeln!(
            models,
            "#[path = {:?}]\nmod {m};\npub use {m}::*;",
            p.display().to_string()
        );
    }
    std::fs::write(out.join("models.rs"), models).unwrap();

    let mut machines = String::new();
    let mut all = Vec::new();
    for p in sources(&src.join("machine"), &["mod.rs", "draw.rs"]) {
        let _ = writeln!(
            machines,
            "#[path = {:?}]\nmod {};",
            p.display().to_string(),
            stem(&p)
        );
        all.extend(specs(&p));
    }
    all.sort_by_key(|s| s.order);
    for w in all.windows(2) {
        assert!(
            w[0].order != w[1].order,
            "machines {} and {} share order {}",
            w[0].id,
            w[1].id,
            w[0].order
        );
    }
    let _ = writeln!(
        machines,
        "/// Every machine pendulab knows, in catalogue order (the default first).\npub static MACHINES: &[&MachineSpec] = &[{}];",
        all.iter().map(|s| format!("&{}::{}", s.module, s.name)).collect::<Vec<_>>().join(", ")
    );
    std::fs::write(out.join("machines.rs"), machines).unwrap();

    // Presets: by machine in catalogue order, the machine's default first, then by name.
    let default_id = all.first().map(|s| s.id.clone()).unwrap_or_default();
    let mut presets: Vec<(usize, bool, String, PathBuf)> = Vec::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(&presets_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    for p in names {
        let text = std::fs::read_to_string(&p).unwrap();
        let name = stem(&p);
        let id = preset_machine(&text, &default_id);
        let m = all
            .iter()
            .position(|s| s.id == id)
            .unwrap_or_else(|| panic!("{}: no machine `{id}`", p.display()));
        presets.push((m, name != all[m].default_preset, name, p));
    }
    presets.sort();
    for s in &all {
        assert!(
            presets.iter().any(|p| p.2 == s.default_preset),
            "the {}'s default preset {} is not in presets/",
            s.id,
            s.default_preset
        );
    }
    let mut shipped = String::from("&[\n");
    for (_, _, name, p) in &presets {
        let _ = writeln!(
            shipped,
            "    ShippedPreset {{ name: {name:?}, text: include_str!({:?}) }},",
            p.display().to_string()
        );
    }
    shipped.push(']');
    std::fs::write(out.join("presets.rs"), shipped).unwrap();
}

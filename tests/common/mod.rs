//! What the command-line tests share: running the binary, reading what it wrote, and
//! the catalogue's presets by machine (so an added machine is tested without editing
//! a test).
#![allow(dead_code)]

use pendulab_core::machine::MachineSpec;
use pendulab_core::preset::{Preset, SHIPPED};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `pendulab` binary, ready to be given arguments.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pendulab"));
    // The web app's address is the user's setting: no test inherits one.
    c.env_remove("PENDULAB_WEB_URL");
    c
}

/// `pendulab ARGS` in the test's folder.
pub fn pendulab(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

/// `pendulab ARGS` in `cwd`.
pub fn pendulab_in(args: &[&str], cwd: &Path) -> Output {
    bin()
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs")
}

/// Bytes as text (lossy).
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// What a command printed on stderr.
pub fn stderr(o: &Output) -> String {
    text(&o.stderr)
}

/// A JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("the file exists"))
        .expect("the file is JSON")
}

/// The lines of a CSV text split at its commas.
pub fn rows(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

/// The files of a folder (not the hidden ones), by name, with their bytes.
pub fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// FNV-1a (64 bits) of `bytes`: the fingerprint the run-file hashes are written in.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The shipped presets of machine `m`, in catalogue order.
pub fn presets_of(m: &MachineSpec) -> Vec<&'static str> {
    SHIPPED
        .iter()
        .filter(|p| Preset::load(p.name, &[]).is_ok_and(|q| q.machine.id == m.id))
        .map(|p| p.name)
        .collect()
}

/// Every machine's default preset (its `-stabilize` one), one per machine of the
/// catalogue.
pub fn stabilize_presets() -> Vec<&'static str> {
    pendulab_core::machine::MACHINES
        .iter()
        .map(|m| m.default_preset)
        .collect()
}

/// The firmware's ELF `binary` for `board` (`pendulab-firmware`, `float-check`), built
/// with `firmware/build.sh` if it is not there yet.
pub fn firmware_binary(board: &str, binary: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let f = root
        .join(pendulab_lab::pil::firmware_path(board))
        .with_file_name(binary);
    if !f.is_file() {
        let o = Command::new(root.join("firmware/build.sh"))
            .arg(board)
            .output()
            .expect("firmware/build.sh runs");
        assert!(
            o.status.success(),
            "firmware/build.sh {board}: {}",
            stderr(&o)
        );
    }
    assert!(
        f.is_file(),
        "{} is missing: build it with firmware/build.sh {board} (and install qemu-system-arm)",
        f.display()
    );
    f
}

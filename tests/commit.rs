//! A result set is all old or all new after a signal at any instant of its commit: for
//! `run`, `compare` and each study, stopped at every step of the commit (the test hook
//! `PENDULAB_COMMIT_HOOK`) by SIGINT, SIGTERM and SIGKILL, the folder holds exactly the
//! earlier set or exactly the new one, and the next command removes what a SIGKILL left.

#![cfg(unix)]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Every file under `dir` with its bytes (relative paths).
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, p: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(p).unwrap().flatten() {
            let path = e.path();
            if path.is_dir() {
                walk(base, &path, out);
            } else {
                let rel = path.strip_prefix(base).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    if dir.is_dir() {
        walk(dir, dir, &mut out);
    }
    out
}

fn run_to(args: &[&str], cwd: &Path, out: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .args(["--out", out])
        .current_dir(cwd)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn siblings(cwd: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(cwd)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

/// `new` over `old` in `out`, stopped at each step by each signal.
fn interrupted_everywhere(name: &str, old: &[&str], new: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    // The two sets, made whole, to compare with.
    run_to(old, cwd, "old");
    run_to(new, cwd, "new");
    let (old_set, new_set) = (tree(&cwd.join("old")), tree(&cwd.join("new")));
    assert!(old_set != new_set, "{name}: the two sets must differ");
    for step in ["staged", "carried", "swapped"] {
        for signal in ["INT", "TERM", "KILL"] {
            let case = format!("{name}, SIG{signal} at {step}");
            // The folder starts as the earlier set (and a file of the user's).
            let out = cwd.join("out");
            let _ = std::fs::remove_dir_all(&out);
            run_to(old, cwd, "out");
            std::fs::write(out.join("notes.txt"), b"mine").unwrap();
            let marker = cwd.join(format!("marker-{step}-{signal}"));
            let mut child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
                .args(new)
                .args(["--out", "out"])
                .env(
                    "PENDULAB_COMMIT_HOOK",
                    format!("{step}:{}", marker.display()),
                )
                .current_dir(cwd)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            let start = Instant::now();
            while !marker.exists() {
                assert!(
                    start.elapsed() < Duration::from_secs(120),
                    "{case}: never reached"
                );
                std::thread::sleep(Duration::from_millis(10));
            }
            let ok = Command::new("kill")
                .args([format!("-{signal}"), child.id().to_string()])
                .status()
                .unwrap();
            assert!(ok.success());
            let status = child.wait().unwrap();
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            std::fs::remove_file(&marker).unwrap();
            if signal == "KILL" {
                assert_eq!(status.code(), None, "{case}: killed");
            } else {
                assert_eq!(status.code(), Some(130), "{case}: {err}");
                // Progress lines may come first; the last says what happened, once.
                let last = err.trim().lines().last().unwrap_or("");
                assert!(last.starts_with("interrupted"), "{case}: {err}");
                assert_eq!(err.matches("interrupted").count(), 1, "{case}: {err}");
                let written = last.contains("written whole");
                assert_eq!(written, step == "swapped", "{case}: {last}");
            }
            let mut now = tree(&out);
            assert_eq!(
                now.remove("notes.txt").as_deref(),
                Some(&b"mine"[..]),
                "{case}: the user's file is kept"
            );
            let whole = if now == old_set {
                "old"
            } else if now == new_set {
                "new"
            } else {
                panic!("{case}: a mixture: {:?}", now.keys().collect::<Vec<_>>());
            };
            // Before the swap the old set stands; from the swap on, the new one.
            let want = if step == "swapped" { "new" } else { "old" };
            assert_eq!(whole, want, "{case}");
            if signal == "KILL" {
                // What the killed process left beside the folder goes with the next command.
                run_to(
                    &[
                        "run",
                        "ecp505-stabilize",
                        "--duration",
                        "0.5",
                        "--no-timing",
                    ],
                    cwd,
                    "out",
                );
            }
            assert!(siblings(cwd).is_empty(), "{case}: left {:?}", siblings(cwd));
        }
    }
}

#[test]
fn a_run_over_an_earlier_run_is_old_or_new_at_every_step_and_signal() {
    interrupted_everywhere(
        "run",
        &[
            "run",
            "cart-pole-stabilize",
            "--duration",
            "1",
            "--no-timing",
        ],
        &["run", "ecp505-stabilize", "--duration", "1", "--no-timing"],
    );
}

#[test]
fn a_comparison_over_an_earlier_one_is_old_or_new_at_every_step_and_signal() {
    interrupted_everywhere(
        "compare",
        &[
            "compare",
            "cart-pole-stabilize",
            "--with",
            "controller.kind=lqr",
            "--duration",
            "1",
            "--no-timing",
        ],
        &[
            "compare",
            "ecp505-stabilize",
            "--with",
            "controller.tau_c=0.4",
            "--duration",
            "1",
            "--no-timing",
        ],
    );
}

#[test]
fn each_study_over_an_earlier_one_is_old_or_new_at_every_step_and_signal() {
    let studies: [(&str, &[&str]); 5] = [
        ("contraction", &["--radii", "3", "--angles", "4"]),
        ("return-map", &[]),
        ("basin", &["--n", "3", "--decisions", "4"]),
        ("robustness", &["--n", "3"]),
        ("disturbance", &["--magnitudes", "3", "--phases", "2"]),
    ];
    for (study, opts) in studies {
        // The earlier set: another preset and a coarser grid.
        let mut old = vec!["analyze", study, "cart-pole-stabilize"];
        old.extend_from_slice(opts);
        let mut new = vec!["analyze", study, "ecp505-deadbeat"];
        new.extend_from_slice(opts);
        interrupted_everywhere(study, &old, &new);
    }
}

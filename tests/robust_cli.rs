//! The command line under hostile conditions: long runs, full disks, blocked names,
//! killed runs, and inputs that used to get through. Every refusal is status 2, one line,
//! and writes nothing.

mod common;

use common::*;
use std::path::Path;
use std::process::Command;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        // The set's manifest is part of every result folder.
        .filter(|n| n != ".pendulab-set")
        .collect();
    v.sort();
    v
}

/// A refused command: status 2, one line naming what, and nothing written.
fn refused(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(args, dir.path());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    assert!(
        names(dir.path()).is_empty(),
        "{args:?} wrote {:?}",
        names(dir.path())
    );
}

#[test]
fn every_writes_every_nth_step_and_keeps_the_whole_section() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "run",
            "ecp505-stabilize",
            "--every",
            "10",
            "--no-timing",
            "--out",
            "a",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = pendulab_in(
        &["run", "ecp505-stabilize", "--no-timing", "--out", "b"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read_to_string(dir.path().join("a/trajectory.csv")).unwrap();
    let b = std::fs::read_to_string(dir.path().join("b/trajectory.csv")).unwrap();
    assert_eq!(a.lines().count(), 1 + 1000);
    // Row k of the thinned file is row 10 k of the whole one, to the byte.
    let whole: Vec<&str> = b.lines().skip(1).collect();
    for (k, line) in a.lines().skip(1).enumerate() {
        assert_eq!(line, whole[10 * k]);
    }
    for f in ["section.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(dir.path().join("a").join(f)).unwrap(),
            std::fs::read(dir.path().join("b").join(f)).unwrap(),
            "{f} does not depend on --every"
        );
    }
    refused(&["run", "ecp505-stabilize", "--every", "0"], &["--every"]);
    refused(&["run", "ecp505-stabilize", "--every", "x"], &["--every"]);
}

#[test]
fn a_run_too_large_for_the_disk_is_refused_before_it_starts() {
    // 1e9 plant steps of the double cart-pole write about 200 GB: more than any folder
    // here has free (RAM-backed /dev/shm where there is one).
    let shm = Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let dir = tempfile::tempdir_in(&base).unwrap();
    let o = pendulab_in(
        &[
            "run",
            "double-cart-pole-stabilize",
            "--duration",
            "1e6",
            "--out",
            "huge",
        ],
        dir.path(),
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("GB") && err.contains("free") && err.contains("--every"),
        "{err}"
    );
    assert!(!dir.path().join("huge").exists(), "nothing created");
}

#[test]
fn a_blocked_name_leaves_the_old_set_whole_and_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &["run", "ecp505-stabilize", "--no-timing", "--out", "res"],
        dir.path(),
    );
    assert!(o.status.success());
    let out = dir.path().join("res");
    let before: Vec<Vec<u8>> = ["trajectory.csv", "section.csv"]
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    // summary.json becomes a folder: the new set cannot be whole.
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::create_dir(out.join("summary.json")).unwrap();
    let o = pendulab_in(
        &[
            "run",
            "ecp505-stabilize",
            "--set",
            "initial.theta=0.2",
            "--no-timing",
            "--out",
            "res",
        ],
        dir.path(),
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("summary.json"), "names the path: {err}");
    for (f, old) in ["trajectory.csv", "section.csv"].iter().zip(&before) {
        assert_eq!(&std::fs::read(out.join(f)).unwrap(), old, "{f} untouched");
    }
    assert_eq!(
        names(&out),
        ["section.csv", "summary.json", "trajectory.csv"]
    );
}

#[test]
fn stale_temporary_files_of_killed_runs_are_cleaned() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    std::fs::create_dir(&out).unwrap();
    // A process id that is not running (the kernel's limit is far below this).
    for stale in [
        ".trajectory.csv.tmp-999999999-0",
        ".summary.json.tmp-999999999",
        ".section.csv.bak-999999999",
    ] {
        std::fs::write(out.join(stale), b"half").unwrap();
    }
    std::fs::write(out.join("notes.txt"), b"mine").unwrap();
    let o = pendulab_in(
        &["run", "ecp505-stabilize", "--duration", "1", "--out", "res"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        names(&out),
        ["notes.txt", "section.csv", "summary.json", "trajectory.csv"]
    );
}

#[cfg(unix)]
#[test]
fn sigterm_and_sigint_remove_the_temporary_files() {
    for signal in ["TERM", "INT"] {
        let dir = tempfile::tempdir().unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
            .args([
                "run",
                "ecp505-stabilize",
                "--duration",
                "100000",
                "--every",
                "100",
                "--out",
                "res",
            ])
            .current_dir(dir.path())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Wait until the run is writing its set, in the folder beside `res`.
        let start = std::time::Instant::now();
        while !names(dir.path()).iter().any(|n| n.starts_with(".res.new-")) {
            assert!(start.elapsed().as_secs() < 20, "the run never started");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let status = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let code = child.wait().unwrap().code();
        assert_eq!(code, Some(130), "SIG{signal}");
        assert!(
            names(dir.path()).is_empty(),
            "SIG{signal} left {:?}",
            names(dir.path())
        );
    }
}

#[test]
fn inputs_that_used_to_get_through_are_refused() {
    refused(&["run", "/dev/zero"], &["/dev/zero", "not a regular file"]);
    refused(
        &[
            "analyze",
            "robustness",
            "ecp505-stabilize",
            "--x",
            "m2",
            "--y",
            "m2",
            "--out",
            "o",
        ],
        &["must differ from x"],
    );
    refused(
        &[
            "analyze",
            "robustness",
            "ecp505-stabilize",
            "--samples",
            "4",
            "--params",
            "m1,m1",
            "--out",
            "o",
        ],
        &["named twice"],
    );
    refused(
        &[
            "analyze",
            "robustness",
            "ecp505-stabilize",
            "--params",
            "foo",
            "--out",
            "o",
        ],
        &["--params", "--samples"],
    );
    refused(
        &[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--theta-max",
            "5",
            "--out",
            "o",
        ],
        &["theta_max", "angle_limit"],
    );
    refused(
        &[
            "analyze",
            "contraction",
            "ecp505-stabilize",
            "--r-max",
            "1e308",
            "--out",
            "o",
        ],
        &["r_max"],
    );
    refused(
        &[
            "analyze",
            "disturbance",
            "ecp505-stabilize",
            "--max-magnitude",
            "1e308",
            "--out",
            "o",
        ],
        &["max_magnitude"],
    );
    refused(
        &[
            "run",
            "ecp505-stabilize",
            "--set",
            "disturbance.0.kind=impulse",
            "--set",
            "disturbance.0.std=[0.1,0.1,0.1,0.1]",
        ],
        &["disturbance[0].std", "only a sensor_noise"],
    );
    refused(
        &["run", "ecp505-stabilize", "--set", "plant.m1=1e308"],
        &["plant.m1", "[0.000001, 10000] kg"],
    );
    refused(
        &[
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "1",
            "--size",
            "5000x5000",
            "--out",
            "a.png",
        ],
        &["--size", "4096"],
    );
    refused(&["app", "no-such-preset"], &["no-such-preset"]);
    refused(&["app", "ecp505-stabilize", "--speed", "100"], &["--speed"]);
    refused(
        &["app", "ecp505-stabilize", "--set", "plant.m1=-1"],
        &["plant.m1"],
    );
}

#[test]
fn a_preset_name_cannot_drive_the_terminal_and_syntax_errors_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("evil.toml"),
        "name = \"x\\u001b[31mred\\u0007\"\n[simulation]\nduration = 0.5\n",
    )
    .unwrap();
    let o = pendulab_in(&["run", "evil.toml", "--out", "r"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(err.contains("\\u{1b}[31mred"), "{err:?}");
    std::fs::write(
        dir.path().join("broken.toml"),
        "name = \"x\"\n[plant\nm1 = 1\n",
    )
    .unwrap();
    let o = pendulab_in(&["run", "broken.toml", "--out", "s"], dir.path());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("broken.toml:2:"), "{err}");
    assert!(!dir.path().join("s").exists());
}

#[test]
fn an_unwritable_output_is_status_2_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a-file"), b"x").unwrap();
    let o = pendulab_in(
        &[
            "analyze",
            "return-map",
            "ecp505-stabilize",
            "--out",
            "a-file",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("a-file"));
    let o = pendulab_in(
        &[
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "0",
            "--out",
            "a-file/x.png",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("a-file"));
}

/// Peak resident memory (kB) of a finished `pendulab` run of `args`.
#[cfg(target_os = "linux")]
#[allow(clippy::zombie_processes)] // reaped by wait4, which also gives its usage
fn peak_rss_kb(args: &[&str], cwd: &Path) -> i64 {
    let child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut status = 0;
    // SAFETY: wait4 on our own child fills the status and usage it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(r, child.id() as i32);
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "{args:?}"
    );
    usage.ru_maxrss
}

#[cfg(target_os = "linux")]
#[test]
fn a_screenshot_far_into_a_run_takes_no_more_memory_than_one_near_its_start_plus_64_mb() {
    let dir = tempfile::tempdir().unwrap();
    let near = peak_rss_kb(
        &[
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "10",
            "--size",
            "400x300",
            "--out",
            "a.png",
        ],
        dir.path(),
    );
    let far = peak_rss_kb(
        &[
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "2000",
            "--size",
            "400x300",
            "--out",
            "b.png",
        ],
        dir.path(),
    );
    assert!(
        far - near <= 64 * 1024,
        "{near} kB at 10 s, {far} kB at 2000 s"
    );
}

#[cfg(unix)]
#[test]
fn every_command_interrupted_by_sigint_or_sigterm_exits_130_saying_so() {
    let long: &[&[&str]] = &[
        &[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--n",
            "80",
            "--out",
            "o",
        ],
        &[
            "analyze",
            "contraction",
            "ecp505-stabilize",
            "--radii",
            "200",
            "--angles",
            "200",
            "--out",
            "o",
        ],
        &[
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "100000",
            "--out",
            "a.png",
        ],
        &[
            "record",
            "ecp505-stabilize",
            "--from",
            "50000",
            "--to",
            "50001",
            "--out",
            "a.gif",
        ],
        &[
            "run",
            "ecp505-stabilize",
            "--duration",
            "100000",
            "--every",
            "1000",
            "--out",
            "o",
        ],
        &[
            "compare",
            "ecp505-stabilize",
            "--with",
            "controller.kind=lqr",
            "--duration",
            "100000",
            "--out",
            "o",
        ],
    ];
    for args in long {
        for signal in ["INT", "TERM"] {
            let dir = tempfile::tempdir().unwrap();
            let mut child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
                .args(*args)
                .current_dir(dir.path())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            std::thread::sleep(std::time::Duration::from_millis(700));
            assert!(
                child.try_wait().unwrap().is_none(),
                "{args:?} ended before the signal"
            );
            let ok = Command::new("kill")
                .args([format!("-{signal}"), child.id().to_string()])
                .status()
                .unwrap();
            assert!(ok.success());
            let o = child.wait_with_output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(130), "{args:?} SIG{signal}: {err}");
            let last = err.trim().lines().last().unwrap_or("");
            assert!(
                last.starts_with("interrupted"),
                "{args:?} SIG{signal}: {err}"
            );
            assert!(
                names(dir.path()).is_empty(),
                "{args:?} SIG{signal} left {:?}",
                names(dir.path())
            );
        }
    }
}

#[test]
fn a_renderer_without_a_runtime_folder_says_nothing_of_it() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args([
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "0.1",
            "--size",
            "300x200",
            "--out",
            "a.png",
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // A refusal of a rendering command is one line too.
    let o = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args([
            "record",
            "ecp505-stabilize",
            "--size",
            "10x10",
            "--out",
            "a.gif",
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
}

//! `pendulab run` end to end: files, reproducibility, and bad input (exit status 2).

mod common;

use common::*;
use std::path::Path;
use std::process::{Command, Output};

#[test]
fn run_writes_trajectory_section_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(&["run", "ecp505-stabilize", "--out", "res"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("res");
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = traj.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("t,s,s_dot,theta,theta_dot,force"));
    assert_eq!(lines.count(), 10_000);
    let section = std::fs::read_to_string(out.join("section.csv")).unwrap();
    let mut lines = section.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("k,t,s,s_dot,theta,theta_dot,p1,cost,iterations,solve_us"));
    assert_eq!(lines.count(), 20);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["converged"], true);
    assert_eq!(summary["decisions"], 20);
    assert_eq!(summary["final_state"].as_array().unwrap().len(), 4);
    for key in [
        "max_abs_s",
        "max_abs_force",
        "max_abs_theta",
        "decision_us_median",
        "decision_us_max",
    ] {
        assert!(summary[key].as_f64().unwrap() > 0.0, "{key}");
    }
    assert!(summary["final_state"][2].as_f64().unwrap().abs() < 1e-6);
    // No temporary file is left behind: the three files and the set's manifest.
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            ".pendulab-set",
            "section.csv",
            "summary.json",
            "trajectory.csv"
        ]
    );
    assert_eq!(
        std::fs::read_to_string(out.join(".pendulab-set")).unwrap(),
        "section.csv\nsummary.json\ntrajectory.csv\n"
    );
    let siblings: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(siblings.is_empty(), "{siblings:?}");
}

#[test]
fn np2_section_has_two_parameter_columns_and_open_loop_none() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &["run", "ecp505-deadbeat", "--duration", "2", "--out", "a"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = std::fs::read_to_string(dir.path().join("a/section.csv")).unwrap();
    assert!(
        s.starts_with("k,t,s,s_dot,theta,theta_dot,p1,p2,cost,"),
        "{s}"
    );
    assert_eq!(s.lines().count(), 1 + 4);
    let o = pendulab_in(&["run", "ecp505-open-loop", "--out", "b"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(dir.path().join("b/summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"slide_limit\""), "{summary}");
}

#[test]
fn same_preset_and_seed_give_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let noisy = [
        "--set",
        "disturbance.0.kind=force_noise",
        "--set",
        "disturbance.0.magnitude=0.05",
        "--set",
        "disturbance.0.length=0",
    ];
    for out in ["one", "two"] {
        let mut args = vec!["run", "ecp505-stabilize", "--no-timing", "--out", out];
        args.extend_from_slice(&noisy);
        let o = pendulab_in(&args, dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for file in ["trajectory.csv", "section.csv", "summary.json"] {
        let a = std::fs::read(dir.path().join("one").join(file)).unwrap();
        let b = std::fs::read(dir.path().join("two").join(file)).unwrap();
        assert!(a == b, "{file} differs between identical runs");
    }
    let mut args = vec![
        "run",
        "ecp505-stabilize",
        "--no-timing",
        "--out",
        "three",
        "--set",
        "simulation.seed=9",
    ];
    args.extend_from_slice(&noisy);
    assert!(pendulab_in(&args, dir.path()).status.success());
    let a = std::fs::read(dir.path().join("one/trajectory.csv")).unwrap();
    let c = std::fs::read(dir.path().join("three/trajectory.csv")).unwrap();
    assert_ne!(a, c, "another seed, other noise");
}

#[test]
fn bad_input_exits_2_with_a_clear_message_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a-file"), b"not a folder").unwrap();
    std::fs::write(
        dir.path().join("broken.toml"),
        b"name = \"x\"\n[plant]\nm1 = 0.2\nmass = 1\n",
    )
    .unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["run", "no-such-preset"],
            &[
                "unknown preset",
                "no-such-preset",
                "`pendulab presets` lists the",
            ],
        ),
        (
            &["run", "cart-pole-stabilise"],
            &["unknown preset", "did you mean `cart-pole-stabilize`?"],
        ),
        (
            &["run", "mine/missing.toml"],
            &["mine/missing.toml: no such file"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "plant.m3=1"],
            &["plant.m3", "unknown field"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "plant.m1=heavy"],
            &["plant.m1", "expected a number"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "plant.m1=-0.2"],
            &["plant.m1", "-0.2", "a mass must be in [0.000001, 10000] kg"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "plant.j2=0"],
            &["plant.j2", "inertia"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "controller.tau_c=0.002"],
            &["controller.tau_c", "0.002", "two plant steps"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "simulation.dt=0"],
            &["simulation.dt", "(0, 0.05] s"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "controller.q=[1.0,0.0]"],
            &["controller.q[1]", "positive definite"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "controller.n_params=5"],
            &["controller.n_params", "5", "between 1 and 4"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "plant.g=nan"],
            &["plant.g", "NaN", "finite"],
        ),
        (
            &["run", "ecp505-stabilize", "--set", "initial.theta_dot=-inf"],
            &["initial.theta_dot", "inf", "finite"],
        ),
        (
            &["run", "ecp505-stabilize", "--duration", "-1"],
            &["--duration", "positive"],
        ),
        (
            &["run", "ecp505-stabilize", "--duration", "abc"],
            &["--duration", "not a number"],
        ),
        (
            &["run", "broken.toml"],
            &["broken.toml:4", "plant.mass", "unknown field"],
        ),
    ];
    let shipped = format!(
        "`pendulab presets` lists the {}",
        pendulab_core::preset::SHIPPED.len()
    );
    for (args, needles) in cases {
        let mut args = args.to_vec();
        args.extend_from_slice(&["--out", "never"]);
        let o = pendulab_in(&args, dir.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
        }
        if args[1] == "no-such-preset" {
            assert!(err.contains(&shipped), "{err}");
        }
        assert_eq!(err.trim().lines().count(), 1, "one clear line: {err}");
        assert!(
            !dir.path().join("never").exists(),
            "{args:?} wrote something"
        );
    }
    // An output folder that cannot be made.
    let o = pendulab_in(
        &["run", "ecp505-stabilize", "--out", "a-file/sub"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("a-file/sub"));
}

#[test]
fn a_failed_run_leaves_earlier_results_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("summary.json"), b"earlier").unwrap();
    let o = pendulab_in(
        &[
            "run",
            "ecp505-stabilize",
            "--set",
            "plant.m1=0",
            "--out",
            "res",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), b"earlier");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
}

#[test]
fn presets_command_lists_the_shipped_presets() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(&["presets"], dir.path());
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for name in [
        "ecp505-stabilize",
        "ecp505-deadbeat",
        "ecp505-robust",
        "ecp505-disturbance",
        "ecp505-limit-cycle",
        "ecp505-open-loop",
    ] {
        assert!(text.contains(name), "{text}");
    }
}

#[test]
fn every_refusal_is_one_short_line_naming_the_option_signed_numbers_included() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["app", "ecp505-stabilize", "--speed", "-2"],
            "--speed -2: a multiple of real time",
        ),
        (
            &[
                "analyze",
                "contraction",
                "ecp505-stabilize",
                "--radii",
                "-1",
                "--out",
                "o",
            ],
            "--radii -1: not a whole number",
        ),
        (
            &[
                "analyze",
                "robustness",
                "ecp505-stabilize",
                "--seed",
                "-3",
                "--out",
                "o",
            ],
            "--seed -3: not a seed",
        ),
        (
            &[
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "1",
                "--size",
                "-5x10",
                "--out",
                "a.png",
            ],
            "--size -5x10",
        ),
        (
            &[
                "record",
                "ecp505-stabilize",
                "--size",
                "-5x10",
                "--out",
                "a.gif",
            ],
            "--size -5x10",
        ),
        (
            &["screenshot", "ecp505-stabilize", "--time", "1"],
            "missing --out",
        ),
        (
            &["screenshot", "ecp505-stabilize", "--out", "a.png"],
            "missing --time",
        ),
        (&["compare", "ecp505-stabilize"], "missing --with"),
        (
            &["run", "ecp505-stabilize", "--frobnicate"],
            "unexpected argument --frobnicate",
        ),
        (
            &["run", "ecp505-stabilize", "--out", "not/there/out"],
            "the folder not/there does not exist",
        ),
        (
            &[
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "1",
                "--out",
                "not/there/a.png",
            ],
            "does not exist",
        ),
    ];
    for (args, needle) in cases {
        let o = pendulab_in(args, dir.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        assert!(
            err.trim().len() <= 200,
            "{args:?}: {} characters: {err}",
            err.trim().len()
        );
    }
    assert!(!dir.path().join("not").exists(), "no folder was made");
}

#[test]
fn a_target_that_is_no_equilibrium_is_warned_about_on_the_terminal_and_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "run",
            "ecp505-stabilize",
            "--set",
            "controller.targets.0.xi_f=[0.08,0.0]",
            "--duration",
            "2",
            "--out",
            "o",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).starts_with("warning: controller.targets.0: no equilibrium"),
        "{}",
        stderr(&o)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("o/summary.json")).unwrap()).unwrap();
    let w = s["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1);
    assert!(
        w[0].as_str().unwrap().contains("theta accelerates"),
        "{w:?}"
    );
    // A target that can be held gives none.
    let o = pendulab_in(
        &["run", "ecp505-stabilize", "--duration", "1", "--out", "p"],
        dir.path(),
    );
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("p/summary.json")).unwrap()).unwrap();
    assert_eq!(s["warnings"], serde_json::json!([]));
}

/// Run pendulab, failing (not hanging) if it takes more than `limit`.
fn pendulab_within(args: &[&str], cwd: &Path, limit: std::time::Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("{args:?} did not finish within {limit:?}: a hang");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn weights_that_used_to_hang_the_riccati_solver_are_refused_at_once_naming_lqr_r() {
    let dir = tempfile::tempdir().unwrap();
    let limit = std::time::Duration::from_secs(20);
    let cases: &[&[&str]] = &[
        &[
            "run",
            "ecp505-stabilize",
            "--set",
            "controller.kind=lqr",
            "--set",
            "controller.lqr_r=1e-300",
            "--out",
            "o",
        ],
        &[
            "run",
            "double-cart-pole-stabilize",
            "--set",
            "controller.kind=lqr",
            "--set",
            "controller.lqr_r=5e-324",
            "--out",
            "o",
        ],
        &[
            "run",
            "furuta-stabilize",
            "--set",
            "controller.kind=lqr",
            "--set",
            "controller.lqr_r=5e-324",
            "--out",
            "o",
        ],
        &[
            "run",
            "pendubot-stabilize",
            "--set",
            "controller.kind=lqr",
            "--set",
            "controller.lqr_r=5e-324",
            "--out",
            "o",
        ],
        &[
            "compare",
            "ecp505-stabilize",
            "--with",
            "controller.kind=lqr,controller.lqr_r=1e-300",
            "--out",
            "o",
        ],
        &[
            "app",
            "ecp505-stabilize",
            "--set",
            "controller.kind=lqr",
            "--set",
            "controller.lqr_r=1e-300",
        ],
    ];
    for args in cases {
        let o = pendulab_within(args, dir.path(), limit);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("controller.lqr_r"), "{args:?}: {err}");
        assert!(
            !err.contains("controller.lqr_q"),
            "{args:?}: blames the state weights: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.trim().len() <= 200, "{args:?}: {err}");
    }
    // Numbers in refusals are short, however extreme the value.
    for args in [
        &[
            "run",
            "ecp505-stabilize",
            "--duration",
            "1e300",
            "--out",
            "o",
        ][..],
        &[
            "run",
            "ecp505-stabilize",
            "--set",
            "plant.angle_limit=5e-324",
            "--out",
            "o",
        ][..],
        &[
            "record",
            "ecp505-stabilize",
            "--fps",
            "1e-300",
            "--out",
            "o.gif",
        ][..],
    ] {
        let o = pendulab_within(args, dir.path(), limit);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.trim().len() <= 200,
            "{args:?}: {} characters: {err}",
            err.trim().len()
        );
        assert!(!err.contains("00000000000"), "{args:?}: {err}");
    }
    // A --set with 10,000 dotted parts is refused at once, not by a stack overflow.
    let key = format!("{}=1", vec!["a"; 10_000].join("."));
    let o = pendulab_within(
        &["run", "ecp505-stabilize", "--set", &key, "--out", "o"],
        dir.path(),
        limit,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("longer than any field's path"),
        "{}",
        stderr(&o)
    );
    // A value with a newline is refused, not half applied.
    let o = pendulab_within(
        &[
            "run",
            "ecp505-stabilize",
            "--set",
            "plant.m1=0.2\n[plant]\nm2=5",
            "--out",
            "o",
        ],
        dir.path(),
        limit,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("control character"), "{}", stderr(&o));
    assert!(!dir.path().join("o").exists());
}

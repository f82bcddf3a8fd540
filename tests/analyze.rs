//! `pendulab analyze`: files and key figures, and bad options (exit status 2).

mod common;

use common::*;
use std::process::Command;

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn contraction_and_basin_write_csv_png_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "analyze",
            "contraction",
            "ecp505-stabilize",
            "--radii",
            "4",
            "--angles",
            "16",
            "--r-max",
            "0.02",
            "--out",
            "c",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&dir.path().join("c"));
    assert_eq!(s["k0"], 2);
    assert!(s["mu"].as_f64().unwrap() < 1.0);
    assert_eq!(s["rho"].as_f64(), Some(0.02));
    assert!(s["note"].as_str().unwrap().contains("not a proof"));
    let csv = std::fs::read_to_string(dir.path().join("c/results.csv")).unwrap();
    assert!(csv.starts_with("r,psi,ratio,psi_completed,worst_angle,directions,failed,failure"));
    assert_eq!(csv.lines().count(), 5);
    let png = image::open(dir.path().join("c/plot.png")).unwrap();
    assert_eq!((png.width(), png.height()), (900, 640));

    // A failing setup: no rho, written as null.
    let o = pendulab_in(
        &[
            "analyze",
            "contraction",
            "ecp505-stabilize",
            "--set",
            "model.m2=2.4",
            "--radii",
            "3",
            "--angles",
            "8",
            "--r-max",
            "0.02",
            "--out",
            "f",
        ],
        dir.path(),
    );
    assert!(o.status.success());
    assert!(summary(&dir.path().join("f"))["rho"].is_null());

    let o = pendulab_in(
        &[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--n",
            "5",
            "--decisions",
            "8",
            "--out",
            "b",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&dir.path().join("b"));
    let f = s["converged_fraction"].as_f64().unwrap();
    assert!(f > 0.0 && f <= 1.0);
    assert_eq!(
        std::fs::read_to_string(dir.path().join("b/results.csv"))
            .unwrap()
            .lines()
            .count(),
        26
    );
}

#[test]
fn bad_analysis_options_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (args, needle) in [
        (
            vec!["analyze", "contraction", "ecp505-stabilize", "--k0", "0"],
            "k0",
        ),
        (
            vec!["analyze", "robustness", "ecp505-stabilize", "--x", "mass"],
            "mass",
        ),
        (
            vec!["analyze", "basin", "ecp505-stabilize", "--theta-max", "-1"],
            "theta_max",
        ),
        (
            vec!["analyze", "basin", "ecp505-open-loop"],
            "controller.kind",
        ),
        (vec!["analyze", "basin", "nope"], "unknown preset"),
        (vec!["analyze", "nonsense", "ecp505-stabilize"], "nonsense"),
    ] {
        let mut args = args.clone();
        args.extend_from_slice(&["--out", "never"]);
        let o = pendulab_in(&args, dir.path());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        let written = dir.path().join("never");
        assert!(
            !written.exists() || std::fs::read_dir(&written).unwrap().count() == 0,
            "{args:?} wrote files"
        );
    }
}

#[test]
fn an_interrupted_study_leaves_no_partial_output() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args([
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--n",
            "400",
            "--out",
            "cut",
        ])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the study must still be running"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let out = dir.path().join("cut");
    let left: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "files left behind: {left:?}");
}

#[test]
fn the_contraction_test_fills_every_cell_on_every_machine_and_says_why_a_direction_fails() {
    let dir = tempfile::tempdir().unwrap();
    for m in pendulab_core::machine::MACHINES {
        let preset = m.default_preset;
        let out = format!("c-{}", m.id);
        let o = pendulab_in(
            &[
                "analyze",
                "contraction",
                preset,
                "--radii",
                "4",
                "--angles",
                "8",
                "--out",
                &out,
            ],
            dir.path(),
        );
        assert!(
            o.status.success(),
            "{preset}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let results = std::fs::read_to_string(dir.path().join(&out).join("results.csv")).unwrap();
        let mut lines = results.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert!(
            header.starts_with(&["r", "psi", "ratio", "psi_completed"]),
            "{header:?}"
        );
        assert!(
            header.ends_with(&["directions", "failed", "failure"]),
            "{header:?}"
        );
        let rows: Vec<Vec<String>> = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        assert_eq!(rows.len(), 4, "{preset}");
        for row in &rows {
            assert!(
                row.iter().all(|c| !c.is_empty()),
                "{preset}: an empty cell in {row:?}"
            );
            let psi: f64 = row[1].parse().unwrap();
            let failed: usize = row[header.len() - 2].parse().unwrap();
            let failure = &row[header.len() - 1];
            // A failed direction makes Psi infinite, and says how it failed.
            assert_eq!(failed > 0, psi.is_infinite(), "{preset}: {row:?}");
            assert_eq!(failed > 0, failure != "none", "{preset}: {row:?}");
            if failed > 0 {
                assert!(
                    ["fell at", "_limit at", "diverged at"]
                        .iter()
                        .any(|w| failure.contains(w)),
                    "{preset}: {failure}"
                );
            }
        }
        let directions =
            std::fs::read_to_string(dir.path().join(&out).join("directions.csv")).unwrap();
        let d: Vec<&str> = directions.lines().skip(1).collect();
        assert_eq!(d.len(), 4 * 8, "{preset}: one row per direction");
        for line in d {
            let (psi, outcome) = {
                let cells: Vec<&str> = line.rsplitn(3, ',').collect();
                (cells[1].parse::<f64>().unwrap(), cells[0])
            };
            assert_eq!(outcome == "completed", psi.is_finite(), "{preset}: {line}");
        }
        let s: serde_json::Value = serde_json::from_slice(
            &std::fs::read(dir.path().join(&out).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert!(s["r_max"].as_f64().unwrap() > 0.0, "{preset}");
        assert_eq!(s["directions"], 32, "{preset}");
        // Every machine's preset contracts on its smallest radii.
        assert!(s["rho"].as_f64().is_some(), "{preset}: {s}");
    }
}

//! Controllers side by side from the command line: `pendulab compare`, the summaries of
//! the classic controllers, and the analyses' `--with`.

mod common;

use common::*;
use std::collections::HashMap;
use std::path::Path;

/// The rows of a CSV file as maps from column name to field (no quoted commas here
/// except in `with`, which these tests do not parse).
fn rows(path: &Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            header
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        // The set's manifest is part of every result folder.
        .filter(|n| n != ".pendulab-set")
        .collect();
    v.sort();
    v
}

/// A number of a summary, or `None` for `null`.
fn field(v: &serde_json::Value, key: &str) -> Option<f64> {
    v[key].as_f64()
}

/// A number of a comparison row, or `None` for an empty field.
fn cell(row: &HashMap<String, String>, key: &str) -> Option<f64> {
    let s = &row[key];
    (!s.is_empty()).then(|| s.parse().unwrap())
}

#[test]
fn compare_writes_a_whole_set_whose_rows_agree_with_separate_runs() {
    let dir = tempfile::tempdir().unwrap();
    let withs = [
        "controller.kind=lqr",
        "controller.tau_c=1.0,controller.n_params=1",
    ];
    let o = pendulab_in(
        &[
            "compare",
            "cart-pole-stabilize",
            "--with",
            withs[0],
            "--with",
            withs[1],
            "--duration",
            "6",
            "--no-timing",
            "--out",
            "cmp",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("cmp");
    assert_eq!(
        files(&out),
        [
            "comparison.csv",
            "lqr",
            "nmpc",
            "plot.png",
            "tau_c-1.0-n_params-1"
        ]
    );
    for sub in ["lqr", "nmpc", "tau_c-1.0-n_params-1"] {
        assert_eq!(
            files(&out.join(sub)),
            ["section.csv", "summary.json", "trajectory.csv"],
            "{sub}"
        );
    }
    let png = std::fs::read(out.join("plot.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    let table = rows(&out.join("comparison.csv"));
    assert_eq!(table.len(), 3);
    assert_eq!(table[0]["controller"], "nmpc");
    assert_eq!(table[0]["with"], "");
    assert_eq!(table[1]["controller"], "lqr");
    // Each row is what a separate `run` of the same variant reports.
    let sets: [&[&str]; 3] = [
        &[],
        &["--set", "controller.kind=lqr"],
        &[
            "--set",
            "controller.tau_c=1.0",
            "--set",
            "controller.n_params=1",
        ],
    ];
    for (row, set) in table.iter().zip(sets) {
        let name = format!("alone-{}", row["controller"]);
        let mut args = vec![
            "run",
            "cart-pole-stabilize",
            "--duration",
            "6",
            "--no-timing",
            "--out",
            &name,
        ];
        args.extend_from_slice(set);
        let o = pendulab_in(&args, dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
        let alone = json(&dir.path().join(&name).join("summary.json"));
        let inset = json(&out.join(&row["controller"]).join("summary.json"));
        assert_eq!(
            alone, inset,
            "{}: the set's summary is the run's",
            row["controller"]
        );
        assert_eq!(row["status"], alone["status"].as_str().unwrap());
        assert_eq!(row["converged"], alone["converged"].to_string());
        for (col, key) in [
            ("settling_time", "settling_time"),
            ("max_abs_x", "max_abs_x"),
            ("max_abs_force", "max_abs_force"),
            ("input_energy", "input_energy"),
            ("decision_us_median", "decision_us_median"),
        ] {
            assert_eq!(
                cell(row, col),
                field(&alone, key),
                "{}: {col}",
                row["controller"]
            );
        }
        // The trajectories are the same bytes.
        let a = std::fs::read(dir.path().join(&name).join("trajectory.csv")).unwrap();
        let b = std::fs::read(out.join(&row["controller"]).join("trajectory.csv")).unwrap();
        assert!(a == b, "{}: trajectories differ", row["controller"]);
    }
    // The LQR used less input energy than the NMPC here, and both converged.
    assert!(cell(&table[1], "input_energy") < cell(&table[0], "input_energy"));
    assert!(table[..2].iter().all(|r| r["converged"] == "true"));
}

#[test]
fn bad_with_values_are_refused_naming_the_field_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    for (with, expect) in [
        ("controller.tau_c=-1", "controller.tau_c"),
        ("controller.lqr_r=0,controller.kind=lqr", "controller.lqr_r"),
        ("plant.mc=2", "plant.mc"),
        ("initial.theta=0.3", "initial.theta"),
        ("controller.kind=pid", "controller.kind"),
        ("nonsense", "KEY=VALUE"),
        (" , ", "KEY=VALUE"),
    ] {
        let o = pendulab_in(
            &[
                "compare",
                "cart-pole-stabilize",
                "--with",
                with,
                "--out",
                "never",
            ],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(2), "{with}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(expect), "{with}: {err}");
        assert!(
            !dir.path().join("never").exists(),
            "{with}: a folder was made"
        );
    }
    // A comparison needs a variant.
    let o = pendulab_in(
        &["compare", "cart-pole-stabilize", "--out", "never"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_set_that_cannot_be_committed_leaves_the_folder_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    std::fs::create_dir_all(out.join("comparison.csv")).unwrap();
    std::fs::write(out.join("keep.txt"), b"mine").unwrap();
    let o = pendulab_in(
        &[
            "compare",
            "ecp505-stabilize",
            "--with",
            "controller.kind=lqr",
            "--duration",
            "1",
            "--out",
            "cmp",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        files(&out),
        ["comparison.csv", "keep.txt"],
        "nothing of the set is left"
    );
}

#[test]
fn the_summaries_report_the_lqr_gain_and_the_swing_up_catch() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "run",
            "furuta-stabilize",
            "--set",
            "controller.kind=lqr",
            "--out",
            "lqr",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&dir.path().join("lqr/summary.json"));
    assert_eq!(s["controller"], "lqr");
    assert_eq!(s["lqr"]["k"].as_array().unwrap().len(), 4);
    let eig = s["lqr"]["eigenvalues"].as_array().unwrap();
    assert_eq!(eig.len(), 4);
    assert!(eig.iter().all(|e| e[0].as_f64().unwrap() < 0.0), "{eig:?}");
    assert!(s["lqr"]["riccati_residual"].as_f64().unwrap() < 1e-9);

    let o = pendulab_in(&["run", "cart-pole-swing-up", "--out", "swing"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&dir.path().join("swing/summary.json"));
    assert_eq!(s["controller"], "swing-up");
    let catch = s["catch_at"].as_f64().unwrap();
    assert!(catch > 0.5 && catch < 10.0, "{catch}");
    assert_eq!(s["switches"][0]["to"], "catch");
    assert_eq!(s["switches"][0]["t"].as_f64(), Some(catch));
    assert_eq!(s["converged"], true);
    // The NMPC caught it: its decisions start at the catch.
    let section = rows(&dir.path().join("swing/section.csv"));
    let first_decision = section
        .iter()
        .find(|r| !r["p1"].is_empty())
        .map(|r| r["t"].parse::<f64>().unwrap())
        .unwrap();
    assert_eq!(first_decision, catch);
}

/// The outcome of every cell of a grid study's results.csv.
fn outcomes(path: &Path, column: &str) -> Vec<String> {
    rows(path).into_iter().map(|r| r[column].clone()).collect()
}

#[test]
fn the_difference_map_is_the_difference_of_the_two_separate_grids() {
    let dir = tempfile::tempdir().unwrap();
    let common = [
        "--n",
        "9",
        "--theta-max",
        "0.9",
        "--theta-dot-max",
        "3",
        "--decisions",
        "8",
    ];
    let run = |extra: &[&str], out: &str| {
        let mut args = vec!["analyze", "basin", "cart-pole-stabilize"];
        args.extend_from_slice(&common);
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        let o = pendulab_in(&args, dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run(&[], "nmpc");
    run(&["--set", "controller.kind=lqr"], "lqr");
    run(&["--with", "controller.kind=lqr"], "both");
    let a = outcomes(&dir.path().join("nmpc/results.csv"), "outcome");
    let b = outcomes(&dir.path().join("lqr/results.csv"), "outcome");
    let both = rows(&dir.path().join("both/results.csv"));
    assert_eq!(both.len(), 81);
    let mut kinds = std::collections::HashSet::new();
    for ((x, y), row) in a.iter().zip(&b).zip(&both) {
        assert_eq!(&row["first_outcome"], x);
        assert_eq!(&row["second_outcome"], y);
        let expect = match (x == "converged", y == "converged") {
            (true, true) => "both",
            (true, false) => "only_first",
            (false, true) => "only_second",
            (false, false) => "neither",
        };
        assert_eq!(row["difference"], expect);
        kinds.insert(expect);
    }
    // The map is not trivial here: the LQR catches states the NMPC does not.
    assert!(
        kinds.contains("both") && kinds.contains("only_second"),
        "{kinds:?}"
    );
    let s = json(&dir.path().join("both/summary.json"));
    assert_eq!(s["first"], "nmpc");
    assert_eq!(s["second"], "lqr");
    let total: u64 = ["both", "only_first", "only_second", "neither"]
        .iter()
        .map(|k| s[*k].as_u64().unwrap())
        .sum();
    assert_eq!(total, 81);

    // A robustness grid compares the same way; Monte-Carlo mode has no grid to compare.
    let o = pendulab_in(
        &[
            "analyze",
            "robustness",
            "cart-pole-stabilize",
            "--n",
            "3",
            "--with",
            "controller.kind=lqr",
            "--out",
            "rob",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&dir.path().join("rob/summary.json"))["second"], "lqr");
    let o = pendulab_in(
        &[
            "analyze",
            "robustness",
            "cart-pole-stabilize",
            "--samples",
            "4",
            "--with",
            "controller.kind=lqr",
            "--out",
            "mc",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--samples"), "{}", stderr(&o));
}

#[test]
fn a_comparison_that_cannot_be_written_leaves_no_folder_behind() {
    let dir = tempfile::tempdir().unwrap();
    // A name the file system takes, whose set's own folder beside it it cannot.
    let name = "c".repeat(250);
    let o = pendulab_in(
        &[
            "compare",
            "ecp505-stabilize",
            "--with",
            "controller.kind=lqr",
            "--duration",
            "0.5",
            "--out",
            &name,
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).trim().lines().last().map(|l| l.len() <= 400),
        Some(true)
    );
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "nothing is left: {:?}",
        files(dir.path())
    );
}

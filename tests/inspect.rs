//! `pendulab inspect`: one decision as files, agreeing with `pendulab run`'s section and
//! with itself, refusals named, and nothing written when it refuses.

mod common;

use common::*;
use std::path::Path;

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

fn json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&read(dir, "decision.json")).unwrap()
}

#[test]
fn inspect_writes_the_decision_the_run_took_and_its_landscape() {
    let tmp = tempfile::tempdir().unwrap();
    let (run, ins) = (tmp.path().join("run"), tmp.path().join("ins"));
    let o = pendulab(&[
        "run",
        "ecp505-stabilize",
        "--duration",
        "2",
        "--no-timing",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = pendulab(&[
        "inspect",
        "ecp505-stabilize",
        "--decision",
        "2",
        "--grid",
        "64",
        "--no-timing",
        "--out",
        ins.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in [
        "landscape.csv",
        "iterates.csv",
        "family.csv",
        "prediction.csv",
        "decision.json",
        "inspect.png",
    ] {
        assert!(ins.join(f).is_file(), "{f}");
    }
    // The section's p and cost for k = 2 are the inspected decision's, digit for digit.
    let section = rows(&read(&run, "section.csv"));
    let head = &section[0];
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let row = section.iter().find(|r| r[0] == "2").unwrap();
    let d = json(&ins);
    let p: f64 = row[col("p1")].parse().unwrap();
    assert_eq!(d["answer"]["p"][0].as_f64().unwrap(), p);
    assert_eq!(
        d["answer"]["cost"].as_f64().unwrap(),
        row[col("cost")].parse::<f64>().unwrap()
    );
    let predictions: usize = row[col("evaluations")].parse().unwrap();
    assert_eq!(
        d["answer"]["predictions"].as_u64().unwrap() as usize,
        predictions
    );
    assert_eq!(
        d["t"].as_f64().unwrap(),
        row[col("t")].parse::<f64>().unwrap()
    );
    // The measured end is the section's next point.
    let next = section.iter().find(|r| r[0] == "3").unwrap();
    let theta: f64 = next[col("theta")].parse().unwrap();
    assert_eq!(d["measured_eta"]["theta"].as_f64().unwrap(), theta);

    let land = rows(&read(&ins, "landscape.csv"));
    assert_eq!(land[0], ["p1", "cost", "penalty"]);
    assert_eq!(land.len(), 1 + 64);
    assert_eq!(land[1][0], "-0.3");
    assert_eq!(land[64][0], "0.3");
    let min = land[1..]
        .iter()
        .map(|r| r[1].parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(d["landscape"]["grid_min_cost"].as_f64().unwrap(), min);
    let fresh = d["answer"]["cost_fresh_prediction"].as_f64().unwrap();
    assert!(min >= fresh * (1.0 - 1e-6), "{min} < {fresh}");
    // The stroke limit binds at the box's ends: there the penalty is the cost's bulk.
    let end: Vec<f64> = land[1].iter().map(|v| v.parse().unwrap()).collect();
    assert!(end[2] > 0.9 * end[1], "{end:?}");

    let it = rows(&read(&ins, "iterates.csv"));
    assert_eq!(it[0], ["iteration", "p1", "cost", "penalty", "weight"]);
    assert_eq!(it.len() - 1, predictions);

    let fam = rows(&read(&ins, "family.csv"));
    assert_eq!(fam[0], ["member", "p1", "t", "q_a_ref"]);
    // The answer and five members, each over the 41 nodes of the prediction.
    assert_eq!(fam.len() - 1, 6 * 41);

    let pred = rows(&read(&ins, "prediction.csv"));
    assert_eq!(
        pred[0],
        [
            "t",
            "theta_pred",
            "theta_dot_pred",
            "theta",
            "theta_dot",
            "force_pred",
            "s_ref"
        ]
    );
    assert_eq!(pred.len() - 1, 41);
    // Starts on the measured state; ends on the predicted eta of decision.json.
    assert_eq!(pred[1][1], pred[1][3]);
    let last = &pred[41];
    assert_eq!(
        last[1].parse::<f64>().unwrap(),
        d["predicted_eta"]["theta"].as_f64().unwrap()
    );
    assert_eq!(last[3].parse::<f64>().unwrap(), theta);

    // Repeatable byte for byte (all but the picture's timing-free text is data).
    let again = tmp.path().join("again");
    let o = pendulab(&[
        "inspect",
        "ecp505-stabilize",
        "--decision",
        "2",
        "--grid",
        "64",
        "--no-timing",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    for f in [
        "landscape.csv",
        "iterates.csv",
        "family.csv",
        "prediction.csv",
        "decision.json",
    ] {
        assert_eq!(read(&ins, f), read(&again, f), "{f}");
    }
}

#[test]
fn a_two_parameter_decision_is_a_map_and_a_four_parameter_one_a_slice() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cp");
    let o = pendulab(&[
        "inspect",
        "cart-pole-stabilize",
        "--decision",
        "1",
        "--grid",
        "9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let land = rows(&read(&out, "landscape.csv"));
    assert_eq!(land[0], ["p1", "p2", "cost", "penalty"]);
    assert_eq!(land.len() - 1, 81);
    // The first axis fastest.
    assert_eq!(land[1][1], land[9][1]);
    assert_ne!(land[1][0], land[2][0]);
    let out = tmp.path().join("dcp");
    let o = pendulab(&[
        "inspect",
        "double-cart-pole-stabilize",
        "--decision",
        "0",
        "--grid",
        "5",
        "--slice",
        "2,4",
        "--members",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let land = rows(&read(&out, "landscape.csv"));
    assert_eq!(land[0], ["p2", "p4", "cost", "penalty"]);
    assert_eq!(land.len() - 1, 25);
    let d = json(&out);
    assert_eq!(d["settings"]["n_params"], 4);
    let fam = rows(&read(&out, "family.csv"));
    assert_eq!(fam[0], ["member", "p1", "p2", "p3", "p4", "t", "q_a_ref"]);
    let members: std::collections::BTreeSet<&str> =
        fam[1..].iter().map(|r| r[0].as_str()).collect();
    assert_eq!(members.len(), 1 + 4 * 3);
}

#[test]
fn inspect_refuses_with_the_reason_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    let o_ = out.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (
            &["ecp505-stabilize", "--set", "simulation.duration=2", "--decision", "4"],
            "--decision 4: the run has 4 decisions (0 to 3)",
        ),
        (
            &["ecp505-stabilize", "--decision", "0", "--grid", "257"],
            "--grid 257: a curve has 3 to 256 points",
        ),
        (
            &["cart-pole-stabilize", "--decision", "0", "--grid", "65"],
            "--grid 65: a map of two parameters has 3 to 64 points a side (64 x 64 predictions at most)",
        ),
        (
            &["double-cart-pole-stabilize", "--decision", "0", "--slice", "1,5"],
            "--slice 1,5: two different parameters between 1 and 4",
        ),
        (&["ecp505-stabilize", "--decision", "0", "--slice", "x"], "--slice x: two parameter numbers, e.g. 1,2"),
        (
            &["ecp505-stabilize", "--set", "controller.kind=lqr", "--decision", "0"],
            "controller.kind` = lqr: only the NMPC",
        ),
        (&["ecp505-stabilize", "--decision", "0", "--members", "17"], "--members 17: 1 to 16 members per parameter"),
    ];
    for (args, want) in cases {
        let mut all = vec!["inspect"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--out", o_]);
        let o = pendulab(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        let err = text(&o.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote something");
    }
    let o = pendulab(&[
        "inspect",
        "ecp505-stabilize",
        "--decision",
        "-1",
        "--out",
        o_,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--decision"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn inspect_runs_on_every_machines_stabilize_preset() {
    let tmp = tempfile::tempdir().unwrap();
    for m in pendulab_core::machine::MACHINES {
        // Each machine's default preset is its -stabilize one.
        let name = m.default_preset.to_string();
        assert!(name.ends_with("-stabilize"), "{name}");
        let out = tmp.path().join(&name);
        let o = pendulab(&[
            "inspect",
            &name,
            "--decision",
            "1",
            "--grid",
            "5",
            "--no-timing",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{name}: {}", text(&o.stderr));
        let d = json(&out);
        let np = d["settings"]["n_params"].as_u64().unwrap() as usize;
        let land = rows(&read(&out, "landscape.csv"));
        assert_eq!(land.len() - 1, 5usize.pow(np.min(2) as u32), "{name}");
        let it = rows(&read(&out, "iterates.csv"));
        assert_eq!(
            it.len() - 1,
            d["answer"]["predictions"].as_u64().unwrap() as usize,
            "{name}"
        );
        assert!(
            d["prediction_error_q"].as_f64().unwrap().is_finite(),
            "{name}"
        );
    }
}

#[test]
fn an_inspection_too_large_to_hold_is_refused_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let start = std::time::Instant::now();
    for (args, want) in [
        (
            vec![
                "--set",
                "controller.prediction_steps=100000",
                "--grid",
                "64",
            ],
            "--grid 64:",
        ),
        (
            vec![
                "--set",
                "controller.prediction_steps=100000",
                "--grid",
                "3",
                "--whole-box",
                "--members",
                "16",
            ],
            "--members 16:",
        ),
        (
            vec!["--set", "controller.prediction_steps=100000", "--grid", "3"],
            "(search included)",
        ),
    ] {
        let mut a = vec!["inspect", "cart-pole-stabilize", "--decision", "0"];
        a.extend(args);
        a.extend(["--out", out.to_str().unwrap()]);
        let o = pendulab(&a);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {e}");
        assert!(e.contains(want) && e.lines().count() == 1, "{e}");
        assert!(!out.exists());
    }
    assert!(start.elapsed().as_secs() < 10, "refused at once");
}

#[test]
fn the_map_spans_where_the_cost_varies_at_least_30_percent_free_of_limits() {
    let dir = tempfile::tempdir().unwrap();
    for preset in [
        "cart-pole-stabilize",
        "double-cart-pole-stabilize",
        "furuta-stabilize",
        "ecp505-deadbeat",
    ] {
        let share = |whole: bool| {
            let out = dir.path().join(format!("{preset}-{whole}"));
            let mut a = vec!["inspect", preset, "--decision", "0", "--no-timing"];
            if whole {
                a.push("--whole-box");
            }
            a.extend(["--out", out.to_str().unwrap()]);
            let o = pendulab(&a);
            assert!(o.status.success(), "{preset}: {}", text(&o.stderr));
            let d = json(&out);
            let l = &d["landscape"];
            // The share written is the share of the landscape's rows without a penalty.
            let land = rows(&read(&out, "landscape.csv"));
            let free = land[1..]
                .iter()
                .filter(|r| r[3].parse::<f64>().unwrap() == 0.0)
                .count() as f64
                / (land.len() - 1) as f64;
            assert!((l["free_share"].as_f64().unwrap() - free).abs() < 1e-12);
            if whole {
                assert!(l["whole_box"].as_bool().unwrap());
            }
            free
        };
        let (region, whole) = (share(false), share(true));
        assert!(
            region >= 0.3 && region > whole,
            "{preset}: {region:.3} of the region's cells free, {whole:.3} of the box's"
        );
    }
}

//! `pendulab analyze ... --shard I/N` and `pendulab merge`: N parts merged are the
//! unsharded study's files byte for byte, for every study, and what does not fit
//! together is refused by name.

mod common;

use common::*;
use std::path::{Path, PathBuf};

fn ok(args: &[&str]) {
    let o = pendulab(args);
    assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
}

fn refused(args: &[&str], want: &str) {
    let o = pendulab(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains(want), "{args:?}:\n{err}\nwanted: {want}");
}

/// The study `args` unsharded and in 1, 2, 3 and 7 parts merged: the same files.
fn same_when_split(tmp: &Path, name: &str, args: &[&str]) {
    let dir = |s: &str| tmp.join(format!("{name}-{s}"));
    let with_out = |out: &PathBuf, extra: &[&str]| {
        let mut a: Vec<String> = vec!["analyze".into()];
        a.extend(args.iter().map(|s| s.to_string()));
        a.extend(extra.iter().map(|s| s.to_string()));
        a.push("--out".into());
        a.push(out.display().to_string());
        a
    };
    let full = dir("full");
    let a = with_out(&full, &[]);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let want = files(&full);
    assert!(
        want.len() >= 3,
        "{name}: {:?}",
        want.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for n in [1usize, 2, 3, 7] {
        let mut parts = Vec::new();
        // Given to merge in reverse: the order of the folders does not matter.
        for i in (1..=n).rev() {
            let p = dir(&format!("{i}of{n}"));
            let shard = format!("{i}/{n}");
            let a = with_out(&p, &["--shard", &shard]);
            ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
            parts.push(p.display().to_string());
        }
        let merged = dir(&format!("merged{n}"));
        let mut m = vec!["merge".to_string()];
        m.extend(parts);
        m.push("--out".into());
        m.push(merged.display().to_string());
        ok(&m.iter().map(String::as_str).collect::<Vec<_>>());
        let got = files(&merged);
        assert_eq!(
            got.iter().map(|f| &f.0).collect::<Vec<_>>(),
            want.iter().map(|f| &f.0).collect::<Vec<_>>(),
            "{name} in {n}"
        );
        for ((f, a), (_, b)) in got.iter().zip(&want) {
            assert!(a == b, "{name} in {n} parts: {f} differs");
        }
    }
}

#[test]
fn every_study_merged_from_parts_is_the_unsharded_study_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    same_when_split(
        t,
        "contraction",
        &[
            "contraction",
            "ecp505-stabilize",
            "--k0",
            "1",
            "--radii",
            "7",
            "--angles",
            "8",
        ],
    );
    same_when_split(
        t,
        "basin",
        &["basin", "ecp505-stabilize", "--n", "3", "--decisions", "4"],
    );
    same_when_split(
        t,
        "basin-with",
        &[
            "basin",
            "ecp505-stabilize",
            "--n",
            "3",
            "--decisions",
            "4",
            "--with",
            "controller.kind=lqr",
        ],
    );
    same_when_split(
        t,
        "robustness",
        &[
            "robustness",
            "ecp505-stabilize",
            "--n",
            "3",
            "--set",
            "simulation.duration=2",
        ],
    );
    same_when_split(
        t,
        "monte-carlo",
        &[
            "robustness",
            "ecp505-stabilize",
            "--samples",
            "8",
            "--set",
            "simulation.duration=2",
        ],
    );
    same_when_split(
        t,
        "disturbance",
        &[
            "disturbance",
            "ecp505-stabilize",
            "--magnitudes",
            "4",
            "--phases",
            "2",
        ],
    );
}

#[test]
fn parts_that_do_not_fit_together_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |s: &str| tmp.path().join(s).display().to_string();
    let basin = |n: &str, shard: &str, out: &str| {
        ok(&[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--n",
            n,
            "--decisions",
            "4",
            "--shard",
            shard,
            "--out",
            &d(out),
        ])
    };
    basin("3", "1/3", "a1");
    basin("3", "2/3", "a2");
    basin("3", "3/3", "a3");
    basin("4", "3/3", "b3");
    let out = d("m");
    refused(
        &["merge", &d("a1"), &d("a2"), "--out", &out],
        "missing part 3/3 of the basin study (2 of 3 given)",
    );
    refused(
        &[
            "merge",
            &d("a1"),
            &d("a2"),
            &d("a2"),
            &d("a3"),
            "--out",
            &out,
        ],
        &format!("part 2/3 is given twice: {} and {}", d("a2"), d("a2")),
    );
    refused(
        &["merge", &d("a1"), &d("a2"), &d("b3"), "--out", &out],
        &format!("{} is not a part of the same study as {}: other settings: `basin ecp505-stabilize --n 4 --decisions 4` against `basin ecp505-stabilize --n 3 --decisions 4`", d("b3"), d("a1")),
    );
    ok(&[
        "analyze",
        "disturbance",
        "ecp505-stabilize",
        "--magnitudes",
        "4",
        "--phases",
        "2",
        "--shard",
        "3/3",
        "--out",
        &d("c3"),
    ]);
    refused(
        &["merge", &d("a1"), &d("a2"), &d("c3"), "--out", &out],
        "a disturbance study, not basin",
    );
    refused(
        &["merge", &d("nothing"), "--out", &out],
        "not a part of pendulab analyze --shard",
    );
    assert!(
        !tmp.path().join("m").exists(),
        "a refused merge writes nothing"
    );
    // What a shard cannot be.
    let o = d("x");
    refused(
        &[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--n",
            "3",
            "--shard",
            "1/10",
            "--out",
            &o,
        ],
        "the study splits into 9 parts (a batch of 9 cases); use at most 9 shards",
    );
    refused(
        &[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--shard",
            "4/3",
            "--out",
            &o,
        ],
        "--shard 4/3: the part must be 1 to N, and N 1 to 10000",
    );
    refused(
        &[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--shard",
            "half",
            "--out",
            &o,
        ],
        "--shard half: give the part and the number of parts, e.g. 2/8",
    );
    refused(
        &[
            "analyze",
            "return-map",
            "ecp505-stabilize",
            "--shard",
            "1/2",
            "--out",
            &o,
        ],
        "return-map is one run of the preset; it has no cases to split",
    );
    assert!(!tmp.path().join("x").exists());
}

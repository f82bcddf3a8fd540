//! A user's files beside a result set are theirs: a command that writes its set again
//! into the same folder keeps them, at the top and inside the set's own subfolders (a
//! comparison's per-run folders), for every command that writes a set.

mod common;

use common::*;
use std::path::Path;

/// The command `args` (with `--out out` appended) twice, the user's files put in
/// between at the top, in a folder of their own and in each of `inside`: all kept.
fn keeps_the_users_files(tmp: &Path, name: &str, args: &[&str], inside: &[&str]) {
    let out = tmp.join(name);
    let mut a: Vec<&str> = args.to_vec();
    let out_s = out.display().to_string();
    a.extend(["--out", &out_s]);
    let o = pendulab(&a);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    let mut mine = vec![
        out.join("my-notes.txt"),
        out.join("mine").join("figure.svg"),
    ];
    for d in inside {
        assert!(out.join(d).is_dir(), "{name}: no folder {d}");
        mine.push(out.join(d).join("my-notes.txt"));
    }
    for (i, f) in mine.iter().enumerate() {
        std::fs::create_dir_all(f.parent().unwrap()).unwrap();
        std::fs::write(f, format!("the user's file {i}")).unwrap();
    }
    let o = pendulab(&a);
    assert!(o.status.success(), "{name} again: {}", stderr(&o));
    for (i, f) in mine.iter().enumerate() {
        assert_eq!(
            std::fs::read_to_string(f).ok().as_deref(),
            Some(format!("the user's file {i}").as_str()),
            "{name}: {} lost",
            f.display()
        );
    }
}

#[test]
fn every_command_that_writes_a_set_keeps_the_users_files_beside_it() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let short = ["--set", "simulation.duration=1"];
    let with = |cmd: &[&'static str]| [cmd, &short[..]].concat();
    keeps_the_users_files(t, "run", &with(&["run", "ecp505-stabilize"]), &[]);
    keeps_the_users_files(
        t,
        "compare",
        &with(&[
            "compare",
            "ecp505-stabilize",
            "--with",
            "controller.kind=lqr",
        ]),
        &["nmpc", "lqr"],
    );
    for (study, opts) in [
        (
            "contraction",
            &["--radii", "2", "--angles", "4", "--k0", "1"][..],
        ),
        ("return-map", &[][..]),
        ("basin", &["--n", "3", "--decisions", "2"][..]),
        ("robustness", &["--n", "3"][..]),
        ("disturbance", &["--magnitudes", "2", "--phases", "2"][..]),
    ] {
        let mut a = vec!["analyze", study, "ecp505-stabilize"];
        a.extend(opts);
        a.extend(short);
        keeps_the_users_files(t, study, &a, &[]);
    }
    keeps_the_users_files(
        t,
        "inspect",
        &[
            "inspect",
            "ecp505-stabilize",
            "--decision",
            "1",
            "--grid",
            "5",
            "--no-timing",
        ],
        &[],
    );
    for i in ["1", "2"] {
        let o = pendulab(&[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--n",
            "3",
            "--decisions",
            "2",
            "--shard",
            &format!("{i}/2"),
            "--out",
            t.join(format!("part{i}")).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    keeps_the_users_files(
        t,
        "merged",
        &[
            "merge",
            t.join("part1").to_str().unwrap(),
            t.join("part2").to_str().unwrap(),
        ],
        &[],
    );
}

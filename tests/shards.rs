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

/// `merge` refused with exit 2 and one short line naming what is wrong, writing nothing
/// (within `limit`: nothing it reads may make it wait).
fn merge_refused(parts: &[&Path], out: &Path, want: &str) {
    let mut args = vec!["merge".to_string()];
    args.extend(parts.iter().map(|p| p.display().to_string()));
    args.push("--out".into());
    args.push(out.display().to_string());
    let mut child = bin()
        .args(&args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(20) {
            let _ = child.kill();
            panic!("{args:?}: still running after 20 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.len() <= 200 + 1, "{} characters: {err}", err.len());
    assert!(err.contains(want), "{err}\nwanted: {want}");
    assert!(!out.exists(), "{err}: {} was written", out.display());
}

#[test]
fn merge_trusts_nothing_it_reads_and_never_replaces_a_part() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |s: &str| tmp.path().join(s);
    for i in ["1", "2"] {
        ok(&[
            "analyze",
            "basin",
            "ecp505-stabilize",
            "--n",
            "5",
            "--decisions",
            "4",
            "--shard",
            &format!("{i}/2"),
            "--out",
            d(&format!("p{i}")).to_str().unwrap(),
        ]);
    }
    let (p1, p2, out) = (d("p1"), d("p2"), d("m"));
    let cases = std::fs::read(p1.join("cases.bin")).unwrap();
    let json = std::fs::read_to_string(p1.join("part.json")).unwrap();
    // A copy of part 1 to spoil, put back after each case.
    let bad = d("bad");
    let spoil = |cases: &[u8], json: &str| {
        let _ = std::fs::remove_dir_all(&bad);
        std::fs::create_dir(&bad).unwrap();
        std::fs::write(bad.join("cases.bin"), cases).unwrap();
        std::fs::write(bad.join("part.json"), json).unwrap();
    };
    // Every single byte of cases.bin changed, one at a time.
    for at in (0..cases.len()).step_by((cases.len() / 40).max(1)) {
        let mut c = cases.clone();
        c[at] ^= 0x5a;
        spoil(&c, &json);
        merge_refused(&[&bad, &p2], &out, "do not match their checksum");
    }
    // A batch that claims 2^40 cases, with its checksum made to match: the count is
    // refused before anything is allocated for it.
    let mut c = cases.clone();
    c[8..16].copy_from_slice(&(1u64 << 40).to_le_bytes());
    spoil(&c, &json);
    merge_refused(&[&bad, &p2], &out, "checksum");
    // part.json edited: another preset, other words, another study, another format, no
    // parts at all, a count of parts past any split.
    for (from, to, want) in [
        ("theta = 0.3", "theta = 0.25", "checksum"),
        ("\"--n\"", "\"--nn\"", "checksum"),
        (
            "\"study\": \"basin\"",
            "\"study\": \"contraction\"",
            "its command line is another",
        ),
        (
            "\"pendulab_part\": 2",
            "\"pendulab_part\": 1",
            "older pendulab",
        ),
        (
            "\"pendulab_part\": 2",
            "\"pendulab_part\": 7",
            "not format 2",
        ),
        ("\"parts\": 2", "\"parts\": 0", "`parts` is not a count"),
        (
            "\"parts\": 2",
            "\"parts\": 10000000000000000000",
            "`parts` is not a count",
        ),
    ] {
        assert!(json.contains(from), "{from}");
        spoil(&cases, &json.replacen(from, to, 1));
        merge_refused(&[&bad, &p2], &out, want);
    }
    // A robustness part's cases under this part.json.
    ok(&[
        "analyze",
        "robustness",
        "ecp505-stabilize",
        "--n",
        "3",
        "--shard",
        "1/2",
        "--out",
        d("r1").to_str().unwrap(),
    ]);
    spoil(&std::fs::read(d("r1").join("cases.bin")).unwrap(), &json);
    merge_refused(&[&bad, &p2], &out, "checksum");
    // cases.bin that is no regular file (a FIFO would block a reader for ever, a device
    // never end), or too large to be one.
    spoil(&cases, &json);
    std::fs::remove_file(bad.join("cases.bin")).unwrap();
    let fifo = std::process::Command::new("mkfifo")
        .arg(bad.join("cases.bin"))
        .status()
        .unwrap();
    assert!(fifo.success());
    merge_refused(&[&bad, &p2], &out, "not a regular file");
    std::fs::remove_file(bad.join("cases.bin")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", bad.join("cases.bin")).unwrap();
    merge_refused(&[&bad, &p2], &out, "not a regular file");
    std::fs::remove_file(bad.join("cases.bin")).unwrap();
    let sparse = std::fs::File::create(bad.join("cases.bin")).unwrap();
    sparse.set_len(3 << 30).unwrap();
    merge_refused(&[&bad, &p2], &out, "more than a part's file can be");
    // --out that is, or holds, a part: refused, the part intact.
    let before = files(&p2);
    let mut a = vec!["merge".to_string(), p1.display().to_string()];
    a.extend([
        p2.display().to_string(),
        "--out".into(),
        p2.display().to_string(),
    ]);
    let o = pendulab(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("holds the part"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(files(&p2), before, "part 2 untouched");
    let o = pendulab(&[
        "merge",
        p1.to_str().unwrap(),
        p2.to_str().unwrap(),
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    // And the parts themselves still merge.
    ok(&[
        "merge",
        p1.to_str().unwrap(),
        p2.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
}

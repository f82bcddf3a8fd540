//! Every refusal is one line of at most 200 characters that names the field or the
//! option at fault: long values and lists are shortened in messages (their start, their
//! end and a count), numbers are in their shortest or scientific form.

mod common;

use common::*;

/// `pendulab ARGS` in `dir`: exit 2, one line of at most 200 characters holding `want`;
/// else what is wrong.
fn one_short_line(dir: &std::path::Path, args: &[&str], want: &str) -> Option<String> {
    let o = pendulab_in(args, dir);
    let err = stderr(&o);
    let shown: Vec<String> = args.iter().map(|a| a.chars().take(40).collect()).collect();
    let n = err.trim_end().chars().count();
    let wrong = if o.status.code() != Some(2) {
        format!("exit {:?}", o.status.code())
    } else if err.trim_end().lines().count() != 1 {
        "more than one line".into()
    } else if n > 200 {
        format!("{n} characters")
    } else if !err.contains(want) {
        format!("no {want:?}")
    } else {
        return None;
    };
    Some(format!("{shown:?}: {wrong}: {err}"))
}

#[test]
fn every_refusal_is_one_line_of_at_most_200_characters_naming_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let long_name = "n".repeat(300);
    let long_out = format!("{long_name}/x");
    let long_png = format!("{long_name}/x.png");
    let big = format!("1{}", "0".repeat(300));
    let digits = format!("0.{}1", "0".repeat(400));
    let kp = format!("controller.kp=400.{}", "0".repeat(300));
    let tau = format!("controller.tau_c={big}");
    std::fs::write(d.join("file"), "not a folder").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        // Unknown fields: their lists shortened.
        (
            vec!["run", "ecp505-stabilize", "--set", "plant.nope=1"],
            "plant.nope",
        ),
        (
            vec!["run", "ecp505-stabilize", "--set", "model.nope=1"],
            "model.nope",
        ),
        (
            vec!["run", "ecp505-stabilize", "--set", "initial.nope=1"],
            "initial.nope",
        ),
        (
            vec!["run", "ecp505-stabilize", "--set", "controller.nope=1"],
            "controller.nope",
        ),
        (
            vec!["run", "ecp505-stabilize", "--set", "simulation.nope=1"],
            "simulation.nope",
        ),
        (vec!["run", "ecp505-stabilize", "--set", "nope=1"], "nope"),
        // Long names echoed back.
        (
            vec!["run", "ecp505-stabilize", "--out", &long_out],
            "(302 characters): its folder does not exist",
        ),
        (
            vec![
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "1",
                "--out",
                &long_png,
            ],
            "--out",
        ),
        // Long numbers.
        (
            vec!["app", "ecp505-stabilize", "--speed", &digits],
            "--speed",
        ),
        // A lesson that is not, a step it does not have.
        (vec!["app", "--lesson", "nope"], "--lesson nope"),
        (
            vec!["app", "--lesson", "02-one-decision", "--step", "9"],
            "--step 9: the lesson 02-one-decision has steps 1 to 2",
        ),
        (
            vec![
                "link",
                "ecp505-stabilize",
                "--base",
                "http://x/",
                "--until",
                &big,
            ],
            "until",
        ),
        (
            vec!["run", "ecp505-stabilize", "--duration", &big],
            "simulation.duration",
        ),
        (
            vec![
                "analyze",
                "contraction",
                "ecp505-stabilize",
                "--r-max",
                &big,
                "--out",
                "o",
            ],
            "r_max",
        ),
        (
            vec![
                "analyze",
                "basin",
                "ecp505-stabilize",
                "--theta-max",
                &big,
                "--out",
                "o",
            ],
            "theta_max",
        ),
        (
            vec![
                "analyze",
                "basin",
                "ecp505-stabilize",
                "--theta-dot-max",
                &big,
                "--out",
                "o",
            ],
            "theta_dot_max",
        ),
        (
            vec![
                "analyze",
                "basin",
                "ecp505-stabilize",
                "--s0",
                &big,
                "--out",
                "o",
            ],
            "s0",
        ),
        (
            vec![
                "analyze",
                "robustness",
                "ecp505-stabilize",
                "--span",
                &big,
                "--out",
                "o",
            ],
            "span",
        ),
        (
            vec![
                "analyze",
                "disturbance",
                "ecp505-stabilize",
                "--max-magnitude",
                &big,
                "--out",
                "o",
            ],
            "max_magnitude",
        ),
        (
            vec!["run", "ecp505-stabilize", "--set", &tau],
            "controller.tau_c",
        ),
        // A long override value whose folder name would be too long: refused first.
        (
            vec!["compare", "ecp505-stabilize", "--with", &kp, "--out", "c"],
            "--with",
        ),
        // Negative values name their option.
        (
            vec![
                "inspect",
                "ecp505-stabilize",
                "--decision",
                "0",
                "--slice",
                "-1,2",
                "--out",
                "o",
            ],
            "--slice -1,2",
        ),
        (
            vec![
                "analyze",
                "basin",
                "ecp505-stabilize",
                "--shard",
                "-1/2",
                "--out",
                "o",
            ],
            "--shard -1/2",
        ),
        // Wording.
        (
            vec!["run", "ecp505-stabilize", "--out", "file/sub"],
            "file is not a folder",
        ),
        (
            vec![
                "inspect",
                "ecp505-stabilize",
                "--set",
                "simulation.duration=0.5",
                "--decision",
                "3",
                "--out",
                "o",
            ],
            "the run has 1 decision (0)",
        ),
        (
            vec![
                "inspect",
                "cart-pole-swing-up",
                "--set",
                "controller.catch=lqr",
                "--decision",
                "0",
                "--out",
                "o",
            ],
            "controller.catch",
        ),
    ];
    let mut failed: Vec<String> = cases
        .iter()
        .filter_map(|(args, want)| one_short_line(d, args, want))
        .collect();
    // Lessons: a field that is not one, named with the fields there are, shortened.
    let lesson = d.join("l.md");
    std::fs::write(
        &lesson,
        "# L\n\n## S\n\n```toml\npreset = \"ecp505-stabilize\"\nexpect = \"no_such_field < 1\"\n```\n",
    )
    .unwrap();
    failed.extend(one_short_line(
        d,
        &["lesson", "check", lesson.to_str().unwrap()],
        "no_such_field",
    ));
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

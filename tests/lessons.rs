//! Lessons: every shipped lesson passes its own check, the folder and the shipped list
//! agree, and `pendulab lesson check` fails a broken copy naming the step and values.

mod common;

use common::*;
use pendulab_lab::lesson::{check, Lesson, SHIPPED};

#[test]
fn every_shipped_lesson_passes_its_check() {
    assert!(SHIPPED.len() >= 8);
    for l in SHIPPED {
        let lesson = Lesson::shipped(l).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            !lesson.title.is_empty() && !lesson.intro.is_empty(),
            "{}",
            l.name
        );
        for s in &lesson.steps {
            let c = check(s).unwrap_or_else(|e| panic!("{}: {}: {e}", l.name, s.title));
            assert_eq!(c.failure, None, "{}: {}", l.name, s.title);
            assert!(
                !s.text.is_empty(),
                "{}: {}: a step says something",
                l.name,
                s.title
            );
        }
    }
}

#[test]
fn the_lessons_folder_holds_exactly_the_shipped_lessons() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/lessons");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let shipped: Vec<String> = SHIPPED.iter().map(|l| format!("{}.md", l.name)).collect();
    assert_eq!(
        files, shipped,
        "lessons/ and lesson::SHIPPED list the same files, in order"
    );
}

#[test]
fn lesson_check_fails_a_broken_copy_naming_the_step_and_its_values() {
    let dir = tempfile::tempdir().unwrap();
    let good = SHIPPED
        .iter()
        .find(|l| l.name == "03-tau-c-and-the-input")
        .unwrap();
    // The "solution" is a value that still asks too much of the motor.
    let broken = good.text.replace(
        "solution = [\"controller.tau_c=1.3\"]",
        "solution = [\"controller.tau_c=0.6\"]",
    );
    assert_ne!(broken, good.text);
    let file = dir.path().join("broken.md");
    std::fs::write(&file, &broken).unwrap();
    let o = pendulab(&["lesson", "check", file.to_str().unwrap(), "02-one-decision"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("FAIL")
            && out.contains("broken.md:7: step 1")
            && out.contains("status = \"fell\""),
        "{out}"
    );
    assert!(out.contains("ok   lessons/02-one-decision.md"), "{out}");
    assert!(out.contains("3 step(s): 2 passed, 1 failed"), "{out}");
    // A file that is no lesson: exit 2, its line and the rule.
    let bad = dir.path().join("bad.md");
    std::fs::write(
        &bad,
        "# L\n\n## S\n\n```toml\npreset = \"ecp505-stabilize\"\nexpect = \"max_abs_x < 1\"\n```\n",
    )
    .unwrap();
    let o = pendulab(&["lesson", "check", bad.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("bad.md:7:") && e.contains("`max_abs_x` is not a field"),
        "{e}"
    );
    let o = pendulab(&["lesson", "check", "no-such-lesson"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("pendulab lesson list"));
}

/// `pendulab lesson check` on a lesson of one step whose settings block is `block`.
fn check_step(dir: &std::path::Path, title: &str, block: &str) -> std::process::Output {
    let file = dir.join("step.md");
    std::fs::write(
        &file,
        format!("# A lesson\n\n## {title}\n\n```toml\n{block}\n```\n\nThe text.\n"),
    )
    .unwrap();
    pendulab(&["lesson", "check", file.to_str().unwrap()])
}

#[test]
fn a_steps_work_is_capped_its_kinds_checked_when_read_and_its_text_kept_in_its_block() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let refused = |o: &std::process::Output, want: &str| {
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.contains(want), "{e}\nwanted: {want}");
    };
    // Work in plant steps, whatever the seconds: a tiny dt, a long duration through set.
    let start = std::time::Instant::now();
    refused(
        &check_step(
            d,
            "Slow",
            "preset = \"ecp505-stabilize\"\nset = [\"simulation.dt=0.000001\"]\nduration = 600.0\nexpect = \"status == \\\"completed\\\"\"",
        ),
        "plant steps",
    );
    refused(
        &check_step(
            d,
            "Long",
            "preset = \"ecp505-stabilize\"\nset = [\"simulation.duration=1000000\"]\nexpect = \"status == \\\"completed\\\"\"",
        ),
        "step.md:7:",
    );
    assert!(start.elapsed().as_secs() < 20, "refused before running");
    // Kinds that cannot be compared, found when the file is read, with the column.
    refused(
        &check_step(
            d,
            "Kinds",
            "preset = \"ecp505-stabilize\"\nexpect = \"converged == true and status > 3\"",
        ),
        "at column 23: `status` (a word) > 3 (a number) cannot be compared",
    );
    // A title's control characters are shown escaped.
    let o = check_step(
        d,
        "Bell\u{7} and \u{1b}[2J",
        "preset = \"ecp505-stabilize\"\nduration = 1.0\nexpect = \"status == \\\"completed\\\"\"",
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}");
    assert!(!out.contains('\u{1b}') && out.contains("\\u{7}"), "{out:?}");
    // A fence line of another kind inside the toml block (in a multi-line string) is
    // part of the block, not its end.
    let o = check_step(
        d,
        "Fence",
        "preset = \"ecp505-stabilize\"\nduration = 1.0\nnote = \"\"\"\n```python\n\"\"\"\nexpect = \"status == \\\"completed\\\"\"",
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("unknown field `note`") && e.contains("step.md:"),
        "the block reaches its real end: {e}"
    );
}

#[test]
fn every_run_figure_of_a_lesson_is_checked_and_one_changed_by_half_fails_naming_itself() {
    let dir = tempfile::tempdir().unwrap();
    let l01 = SHIPPED
        .iter()
        .find(|l| l.name == "01-feedback-linearisation")
        .unwrap();
    // The text states the run's figures as written; the student sees their values.
    let lesson = pendulab_lab::lesson::Lesson::shipped(l01).unwrap();
    assert!(lesson.steps[0].text.contains("after 0.88 s."));
    assert!(lesson.steps.iter().all(|s| !s.text.contains("{{")));
    assert!(lesson.steps.iter().map(|s| s.figures.len()).sum::<usize>() >= 4);
    // 0.88 s changed by 50 %: the step fails naming the figure, its line and the run's value.
    let broken = l01
        .text
        .replace("{{ended_at ~ 0.88 s}}", "{{ended_at ~ 1.32 s}}");
    assert_ne!(broken, l01.text);
    let file = dir.path().join("figure.md");
    std::fs::write(&file, &broken).unwrap();
    let o = pendulab(&["lesson", "check", file.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let line = broken.lines().position(|l| l.contains("1.32 s")).unwrap() + 1;
    assert!(
        out.contains("FAIL")
            && out.contains("step 1")
            && out.contains("{{ended_at ~ 1.32 s}}")
            && out.contains(&format!("(line {line})"))
            && out.contains("the run gives 0.88"),
        "{out}"
    );
    assert!(out.contains("3 step(s): 2 passed, 1 failed"), "{out}");
    // A figure of a run with more overrides is checked on that run.
    let with = l01.text.replace(
        "{{ended_at ~ 0.88 s}}",
        "{{with plant.m2=3.6: ended_at ~ 0.88 s}}",
    );
    std::fs::write(&file, &with).unwrap();
    let o = pendulab(&["lesson", "check", file.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("FAIL") && out.contains("the run with plant.m2=3.6 gives"),
        "{out}"
    );
}

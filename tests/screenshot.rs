//! `pendulab screenshot`: a PNG of the right size that is not blank, and bad arguments.

mod common;

use common::*;

#[test]
fn screenshot_writes_a_png_of_the_requested_size_with_content() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "0.4",
            "--out",
            "shot.png",
            "--size",
            "900x600",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(dir.path().join("shot.png")).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (900, 600));
    // Not blank: many distinct colours, and both dark background and bright text.
    let mut colours = std::collections::HashSet::new();
    for p in img.pixels() {
        colours.insert(p.0);
    }
    assert!(colours.len() > 200, "{} colours", colours.len());
    let lum = |p: &image::Rgba<u8>| p.0[0] as u32 + p.0[1] as u32 + p.0[2] as u32;
    assert!(img.pixels().any(|p| lum(p) < 120) && img.pixels().any(|p| lum(p) > 600));
}

#[test]
fn screenshot_bad_arguments_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (args, needle) in [
        (
            vec![
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "-1",
                "--out",
                "a.png",
            ],
            "--time",
        ),
        (
            vec![
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "x",
                "--out",
                "a.png",
            ],
            "not a number",
        ),
        (
            vec![
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "1",
                "--out",
                "a.png",
                "--size",
                "big",
            ],
            "--size",
        ),
        (
            vec![
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "1",
                "--out",
                "a.jpg",
            ],
            ".png",
        ),
        (
            vec![
                "screenshot",
                "ecp505-stabilize",
                "--time",
                "1",
                "--out",
                "nowhere/a.png",
            ],
            "does not exist",
        ),
        (
            vec!["screenshot", "nope", "--time", "1", "--out", "a.png"],
            "unknown preset",
        ),
        (
            vec!["screenshot", "ecp505-stabilize", "--out", "a.png"],
            "--time",
        ),
    ] {
        let o = pendulab_in(&args, dir.path());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!dir.path().join("a.png").exists());
    }
}

#[test]
fn the_largest_documented_size_renders() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "screenshot",
            "pendubot-stabilize",
            "--time",
            "0.2",
            "--out",
            "big.png",
            "--size",
            "4096x4096",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(dir.path().join("big.png")).unwrap();
    assert_eq!((img.width(), img.height()), (4096, 4096));
}

#[test]
fn a_late_screenshot_holds_the_run_in_the_bounded_history() {
    // The headless app absorbs the run chunk by chunk: after a long advance nothing waits
    // in the worker and the history holds at most its capacity.
    let preset = pendulab_core::preset::Preset::load("ecp505-stabilize", &[]).unwrap();
    let mut app = pendulab::app::PendulabApp::headless(preset, "x");
    app.advance(1200.0);
    let worker = app.inline_worker().unwrap();
    assert_eq!(worker.pending(), 0);
    assert!((worker.simulation().time() - 1200.0).abs() < 1e-6);
    assert!(app.history().len() <= pendulab::app::history::CAPACITY);
    assert!(
        app.history().thinned >= 1,
        "1.2 million samples were thinned to fit"
    );
}

#[test]
fn screenshot_present_renders_presentation_mode() {
    let dir = tempfile::tempdir().unwrap();
    let shot = |name: &str, present: bool| {
        let mut args = vec![
            "screenshot",
            "ecp505-stabilize",
            "--time",
            "2",
            "--size",
            "1024x768",
            "--out",
            name,
        ];
        if present {
            args.push("--present");
        }
        let o = pendulab_in(&args, dir.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        image::open(dir.path().join(name)).unwrap().to_rgba8()
    };
    let (normal, present) = (shot("normal.png", false), shot("present.png", true));
    assert_eq!(present.dimensions(), (1024, 768));
    let differ = normal
        .pixels()
        .zip(present.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differ as f64 > 0.1 * (1024.0 * 768.0),
        "--present drew the normal window ({differ} pixels differ)"
    );
}

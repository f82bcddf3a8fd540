//! `pendulab record`: GIF and MP4 recordings made from the headless renderer, bad input,
//! and memory that does not grow with the recording.

mod common;

use common::*;
use std::path::Path;
use std::process::Command;

/// The frames of a GIF, as RGBA images.
fn gif_frames(path: &Path) -> Vec<image::RgbaImage> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (d.width() as u32, d.height() as u32);
    let mut frames = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width as u32, f.height as u32), (w, h), "full frames");
        frames.push(image::RgbaImage::from_raw(w, h, f.buffer.to_vec()).unwrap());
    }
    frames
}

/// Mean absolute difference per channel (0-255).
fn mean_diff(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| (*x as i32 - *y as i32).unsigned_abs() as u64)
        .sum();
    sum as f64 / a.as_raw().len() as f64
}

#[test]
fn a_two_second_gif_at_ten_fps_has_twenty_frames_starting_at_the_screenshot() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "record",
            "cart-pole-stabilize",
            "--from",
            "0.5",
            "--to",
            "2.5",
            "--fps",
            "10",
            "--size",
            "480x320",
            "--out",
            "run.gif",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let frames = gif_frames(&dir.path().join("run.gif"));
    assert_eq!(frames.len(), 20);
    // The message counts the file's frames.
    assert!(stderr(&o).contains("(20 frames,"), "{}", stderr(&o));
    assert!(frames.iter().all(|f| f.dimensions() == (480, 320)));
    let o = pendulab_in(
        &[
            "screenshot",
            "cart-pole-stabilize",
            "--time",
            "0.5",
            "--size",
            "480x320",
            "--out",
            "at.png",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let shot = image::open(dir.path().join("at.png")).unwrap().to_rgba8();
    // The same pixels, up to the GIF's 256-colour palette.
    let d0 = mean_diff(&frames[0], &shot);
    assert!(d0 < 2.0, "first frame vs screenshot: {d0}");
    // The machine moves: later frames differ from the first by more than the palette does.
    let d_last = mean_diff(&frames[19], &shot);
    assert!(d_last > 2.0 * d0 + 0.2, "{d_last} vs {d0}");
    assert!(
        frames.windows(2).all(|w| w[0] != w[1]),
        "every frame differs from the last"
    );
    // No temporary file is left.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

#[test]
fn the_scene_view_records_just_the_machine() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "record",
            "pendubot-stabilize",
            "--to",
            "0.4",
            "--fps",
            "10",
            "--size",
            "320x240",
            "--view",
            "scene",
            "--out",
            "scene.gif",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let frames = gif_frames(&dir.path().join("scene.gif"));
    assert_eq!(frames.len(), 4);
    assert_eq!(frames[0].dimensions(), (320, 240));
}

#[test]
fn bad_recordings_are_refused_and_write_nothing() {
    for (args, needle) in [
        (vec!["--fps", "0"], "--fps"),
        (vec!["--fps", "-3"], "--fps"),
        (vec!["--from", "2", "--to", "1"], "--to"),
        (vec!["--size", "10x10"], "--size"),
        (vec!["--out", "run.avi"], ".gif or an .mp4"),
        (vec!["--out", "missing/run.gif"], "does not exist"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let mut full = vec!["record", "ecp505-stabilize"];
        if !args.contains(&"--out") {
            full.extend(["--out", "run.gif"]);
        }
        full.extend(args.iter().copied());
        let o = pendulab_in(&full, dir.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{full:?}: {err}");
        assert!(err.contains(needle), "{full:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{full:?} wrote something"
        );
    }
}

fn need_ffmpeg() {
    let have = |tool: &str| {
        Command::new(tool)
            .arg("-version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    assert!(
        have("ffmpeg") && have("ffprobe"),
        "the MP4 test needs ffmpeg and ffprobe (Debian: apt-get install ffmpeg; .ci/run installs it)"
    );
}

/// `width,height,frames` of an MP4's video, as ffprobe reads them.
fn probe(path: &Path) -> String {
    let probe = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=width,height,nb_read_frames",
            "-of",
            "csv=p=0",
        ])
        .arg(path)
        .output()
        .unwrap();
    String::from_utf8_lossy(&probe.stdout).trim().to_string()
}

/// The delays of a GIF's frames (hundredths of a second).
fn gif_delays(path: &Path) -> Vec<u16> {
    let mut d = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        out.push(f.delay);
    }
    out
}

#[test]
fn an_odd_sized_mp4_is_padded_to_even_and_ffprobe_reads_its_frames() {
    need_ffmpeg();
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "record",
            "ecp505-stabilize",
            "--size",
            "725x313",
            "--to",
            "0.4",
            "--fps",
            "10",
            "--out",
            "x.mp4",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(probe(&dir.path().join("x.mp4")), "726,314,4");
}

#[test]
fn a_gif_at_thirty_frames_a_second_lasts_what_it_shows() {
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "record",
            "ecp505-stabilize",
            "--size",
            "240x200",
            "--to",
            "1",
            "--fps",
            "30",
            "--view",
            "scene",
            "--out",
            "x.gif",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let delays = gif_delays(&dir.path().join("x.gif"));
    assert_eq!(delays.len(), 30);
    // 1/30 s is 3.33 hundredths: the delays alternate so that the total is exact.
    assert_eq!(
        delays.iter().map(|d| *d as u32).sum::<u32>(),
        100,
        "{delays:?}"
    );
    assert!(delays.iter().all(|d| (3..=4).contains(d)), "{delays:?}");
}

#[test]
fn ffmpegs_own_error_reaches_the_user_once_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    // An ffmpeg that answers -version but fails on any real work, as a broken install.
    let fake = bin.join("ffmpeg");
    std::fs::write(
        &fake,
        "#!/bin/sh\nif [ \"$1\" = -version ]; then echo ffmpeg fake; exit 0; fi\necho 'Unknown encoder libx264' >&2\nexit 1\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args([
            "record",
            "ecp505-stabilize",
            "--to",
            "2",
            "--size",
            "320x240",
            "--out",
            "x.mp4",
        ])
        .env("PATH", path)
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert_eq!(err.matches("Unknown encoder libx264").count(), 1, "{err}");
    assert!(
        err.contains("ffmpeg failed") && !err.contains("Broken pipe"),
        "{err}"
    );
    assert!(!dir.path().join("x.mp4").exists());
}

#[test]
fn an_mp4_through_ffmpeg_has_its_frames() {
    need_ffmpeg();
    let dir = tempfile::tempdir().unwrap();
    let o = pendulab_in(
        &[
            "record",
            "furuta-stabilize",
            "--to",
            "1",
            "--fps",
            "12",
            "--size",
            "320x240",
            "--out",
            "run.mp4",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = probe(&dir.path().join("run.mp4"));
    assert_eq!(text, "320,240,12", "ffprobe: {text}");
}

#[test]
fn recording_memory_does_not_grow_with_its_length() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long.gif");
    let cli = <pendulab::cli::Cli as clap::Parser>::try_parse_from([
        "pendulab",
        "record",
        "reaction-wheel-stabilize",
        "--to",
        "3",
        "--fps",
        "20",
        "--size",
        "240x200",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let Some(pendulab::cli::Command::Record(args)) = cli.command else {
        panic!("a record command")
    };
    pendulab::cli::record::run(args).unwrap();
    assert_eq!(gif_frames(&out).len(), 60);
    // Sixty frames rendered, never more than two alive at once (the frame being
    // encoded, and its resized copy when sizes differ).
    let peak = pendulab::video::FRAMES_PEAK.load(std::sync::atomic::Ordering::SeqCst);
    assert!((1..=2).contains(&peak), "{peak} frames held at once");
}

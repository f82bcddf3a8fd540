//! The app in a real window under Xvfb (the window's own renderer, the system's
//! clipboard and keyboard): what the offscreen harness cannot show. Needs `Xvfb`,
//! `xdotool` and `xclip` (Debian: `apt-get install xvfb xdotool xclip`; `.ci/run`
//! installs them).

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// An Xvfb of the test's own, and everything started on it.
struct Screen {
    display: String,
    children: Vec<Child>,
}

impl Screen {
    fn new() -> Self {
        for tool in ["Xvfb", "xdotool", "xclip"] {
            assert!(
                have(tool),
                "the window tests need {tool} (Debian: apt-get install xvfb xdotool xclip; .ci/run installs them)"
            );
        }
        // A display number no other test (of this run, or another) or session uses.
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let n = 120 + (std::process::id() % 250) * 2 + k;
        let display = format!(":{n}");
        let server = Command::new("Xvfb")
            .args([
                display.as_str(),
                "-screen",
                "0",
                "1600x1000x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb starts");
        // Listening, not merely there: a socket left by an earlier run's killed server
        // exists before this one takes its place.
        let deadline = Instant::now() + Duration::from_secs(10);
        while std::os::unix::net::UnixStream::connect(format!("/tmp/.X11-unix/X{n}")).is_err() {
            assert!(Instant::now() < deadline, "Xvfb did not come up");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self {
            display,
            children: vec![server],
        }
    }

    fn run(&self, tool: &str, args: &[&str]) -> String {
        let o = Command::new(tool)
            .args(args)
            .env("DISPLAY", &self.display)
            .output()
            .expect("the tool runs");
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    /// The app's window, opened with `args`, focused; its home is `home`.
    fn app(&mut self, args: &[&str], home: &Path) -> String {
        let child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
            .arg("app")
            .args(args)
            .env("DISPLAY", &self.display)
            .env("HOME", home)
            .env_remove("WAYLAND_DISPLAY")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("the app starts");
        self.children.push(child);
        // Generous: a loaded 2-core machine has taken more than a minute (seen in CI).
        let deadline = Instant::now() + Duration::from_secs(180);
        loop {
            let id = self.run("xdotool", &["search", "--name", "^pendulab$"]);
            if let Some(id) = id.lines().next() {
                let id = id.to_string();
                // Its first frames, then the keyboard's focus.
                std::thread::sleep(Duration::from_millis(1500));
                self.run("xdotool", &["windowfocus", "--sync", &id]);
                return id;
            }
            assert!(Instant::now() < deadline, "no window appeared");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn key(&self, keys: &str) {
        self.run("xdotool", &["key", "--clearmodifiers", keys]);
    }

    /// The clipboard's text once it contains `needle` (waiting up to 10 s).
    fn clipboard_with(&self, needle: &str) -> String {
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let text = self.run("xclip", &["-o", "-selection", "clipboard"]);
            if text.contains(needle) || Instant::now() > deadline {
                return text;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Screen {
    fn drop(&mut self) {
        for c in self.children.iter_mut().rev() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[test]
fn copy_reaches_and_paste_comes_from_the_system_clipboard() {
    let home = tempfile::tempdir().unwrap();
    let mut screen = Screen::new();
    screen.app(&["ecp505-stabilize"], home.path());
    // Ctrl+C in the app: an editor or a chat gets the state.
    screen.key("ctrl+c");
    let copied = screen.clipboard_with("[initial]");
    assert!(
        copied.starts_with("# pendulab: the ECP 505") && copied.contains("theta = 0.3"),
        "the clipboard holds {copied:?}"
    );
    // A state copied elsewhere, pasted into the app: Reset starts from it, and copying
    // again shows it came through.
    let mut xclip = Command::new("xclip")
        .args(["-i", "-selection", "clipboard"])
        .env("DISPLAY", &screen.display)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        xclip
            .stdin
            .take()
            .unwrap()
            .write_all(b"[initial]\ntheta = 0.123\n")
            .unwrap();
    }
    let _ = xclip.wait();
    assert!(screen.clipboard_with("0.123").contains("theta = 0.123"));
    screen.key("ctrl+v");
    std::thread::sleep(Duration::from_millis(500));
    screen.key("r");
    std::thread::sleep(Duration::from_millis(500));
    screen.key("ctrl+c");
    let again = screen.clipboard_with("# pendulab");
    assert!(
        again.starts_with("# pendulab") && again.contains("theta = 0.123"),
        "the paste came from the system clipboard: {again:?}"
    );
}

impl Screen {
    /// A PNG of the whole screen, through ffmpeg's X11 grabber (decoded).
    fn grab(&self) -> image::RgbaImage {
        let file = tempfile::Builder::new().suffix(".png").tempfile().unwrap();
        let o = Command::new("ffmpeg")
            .args([
                "-loglevel",
                "error",
                "-y",
                "-f",
                "x11grab",
                "-video_size",
                "1600x1000",
                "-i",
                &self.display,
                "-frames:v",
                "1",
            ])
            .arg(file.path())
            .output()
            .expect("ffmpeg runs");
        assert!(
            o.status.success(),
            "ffmpeg: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        image::open(file.path()).unwrap().into_rgba8()
    }

    /// Stop the apps started so far (the server stays).
    fn close_apps(&mut self) {
        let server = self.children.remove(0);
        for mut c in self.children.drain(..) {
            let _ = c.kill();
            let _ = c.wait();
        }
        self.children.push(server);
    }
}

/// What eframe stored for the app in `home` (its RON file), if anything.
fn stored(home: &Path) -> String {
    std::fs::read_to_string(home.join(".local/share/pendulab/app.ron")).unwrap_or_default()
}

#[test]
fn a_presentation_session_leaves_the_next_session_as_a_fresh_one() {
    assert!(
        have("ffmpeg"),
        "this test needs ffmpeg (Debian: apt-get install ffmpeg)"
    );
    let mut screen = Screen::new();
    // A fresh start, as the reference.
    let fresh = tempfile::tempdir().unwrap();
    screen.app(&[], fresh.path());
    std::thread::sleep(Duration::from_millis(1500));
    let want = screen.grab();
    screen.close_apps();
    // Presenting and playing past eframe's periodic save (every 30 s).
    let home = tempfile::tempdir().unwrap();
    screen.app(&["--present", "--play"], home.path());
    let deadline = Instant::now() + Duration::from_secs(60);
    while !stored(home.path()).contains("zoom_factor") {
        assert!(Instant::now() < deadline, "the session was never stored");
        std::thread::sleep(Duration::from_millis(500));
    }
    let text = stored(home.path());
    screen.close_apps();
    assert!(
        !text.contains("zoom_factor:1.5") && !text.contains("fullscreen:true"),
        "presentation stored: {text}"
    );
    // The next plain start: the same window as a fresh one, pixel for pixel but for
    // the few that blink.
    screen.app(&[], home.path());
    std::thread::sleep(Duration::from_millis(1500));
    let got = screen.grab();
    assert_eq!(got.dimensions(), want.dimensions());
    let differ = got
        .pixels()
        .zip(want.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0.iter()).any(|(x, y)| x.abs_diff(*y) > 40))
        .count();
    let share = differ as f64 / (got.width() * got.height()) as f64;
    assert!(
        share < 0.002,
        "{:.2} % of the pixels differ from a fresh start",
        100.0 * share
    );
}

//! The app against the clock, with its window open (under Xvfb when there is no display):
//!
//! - at 1x, the CPU the whole process takes (the window's rasteriser threads included)
//!   and the frames it draws per second;
//! - at speed "max", resident memory over time, frames per second, simulated seconds per
//!   wall second, and how long a Space press takes to show "paused" in the window;
//! - the simulation thread alone (no window): its duty cycle at 1x, and memory and Pause
//!   latency at "max" with a UI that takes batches at 60 frames per second.
//!
//! `cargo bench --bench realtime`; `PENDULAB_MAX_SECONDS` (default 60) and
//! `PENDULAB_ONE_X_SECONDS` (default 20) set the windowed phases' lengths. Needs Linux
//! (/proc), and for the window `Xvfb` and `xdotool` (Debian: `apt-get install xvfb
//! xdotool`) unless a display is set. The app writes its frames through
//! `PENDULAB_FRAME_STATS` (see `src/app/frame_stats.rs`).

use pendulab::app::history::History;
use pendulab::app::worker::{Command, SimLink, Speed};
use pendulab_core::preset::Preset;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

fn seconds(var: &str, default: f64) -> f64 {
    std::env::var(var)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn epoch() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// CPU time of process `pid`, all threads (s).
fn cpu_of(pid: u32) -> f64 {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Fields after the command name (which may hold spaces) start after the last ')'.
    let rest = text.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    (ticks(11) + ticks(12)) / 100.0
}

/// Resident memory of process `pid` (MB).
fn rss_of(pid: u32) -> f64 {
    std::fs::read_to_string(format!("/proc/{pid}/statm"))
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map_or(0.0, |pages| pages * 4096.0 / 1e6)
}

/// A display to open windows on: the session's, or an Xvfb of our own.
struct Display {
    name: String,
    server: Option<Child>,
}

impl Display {
    fn get() -> Option<Self> {
        if let Ok(d) = std::env::var("DISPLAY") {
            if !d.is_empty() {
                return Some(Self {
                    name: d,
                    server: None,
                });
            }
        }
        for n in 90..110 {
            if Path::new(&format!("/tmp/.X11-unix/X{n}")).exists() {
                continue;
            }
            let name = format!(":{n}");
            let child = Process::new("Xvfb")
                .args([
                    name.as_str(),
                    "-screen",
                    "0",
                    "1600x1000x24",
                    "-nolisten",
                    "tcp",
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .ok()?;
            std::thread::sleep(Duration::from_millis(800));
            return Some(Self {
                name,
                server: Some(child),
            });
        }
        None
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(c) = self.server.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The app in a window, writing its frame statistics.
struct Window {
    child: Child,
    stats: PathBuf,
}

impl Window {
    fn open(display: &Display, args: &[&str], stats: PathBuf) -> Self {
        let _ = std::fs::remove_file(&stats);
        let child = Process::new(env!("CARGO_BIN_EXE_pendulab"))
            .arg("app")
            .args(args)
            .env("DISPLAY", &display.name)
            .env("PENDULAB_FRAME_STATS", &stats)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("the app starts");
        Self { child, stats }
    }

    fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The per-second lines: (wall, frames, simulated time, rss MB).
    fn seconds(&self) -> Vec<(f64, f64, f64, f64)> {
        std::fs::read_to_string(&self.stats)
            .unwrap_or_default()
            .lines()
            .filter_map(|l| {
                let v: Vec<f64> = l
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                (v.len() == 5).then(|| (v[0], v[1], v[2], v[4]))
            })
            .collect()
    }

    /// When the window first showed `state` ("paused" or "playing") after `since`.
    fn shown(&self, state: &str, since: f64) -> Option<f64> {
        std::fs::read_to_string(&self.stats)
            .unwrap_or_default()
            .lines()
            .filter_map(|l| {
                let rest = l.strip_prefix("shown ")?;
                let (s, t) = rest.split_once(' ')?;
                (s == state).then(|| t.parse::<f64>().ok()).flatten()
            })
            .find(|t| *t >= since)
    }
}

impl Drop for Window {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn windowed_one_x(display: &Display, dir: &Path) {
    let length = seconds("PENDULAB_ONE_X_SECONDS", 20.0);
    let w = Window::open(
        display,
        &["ecp505-disturbance", "--play"],
        dir.join("one_x.txt"),
    );
    std::thread::sleep(Duration::from_secs(4));
    let (cpu0, wall0) = (cpu_of(w.pid()), Instant::now());
    let n0 = w.seconds().len();
    std::thread::sleep(Duration::from_secs_f64(length));
    let cpu = cpu_of(w.pid()) - cpu0;
    let wall = wall0.elapsed().as_secs_f64();
    let s = w.seconds();
    let frames: Vec<f64> = s[n0.min(s.len())..].iter().map(|x| x.1).collect();
    let fps = frames.iter().sum::<f64>() / frames.len().max(1) as f64;
    println!(
        "window at 1x, 1400x900: {:.1} % of one core for the whole process, {fps:.1} frames a second (over {wall:.0} s)",
        100.0 * cpu / wall
    );
}

fn windowed_max(display: &Display, dir: &Path) {
    let length = seconds("PENDULAB_MAX_SECONDS", 60.0);
    let w = Window::open(
        display,
        &[
            "ecp505-disturbance",
            "--set",
            "simulation.duration=1e5",
            "--play",
            "--speed",
            "max",
        ],
        dir.join("max.txt"),
    );
    let start = Instant::now();
    let (mut peak, mut at_10, mut at_60) = (0.0f64, None, None);
    while start.elapsed().as_secs_f64() < length {
        std::thread::sleep(Duration::from_millis(250));
        let r = rss_of(w.pid());
        peak = peak.max(r);
        let e = start.elapsed().as_secs_f64();
        if e >= 10.0 && at_10.is_none() {
            at_10 = Some(r);
        }
        if e >= 60.0 && at_60.is_none() {
            at_60 = Some(r);
        }
    }
    let end_rss = rss_of(w.pid());
    let s = w.seconds();
    let steady: Vec<_> = s.iter().skip(3).collect();
    let fps: Vec<f64> = steady.iter().map(|x| x.1).collect();
    let mean = fps.iter().sum::<f64>() / fps.len().max(1) as f64;
    let least = fps.iter().copied().fold(f64::INFINITY, f64::min);
    let rate = match (steady.first(), steady.last()) {
        (Some(a), Some(b)) if b.0 > a.0 => (b.2 - a.2) / (b.0 - a.0),
        _ => 0.0,
    };
    // Space pressed in the window: when does it show "paused"?
    let focus = Process::new("xdotool")
        .args(["search", "--name", "pendulab"])
        .env("DISPLAY", &display.name)
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.lines().next().map(str::to_string));
    let latency = focus.and_then(|id| {
        let _ = Process::new("xdotool")
            .args(["windowfocus", &id])
            .env("DISPLAY", &display.name)
            .status();
        std::thread::sleep(Duration::from_millis(300));
        let sent = epoch();
        let _ = Process::new("xdotool")
            .args(["key", "space"])
            .env("DISPLAY", &display.name)
            .status();
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Some(t) = w.shown("paused", sent) {
                return Some(t - sent);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    });
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.0}"));
    println!(
        "window at speed max, 1400x900, {length:.0} s: {mean:.1} frames a second (slowest second {least:.0}), {rate:.0} s simulated per s; resident memory {} MB at 10 s, {} MB at 60 s, {end_rss:.0} MB at the end, peak {peak:.0} MB; Space showed \"paused\" after {}",
        fmt(at_10),
        fmt(at_60),
        latency.map_or("(no xdotool: not measured)".to_string(), |l| format!("{:.0} ms", l * 1e3)),
    );
}

/// CPU time (ns) of every thread of this process but the calling one.
fn other_threads_cpu_ns() -> u64 {
    let me = std::fs::read_link("/proc/thread-self").ok();
    let mut total = 0;
    for entry in std::fs::read_dir("/proc/self/task")
        .into_iter()
        .flatten()
        .flatten()
    {
        if me.as_ref().is_some_and(|m| m.ends_with(entry.file_name())) {
            continue;
        }
        if let Ok(text) = std::fs::read_to_string(entry.path().join("schedstat")) {
            total += text
                .split_whitespace()
                .next()
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or(0);
        }
    }
    total
}

fn worker_one_x() {
    let preset = Preset::load("ecp505-disturbance", &[]).unwrap();
    let mut link = SimLink::spawn(preset, || {});
    link.send(Command::Play);
    std::thread::sleep(Duration::from_millis(500));
    let _ = link.poll();
    let (cpu0, wall0) = (other_threads_cpu_ns(), Instant::now());
    let mut sim_time = 0.0;
    let mut t_start = None;
    while wall0.elapsed().as_secs_f64() < 10.0 {
        std::thread::sleep(Duration::from_millis(100));
        if let Some(b) = link.poll() {
            t_start.get_or_insert(b.time);
            sim_time = b.time;
        }
    }
    let wall = wall0.elapsed().as_secs_f64();
    let cpu = (other_threads_cpu_ns() - cpu0) as f64 * 1e-9;
    let simulated = sim_time - t_start.unwrap_or(sim_time);
    println!(
        "simulation thread alone at 1x: {simulated:.2} s simulated in {wall:.2} s wall, {:.3} % of one core",
        100.0 * cpu / wall
    );
}

fn worker_max() {
    let preset = Preset::load("ecp505-disturbance", &["simulation.duration=1e5".into()]).unwrap();
    let mut history = History::new(2);
    let mut link = SimLink::spawn(preset, || {});
    link.send(Command::Speed(Speed::Max));
    link.send(Command::Play);
    let wall0 = Instant::now();
    let mut sim_time = 0.0;
    while wall0.elapsed().as_secs_f64() < 10.0 {
        if let Some(b) = link.poll() {
            history.extend(&b.run.samples, &b.run.seen);
            history.extend_section(&b.run.section);
            sim_time = b.time;
            link.recycle(b.run.samples);
        }
        std::thread::sleep(Duration::from_millis(16));
    }
    let click = Instant::now();
    link.send(Command::Pause);
    let latency = loop {
        if let Some(b) = link.poll() {
            history.extend(&b.run.samples, &b.run.seen);
            if !b.playing {
                break click.elapsed().as_secs_f64();
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    println!(
        "simulation thread alone at speed max for 10 s: {:.0}x real time, history {:.0} MB ({} samples), Pause seen by it after {:.1} ms",
        sim_time / 10.0,
        history.bytes() as f64 / 1e6,
        history.len(),
        latency * 1e3
    );
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    worker_one_x();
    worker_max();
    let dir = std::env::temp_dir().join(format!("pendulab-realtime-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    match Display::get() {
        Some(display) => {
            windowed_one_x(&display, &dir);
            windowed_max(&display, &dir);
        }
        None => println!("no display and no Xvfb: the window's figures were not measured"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

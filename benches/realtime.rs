//! The simulation thread against the clock: its duty cycle at 1x (how much of one core
//! keeping real time takes), and the app's memory and responsiveness at speed "max"
//! with a UI that takes batches at 60 frames per second. Reads /proc (Linux).
//!
//! `cargo bench --bench realtime` (set `PENDULAB_MAX_SECONDS` for a longer max-speed run)

use pendulab::app::history::History;
use pendulab::app::worker::{Command, SimLink, Speed};
use pendulab_core::preset::Preset;
use std::time::{Duration, Instant};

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

/// Resident memory of this process (MB).
fn rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map_or(0.0, |pages| pages * 4096.0 / 1e6)
}

fn one_x() {
    let preset = Preset::load("ecp505-disturbance", &[]).unwrap();
    let mut link = SimLink::spawn(preset, || {});
    link.send(Command::Play);
    std::thread::sleep(Duration::from_millis(500));
    let _ = link.poll();
    let (cpu0, wall0) = (other_threads_cpu_ns(), Instant::now());
    let seconds = 10.0;
    let mut sim_time = 0.0;
    let mut t_start = None;
    while wall0.elapsed().as_secs_f64() < seconds {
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
        "simulation thread at 1x: {simulated:.2} s simulated in {wall:.2} s wall, {:.3} % of one core",
        100.0 * cpu / wall
    );
}

fn max_speed() {
    let seconds: f64 = std::env::var("PENDULAB_MAX_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let preset = Preset::load("ecp505-disturbance", &["simulation.duration=1e5".into()]).unwrap();
    let mut history = History::new(2);
    let mut link = SimLink::spawn(preset, || {});
    link.send(Command::Speed(Speed::Max));
    link.send(Command::Play);
    let rss0 = rss_mb();
    let wall0 = Instant::now();
    let (mut peak, mut sim_time, mut worst_frame) = (rss0, 0.0, 0.0f64);
    while wall0.elapsed().as_secs_f64() < seconds {
        let frame = Instant::now();
        if let Some(b) = link.poll() {
            history.extend(&b.samples);
            history.extend_section(&b.section);
            sim_time = b.time;
        }
        worst_frame = worst_frame.max(frame.elapsed().as_secs_f64());
        peak = peak.max(rss_mb());
        std::thread::sleep(Duration::from_millis(16));
    }
    // A click: Pause must show within a frame or two.
    let click = Instant::now();
    link.send(Command::Pause);
    let latency = loop {
        if let Some(b) = link.poll() {
            history.extend(&b.samples);
            if !b.playing {
                break click.elapsed().as_secs_f64();
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    println!(
        "speed max for {seconds:.0} s: {sim_time:.0} s simulated ({:.0}x real time), resident memory {rss0:.0} MB -> peak {peak:.0} MB, history {:.0} MB ({} samples, thinned {} times), slowest frame's batch {:.1} ms, Pause seen after {:.1} ms",
        sim_time / seconds,
        history.bytes() as f64 / 1e6,
        history.len(),
        history.thinned,
        worst_frame * 1e3,
        latency * 1e3
    );
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    one_x();
    max_speed();
}

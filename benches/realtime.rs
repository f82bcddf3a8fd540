//! Duty cycle of the simulation thread at 1x: how much of one core it takes to keep
//! real time. Reads the thread's CPU time from /proc (Linux).
//!
//! `cargo bench --bench realtime`

use pendulab::app::worker::{Command, SimLink};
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

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let preset = Preset::load("ecp505-disturbance", &[]).unwrap();
    let ctx = egui::Context::default();
    let mut link = SimLink::spawn(preset, ctx);
    link.send(Command::Play);
    std::thread::sleep(Duration::from_millis(500));
    let _ = link.poll();
    let (cpu0, wall0) = (other_threads_cpu_ns(), Instant::now());
    let seconds = 10.0;
    let mut sim_time = 0.0;
    let mut t_start = None;
    while wall0.elapsed().as_secs_f64() < seconds {
        std::thread::sleep(Duration::from_millis(100));
        for b in link.poll() {
            t_start.get_or_insert(b.time);
            sim_time = b.time;
        }
    }
    let wall = wall0.elapsed().as_secs_f64();
    let cpu = (other_threads_cpu_ns() - cpu0) as f64 * 1e-9;
    let simulated = sim_time - t_start.unwrap_or(sim_time);
    println!(
        "simulation thread at 1x: {:.2} s simulated in {:.2} s wall, {:.3} % of one core",
        simulated,
        wall,
        100.0 * cpu / wall
    );
}

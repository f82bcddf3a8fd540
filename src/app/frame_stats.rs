//! Frame statistics for the window benchmark (`cargo bench --bench realtime`): with
//! `PENDULAB_FRAME_STATS=FILE` set, the app appends one line per second of wall time
//! (`wall_s frames sim_t playing rss_mb`) and one line the first frame that shows a
//! change of the play state (`shown playing|paused wall_s`), wall times in seconds
//! since the Unix epoch so that another process can compare them with its own clock.
//! Unset (always, but for the benchmark), it costs one branch per frame.

use std::io::Write;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// The environment variable that turns the statistics on.
pub const ENV: &str = "PENDULAB_FRAME_STATS";

/// The statistics being written.
pub struct FrameStats {
    file: std::fs::File,
    since: Instant,
    frames: u32,
    playing: Option<bool>,
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Resident memory of this process (MB; Linux).
pub fn rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map_or(0.0, |pages| pages * 4096.0 / 1e6)
}

impl FrameStats {
    /// The statistics, if [`ENV`] names a file that can be written.
    pub fn from_env() -> Option<Self> {
        let path = std::env::var_os(ENV)?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .ok()?;
        Some(Self {
            file,
            since: Instant::now(),
            frames: 0,
            playing: None,
        })
    }

    /// Count a frame that shows simulated time `t` and the play state `playing`.
    pub fn frame(&mut self, t: f64, playing: bool) {
        self.frames += 1;
        if self.playing != Some(playing) {
            self.playing = Some(playing);
            let state = if playing { "playing" } else { "paused" };
            let _ = writeln!(self.file, "shown {state} {:.6}", now());
        }
        if self.since.elapsed() >= Duration::from_secs(1) {
            let _ = writeln!(
                self.file,
                "{:.6} {} {t:.6} {} {:.1}",
                now(),
                self.frames,
                playing as u8,
                rss_mb()
            );
            self.frames = 0;
            self.since = Instant::now();
        }
    }
}

/// CPU time of this process so far, all threads (s).
pub fn process_cpu() -> f64 {
    #[cfg(unix)]
    {
        // SAFETY: getrusage writes the struct it is given and has no other effect.
        let mut u: libc::rusage = unsafe { std::mem::zeroed() };
        if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } == 0 {
            let t = |tv: libc::timeval| tv.tv_sec as f64 + tv.tv_usec as f64 * 1e-6;
            return t(u.ru_utime) + t(u.ru_stime);
        }
        0.0
    }
    #[cfg(not(unix))]
    {
        0.0
    }
}

/// The window's frame rate at real-time speeds: up to [`FASTEST`] frames a second, and
/// fewer when drawing them costs more than [`BUDGET`] of one core (a software
/// rasteriser), never fewer than [`SLOWEST`]. The simulation's requests for a frame
/// wait for the interval this keeps; input still repaints at once.
pub struct Governor {
    interval_us: std::sync::Arc<std::sync::atomic::AtomicU64>,
    since: Instant,
    cpu: f64,
}

/// Most frames a second (what the run's motion needs to look smooth).
pub const FASTEST: f64 = 25.0;
/// Fewest frames a second.
pub const SLOWEST: f64 = 12.0;
/// Share of one core the window may spend drawing a run at real-time speeds.
pub const BUDGET: f64 = 0.36;

impl Default for Governor {
    fn default() -> Self {
        Self {
            interval_us: std::sync::Arc::new(std::sync::atomic::AtomicU64::new(
                (1e6 / FASTEST) as u64,
            )),
            since: Instant::now(),
            cpu: process_cpu(),
        }
    }
}

impl Governor {
    /// The interval, shared with whoever asks for frames.
    pub fn shared(&self) -> std::sync::Arc<std::sync::atomic::AtomicU64> {
        self.interval_us.clone()
    }

    /// The interval now.
    pub fn interval(&self) -> Duration {
        Duration::from_micros(self.interval_us.load(std::sync::atomic::Ordering::Relaxed))
    }

    /// Look at the last second's cost (once a second); `governed` is false at speed
    /// "max" or when paused, where the interval goes back to the fastest.
    pub fn frame(&mut self, governed: bool) {
        let wall = self.since.elapsed().as_secs_f64();
        if wall < 1.0 {
            return;
        }
        let cpu = process_cpu();
        let share = (cpu - self.cpu) / wall;
        self.since = Instant::now();
        self.cpu = cpu;
        let now = self.interval().as_secs_f64();
        let next = if !governed {
            1.0 / FASTEST
        } else if share > BUDGET {
            // Frames cost share/rate each: the rate that fits the budget, with a margin.
            (now * share / (0.9 * BUDGET)).min(1.0 / SLOWEST)
        } else if share < 0.85 * BUDGET {
            (now * 0.85).max(1.0 / FASTEST)
        } else {
            now
        };
        self.interval_us
            .store((next * 1e6) as u64, std::sync::atomic::Ordering::Relaxed);
    }
}

//! Recording the live window (or its scene) while the run plays: at a fixed rate of
//! simulated time the app asks for a screenshot, and a writer thread stores each frame
//! as a PNG in a temporary folder (on disk, not in memory), stamped with the simulated
//! time it shows. Saving encodes the frames on a thread of its own, each shown for the
//! simulated time until the next one, so the recording lasts as long as what it shows
//! at 1x however fast the window drew; the folder goes once the recording is saved or
//! discarded, and folders left by a killed app are removed at the next start.
//!
//! Nothing here waits on the UI thread: stopping only raises a flag. The writer ends
//! once every frame asked for has arrived (a screenshot is delivered a frame later, by
//! the UI thread itself) or a second after the stop, whichever is first.

use crate::video::{Frame, Recorder};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Frames per second of simulated time of a live recording, at most.
pub const FPS: f64 = crate::video::RECORDING_FPS;

/// How long the writer waits, after a stop, for screenshots still on their way.
const GRACE: Duration = Duration::from_secs(1);

/// Prefix of the frames folders in the system's temporary folder.
const DIR_PREFIX: &str = "pendulab-recording-";

/// A screenshot on its way to the writer: its number, pixels, crop and simulated time.
type Shot = (usize, egui::ColorImage, Option<egui::Rect>, f64);

/// What the writer and the UI share.
#[derive(Default)]
struct Shared {
    /// Frames stored, with the simulated time each shows.
    stored: Mutex<Vec<(usize, f64)>>,
    /// Screenshots that reached the writer (stored or not).
    arrived: AtomicUsize,
    /// Screenshots that could not be handed over (the writer was behind or gone).
    dropped: AtomicUsize,
    /// Frames asked for in all, once stopped.
    asked: AtomicUsize,
    /// Stopped: no more frames will be asked for.
    stopped: AtomicBool,
}

/// A recording in progress (or stopped, waiting to be saved).
pub struct Recording {
    dir: PathBuf,
    /// Record the scene only (cropped from the window).
    pub scene_only: bool,
    next: f64,
    /// Simulated time when it stopped (the last frame lasts until then).
    end: Option<f64>,
    requested: usize,
    shared: Arc<Shared>,
    tx: Option<SyncSender<Shot>>,
    writer: Option<JoinHandle<()>>,
}

/// A saved recording: frames written and the seconds it lasts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saved {
    /// Frames in the file (a GIF merges frames too short to show).
    pub frames: usize,
    /// Its length (s), which is the simulated time it shows.
    pub seconds: f64,
}

/// A recording being encoded on its own thread.
pub struct SaveJob {
    /// Where it goes.
    pub path: PathBuf,
    handle: JoinHandle<std::result::Result<Saved, Box<(Recording, String)>>>,
}

impl SaveJob {
    /// Has it finished?
    pub fn is_finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// Wait for it: what was saved, or the recording back with the reason it was not.
    pub fn wait(self) -> std::result::Result<Saved, (Option<Box<Recording>>, String)> {
        match self.handle.join() {
            Ok(Ok(s)) => Ok(s),
            Ok(Err(b)) => {
                let (r, e) = *b;
                Err((Some(Box::new(r)), e))
            }
            Err(_) => Err((None, "saving the recording panicked".into())),
        }
    }
}

fn writer_main(rx: Receiver<Shot>, dir: PathBuf, shared: Arc<Shared>) {
    let mut stopped_at: Option<Instant> = None;
    loop {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok((k, image, crop, t)) => {
                if store(&dir, k, &image, crop) {
                    shared
                        .stored
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push((k, t));
                }
                shared.arrived.fetch_add(1, Ordering::SeqCst);
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => return,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        if shared.stopped.load(Ordering::SeqCst) {
            let since = *stopped_at.get_or_insert_with(Instant::now);
            let accounted =
                shared.arrived.load(Ordering::SeqCst) + shared.dropped.load(Ordering::SeqCst);
            if accounted >= shared.asked.load(Ordering::SeqCst) || since.elapsed() > GRACE {
                return;
            }
        }
    }
}

/// Store one frame as a PNG; false if it could not be.
fn store(dir: &Path, k: usize, image: &egui::ColorImage, crop: Option<egui::Rect>) -> bool {
    let Ok(mut img) = crate::render::from_color_image(image) else {
        return false;
    };
    if let Some(r) = crop {
        img = crate::video::crop(&img, r);
    }
    img.save(frame_path(dir, k)).is_ok()
}

fn frame_path(dir: &Path, k: usize) -> PathBuf {
    dir.join(format!("frame-{k:06}.png"))
}

/// How long each stored frame is shown: until the next frame's time, the last until
/// `end` (at least one frame period), in order of their numbers.
pub fn frame_durations(mut stored: Vec<(usize, f64)>, end: Option<f64>) -> Vec<(usize, f64)> {
    stored.sort_by_key(|s| s.0);
    let n = stored.len();
    (0..n)
        .map(|i| {
            let (k, t) = stored[i];
            let d = match stored.get(i + 1) {
                Some(&(_, next)) => next - t,
                None => end.map_or(1.0 / FPS, |e| (e - t).max(1.0 / FPS)),
            };
            (k, d.max(0.0))
        })
        .collect()
}

impl Recording {
    /// Start recording from simulated time `t`.
    pub fn start(t: f64, scene_only: bool) -> Result<Self> {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "{DIR_PREFIX}{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let (tx, rx) = mpsc::sync_channel::<Shot>(4);
        let shared = Arc::new(Shared::default());
        let (s, d) = (shared.clone(), dir.clone());
        let writer = std::thread::Builder::new()
            .name("pendulab-recording".into())
            .spawn(move || writer_main(rx, d, s))
            .context("starting the recording's writer")?;
        Ok(Self {
            dir,
            scene_only,
            next: t,
            end: None,
            requested: 0,
            shared,
            tx: Some(tx),
            writer: Some(writer),
        })
    }

    /// Remove the frames folders that apps no longer running left behind; how many.
    pub fn clean_stale() -> usize {
        let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
            return 0;
        };
        let mut n = 0;
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            let Some(pid) = name
                .strip_prefix(DIR_PREFIX)
                .and_then(|rest| rest.split('-').next())
                .and_then(|p| p.parse::<u32>().ok())
            else {
                continue;
            };
            if !pendulab_lab::output::atomic::alive(pid)
                && e.path().is_dir()
                && std::fs::remove_dir_all(e.path()).is_ok()
            {
                n += 1;
            }
        }
        n
    }

    /// The folder the frames are stored in (removed when the recording goes).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Frames stored so far.
    pub fn frames(&self) -> usize {
        self.shared
            .stored
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .len()
    }

    /// Is it still taking frames?
    pub fn is_running(&self) -> bool {
        self.tx.is_some()
    }

    /// Ask for a frame if simulated time `t` has reached the next one; `crop` is the
    /// scene's rectangle in pixels when recording the scene only. The frame is stamped
    /// with `t`, the time the window shows.
    pub fn tick(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>) {
        let Some(tx) = &self.tx else {
            return;
        };
        if t + 1e-9 < self.next {
            return;
        }
        // One frame per 1/FPS of simulated time at most; a run faster than the window
        // draws gives fewer frames, each shown for longer.
        self.next = if t - self.next > 1.0 / FPS {
            t + 1.0 / FPS
        } else {
            self.next + 1.0 / FPS
        };
        let k = self.requested;
        self.requested += 1;
        let (tx, shared) = (tx.clone(), self.shared.clone());
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |image| {
                if tx.try_send((k, (*image).clone(), crop, t)).is_err() {
                    shared.dropped.fetch_add(1, Ordering::SeqCst);
                }
            }),
        ));
    }

    /// Stop taking frames at simulated time `t` (they stay on disk until saved or
    /// discarded). Returns at once.
    pub fn stop(&mut self, t: f64) {
        if self.tx.take().is_some() {
            self.end = Some(t);
            self.shared.asked.store(self.requested, Ordering::SeqCst);
            self.shared.stopped.store(true, Ordering::SeqCst);
        }
    }

    /// Wait for the writer to have stored what it will store.
    fn settle(&mut self) {
        if self.tx.is_some() {
            let t = self.next;
            self.stop(t);
        }
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }

    /// Encode the frames into `path` (GIF or MP4), one at a time, each shown for its
    /// slice of simulated time.
    pub fn save(&mut self, path: &Path) -> Result<Saved> {
        self.settle();
        let stored = self
            .shared
            .stored
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        let frames = frame_durations(stored, self.end);
        let (first, _) = frames.first().context("the recording has no frame")?;
        let size = image::image_dimensions(frame_path(&self.dir, *first))
            .context("reading the first frame")?;
        let mut rec = Recorder::create(path, size, FPS)?;
        for (k, d) in &frames {
            let f = frame_path(&self.dir, *k);
            let img = image::open(&f)
                .with_context(|| format!("reading {}", f.display()))?
                .to_rgba8();
            rec.push_for(Frame::new(img), *d)?;
        }
        let saved = Saved {
            frames: rec.frames(),
            seconds: rec.duration(),
        };
        rec.finish()?;
        Ok(saved)
    }

    /// Save on a thread of its own (the window goes on drawing meanwhile).
    pub fn save_in_background(mut self, path: PathBuf) -> Result<SaveJob> {
        let p = path.clone();
        let handle = std::thread::Builder::new()
            .name("pendulab-recording-save".into())
            .spawn(move || match self.save(&p) {
                Ok(s) => Ok(s),
                Err(e) => {
                    let msg = pendulab_lab::input::message(&e);
                    Err(Box::new((self, msg)))
                }
            })
            .context("starting the recording's encoder")?;
        Ok(SaveJob { path, handle })
    }
}

impl super::host::LiveRecording for Recording {
    fn is_running(&self) -> bool {
        Recording::is_running(self)
    }

    fn frames(&self) -> usize {
        Recording::frames(self)
    }

    fn tick(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>) {
        Recording::tick(self, ctx, t, crop)
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        self.settle();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_frame_lasts_until_the_next_and_the_last_until_the_stop() {
        let d = frame_durations(vec![(2, 0.5), (0, 0.1), (1, 0.3)], Some(0.9));
        let want = [(0, 0.2), (1, 0.2), (2, 0.4)];
        for ((k, d), (wk, wd)) in d.iter().zip(want) {
            assert_eq!(*k, wk);
            assert!((d - wd).abs() < 1e-12, "{d} vs {wd}");
        }
        let total: f64 = d.iter().map(|x| x.1).sum();
        assert!(
            (total - 0.8).abs() < 1e-12,
            "lasts from the first frame to the stop"
        );
        // A stop at the last frame still shows it for one period.
        let d = frame_durations(vec![(0, 1.0)], Some(1.0));
        assert_eq!(d, vec![(0, 1.0 / FPS)]);
    }

    #[test]
    fn frames_folders_of_apps_no_longer_running_are_removed_and_live_ones_kept() {
        // A process id that cannot be running (beyond the kernel's pid_max).
        let dead = std::env::temp_dir().join(format!("{DIR_PREFIX}{}-0", 4_194_305 + 7));
        std::fs::create_dir_all(&dead).unwrap();
        std::fs::write(dead.join("frame-000000.png"), b"x").unwrap();
        let live = Recording::start(0.0, false).unwrap();
        Recording::clean_stale();
        assert!(!dead.exists(), "a killed app's frames go");
        assert!(live.dir().exists(), "a running recording's stay");
    }

    #[test]
    fn a_stop_returns_at_once_even_with_a_screenshot_on_its_way() {
        let mut r = Recording::start(0.0, false).unwrap();
        let ctx = egui::Context::default();
        // Asked for, never delivered: no frame follows in this test.
        r.tick(&ctx, 0.0, None);
        let t0 = Instant::now();
        r.stop(0.04);
        assert!(t0.elapsed() < Duration::from_millis(50), "stop waited");
        assert!(!r.is_running());
        let dir = r.dir().to_path_buf();
        let t0 = Instant::now();
        drop(r);
        assert!(t0.elapsed() < GRACE + Duration::from_millis(500));
        assert!(!dir.exists(), "the frames folder goes with the recording");
    }
}

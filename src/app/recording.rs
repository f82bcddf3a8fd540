//! Recording the live window (or its scene) while the run plays: at a fixed rate of
//! simulated time the app asks for a screenshot, and a writer thread stores each frame
//! as a PNG in a temporary folder (on disk, not in memory). When the recording stops,
//! the frames are encoded into the GIF or MP4 the user names, and the folder goes.

use crate::video::{Frame, Recorder};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Frames per second of simulated time of a live recording.
pub const FPS: f64 = 25.0;

/// A recording in progress (or stopped, waiting to be saved).
pub struct Recording {
    dir: PathBuf,
    /// Record the scene only (cropped from the window).
    pub scene_only: bool,
    next: f64,
    requested: usize,
    written: Arc<AtomicUsize>,
    dropped: Arc<AtomicUsize>,
    tx: Option<SyncSender<(usize, egui::ColorImage, Option<egui::Rect>)>>,
    writer: Option<JoinHandle<()>>,
}

impl Recording {
    /// Start recording from simulated time `t`.
    pub fn start(t: f64, scene_only: bool) -> Result<Self> {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "pendulab-recording-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let (tx, rx) = mpsc::sync_channel::<(usize, egui::ColorImage, Option<egui::Rect>)>(4);
        let written = Arc::new(AtomicUsize::new(0));
        let (w, d) = (written.clone(), dir.clone());
        let writer = std::thread::Builder::new()
            .name("pendulab-recording".into())
            .spawn(move || {
                for (k, image, crop) in rx {
                    let Ok(mut img) = crate::render::from_color_image(&image) else {
                        continue;
                    };
                    if let Some(r) = crop {
                        let (x, y) = (r.min.x.max(0.0) as u32, r.min.y.max(0.0) as u32);
                        let cw = (r.width() as u32).min(img.width().saturating_sub(x)).max(1);
                        let ch = (r.height() as u32)
                            .min(img.height().saturating_sub(y))
                            .max(1);
                        img = image::imageops::crop_imm(&img, x, y, cw, ch).to_image();
                    }
                    if img.save(d.join(format!("frame-{k:06}.png"))).is_ok() {
                        w.fetch_add(1, Ordering::Relaxed);
                    }
                }
            })
            .context("starting the recording's writer")?;
        Ok(Self {
            dir,
            scene_only,
            next: t,
            requested: 0,
            written,
            dropped: Arc::new(AtomicUsize::new(0)),
            tx: Some(tx),
            writer: Some(writer),
        })
    }

    /// Frames stored so far.
    pub fn frames(&self) -> usize {
        self.written.load(Ordering::Relaxed)
    }

    /// Is it still taking frames?
    pub fn is_running(&self) -> bool {
        self.tx.is_some()
    }

    /// Ask for a frame if simulated time `t` has reached the next one; `crop` is the
    /// scene's rectangle in pixels when recording the scene only.
    pub fn tick(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>) {
        let Some(tx) = &self.tx else {
            return;
        };
        if t + 1e-9 < self.next {
            return;
        }
        // One frame per 1/FPS of simulated time; a faster run skips frames it outran.
        self.next = if t - self.next > 1.0 / FPS {
            t + 1.0 / FPS
        } else {
            self.next + 1.0 / FPS
        };
        let k = self.requested;
        self.requested += 1;
        let (tx, dropped) = (tx.clone(), self.dropped.clone());
        let crop = if self.scene_only { crop } else { None };
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |image| {
                if tx.try_send((k, (*image).clone(), crop)).is_err() {
                    dropped.fetch_add(1, Ordering::Relaxed);
                }
            }),
        ));
    }

    /// Stop taking frames (they stay on disk until saved or discarded).
    pub fn stop(&mut self) {
        self.tx = None;
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }

    /// The stored frames, in order.
    fn frame_paths(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(&self.dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        v.sort();
        v
    }

    /// Encode the frames into `path` (GIF or MP4), one at a time.
    pub fn save(&mut self, path: &Path) -> Result<usize> {
        self.stop();
        let frames = self.frame_paths();
        let first = frames.first().context("the recording has no frame")?;
        let size = image::image_dimensions(first).context("reading the first frame")?;
        let mut rec = Recorder::create(path, size, FPS)?;
        for f in &frames {
            let img = image::open(f)
                .with_context(|| format!("reading {}", f.display()))?
                .to_rgba8();
            rec.push(Frame::new(img))?;
        }
        let n = rec.frames();
        rec.finish()?;
        Ok(n)
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        self.stop();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

//! Recordings: frames streamed one at a time to a GIF encoder (in Rust) or to `ffmpeg`
//! for MP4, into a temporary file committed when the recording is whole (in the browser,
//! a GIF in memory, downloaded when whole). No frame is kept once it is encoded, so
//! memory does not grow with the recording's length; each frame is shown for its own
//! slice of time.

use anyhow::Result;
#[cfg(not(target_arch = "wasm32"))]
use pendulab_lab::input::{BadInput, IoFailure};
#[cfg(not(target_arch = "wasm32"))]
use pendulab_lab::output::atomic::AtomicFile;
use std::io::Write;
#[cfg(not(target_arch = "wasm32"))]
use std::path::{Path, PathBuf};
#[cfg(not(target_arch = "wasm32"))]
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Frames per second of simulated time a live recording takes at most (the window's
/// and the page's).
pub const RECORDING_FPS: f64 = 25.0;

/// Frames alive at once (rendered and not yet encoded); tests read the peak.
pub static FRAMES_ALIVE: AtomicUsize = AtomicUsize::new(0);
/// The most frames alive at once since the process started.
pub static FRAMES_PEAK: AtomicUsize = AtomicUsize::new(0);

/// One rendered frame, counted while it lives.
pub struct Frame(pub image::RgbaImage);

impl Frame {
    /// Count a new frame.
    pub fn new(img: image::RgbaImage) -> Self {
        let n = FRAMES_ALIVE.fetch_add(1, Ordering::SeqCst) + 1;
        FRAMES_PEAK.fetch_max(n, Ordering::SeqCst);
        Self(img)
    }
}

impl Drop for Frame {
    fn drop(&mut self) {
        FRAMES_ALIVE.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Shortest time a GIF frame may be shown (hundredths of a second): browsers show a
/// delay of 0 or 1 as 10, so a shorter frame would slow the whole recording down.
const GIF_MIN_DELAY: u32 = 2;

/// A GIF being encoded: frames go in one at a time, each shown for its own slice of time.
///
/// The GIF has a clock of hundredths of a second. Frame `k` is shown from `E_k` to
/// `E_k + d_k` (`E` the time pushed so far), for `round(E_k + d_k) - round(E_k)`
/// hundredths: rounding never accumulates, so the GIF lasts as long as the frames it was
/// given, within one hundredth. A frame too short to show (under [`GIF_MIN_DELAY`]) is
/// merged into the one before, which then stays up longer.
pub struct GifFrames<W: Write> {
    enc: gif::Encoder<W>,
    size: (u32, u32),
    elapsed: f64,
    ticks: u64,
    held: Option<Frame>,
    frames: usize,
}

impl<W: Write> GifFrames<W> {
    /// A looping GIF of `size` frames into `w`.
    pub fn new(w: W, size: (u32, u32)) -> Result<Self, gif::EncodingError> {
        let mut enc = gif::Encoder::new(w, size.0 as u16, size.1 as u16, &[])?;
        enc.set_repeat(gif::Repeat::Infinite)?;
        Ok(Self {
            enc,
            size,
            elapsed: 0.0,
            ticks: 0,
            held: None,
            frames: 0,
        })
    }

    /// Frames the GIF holds when finished: those written and the one held.
    pub fn frames(&self) -> usize {
        self.frames + usize::from(self.held.is_some())
    }

    /// Seconds the GIF lasts so far.
    pub fn duration(&self) -> f64 {
        self.elapsed
    }

    /// Encode `frame` (of the GIF's size) shown for `seconds`.
    pub fn push_for(&mut self, frame: Frame, seconds: f64) -> Result<(), gif::EncodingError> {
        let seconds = if seconds.is_finite() {
            seconds.max(0.0)
        } else {
            0.0
        };
        // The frame held so far is shown until this one starts.
        if let Some(prev) = self.held.take() {
            let due = (self.elapsed * 100.0).round() as u64;
            let delay = due.saturating_sub(self.ticks) as u32;
            if delay >= GIF_MIN_DELAY {
                self.write(prev, delay)?;
                self.held = Some(frame);
            } else {
                self.held = Some(prev);
            }
        } else {
            self.held = Some(frame);
        }
        self.elapsed += seconds;
        Ok(())
    }

    fn write(&mut self, mut img: Frame, delay: u32) -> Result<(), gif::EncodingError> {
        let (w, h) = self.size;
        let mut rgba = std::mem::take(&mut img.0).into_raw();
        drop(img);
        let mut f = gif::Frame::from_rgba_speed(w as u16, h as u16, &mut rgba, 20);
        f.delay = delay.min(u16::MAX as u32) as u16;
        self.enc.write_frame(&f)?;
        self.ticks += delay as u64;
        self.frames += 1;
        Ok(())
    }

    /// Write the last frame and end the GIF; its bytes' destination.
    pub fn finish(mut self) -> Result<W, gif::EncodingError> {
        if let Some(img) = self.held.take() {
            let due = (self.elapsed * 100.0).round() as u64;
            let delay = (due.saturating_sub(self.ticks) as u32).max(GIF_MIN_DELAY);
            self.write(img, delay)?;
        }
        self.enc.into_inner().map_err(gif::EncodingError::from)
    }
}

/// An image as PNG bytes.
pub fn png(image: &image::RgbaImage) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| anyhow::anyhow!("encoding the PNG: {e}"))?;
    Ok(bytes)
}

/// An egui screenshot as an image.
pub fn from_color_image(image: &egui::ColorImage) -> Result<image::RgbaImage> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    image::RgbaImage::from_raw(w as u32, h as u32, rgba)
        .ok_or_else(|| anyhow::anyhow!("bad screenshot size"))
}

/// The part of `img` inside `rect` (pixels), clamped to the image and at least 1x1:
/// the scene of a window's frame, for recordings of the scene only.
pub fn crop(img: &image::RgbaImage, rect: egui::Rect) -> image::RgbaImage {
    let (x, y) = (rect.min.x.max(0.0) as u32, rect.min.y.max(0.0) as u32);
    let w = (rect.width() as u32)
        .min(img.width().saturating_sub(x))
        .max(1);
    let h = (rect.height() as u32)
        .min(img.height().saturating_sub(y))
        .max(1);
    image::imageops::crop_imm(img, x, y, w, h).to_image()
}

/// `frame` at `size` (resized if it is not, e.g. a window that changed size).
pub fn fitted(frame: Frame, (w, h): (u32, u32)) -> Frame {
    if frame.0.dimensions() == (w, h) {
        return frame;
    }
    let resized = image::imageops::resize(&frame.0, w, h, image::imageops::FilterType::Triangle);
    drop(frame);
    Frame::new(resized)
}

#[cfg(not(target_arch = "wasm32"))]
pub use native::*;

/// The desktop's recordings: files, and MP4 through `ffmpeg`.
#[cfg(not(target_arch = "wasm32"))]
mod native {
    use super::*;

    /// The container of a recording, from its file name.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Format {
        /// Animated GIF (256 colours per frame), encoded in Rust.
        Gif,
        /// H.264 in MP4 through `ffmpeg`.
        Mp4,
    }

    impl Format {
        /// The format of `path`, or a clear refusal.
        pub fn of(path: &Path) -> Result<Self> {
            match pendulab_lab::input::extension(path).as_deref() {
                Some("gif") => Ok(Self::Gif),
                Some("mp4") => Ok(Self::Mp4),
                _ => Err(BadInput(format!(
                    "{}: a recording is a .gif or an .mp4 file",
                    path.display()
                ))
                .into()),
            }
        }
    }

    /// Is `ffmpeg` on `PATH`?
    pub fn ffmpeg_available() -> bool {
        Command::new("ffmpeg")
            .arg("-version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    }

    /// Refuse an MP4 without `ffmpeg`, naming the tool.
    pub fn check_tools(format: Format) -> Result<()> {
        if format == Format::Mp4 && !ffmpeg_available() {
            return Err(BadInput(
            "an .mp4 recording needs ffmpeg on PATH, which was not found: install ffmpeg (Debian: apt-get install ffmpeg) or record a .gif".into(),
        )
        .into());
        }
        Ok(())
    }

    enum Sink {
        Gif(GifFrames<std::io::BufWriter<std::fs::File>>),
        Mp4 {
            child: Child,
            /// ffmpeg's standard error, read on a thread so that it can never fill its pipe.
            stderr: Option<std::thread::JoinHandle<String>>,
        },
    }

    /// A recording being written: frames go in one at a time, each shown for its own slice
    /// of time; `finish` makes the file whole.
    ///
    /// A GIF keeps its own clock ([`GifFrames`]); an MP4 has a clock of `1/fps`, on which
    /// frame `k` is repeated `round(E_k + d_k) - round(E_k)` times (`E` the time pushed so
    /// far): rounding never accumulates, so the recording lasts as long as the frames it was
    /// given, within one frame.
    pub struct Recorder {
        set: Option<AtomicFile>,
        path: PathBuf,
        sink: Option<Sink>,
        size: (u32, u32),
        fps: f64,
        /// MP4: frames written, seconds pushed, frames of the output's clock written.
        frames: usize,
        elapsed: f64,
        ticks: u64,
    }

    fn pipe_error(path: &Path, e: std::io::Error) -> anyhow::Error {
        IoFailure::new(path, "cannot write", e).into()
    }

    impl Recorder {
        /// Start a recording of `size` frames at `fps` into `path` (an MP4 of an odd size is
        /// padded by a pixel to the even size H.264 needs).
        pub fn create(path: &Path, size: (u32, u32), fps: f64) -> Result<Self> {
            let format = Format::of(path)?;
            check_tools(format)?;
            if path.file_name().is_none() {
                return Err(BadInput(format!("{}: no file name", path.display())).into());
            }
            let mut set = AtomicFile::create(path)?;
            let file = set
                .file()
                .try_clone()
                .map_err(|e| IoFailure::new(path, "cannot write", e))?;
            let temp = set.temp_path().to_path_buf();
            let sink = match format {
                Format::Gif => Sink::Gif(
                    GifFrames::new(std::io::BufWriter::new(file), size)
                        .map_err(|e| pipe_error(path, std::io::Error::other(e)))?,
                ),
                Format::Mp4 => {
                    drop(file);
                    let mut child = Command::new("ffmpeg")
                        .args([
                            "-y",
                            "-nostdin",
                            "-loglevel",
                            "error",
                            "-f",
                            "rawvideo",
                            "-pix_fmt",
                            "rgba",
                            "-s",
                        ])
                        .arg(format!("{}x{}", size.0, size.1))
                        .arg("-r")
                        .arg(format!("{fps}"))
                        .args([
                            "-i",
                            "-",
                            "-an",
                            // H.264 in yuv420p needs even sides: pad, never fail.
                            "-vf",
                            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                            "-c:v",
                            "libx264",
                            "-pix_fmt",
                            "yuv420p",
                            "-f",
                            "mp4",
                        ])
                        .arg(&temp)
                        .stdin(Stdio::piped())
                        .stdout(Stdio::null())
                        .stderr(Stdio::piped())
                        .spawn()
                        .map_err(|e| IoFailure::new(Path::new("ffmpeg"), "cannot start", e))?;
                    let stderr = child.stderr.take().map(|mut err| {
                        std::thread::spawn(move || {
                            let mut text = String::new();
                            let _ = std::io::Read::read_to_string(&mut err, &mut text);
                            text
                        })
                    });
                    Sink::Mp4 { child, stderr }
                }
            };
            Ok(Self {
                set: Some(set),
                path: path.to_path_buf(),
                sink: Some(sink),
                size,
                fps,
                frames: 0,
                elapsed: 0.0,
                ticks: 0,
            })
        }

        /// Frames written so far.
        pub fn frames(&self) -> usize {
            match &self.sink {
                Some(Sink::Gif(g)) => g.frames(),
                _ => self.frames,
            }
        }

        /// Seconds the recording lasts so far.
        pub fn duration(&self) -> f64 {
            match &self.sink {
                Some(Sink::Gif(g)) => g.duration(),
                _ => self.elapsed,
            }
        }

        /// Encode one frame shown for `1/fps` (and let it go).
        pub fn push(&mut self, frame: Frame) -> Result<()> {
            let d = 1.0 / self.fps;
            self.push_for(frame, d)
        }

        /// Encode one frame shown for `seconds` (and let it go).
        pub fn push_for(&mut self, frame: Frame, seconds: f64) -> Result<()> {
            let img = fitted(frame, self.size);
            let seconds = if seconds.is_finite() {
                seconds.max(0.0)
            } else {
                0.0
            };
            let path = self.path.clone();
            match self.sink.as_mut() {
                Some(Sink::Gif(g)) => g
                    .push_for(img, seconds)
                    .map_err(|e| pipe_error(&path, std::io::Error::other(e)))?,
                Some(Sink::Mp4 { .. }) => {
                    self.elapsed += seconds;
                    let due = (self.elapsed * self.fps).round() as u64;
                    let copies = due.saturating_sub(self.ticks);
                    for _ in 0..copies {
                        self.write_mp4(&img)?;
                    }
                    self.ticks += copies;
                    if copies > 0 {
                        self.frames += 1;
                    }
                }
                None => unreachable!("not finished"),
            }
            Ok(())
        }

        fn write_mp4(&mut self, img: &Frame) -> Result<()> {
            let Some(Sink::Mp4 { child, .. }) = self.sink.as_mut() else {
                unreachable!("an MP4")
            };
            let stdin = child.stdin.as_mut().expect("piped");
            if let Err(e) = stdin.write_all(img.0.as_raw()) {
                // ffmpeg stopped reading: its own words say why, once.
                return Err(match self.sink.take() {
                    Some(Sink::Mp4 { child, stderr }) => ffmpeg_failure(&self.path, child, stderr)
                        .unwrap_or_else(|| pipe_error(&self.path, e)),
                    _ => pipe_error(&self.path, e),
                });
            }
            Ok(())
        }

        /// Close the file and commit it (whole, or absent on any failure).
        pub fn finish(mut self) -> Result<()> {
            match self.sink.take().expect("finished once") {
                Sink::Gif(g) => {
                    let w = g
                        .finish()
                        .map_err(|e| pipe_error(&self.path, std::io::Error::other(e)))?;
                    w.into_inner()
                        .map_err(|e| IoFailure::new(&self.path, "cannot write", e.into_error()))?
                        .sync_all()
                        .map_err(|e| IoFailure::new(&self.path, "cannot write", e))?;
                }
                Sink::Mp4 { mut child, stderr } => {
                    drop(child.stdin.take());
                    if let Some(e) = ffmpeg_failure(&self.path, child, stderr) {
                        return Err(e);
                    }
                }
            }
            self.set.take().expect("once").commit()
        }
    }

    /// Wait for ffmpeg; its failure, in its own words, if it failed.
    fn ffmpeg_failure(
        path: &Path,
        mut child: Child,
        stderr: Option<std::thread::JoinHandle<String>>,
    ) -> Option<anyhow::Error> {
        drop(child.stdin.take());
        let status = child.wait();
        let text = stderr.and_then(|h| h.join().ok()).unwrap_or_default();
        match status {
            Ok(s) if s.success() => None,
            Ok(s) => {
                let said = text.trim();
                let said = if said.is_empty() {
                    format!("it exited with {s}")
                } else {
                    // The last lines are the reason; a screenful of them helps nobody.
                    let lines: Vec<&str> = said.lines().collect();
                    lines[lines.len().saturating_sub(3)..].join(" / ")
                };
                Some(BadInput(format!("{}: ffmpeg failed: {said}", path.display())).into())
            }
            Err(e) => Some(IoFailure::new(Path::new("ffmpeg"), "cannot wait for it", e).into()),
        }
    }

    impl Drop for Recorder {
        fn drop(&mut self) {
            if let Some(Sink::Mp4 { mut child, .. }) = self.sink.take() {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
    }
}

//! Recordings: frames streamed one at a time to a GIF encoder (in Rust) or to `ffmpeg`
//! for MP4, into a temporary file committed when the recording is whole. No frame is
//! kept once it is encoded, so memory does not grow with the recording's length.

use crate::input::{BadInput, IoFailure};
use crate::output::atomic::AtomicFile;
use anyhow::Result;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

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
        match crate::input::extension(path).as_deref() {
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
    Gif(gif::Encoder<std::io::BufWriter<std::fs::File>>),
    Mp4 {
        child: Child,
        /// ffmpeg's standard error, read on a thread so that it can never fill its pipe.
        stderr: Option<std::thread::JoinHandle<String>>,
    },
}

/// Shortest time a GIF frame may be shown (hundredths of a second): browsers show a
/// delay of 0 or 1 as 10, so a shorter frame would slow the whole recording down.
const GIF_MIN_DELAY: u32 = 2;

/// A recording being written: frames go in one at a time, each shown for its own slice
/// of time; `finish` makes the file whole.
///
/// The output has a clock of its own (hundredths of a second for a GIF, `1/fps` for an
/// MP4). Frame `k` is shown from `E_k` to `E_k + d_k` (`E` the time pushed so far), for
/// `round(E_k + d_k) - round(E_k)` ticks: rounding never accumulates, so the recording
/// lasts as long as the frames it was given, within one tick.
pub struct Recorder {
    set: Option<AtomicFile>,
    path: PathBuf,
    sink: Option<Sink>,
    size: (u32, u32),
    fps: f64,
    frames: usize,
    /// Seconds pushed so far.
    elapsed: f64,
    /// Ticks written so far.
    ticks: u64,
    /// A GIF frame waiting for its delay to reach [`GIF_MIN_DELAY`].
    held: Option<Frame>,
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
            Format::Gif => {
                let mut e = gif::Encoder::new(
                    std::io::BufWriter::new(file),
                    size.0 as u16,
                    size.1 as u16,
                    &[],
                )
                .map_err(|e| pipe_error(path, std::io::Error::other(e)))?;
                e.set_repeat(gif::Repeat::Infinite)
                    .map_err(|e| pipe_error(path, std::io::Error::other(e)))?;
                Sink::Gif(e)
            }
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
            held: None,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Seconds the recording lasts so far.
    pub fn duration(&self) -> f64 {
        self.elapsed
    }

    /// Ticks of the output's clock per second.
    fn tick_rate(&self) -> f64 {
        match self.sink {
            Some(Sink::Gif(_)) => 100.0,
            _ => self.fps,
        }
    }

    /// Encode one frame shown for `1/fps` (and let it go).
    pub fn push(&mut self, frame: Frame) -> Result<()> {
        let d = 1.0 / self.fps;
        self.push_for(frame, d)
    }

    /// Encode one frame shown for `seconds` (and let it go).
    pub fn push_for(&mut self, frame: Frame, seconds: f64) -> Result<()> {
        let (w, h) = self.size;
        let img = if frame.0.dimensions() == (w, h) {
            frame
        } else {
            let resized =
                image::imageops::resize(&frame.0, w, h, image::imageops::FilterType::Triangle);
            drop(frame);
            Frame::new(resized)
        };
        let rate = self.tick_rate();
        let seconds = if seconds.is_finite() {
            seconds.max(0.0)
        } else {
            0.0
        };
        match self.sink {
            Some(Sink::Gif(_)) => {
                // The frame held so far is shown until this one starts.
                if let Some(prev) = self.held.take() {
                    let due = (self.elapsed * rate).round() as u64;
                    let delay = due.saturating_sub(self.ticks) as u32;
                    if delay >= GIF_MIN_DELAY {
                        self.write_gif(prev, delay)?;
                        self.held = Some(img);
                    } else {
                        // Too short to show: the earlier frame stays up longer.
                        self.held = Some(prev);
                    }
                } else {
                    self.held = Some(img);
                }
                self.elapsed += seconds;
            }
            Some(Sink::Mp4 { .. }) => {
                self.elapsed += seconds;
                let due = (self.elapsed * rate).round() as u64;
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

    fn write_gif(&mut self, mut img: Frame, delay: u32) -> Result<()> {
        let (w, h) = self.size;
        let Some(Sink::Gif(enc)) = self.sink.as_mut() else {
            unreachable!("a GIF")
        };
        let mut rgba = std::mem::take(&mut img.0).into_raw();
        drop(img);
        let mut f = gif::Frame::from_rgba_speed(w as u16, h as u16, &mut rgba, 20);
        f.delay = delay.min(u16::MAX as u32) as u16;
        enc.write_frame(&f)
            .map_err(|e| pipe_error(&self.path, std::io::Error::other(e)))?;
        self.ticks += delay as u64;
        self.frames += 1;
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
        if let Some(img) = self.held.take() {
            let due = (self.elapsed * 100.0).round() as u64;
            let delay = (due.saturating_sub(self.ticks) as u32).max(GIF_MIN_DELAY);
            self.write_gif(img, delay)?;
        }
        match self.sink.take().expect("finished once") {
            Sink::Gif(enc) => {
                let w = enc
                    .into_inner()
                    .map_err(|e| IoFailure::new(&self.path, "cannot write", e))?;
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

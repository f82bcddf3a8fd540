//! Recordings: frames streamed one at a time to a GIF encoder (in Rust) or to `ffmpeg`
//! for MP4, into a temporary file committed when the recording is whole. No frame is
//! kept once it is encoded, so memory does not grow with the recording's length.

use crate::input::{BadInput, IoFailure};
use crate::output::ResultSet;
use anyhow::{Context, Result};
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
    Mp4(Child),
}

/// A recording being written: frames go in one at a time; `finish` makes the file whole.
pub struct Recorder {
    set: Option<ResultSet>,
    name: String,
    path: PathBuf,
    sink: Option<Sink>,
    size: (u32, u32),
    fps: f64,
    frames: usize,
}

impl Recorder {
    /// Start a recording of `size` frames at `fps` into `path`.
    pub fn create(path: &Path, size: (u32, u32), fps: f64) -> Result<Self> {
        let format = Format::of(path)?;
        check_tools(format)?;
        let name = path
            .file_name()
            .ok_or_else(|| BadInput(format!("{}: no file name", path.display())))?
            .to_string_lossy()
            .to_string();
        let mut set = ResultSet::new(crate::input::parent_dir(path))?;
        let file = set.create(&name)?;
        let temp = set.temp_path(&name).expect("just created");
        let sink = match format {
            Format::Gif => {
                let mut e = gif::Encoder::new(
                    std::io::BufWriter::new(file),
                    size.0 as u16,
                    size.1 as u16,
                    &[],
                )
                .map_err(|e| IoFailure::new(path, "cannot write", std::io::Error::other(e)))?;
                e.set_repeat(gif::Repeat::Infinite)
                    .map_err(|e| IoFailure::new(path, "cannot write", std::io::Error::other(e)))?;
                Sink::Gif(e)
            }
            Format::Mp4 => {
                drop(file);
                let child = Command::new("ffmpeg")
                    .args([
                        "-y",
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
                        "-i", "-", "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4",
                    ])
                    .arg(&temp)
                    .stdin(Stdio::piped())
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .context("starting ffmpeg")?;
                Sink::Mp4(child)
            }
        };
        Ok(Self {
            set: Some(set),
            name,
            path: path.to_path_buf(),
            sink: Some(sink),
            size,
            fps,
            frames: 0,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Encode one frame (and let it go).
    pub fn push(&mut self, frame: Frame) -> Result<()> {
        let (w, h) = self.size;
        let img = if frame.0.dimensions() == (w, h) {
            frame
        } else {
            Frame::new(image::imageops::resize(
                &frame.0,
                w,
                h,
                image::imageops::FilterType::Triangle,
            ))
        };
        let fail = |e: std::io::Error| IoFailure::new(&self.path, "cannot write", e);
        match self.sink.as_mut().expect("not finished") {
            Sink::Gif(enc) => {
                let mut rgba = img.0.as_raw().clone();
                let mut f = gif::Frame::from_rgba_speed(w as u16, h as u16, &mut rgba, 20);
                // GIF delays are hundredths of a second.
                f.delay = (100.0 / self.fps).round().max(1.0) as u16;
                enc.write_frame(&f)
                    .map_err(|e| fail(std::io::Error::other(e)))?;
            }
            Sink::Mp4(child) => {
                let stdin = child.stdin.as_mut().expect("piped");
                stdin.write_all(img.0.as_raw()).map_err(fail)?;
            }
        }
        self.frames += 1;
        Ok(())
    }

    /// Close the file and commit it (whole, or absent on any failure).
    pub fn finish(mut self) -> Result<()> {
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
            Sink::Mp4(mut child) => {
                drop(child.stdin.take());
                let out = child.wait_with_output().context("waiting for ffmpeg")?;
                if !out.status.success() {
                    anyhow::bail!(
                        "ffmpeg failed on {}: {}",
                        self.path.display(),
                        String::from_utf8_lossy(&out.stderr).trim()
                    );
                }
            }
        }
        let _ = &self.name;
        self.set.take().expect("once").commit()
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if let Some(Sink::Mp4(mut child)) = self.sink.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

//! The desktop's host: a path window for every file action (files written whole),
//! screenshots and live recordings saved to disk (encoded on threads of their own), the
//! system's clipboard, and the files opened lately. (The browser's is `web.rs`.)

use super::files::{self, FileAction, PathPrompt, PromptOutcome};
use super::host::{Host, Message, Offer};
use super::recording::{self, Recording, SaveJob};
use super::request::Request;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Messages that arrive from callbacks (screenshots) for the message line.
type Inbox = Arc<Mutex<Vec<Message>>>;

/// The desktop's host.
#[derive(Default)]
pub struct DesktopHost {
    /// The open path window, if any.
    pub prompt: Option<PathPrompt>,
    /// What the open path window saves (its action's offer, or the window itself).
    pending: Option<Pending>,
    /// The live recording, if one is running or waits to be saved.
    pub recording: Option<Recording>,
    /// Recordings being encoded on their own threads.
    saving: Vec<SaveJob>,
    inbox: Inbox,
    recent: Vec<PathBuf>,
}

/// What a path window will save once it has its path.
enum Pending {
    Offer(Offer),
    Screenshot(egui::Context),
}

impl DesktopHost {
    /// A host with no window open; recordings' folders a killed app left are removed.
    pub fn new() -> Self {
        Recording::clean_stale();
        Self::default()
    }

    /// Open the path window for `action`.
    fn ask(&mut self, action: FileAction, pending: Option<Pending>) {
        self.prompt = Some(PathPrompt::new(action));
        self.pending = pending;
    }

    /// Carry out `action` on `path`: the message, or why it failed.
    fn perform(
        &mut self,
        action: FileAction,
        path: &Path,
    ) -> (Result<String, String>, Vec<Request>) {
        let mut requests = Vec::new();
        let done = match action {
            FileAction::Open => self.open(path).map(|r| {
                requests = r;
                format!("loaded {}", path.display())
            }),
            FileAction::OpenLesson => pendulab_lab::lesson::Lesson::load(path)
                .map(|l| {
                    let msg = format!("opened the lesson {}", l.title);
                    requests.push(Request::AddLesson(Box::new(l)));
                    msg
                })
                .map_err(|e| e.to_string()),
            FileAction::Screenshot => match &self.pending {
                Some(Pending::Screenshot(ctx)) => {
                    let ctx = ctx.clone();
                    self.screenshot_to(path, &ctx)
                        .map(|_| format!("saving {}", path.display()))
                }
                _ => Err("no window to take a screenshot of".into()),
            },
            FileAction::SaveRecording => self.save_recording(path),
            _ => match &self.pending {
                Some(Pending::Offer(offer)) => write(offer, path),
                _ => Err("nothing to save".into()),
            },
        };
        (done, requests)
    }

    /// Read a preset file: its text as a request, and it joins the recent files.
    fn open(&mut self, path: &Path) -> Result<Vec<Request>, String> {
        let (text, label) = pendulab_core::preset::shipped::read(&path.display().to_string())
            .map_err(|e| e.to_string())?;
        // Refused here, in the window, with the reason (nothing changes).
        pendulab_core::Preset::from_toml(&text, &label, &[]).map_err(|e| e.to_string())?;
        self.recent.retain(|p| p != path);
        self.recent.insert(0, path.to_path_buf());
        self.recent.truncate(8);
        Ok(vec![Request::LoadText { text, label }])
    }

    fn screenshot_to(&mut self, path: &Path, ctx: &egui::Context) -> Result<(), String> {
        if pendulab_lab::input::extension(path).as_deref() != Some("png") {
            return Err(format!("{}: a screenshot is a .png file", path.display()));
        }
        pendulab_lab::input::check_output_file("screenshot", path)
            .map_err(|e| pendulab_lab::input::message(&e))?;
        let inbox = self.inbox.clone();
        let path = path.to_path_buf();
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |image| {
                let result = crate::render::from_color_image(&image)
                    .and_then(|img| crate::render::png(&img))
                    .and_then(|png| pendulab_lab::output::write_atomic(&path, &png));
                let msg = match result {
                    Ok(()) => (format!("saved {}", path.display()), false),
                    Err(e) => (
                        format!("screenshot: {}", pendulab_lab::input::message(&e)),
                        true,
                    ),
                };
                inbox.lock().unwrap_or_else(|e| e.into_inner()).push(msg);
            }),
        ));
        Ok(())
    }

    /// Save the stopped recording to `path` on a thread of its own; the outcome reaches
    /// the message line when it is done. The path is checked first, so a bad one is
    /// refused in the window at once.
    fn save_recording(&mut self, path: &Path) -> Result<String, String> {
        if self.recording.is_none() {
            return Err("no recording to save".to_string());
        }
        crate::video::Format::of(path)
            .and_then(crate::video::check_tools)
            .and_then(|_| pendulab_lab::input::check_output_file("recording", path))
            .map_err(|e| pendulab_lab::input::message(&e))?;
        let r = self.recording.take().expect("checked");
        let job = r
            .save_in_background(path.to_path_buf())
            .map_err(|e| pendulab_lab::input::message(&e))?;
        self.saving.push(job);
        Ok(format!("saving the recording to {} ...", path.display()))
    }

    /// A finished save: its message (and the recording back, with a path window, when
    /// it could not be saved: the frames are kept for another path).
    fn finish_save(&mut self, job: SaveJob) -> Message {
        let path = job.path.clone();
        match job.wait() {
            Ok(s) => (
                format!(
                    "saved {} frames ({:.2} s) in {}",
                    s.frames,
                    s.seconds,
                    path.display()
                ),
                false,
            ),
            Err((back, e)) => {
                if let Some(r) = back {
                    self.recording = Some(*r);
                    let mut p = PathPrompt::new(FileAction::SaveRecording);
                    p.path = path.display().to_string();
                    p.error = Some(e.clone());
                    self.prompt = Some(p);
                }
                (format!("the recording was not saved: {e}"), true)
            }
        }
    }

    /// Wait for every recording being saved (tests, and before the app closes).
    pub fn wait_for_saves(&mut self) -> Vec<Message> {
        std::mem::take(&mut self.saving)
            .into_iter()
            .map(|job| self.finish_save(job))
            .collect()
    }

    /// The path window, and what its outcome asks for.
    fn prompt_ui(&mut self, ctx: &egui::Context) -> Vec<Request> {
        let Some(mut prompt) = self.prompt.take() else {
            return Vec::new();
        };
        let mut out = Vec::new();
        match prompt.ui(ctx) {
            PromptOutcome::Open => self.prompt = Some(prompt),
            PromptOutcome::Cancelled => {
                self.pending = None;
                if prompt.action == FileAction::SaveRecording {
                    self.recording = None;
                    out.push(Request::Message("recording discarded".into(), false));
                }
            }
            PromptOutcome::Confirmed(path) => {
                if !matches!(prompt.action, FileAction::Open | FileAction::OpenLesson) {
                    if let Some(dir) = files::missing_folder(&path) {
                        // Saving would make folders: ask first.
                        prompt.missing = Some(dir);
                        self.prompt = Some(prompt);
                        return out;
                    }
                }
                self.confirmed(prompt, &path, &mut out);
            }
            PromptOutcome::CreateAndConfirm(path) => {
                let made = files::missing_folder(&path).map_or(Ok(()), |d| {
                    std::fs::create_dir_all(&d)
                        .map_err(|e| format!("{}: cannot create the folder: {e}", d.display()))
                });
                match made {
                    Ok(()) => self.confirmed(prompt, &path, &mut out),
                    Err(e) => {
                        prompt.missing = None;
                        prompt.error = Some(e.clone());
                        self.prompt = Some(prompt);
                        out.push(Request::Message(e, true));
                    }
                }
            }
        }
        out
    }

    /// Act on the path the window was given; a failure keeps the window open with it.
    fn confirmed(&mut self, mut prompt: PathPrompt, path: &Path, out: &mut Vec<Request>) {
        let (done, mut requests) = self.perform(prompt.action, path);
        match done {
            Ok(msg) => {
                self.pending = None;
                out.append(&mut requests);
                out.push(Request::Message(msg, false));
            }
            Err(e) => {
                prompt.missing = None;
                prompt.error = Some(e.clone());
                self.prompt = Some(prompt);
                out.push(Request::Message(e, true));
            }
        }
    }
}

/// Write an offer at `path`: the message, or why it could not be.
fn write(offer: &Offer, path: &Path) -> Result<String, String> {
    let failed = |e: anyhow::Error| pendulab_lab::input::message(&e);
    match offer {
        Offer::Preset { text, what, .. } => {
            pendulab_lab::output::write_atomic(path, text.as_bytes())
                .map(|_| match what {
                    Some(w) => format!("saved {w} in {}", path.display()),
                    None => format!("saved {}", path.display()),
                })
                .map_err(failed)
        }
        Offer::Csv {
            trajectory,
            section,
        } => {
            let result = pendulab_lab::output::ResultSet::new(path).and_then(|mut set| {
                set.write("trajectory.csv", trajectory)?;
                set.write("section.csv", section)?;
                set.commit()
            });
            result
                .map(|_| format!("wrote trajectory.csv and section.csv in {}", path.display()))
                .map_err(failed)
        }
        Offer::Study { result, machine } => crate::study_plot::write_result(result, machine, path)
            .map(|_| {
                format!(
                    "wrote results.csv, plot.png and summary.json in {}",
                    path.display()
                )
            })
            .map_err(failed),
    }
}

impl Host for DesktopHost {
    fn offer(&mut self, action: FileAction, offer: Offer) -> Option<Message> {
        self.ask(action, Some(Pending::Offer(offer)));
        None
    }

    fn pick(&mut self, action: FileAction) -> Option<Message> {
        self.ask(action, None);
        None
    }

    fn screenshot(&mut self, ctx: &egui::Context, _stem: &str) -> Option<Message> {
        self.ask(
            FileAction::Screenshot,
            Some(Pending::Screenshot(ctx.clone())),
        );
        None
    }

    fn toggle_recording(&mut self, t: f64, scene_only: bool, _stem: &str) -> Option<Message> {
        match self.recording.as_mut() {
            Some(r) if r.is_running() => {
                // Stopping does not wait: the frames still on their way are stored by the
                // recording's own thread.
                r.stop(t);
                self.ask(FileAction::SaveRecording, None);
                None
            }
            _ => Some(match Recording::start(t, scene_only) {
                Ok(r) => {
                    self.recording = Some(r);
                    (
                        format!(
                            "recording (F9 stops): up to {} frames per second of simulated time, each shown for as long as it lasted",
                            recording::FPS
                        ),
                        false,
                    )
                }
                Err(e) => (
                    format!("cannot record: {}", pendulab_lab::input::message(&e)),
                    true,
                ),
            }),
        }
    }

    fn recording_frames(&self) -> Option<usize> {
        super::host::running_frames(&self.recording)
    }

    fn tick_recording(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>) {
        super::host::tick_running(&mut self.recording, ctx, t, crop);
    }

    fn copy(&mut self, ctx: &egui::Context, text: String) -> Result<(), String> {
        ctx.copy_text(text);
        Ok(())
    }

    fn link_base(&self) -> Option<String> {
        pendulab_lab::link::web_base()
    }

    fn recent(&self) -> &[PathBuf] {
        &self.recent
    }

    fn open_recent(&mut self, path: &Path) -> Vec<Request> {
        match self.open(path) {
            Ok(mut r) => {
                r.push(Request::Message(
                    format!("loaded {}", path.display()),
                    false,
                ));
                r
            }
            Err(e) => vec![Request::Message(e, true)],
        }
    }

    fn set_recent(&mut self, recent: Vec<PathBuf>) {
        self.recent = recent;
    }

    fn asking(&self) -> bool {
        self.prompt.is_some()
    }

    fn ui(&mut self, ctx: &egui::Context) -> Vec<Request> {
        let mut out: Vec<Request> = self
            .inbox
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .drain(..)
            .map(|(m, e)| Request::Message(m, e))
            .collect();
        let (done, going): (Vec<_>, Vec<_>) = std::mem::take(&mut self.saving)
            .into_iter()
            .partition(|j| j.is_finished());
        self.saving = going;
        for job in done {
            let (m, e) = self.finish_save(job);
            out.push(Request::Message(m, e));
        }
        if !self.saving.is_empty() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        out.extend(self.prompt_ui(ctx));
        out
    }

    fn busy(&self) -> bool {
        !self.saving.is_empty()
    }
}

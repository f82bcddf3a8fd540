//! The desktop's file actions: path windows, files written whole, screenshots and live
//! recordings saved to disk. (The browser's are downloads: `web.rs`.)

use super::files::{self, FileAction, PathPrompt, PromptOutcome};
use super::recording;
use super::PendulabApp;
use std::path::{Path, PathBuf};

impl PendulabApp {
    /// Open the path window for `action`.
    pub fn ask(&mut self, action: FileAction) {
        self.prompt = Some(PathPrompt::new(action));
    }

    /// Carry out a file action on `path`; the outcome goes to the message bar.
    pub fn perform(
        &mut self,
        action: FileAction,
        path: &Path,
        ctx: Option<&egui::Context>,
    ) -> Result<(), String> {
        let done = match action {
            FileAction::Open => self
                .open_path(path.to_path_buf())
                .map(|_| format!("loaded {}", path.display())),
            FileAction::Save => {
                pendulab_lab::output::write_atomic(path, self.preset.to_toml().as_bytes())
                    .map(|_| format!("saved {}", path.display()))
                    .map_err(|e| pendulab_lab::input::message(&e))
            }
            FileAction::ExportCsv => self
                .export_csv(path)
                .map(|_| format!("wrote trajectory.csv and section.csv in {}", path.display()))
                .map_err(|e| pendulab_lab::input::message(&e)),
            FileAction::ExportStudy => self
                .analysis
                .export(path)
                .map(|_| {
                    format!(
                        "wrote results.csv, plot.png and summary.json in {}",
                        path.display()
                    )
                })
                .map_err(|e| pendulab_lab::input::message(&e)),
            FileAction::Screenshot => self
                .screenshot(path, ctx)
                .map(|_| format!("saving {}", path.display())),
            FileAction::SaveState => {
                let p = self.moment_preset();
                p.validate()
                    .map_err(|e| format!("this moment cannot be a preset: {e}"))
                    .and_then(|_| {
                        pendulab_lab::output::write_atomic(path, p.to_toml().as_bytes())
                            .map(|_| {
                                format!(
                                    "saved the settings and the state at t = {} s in {}",
                                    p.start_time,
                                    path.display()
                                )
                            })
                            .map_err(|e| pendulab_lab::input::message(&e))
                    })
            }
            FileAction::SaveRecording => self.save_recording(path),
            FileAction::OpenLesson => pendulab_lab::lesson::Lesson::load(path)
                .map(|l| {
                    let msg = format!("opened the lesson {}", l.title);
                    self.lessons.add(l);
                    msg
                })
                .map_err(|e| e.to_string()),
        };
        match done {
            Ok(msg) => {
                self.message = Some((msg, false));
                Ok(())
            }
            Err(e) => {
                self.message = Some((e.clone(), true));
                Err(e)
            }
        }
    }

    pub(super) fn screenshot(
        &mut self,
        path: &Path,
        ctx: Option<&egui::Context>,
    ) -> Result<(), String> {
        if pendulab_lab::input::extension(path).as_deref() != Some("png") {
            return Err(format!("{}: a screenshot is a .png file", path.display()));
        }
        pendulab_lab::input::check_output_file("screenshot", path)
            .map_err(|e| pendulab_lab::input::message(&e))?;
        let ctx = ctx.ok_or("no window to take a screenshot of")?;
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

    pub(super) fn open_path(&mut self, path: PathBuf) -> Result<(), String> {
        let (text, source) = pendulab_core::preset::shipped::read(&path.display().to_string())
            .map_err(|e| e.to_string())?;
        self.load_preset_text(&text, &source)?;
        self.recent.retain(|p| p != &path);
        self.recent.insert(0, path);
        self.recent.truncate(8);
        Ok(())
    }

    /// Write the history as `trajectory.csv` and `section.csv` into `dir`.
    pub fn export_csv(&self, dir: &Path) -> anyhow::Result<()> {
        let (trajectory, section) = self.csv_files();
        let mut set = pendulab_lab::output::ResultSet::new(dir)?;
        set.write("trajectory.csv", &trajectory)?;
        set.write("section.csv", &section)?;
        set.commit()
    }

    pub(super) fn prompt_ui(&mut self, ctx: &egui::Context) {
        let Some(mut prompt) = self.prompt.take() else {
            return;
        };
        match prompt.ui(ctx) {
            PromptOutcome::Open => self.prompt = Some(prompt),
            PromptOutcome::Cancelled => {
                if prompt.action == FileAction::SaveRecording {
                    self.recording = None;
                    self.message = Some(("recording discarded".into(), false));
                }
            }
            PromptOutcome::Confirmed(path) => {
                if !matches!(prompt.action, FileAction::Open | FileAction::OpenLesson) {
                    if let Some(dir) = files::missing_folder(&path) {
                        // Saving would make folders: ask first.
                        prompt.missing = Some(dir);
                        self.prompt = Some(prompt);
                        return;
                    }
                }
                if let Err(e) = self.perform(prompt.action, &path, Some(ctx)) {
                    prompt.error = Some(e);
                    self.prompt = Some(prompt);
                }
            }
            PromptOutcome::CreateAndConfirm(path) => {
                let made = files::missing_folder(&path).map_or(Ok(()), |d| {
                    std::fs::create_dir_all(&d)
                        .map_err(|e| format!("{}: cannot create the folder: {e}", d.display()))
                });
                if let Err(e) = made.and_then(|_| self.perform(prompt.action, &path, Some(ctx))) {
                    prompt.missing = None;
                    prompt.error = Some(e);
                    self.prompt = Some(prompt);
                }
            }
        }
    }

    /// Start or stop the live recording; stopping asks where to save it. Neither
    /// waits: the frames still on their way are stored by the recording's own thread.
    pub fn toggle_recording(&mut self) {
        let t = self.time;
        match self.recording.as_mut() {
            Some(r) if r.is_running() => {
                r.stop(t);
                self.ask(FileAction::SaveRecording);
            }
            _ => match recording::Recording::start(t, self.record_scene_only) {
                Ok(r) => {
                    self.recording = Some(r);
                    self.message = Some((
                        format!(
                            "recording (F9 stops): up to {} frames per second of simulated time, each shown for as long as it lasted",
                            recording::FPS
                        ),
                        false,
                    ));
                }
                Err(e) => {
                    self.message = Some((
                        format!("cannot record: {}", pendulab_lab::input::message(&e)),
                        true,
                    ))
                }
            },
        }
    }

    /// Save the stopped recording to `path` on a thread of its own; the outcome reaches
    /// the message bar when it is done. The path is checked first, so a bad one is
    /// refused in the window at once.
    pub(super) fn save_recording(&mut self, path: &Path) -> Result<String, String> {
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

    /// Take in the recordings that finished saving.
    pub(super) fn poll_saves(&mut self) {
        let (done, going): (Vec<_>, Vec<_>) = std::mem::take(&mut self.saving)
            .into_iter()
            .partition(|j| j.is_finished());
        self.saving = going;
        for job in done {
            self.finish_save(job);
        }
    }

    pub(super) fn finish_save(&mut self, job: recording::SaveJob) {
        let path = job.path.clone();
        match job.wait() {
            Ok(s) => {
                self.message = Some((
                    format!(
                        "saved {} frames ({:.2} s) in {}",
                        s.frames,
                        s.seconds,
                        path.display()
                    ),
                    false,
                ))
            }
            Err((back, e)) => {
                // The frames are kept: the user can try another path.
                if let Some(r) = back {
                    self.recording = Some(*r);
                    let mut p = PathPrompt::new(FileAction::SaveRecording);
                    p.path = path.display().to_string();
                    p.error = Some(e.clone());
                    self.prompt = Some(p);
                }
                self.message = Some((format!("the recording was not saved: {e}"), true));
            }
        }
    }

    /// Wait for every recording being saved (tests, and before the app closes).
    pub fn wait_for_saves(&mut self) {
        for job in std::mem::take(&mut self.saving) {
            self.finish_save(job);
        }
    }
}

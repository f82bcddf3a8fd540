//! File actions that cannot fail silently: every Open, Save, Export and Screenshot goes
//! through a small window with a path field (prefilled with a sensible default), a
//! *Browse...* button for the system's file dialog where one exists, and the outcome
//! (or the failure, with its reason) shown in the window.

use egui::{Color32, RichText, Ui};
use std::path::PathBuf;

/// What a path is asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileAction {
    /// Open a preset file.
    Open,
    /// Save the settings in force as a preset.
    Save,
    /// Export the history as `trajectory.csv` and `section.csv` (a folder).
    ExportCsv,
    /// A PNG of the window.
    Screenshot,
    /// The Analysis tab's three files (a folder).
    ExportStudy,
    /// The settings and the current (or scrubbed) state as a preset `run` reproduces.
    SaveState,
    /// The live recording as a GIF or an MP4.
    SaveRecording,
    /// Open a lesson file.
    OpenLesson,
}

impl FileAction {
    /// The window's title.
    pub fn title(&self) -> &'static str {
        match self {
            Self::Open => "Open a preset",
            Self::Save => "Save the settings as a preset",
            Self::ExportCsv => "Export trajectory.csv and section.csv into a folder",
            Self::Screenshot => "Save a screenshot of the window",
            Self::ExportStudy => "Export results.csv, plot.png and summary.json into a folder",
            Self::SaveState => "Save the settings and this moment as a preset",
            Self::SaveRecording => "Save the recording (.gif, or .mp4 with ffmpeg)",
            Self::OpenLesson => "Open a lesson",
        }
    }

    /// The confirm button.
    pub fn verb(&self) -> &'static str {
        match self {
            Self::Open | Self::OpenLesson => "Open",
            Self::Save | Self::Screenshot | Self::SaveState | Self::SaveRecording => "Save",
            Self::ExportCsv | Self::ExportStudy => "Export",
        }
    }

    /// Does the action take a folder?
    pub fn is_folder(&self) -> bool {
        matches!(self, Self::ExportCsv | Self::ExportStudy)
    }

    /// The default path, in the current folder.
    pub fn default_path(&self) -> PathBuf {
        let here = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        here.join(match self {
            Self::Open | Self::Save => "preset.toml",
            Self::OpenLesson => "lesson.md",
            Self::SaveState => "moment.toml",
            Self::SaveRecording => "pendulab.gif",
            Self::ExportCsv => "pendulab-export",
            Self::Screenshot => "pendulab.png",
            Self::ExportStudy => "pendulab-study",
        })
    }

    /// The system's file dialog (None if cancelled or if none exists).
    #[cfg(not(target_arch = "wasm32"))]
    fn browse(&self, current: &str) -> Option<PathBuf> {
        let start = PathBuf::from(current);
        let mut d = rfd::FileDialog::new();
        if let Some(dir) = start.parent().filter(|p| p.is_dir()) {
            d = d.set_directory(dir);
        }
        match self {
            Self::Open => d.add_filter("pendulab preset", &["toml"]).pick_file(),
            Self::OpenLesson => d.add_filter("lesson (Markdown)", &["md"]).pick_file(),
            Self::Save | Self::SaveState => d
                .add_filter("pendulab preset", &["toml"])
                .set_file_name("preset.toml")
                .save_file(),
            Self::SaveRecording => d
                .add_filter("GIF or MP4", &["gif", "mp4"])
                .set_file_name("pendulab.gif")
                .save_file(),
            Self::Screenshot => d
                .add_filter("PNG", &["png"])
                .set_file_name("pendulab.png")
                .save_file(),
            Self::ExportCsv | Self::ExportStudy => d.pick_folder(),
        }
    }
}

/// An open path window.
#[derive(Clone, Debug)]
pub struct PathPrompt {
    /// What the path is for.
    pub action: FileAction,
    /// The path typed so far.
    pub path: String,
    /// The last failure, shown in the window.
    pub error: Option<String>,
    /// A folder the path needs that does not exist: the window asks before making it.
    pub missing: Option<PathBuf>,
    focused: bool,
}

/// What the user did in the window.
pub enum PromptOutcome {
    /// Still open.
    Open,
    /// Closed without acting.
    Cancelled,
    /// Act on this path.
    Confirmed(PathBuf),
    /// Make the missing folder, then act on this path.
    CreateAndConfirm(PathBuf),
}

/// The folder that saving to `path` would have to create, if any: the parent of a file
/// (or of a result folder, which is itself made).
pub fn missing_folder(path: &std::path::Path) -> Option<PathBuf> {
    let parent = pendulab_lab::input::parent_dir(path);
    (!parent.exists()).then(|| parent.to_path_buf())
}

impl PathPrompt {
    /// A window for `action` with its default path.
    pub fn new(action: FileAction) -> Self {
        Self {
            action,
            path: action.default_path().display().to_string(),
            error: None,
            missing: None,
            focused: false,
        }
    }

    /// Show the window: Enter takes the path in the field (prefilled), Esc closes it.
    pub fn ui(&mut self, ctx: &egui::Context) -> PromptOutcome {
        let mut outcome = PromptOutcome::Open;
        let mut open = true;
        let (enter, escape) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Enter),
                i.key_pressed(egui::Key::Escape),
            )
        });
        egui::Window::new(self.action.title())
            .id(egui::Id::unique("path prompt"))
            .collapsible(false)
            .resizable(false)
            .open(&mut open)
            .show(ctx, |ui: &mut Ui| {
                ui.horizontal(|ui| {
                    let l = ui.label(if self.action.is_folder() { "folder" } else { "file" });
                    let r = ui
                        .add(egui::TextEdit::singleline(&mut self.path).desired_width(380.0))
                        .labelled_by(l.id);
                    if !self.focused {
                        // Typing goes to the path at once; Enter takes it as it stands.
                        r.request_focus();
                        self.focused = true;
                    }
                    if r.changed() {
                        self.missing = None;
                    }
                    let focus_elsewhere = ui.ctx().memory(|m| m.focused()).is_some_and(|id| id != r.id);
                    if enter && (r.has_focus() || r.lost_focus() || !focus_elsewhere) {
                        outcome = PromptOutcome::Confirmed(PathBuf::from(self.path.trim()));
                    }
                });
                if let Some(dir) = self.missing.clone() {
                    ui.label(
                        RichText::new(format!("The folder {} does not exist.", dir.display()))
                            .color(Color32::from_rgb(230, 160, 60)),
                    );
                    if ui.button("Create the folder and save").clicked() {
                        outcome = PromptOutcome::CreateAndConfirm(PathBuf::from(self.path.trim()));
                    }
                }
                ui.horizontal(|ui| {
                    #[cfg(not(target_arch = "wasm32"))]
                    if ui.button("Browse...").on_hover_text("The system's file dialog, where the desktop has one").clicked() {
                        match self.action.browse(&self.path) {
                            Some(p) => {
                                self.path = p.display().to_string();
                                self.error = None;
                            }
                            None => {
                                self.error = Some("no file chosen (or no file dialog on this desktop): type the path above".into());
                            }
                        }
                    }
                    if ui.button(self.action.verb()).clicked() {
                        outcome = PromptOutcome::Confirmed(PathBuf::from(self.path.trim()));
                    }
                    if ui.button("Cancel").clicked() {
                        outcome = PromptOutcome::Cancelled;
                    }
                });
                if let Some(e) = &self.error {
                    ui.label(RichText::new(e).color(Color32::from_rgb(230, 70, 70)));
                }
            });
        if !open || escape {
            outcome = PromptOutcome::Cancelled;
        }
        outcome
    }
}

//! The browser's host: downloads instead of files, the page's file picker for presets
//! and lessons, GIF recordings encoded in memory and downloaded when they stop,
//! screenshots as PNG downloads, the page's clipboard, and the state the page API reads
//! (`window.pendulab`).

use super::files::FileAction;
use super::host::{Host, Message, Offer};
use super::request::Request;
use crate::video::{Frame, GifFrames};
use std::cell::RefCell;
use std::sync::{Arc, Mutex};
use wasm_bindgen::JsCast;

thread_local! {
    /// The state `window.pendulab.state()` returns, as JSON, refreshed every frame.
    pub static PAGE_STATE: RefCell<String> = const { RefCell::new(String::new()) };
    /// Fragments `window.pendulab.load()` asked for, opened on the next frame.
    pub static PAGE_LOADS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
    /// The egui context, so the page API can ask for a frame.
    pub static PAGE_CTX: RefCell<Option<egui::Context>> = const { RefCell::new(None) };
    /// Downloads offered so far (the end-to-end test reads them).
    pub static DOWNLOADS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

/// What arrives from the page between frames.
pub enum WebEvent {
    /// A preset file the user picked: its name and text (or why it could not be read).
    Opened(String, Result<String, String>),
    /// A message for the message line.
    Message(String, bool),
    /// A lesson file the user picked: its name and text (or why it could not be read).
    OpenedLesson(String, Result<String, String>),
}

/// The events waiting for the next frame.
pub type WebInbox = Arc<Mutex<Vec<WebEvent>>>;

/// Offer `bytes` as a download named `name`.
pub fn download(name: &str, mime: &str, bytes: &[u8]) -> Result<(), String> {
    let js = |e: wasm_bindgen::JsValue| format!("{e:?}");
    let window = web_sys::window().ok_or("no window")?;
    let document = window.document().ok_or("no document")?;
    let array = js_sys::Uint8Array::from(bytes);
    let parts = js_sys::Array::new();
    parts.push(&array.buffer());
    let opts = web_sys::BlobPropertyBag::new();
    opts.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &opts).map_err(js)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js)?;
    let a: web_sys::HtmlAnchorElement = document
        .create_element("a")
        .map_err(js)?
        .dyn_into()
        .map_err(|_| "not an anchor".to_string())?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    DOWNLOADS.with(|d| d.borrow_mut().push(name.to_string()));
    // The browser has the blob once the click is handled; the URL is kept until then.
    let later = wasm_bindgen::closure::Closure::once_into_js(move || {
        let _ = web_sys::Url::revoke_object_url(&url);
    });
    let _ =
        window.set_timeout_with_callback_and_timeout_and_arguments_0(later.unchecked_ref(), 10_000);
    Ok(())
}

/// The page's address without its fragment.
pub fn page_base() -> String {
    web_sys::window()
        .and_then(|w| {
            let l = w.location();
            Some(format!("{}{}", l.origin().ok()?, l.pathname().ok()?))
        })
        .unwrap_or_default()
}

/// A recording in memory: frames stamped with the simulated time they show, each encoded
/// when the next arrives (its duration is then known), so only one frame is held.
pub struct WebRecording {
    /// Record the scene only (cropped from the window).
    pub scene_only: bool,
    next: f64,
    running: bool,
    shared: Arc<Mutex<RecState>>,
}

#[derive(Default)]
struct RecState {
    gif: Option<GifFrames<Vec<u8>>>,
    pending: Option<(Frame, f64)>,
    stored: usize,
    error: Option<String>,
}

impl RecState {
    fn take(&mut self, img: image::RgbaImage, t: f64) {
        let size = img.dimensions();
        if self.gif.is_none() {
            match GifFrames::new(Vec::new(), size) {
                Ok(g) => self.gif = Some(g),
                Err(e) => {
                    self.error = Some(e.to_string());
                    return;
                }
            }
        }
        let gif = self.gif.as_mut().expect("made");
        let frame = crate::video::fitted(Frame::new(img), (size.0, size.1));
        if let Some((prev, t0)) = self.pending.take() {
            if let Err(e) = gif.push_for(prev, t - t0) {
                self.error = Some(e.to_string());
            }
        }
        self.pending = Some((frame, t));
        self.stored += 1;
    }
}

impl WebRecording {
    /// Start recording from simulated time `t`.
    pub fn start(t: f64, scene_only: bool) -> Self {
        Self {
            scene_only,
            next: t,
            running: true,
            shared: Arc::default(),
        }
    }

    /// Is it still taking frames?
    pub fn is_running(&self) -> bool {
        self.running
    }

    /// Frames taken so far.
    pub fn frames(&self) -> usize {
        self.shared.lock().map_or(0, |s| s.stored)
    }

    /// Ask for a frame if simulated time `t` has reached the next one (at most
    /// [`super::recording_fps`] a simulated second).
    pub fn tick(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>) {
        if !self.running || t + 1e-9 < self.next {
            return;
        }
        let step = 1.0 / crate::video::RECORDING_FPS;
        self.next = if t - self.next > step {
            t + step
        } else {
            self.next + step
        };
        let shared = self.shared.clone();
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |image| {
                let Ok(mut img) = crate::video::from_color_image(&image) else {
                    return;
                };
                if let Some(r) = crop {
                    img = crate::video::crop(&img, r);
                }
                if let Ok(mut s) = shared.lock() {
                    s.take(img, t);
                }
            }),
        ));
    }

    /// Stop at simulated time `t` and give the GIF's bytes (the last frame lasts until
    /// `t`), or why there is none.
    pub fn finish(mut self, t: f64) -> Result<(Vec<u8>, usize, f64), String> {
        self.running = false;
        let mut s = self.shared.lock().map_err(|_| "the recording broke")?;
        if let Some(e) = s.error.take() {
            return Err(e);
        }
        let (frame, t0) = s.pending.take().ok_or("the recording has no frame")?;
        let mut gif = s.gif.take().ok_or("the recording has no frame")?;
        gif.push_for(frame, (t - t0).max(1.0 / crate::video::RECORDING_FPS))
            .map_err(|e| e.to_string())?;
        let (frames, seconds) = (gif.frames(), gif.duration());
        let bytes = gif.finish().map_err(|e| e.to_string())?;
        Ok((bytes, frames, seconds))
    }
}

impl super::host::LiveRecording for WebRecording {
    fn is_running(&self) -> bool {
        WebRecording::is_running(self)
    }

    fn frames(&self) -> usize {
        WebRecording::frames(self)
    }

    fn tick(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>) {
        WebRecording::tick(self, ctx, t, crop)
    }
}

/// The browser's host.
#[derive(Default)]
pub struct WebHost {
    /// What the page sends in (a picked file, a screenshot's outcome).
    inbox: WebInbox,
    /// The live recording (in memory, downloaded as a GIF when it stops).
    recording: Option<WebRecording>,
    /// Text the page could not put on the clipboard, shown to be copied by hand.
    to_copy: Option<String>,
}

/// Put `text` on the clipboard where the page has no `navigator.clipboard` (a plain
/// http:// address on a LAN, the classroom's case): a hidden text area and the
/// browser's `copy` command. `false`: the browser refused.
fn copy_by_command(text: &str) -> bool {
    use wasm_bindgen::JsCast;
    let Some(doc) = web_sys::window().and_then(|w| w.document()) else {
        return false;
    };
    let Some(body) = doc.body() else {
        return false;
    };
    let Ok(area) = doc
        .create_element("textarea")
        .map(|e| e.unchecked_into::<web_sys::HtmlTextAreaElement>())
    else {
        return false;
    };
    area.set_value(text);
    let _ = area.set_attribute("readonly", "");
    let _ = area.set_attribute("style", "position:fixed;top:0;left:0;opacity:0");
    if body.append_child(&area).is_err() {
        return false;
    }
    area.select();
    let copied = doc
        .dyn_ref::<web_sys::HtmlDocument>()
        .and_then(|d| d.exec_command("copy").ok())
        .unwrap_or(false);
    area.remove();
    copied
}

/// Has the page the asynchronous clipboard (a secure origin: https, localhost)?
fn has_clipboard() -> bool {
    let Some(w) = web_sys::window() else {
        return false;
    };
    let nav = w.navigator();
    w.is_secure_context()
        && js_sys::Reflect::get(&nav, &"clipboard".into()).is_ok_and(|c| !c.is_undefined())
}

impl WebHost {
    /// A host with nothing picked or recorded yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The page's file picker for a text file; `event` carries it to a later frame.
    fn pick_text(
        &mut self,
        what: &'static str,
        extensions: &'static [&'static str],
        event: impl FnOnce(String, Result<String, String>) -> WebEvent + 'static,
    ) {
        let inbox = self.inbox.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let picked = rfd::AsyncFileDialog::new()
                .add_filter(what, extensions)
                .pick_file()
                .await;
            let Some(file) = picked else {
                return;
            };
            let name = file.file_name();
            let bytes = file.read().await;
            let text = if bytes.len() as u64 > pendulab_core::preset::shipped::MAX_PRESET_BYTES {
                Err(format!("{name}: too large"))
            } else {
                String::from_utf8(bytes).map_err(|_| format!("{name}: not UTF-8 text"))
            };
            if let Ok(mut i) = inbox.lock() {
                i.push(event(name, text));
            }
            with_ctx(|ctx| ctx.request_repaint());
        });
    }
}

/// A message for the outcome of downloads.
fn downloaded(r: Result<String, String>) -> Option<Message> {
    Some(match r {
        Ok(m) => (m, false),
        Err(e) => (e, true),
    })
}

impl Host for WebHost {
    fn offer(&mut self, _action: FileAction, offer: Offer) -> Option<Message> {
        downloaded(match offer {
            Offer::Preset { name, text, .. } => {
                download(&name, "application/toml", text.as_bytes())
                    .map(|_| format!("downloaded {name}"))
            }
            Offer::Csv {
                trajectory,
                section,
            } => download("trajectory.csv", "text/csv", &trajectory)
                .and_then(|_| download("section.csv", "text/csv", &section))
                .map(|_| "downloaded trajectory.csv and section.csv".to_string()),
            Offer::Study { result, machine } => {
                let m = machine;
                let mut summary = serde_json::to_vec_pretty(&result.summary(m)).unwrap_or_default();
                summary.push(b'\n');
                let mut out = download("results.csv", "text/csv", &result.csv(m))
                    .and_then(|_| download("summary.json", "application/json", &summary));
                if let pendulab_lab::study::AnalysisResult::Contraction(c) = &*result {
                    out = out.and_then(|_| {
                        download(
                            "directions.csv",
                            "text/csv",
                            &pendulab_lab::study::directions_csv(c, m),
                        )
                    });
                }
                out.map(|_| "downloaded results.csv and summary.json".to_string())
            }
        })
    }

    fn pick(&mut self, action: FileAction) -> Option<Message> {
        if action == FileAction::OpenLesson {
            self.pick_text("lesson (Markdown)", &["md"], WebEvent::OpenedLesson);
            Some(("choose a lesson file".into(), false))
        } else {
            self.pick_text("pendulab preset", &["toml"], WebEvent::Opened);
            Some(("choose a preset file".into(), false))
        }
    }

    fn screenshot(&mut self, ctx: &egui::Context, stem: &str) -> Option<Message> {
        let inbox = self.inbox.clone();
        let name = format!("{stem}.png");
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |image| {
                let msg = crate::video::from_color_image(&image)
                    .and_then(|img| crate::video::png(&img))
                    .map_err(|e| e.to_string())
                    .and_then(|png| download(&name, "image/png", &png))
                    .map(|_| (format!("downloaded {name}"), false))
                    .unwrap_or_else(|e| (format!("screenshot: {e}"), true));
                if let Ok(mut i) = inbox.lock() {
                    i.push(WebEvent::Message(msg.0, msg.1));
                }
            }),
        ));
        Some(("taking a screenshot".into(), false))
    }

    fn toggle_recording(&mut self, t: f64, scene_only: bool, stem: &str) -> Option<Message> {
        Some(match self.recording.take() {
            Some(r) if r.is_running() => match r.finish(t) {
                Ok((bytes, frames, seconds)) => {
                    let name = format!("{stem}.gif");
                    match download(&name, "image/gif", &bytes) {
                        Ok(()) => (
                            format!("downloaded {name}: {frames} frames, {seconds:.2} s"),
                            false,
                        ),
                        Err(e) => (format!("the recording was not saved: {e}"), true),
                    }
                }
                Err(e) => (format!("the recording was not saved: {e}"), true),
            },
            _ => {
                self.recording = Some(WebRecording::start(t, scene_only));
                (
                    "recording (F9 stops and downloads a GIF): each frame shown for as long as it lasted"
                        .into(),
                    false,
                )
            }
        })
    }

    fn recording_frames(&self) -> Option<usize> {
        super::host::running_frames(&self.recording)
    }

    fn tick_recording(&mut self, ctx: &egui::Context, t: f64, crop: Option<egui::Rect>) {
        super::host::tick_running(&mut self.recording, ctx, t, crop);
    }

    fn copy(&mut self, ctx: &egui::Context, text: String) -> Result<(), String> {
        if has_clipboard() {
            ctx.copy_text(text);
            return Ok(());
        }
        if copy_by_command(&text) {
            return Ok(());
        }
        // Never say "copied" for a copy that did not happen: show it to copy by hand.
        self.to_copy = Some(text);
        Err("this page cannot use the clipboard (a plain http:// address): select the text in the window and copy it".into())
    }

    fn link_base(&self) -> Option<String> {
        let l = web_sys::window()?.location();
        let href = l.href().ok()?;
        Some(href.split('#').next().unwrap_or(&href).to_string())
    }

    fn recent(&self) -> &[std::path::PathBuf] {
        &[]
    }

    fn open_recent(&mut self, _path: &std::path::Path) -> Vec<Request> {
        Vec::new()
    }

    fn set_recent(&mut self, _recent: Vec<std::path::PathBuf>) {}

    fn asking(&self) -> bool {
        false
    }

    fn ui(&mut self, ctx: &egui::Context) -> Vec<Request> {
        if let Some(mut text) = self.to_copy.take() {
            let mut open = true;
            egui::Window::new("Copy this")
                .collapsible(false)
                .open(&mut open)
                .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
                .show(ctx, |ui| {
                    ui.label("Select it (Ctrl+A) and copy it (Ctrl+C):");
                    let r = ui.add(
                        egui::TextEdit::multiline(&mut text)
                            .desired_width(ui.available_width().min(520.0))
                            .desired_rows(4),
                    );
                    r.request_focus();
                });
            if open {
                self.to_copy = Some(text);
            }
        }
        let events: Vec<WebEvent> = self
            .inbox
            .lock()
            .map(|mut i| std::mem::take(&mut *i))
            .unwrap_or_default();
        let mut out = Vec::new();
        for e in events {
            match e {
                WebEvent::Opened(name, Ok(text)) => {
                    out.push(Request::LoadText { text, label: name })
                }
                WebEvent::Opened(_, Err(e)) | WebEvent::OpenedLesson(_, Err(e)) => {
                    out.push(Request::Message(e, true))
                }
                WebEvent::OpenedLesson(name, Ok(text)) => {
                    match pendulab_lab::lesson::Lesson::parse(&text, &name, None) {
                        Ok(l) => {
                            out.push(Request::Message(
                                format!("opened the lesson {}", l.title),
                                false,
                            ));
                            out.push(Request::AddLesson(Box::new(l)));
                        }
                        Err(e) => out.push(Request::Message(e.to_string(), true)),
                    }
                }
                WebEvent::Message(m, is_err) => out.push(Request::Message(m, is_err)),
            }
        }
        let loads = PAGE_LOADS.with(|l| std::mem::take(&mut *l.borrow_mut()));
        out.extend(loads.into_iter().map(Request::OpenLink));
        out
    }

    fn busy(&self) -> bool {
        false
    }

    fn publish(&mut self, state: &serde_json::Value) {
        let s = state.to_string();
        PAGE_STATE.with(|p| *p.borrow_mut() = s);
    }

    fn follows_address(&self) -> bool {
        true
    }

    fn follow_address(&mut self, fragment: &str) {
        let Some(w) = web_sys::window() else {
            return;
        };
        if w.location().hash().ok().as_deref() == Some(fragment) {
            return;
        }
        // replaceState: no history entry per change, and no hashchange (which would
        // open the link again).
        if let Ok(h) = w.history() {
            let _ = h.replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(fragment));
        }
    }
}

/// Run `f` with the app's egui context, if the app has started.
pub fn with_ctx(f: impl FnOnce(&egui::Context)) {
    PAGE_CTX.with(|c| {
        if let Some(ctx) = c.borrow().as_ref() {
            f(ctx);
        }
    });
}

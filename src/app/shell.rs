//! The window around the parts: the message line, presentation mode, the frame
//! statistics and the frame-rate governor, and the user's preferences that outlive a
//! run (what a session stores).

use super::frame_stats;
use super::worker::Speed;
use egui::{Color32, RichText, Ui};

/// How much larger everything is in presentation mode.
pub const PRESENT_ZOOM: f32 = 1.5;

/// The colour of errors.
pub const ERROR: Color32 = Color32::from_rgb(230, 70, 70);

/// The shell's state.
pub struct Shell {
    /// The last message to the user (text, is it an error).
    pub message: Option<(String, bool)>,
    /// A button beside the message and what it asks for (a way back).
    pub offer: Option<(String, super::request::Request)>,
    /// Enter presentation mode at the next frame (a headless render's `--present`).
    pub present_next: bool,
    /// The address shown (the browser's): its fragment and what it was made from
    /// (settings, label, playing, speed).
    pub address: Option<(AddressOf, String)>,
    /// Presentation mode.
    pub present: bool,
    /// The zoom before presentation mode (restored when it ends, and what is stored).
    zoom_before_present: Option<f32>,
    /// Frames drawn since the window opened (the page API reports it: frame rate).
    pub frames_drawn: u64,
    /// Seconds the last frame took on this thread before painting (eframe's measure).
    pub frame_cpu: Option<f32>,
    /// Frame statistics on stderr (`PENDULAB_FRAME_STATS`).
    pub frame_stats: Option<frame_stats::FrameStats>,
    /// The frame-rate governor of a window's simulation thread.
    pub governor: Option<frame_stats::Governor>,
    /// Drawn in a window (whose clear colour is the panels' fill, so they need none).
    pub native: bool,
    /// Show wall-clock solve times (off in headless renders, which must be reproducible).
    pub show_timing: bool,
    /// The speed the user chose (stored; a speed a launch or a link brings is not).
    pub chosen_speed: Speed,
    /// The window's context, for saving what presentation mode changed back as it was.
    pub ctx: Option<egui::Context>,
}

impl Default for Shell {
    fn default() -> Self {
        Self {
            message: None,
            offer: None,
            address: None,
            present_next: false,
            present: false,
            zoom_before_present: None,
            frames_drawn: 0,
            frame_cpu: None,
            frame_stats: None,
            governor: None,
            native: false,
            show_timing: true,
            chosen_speed: Speed::Times(1.0),
            ctx: None,
        }
    }
}

/// What the address is made from: the settings in force, their label, playing, speed.
pub type AddressOf = (
    std::sync::Arc<pendulab_core::preset::Preset>,
    String,
    bool,
    super::worker::Speed,
);

impl Shell {
    /// Say something on the message line.
    pub fn say(&mut self, text: impl Into<String>, error: bool) {
        self.message = Some((text.into(), error));
        self.offer = None;
    }

    /// Say something with a button beside it (`label`) that asks for `then`.
    pub fn offer(&mut self, text: impl Into<String>, label: &str, then: super::request::Request) {
        self.say(text, false);
        self.offer = Some((label.to_string(), then));
    }

    /// Presentation mode on or off: full screen, large.
    pub fn set_presenting(&mut self, ctx: &egui::Context, on: bool) {
        if on == self.present {
            return;
        }
        self.present = on;
        if on {
            self.zoom_before_present = Some(ctx.zoom_factor());
            ctx.set_zoom_factor(ctx.zoom_factor() * PRESENT_ZOOM);
            ctx.send_viewport_cmd(egui::ViewportCommand::Fullscreen(true));
        } else {
            ctx.set_zoom_factor(self.zoom_before_present.take().unwrap_or(1.0));
            ctx.send_viewport_cmd(egui::ViewportCommand::Fullscreen(false));
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    /// What eframe stored that presentation mode changed, put back as it was before
    /// (egui's memory with the zoom before presenting, the window not full screen): a
    /// session never stores a mode.
    pub fn unstore_presentation(&self, storage: &mut dyn eframe::Storage) {
        if !self.present {
            return;
        }
        if let Some(ctx) = &self.ctx {
            let mut memory = ctx.memory(|m| m.clone());
            memory.options.zoom_factor = self.zoom_before_present.unwrap_or(1.0);
            eframe::set_value(storage, EGUI_MEMORY_KEY, &memory);
        }
        if let Some(w) = storage.get_string(WINDOW_KEY) {
            storage.set_string(WINDOW_KEY, w.replace("fullscreen:true", "fullscreen:false"));
        }
    }

    /// A panel's frame: without a fill in a window (the clear colour is the fill), with
    /// one when rendered offscreen (whose canvas starts transparent). The pixels are the
    /// same either way.
    pub fn panel_frame(&self, ui: &Ui, central: bool) -> egui::Frame {
        let f = if central {
            egui::Frame::central_panel(ui.style())
        } else {
            egui::Frame::side_top_panel(ui.style())
        };
        if self.native {
            f.fill(Color32::TRANSPARENT)
        } else {
            f
        }
    }

    /// The message line: the simulation's error, the last message (whole: it wraps), or
    /// the key hint; the offer's button, when clicked, gives its request.
    pub fn message_line(
        &mut self,
        ui: &mut Ui,
        sim_error: Option<&str>,
    ) -> Option<super::request::Request> {
        let mut asked = None;
        ui.horizontal(|ui| {
            if let Some(err) = sim_error {
                ui.add(egui::Label::new(RichText::new(err).color(ERROR)).truncate());
            } else if let Some((msg, is_err)) = self.message.clone() {
                let colour = if is_err {
                    ERROR
                } else {
                    ui.visuals().weak_text_color()
                };
                if ui.small_button("dismiss").clicked() {
                    self.message = None;
                    self.offer = None;
                }
                if let Some((label, _)) = &self.offer {
                    if ui.small_button(label.as_str()).clicked() {
                        asked = self.offer.take().map(|(_, r)| r);
                        self.message = None;
                    }
                }
                ui.add(egui::Label::new(RichText::new(msg).color(colour)).wrap());
            } else {
                ui.add(
                    egui::Label::new(
                        RichText::new(
                            "Space: play/pause   S: step one tau_c   R: reset   Left/Right: look back one tau_c   F9: record   F5: present   ?: every key   drag the machine to push it",
                        )
                        .small()
                        .weak(),
                    )
                    .truncate(),
                );
            }
        });
        asked
    }
}

/// eframe's key of egui's memory in its storage.
#[cfg(not(target_arch = "wasm32"))]
const EGUI_MEMORY_KEY: &str = "egui";
/// eframe's key of the window's geometry in its storage.
#[cfg(not(target_arch = "wasm32"))]
const WINDOW_KEY: &str = "window";

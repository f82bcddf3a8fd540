//! The top bar: machine and preset menus, file actions, play controls, speed, plot
//! window, time and status. It wraps onto a second line on a narrow window rather than
//! cutting anything off; every control's tooltip names its key.

use super::host::Host;
use super::keys::{tip, Action};
use super::plots::Window;
use super::request::Request;
use super::run::Run;
use super::views::Views;
use super::worker::Speed;
use pendulab_core::machine::MACHINES;
use pendulab_core::preset::{Preset, SHIPPED};

/// What *Record* does: the desktop saves a GIF or an MP4 (through ffmpeg); a browser
/// has no ffmpeg, so the page downloads a GIF.
#[cfg(not(target_arch = "wasm32"))]
const RECORD_TIP: &str = "Record the window (or the scene), each frame shown for the simulated time it lasted; stop to save a GIF or MP4";
#[cfg(target_arch = "wasm32")]
const RECORD_TIP: &str = "Record the window (or the scene), each frame shown for the simulated time it lasted; stop to download it as a GIF";

/// Narrowest window (points) whose top bar shows the file and view buttons themselves.
pub const COMPACT: f32 = 1360.0;

/// The top bar, from the runs and the views it shows; what the user clicks comes back
/// as requests (the plot window is the views' own, changed here).
pub fn top_bar(
    ui: &mut egui::Ui,
    run: &Run,
    views: &mut Views,
    host: &dyn Host,
    scene_only: &mut bool,
) -> Vec<Request> {
    let mut out = Vec::new();
    let preset = run.preset();
    ui.horizontal_wrapped(|ui| {
            let narrow = ui.ctx().content_rect().width() < super::layout::NARROW;
            // A phone's width: the machine, the presets, the files and the view in one menu.
            let machine_and_presets = |ui: &mut egui::Ui, out: &mut Vec<Request>| {
            ui.menu_button("Machine", |ui| {
                for m in MACHINES {
                    let current = m.id == preset.machine.id;
                    if ui
                        .selectable_label(current, m.name)
                        .on_hover_text(m.about)
                        .clicked()
                    {
                        if let Some(p) = pendulab_core::preset::shipped(m.default_preset) {
                            out.push(Request::LoadText {
                                text: p.text.to_string(),
                                label: p.name.to_string(),
                            });
                        }
                        ui.close();
                    }
                }
            });
            ui.menu_button("Preset", |ui| {
                for m in MACHINES {
                    ui.label(egui::RichText::new(m.name).strong());
                    for p in SHIPPED {
                        let Ok(shipped) = Preset::from_toml(p.text, p.name, &[]) else {
                            continue;
                        };
                        if shipped.machine.id != m.id {
                            continue;
                        }
                        if ui
                            .button(p.name)
                            .on_hover_text(format!("{}\n\n{}", shipped.name, shipped.description))
                            .clicked()
                        {
                            out.push(Request::LoadText {
                                text: p.text.to_string(),
                                label: p.name.to_string(),
                            });
                            ui.close();
                        }
                    }
                }
                if !host.recent().is_empty() {
                    ui.separator();
                    ui.label("Recent files");
                    for path in host.recent() {
                        if ui.button(path.display().to_string()).clicked() {
                            out.push(Request::OpenRecent(path.clone()));
                            ui.close();
                        }
                    }
                }
            });
            };
            if narrow {
                ui.menu_button("Menu", |ui| {
                    machine_and_presets(ui, &mut out);
                    ui.separator();
                    let all = [
                        ("Open...", Action::Open),
                        ("Save...", Action::Save),
                        ("Export CSV...", Action::ExportCsv),
                        ("Screenshot...", Action::Screenshot),
                        ("Light or dark", Action::Theme),
                        ("Present", Action::Present),
                        ("Keys...", Action::Keys),
                    ];
                    for (label, action) in all {
                        if ui.button(label).clicked() {
                            out.push(Request::Act(action));
                            ui.close();
                        }
                    }
                });
            } else {
                machine_and_presets(ui, &mut out);
            }
            let ctx = ui.ctx().clone();
            // A narrow window folds the file actions and the view's buttons into menus.
            let compact = ctx.content_rect().width() < COMPACT;
            let files_shown = !narrow;
            let files = [
                ("Open...", Action::Open, "Open a preset file"),
                ("Save...", Action::Save, "Save the settings as a preset"),
                (
                    "Export CSV...",
                    Action::ExportCsv,
                    "Write the run as trajectory.csv and section.csv",
                ),
                ("Screenshot...", Action::Screenshot, "Save the window as a PNG"),
            ];
            if !files_shown {
            } else if compact {
                ui.menu_button("File", |ui| {
                    for (label, action, what) in files {
                        if ui.button(label).on_hover_text(tip(action, what)).clicked() {
                            out.push(Request::Act(action));
                            ui.close();
                        }
                    }
                });
            } else {
                for (label, action, what) in files {
                    if ui.button(label).on_hover_text(tip(action, what)).clicked() {
                        out.push(Request::Act(action));
                    }
                }
            }
            ui.separator();
            if ui
                .button(if run.playing { "Pause" } else { "Play" })
                .on_hover_text(tip(Action::PlayPause, "Play or pause"))
                .clicked()
            {
                out.push(Request::Act(Action::PlayPause));
            }
            if ui
                .button("Step")
                .on_hover_text(tip(Action::Step, "Advance exactly one tau_c"))
                .clicked()
            {
                out.push(Request::Act(Action::Step));
            }
            if ui
                .button("Reset")
                .on_hover_text(tip(Action::Reset, "Back to the initial state"))
                .clicked()
            {
                out.push(Request::Act(Action::Reset));
            }
            let speed_label = if narrow {
                ui.label("x")
            } else {
                ui.label("speed")
            };
            egui::ComboBox::from_id_salt("speed")
                .width(56.0)
                .selected_text(run.speed.label())
                .show_ui(ui, |ui| {
                    for s in Speed::CHOICES {
                        if ui.selectable_label(run.speed == s, s.label()).clicked() {
                            out.push(Request::Speed(s));
                        }
                    }
                })
                .response
                .labelled_by(speed_label.id)
                .on_hover_text(format!(
                    "{} / {}",
                    tip(Action::Faster, "Faster"),
                    tip(Action::Slower, "slower")
                ));
            if !narrow {
            let window_label = ui.label("window");
            egui::ComboBox::from_id_salt("window")
                .width(56.0)
                .selected_text(views.window.label())
                .show_ui(ui, |ui| {
                    for w in Window::CHOICES {
                        if ui.selectable_label(views.window == w, w.label()).clicked() {
                            views.window = w;
                            views.axis.manual = None;
                        }
                    }
                })
                .response
                .labelled_by(window_label.id)
                .on_hover_text(tip(Action::PlotWindow, "The time the plots show"));
            }
            if views.axis.manual.is_some()
                && ui
                    .button("follow")
                    .on_hover_text(tip(Action::Follow, "The time axes show a range you chose; follow the run again (or double-click a plot)"))
                    .clicked()
            {
                views.axis.manual = None;
            }
            ui.separator();
            let frames = host.recording_frames();
            if ui
                .selectable_label(frames.is_some(), "Record")
                .on_hover_text(tip(Action::Record, RECORD_TIP))
                .clicked()
            {
                out.push(Request::Act(Action::Record));
            }
            if let Some(n) = frames {
                ui.label(
                    egui::RichText::new(format!(" REC {n} "))
                        .color(egui::Color32::WHITE)
                        .background_color(egui::Color32::from_rgb(200, 40, 40))
                        .strong(),
                );
            } else if !narrow {
                ui.checkbox(scene_only, "scene only")
                    .on_hover_text("Record just the machine (for slides)");
            }
            if host.link_base().is_some()
                && ui
                    .button("Copy link")
                    .on_hover_text(tip(
                        Action::CopyLink,
                        "Copy a link that opens this experiment (its settings, a branch's initial state included, playing and its speed as now) in the web app; Shift+click or Shift+L: at this moment (until=t)",
                    ))
                    .clicked()
            {
                let here = ui.input(|i| i.modifiers.shift);
                out.push(Request::Act(if here {
                    Action::CopyLinkHere
                } else {
                    Action::CopyLink
                }));
            }
            ui.separator();
            ui.monospace(format!("t = {:.3} s", run.time));
            let text = run.status_text();
            let color = match text.as_str() {
                "running" => egui::Color32::from_rgb(70, 140, 230),
                "converged" => egui::Color32::from_rgb(60, 170, 90),
                "paused" => egui::Color32::from_gray(140),
                _ => egui::Color32::from_rgb(220, 70, 60),
            };
            // A badge as wide as "fell at t = 12.345 s" whatever it says, so that the bar
            // neither wraps nor moves when the run falls.
            let badge = egui::RichText::new(format!(" {text} "))
                .color(egui::Color32::WHITE)
                .background_color(color)
                .strong();
            let wide = egui::WidgetText::from(
                egui::RichText::new(" fell at t = 12.345 s ").strong(),
            )
            .into_galley(ui, Some(egui::TextWrapMode::Extend), f32::INFINITY, egui::TextStyle::Body)
            .size();
            ui.allocate_ui_with_layout(
                wide,
                egui::Layout::left_to_right(egui::Align::Center),
                |ui| ui.label(badge),
            );
            ui.separator();
            let dark = ui.visuals().dark_mode;
            let view = [
                (if dark { "Light" } else { "Dark" }, Action::Theme, "Light or dark"),
                (
                    "Present",
                    Action::Present,
                    "Full screen: the machine large beside its key plots (Esc leaves)",
                ),
                ("?", Action::Keys, "Every key"),
            ];
            if narrow {
            } else if compact {
                ui.menu_button("View", |ui| {
                    for (label, action, what) in view {
                        let label = if label == "?" { "Keys..." } else { label };
                        if ui.button(label).on_hover_text(tip(action, what)).clicked() {
                            out.push(Request::Act(action));
                            ui.close();
                        }
                    }
                });
            } else {
                for (label, action, what) in view {
                    if ui.button(label).on_hover_text(tip(action, what)).clicked() {
                        out.push(Request::Act(action));
                    }
                }
            }
        });
    out
}

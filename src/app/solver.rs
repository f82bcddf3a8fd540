//! The solver's figures in the section panel: the last decision of an NMPC (its `p`,
//! cost, iterations, solve time), the gain and closed-loop eigenvalues of an LQR, a
//! swing-up's mode; for the comparison too, in its colour.

use super::history::History;
use super::run::Run;
use crate::palette::RUN_COLOURS;
use pendulab_core::preset::{ControllerKind, Preset};
use pendulab_core::stats;

/// The solver panel's caches (one LQR per run).
#[derive(Default)]
pub struct Solver {
    lqr: [LqrCache; 2],
}

impl Solver {
    /// The figures of both runs (`timing`: show wall-clock solve times).
    pub fn ui(&mut self, ui: &mut egui::Ui, run: &Run, timing: bool) {
        ui.heading("Solver");
        let [first, second] = &mut self.lqr;
        let lqr = first.get(run.preset());
        match &run.compare {
            None => run_figures(ui, run.preset(), &run.main.history, lqr, timing, None),
            Some(c) => {
                // Stacked, in a scroll area: the panel keeps its width.
                let other = second.get(c.view.preset());
                egui::ScrollArea::vertical()
                    .id_salt("solver figures")
                    .show(ui, |ui| {
                        run_figures(
                            ui,
                            run.preset(),
                            &run.main.history,
                            lqr,
                            timing,
                            Some(("this run", RUN_COLOURS[0])),
                        );
                        ui.separator();
                        run_figures(
                            ui,
                            c.view.preset(),
                            &c.view.history,
                            other,
                            timing,
                            Some((&c.label, RUN_COLOURS[1])),
                        );
                    });
            }
        }
        if run.pending_controller {
            ui.label(egui::RichText::new("controller change waiting for the next t_k").italics());
        }
    }
}

/// The LQR of a preset, kept until its controller or model changes (solving its Riccati
/// equation every frame would be wasteful).
#[derive(Default)]
pub struct LqrCache {
    key: String,
    value: Option<Result<pendulab_core::control::Lqr, String>>,
}

impl LqrCache {
    /// The preset's LQR, if it runs one (an error says why there is none).
    pub fn get(&mut self, preset: &Preset) -> Option<&Result<pendulab_core::control::Lqr, String>> {
        if !preset.uses_lqr() {
            return None;
        }
        let key = format!(
            "{:?}{:?}{:?}",
            preset.controller, preset.model, preset.plant
        );
        if self.value.is_none() || key != self.key {
            self.key = key;
            self.value = Some(preset.build_lqr().map_err(|(_, e)| e));
        }
        self.value.as_ref()
    }
}

/// One run's controller figures: the last decision of an NMPC, the gain and closed-loop
/// eigenvalues of an LQR, a swing-up's mode.
fn run_figures(
    ui: &mut egui::Ui,
    preset: &Preset,
    history: &History,
    lqr: Option<&Result<pendulab_core::control::Lqr, String>>,
    show_timing: bool,
    title: Option<(&str, egui::Color32)>,
) {
    if let Some((t, c)) = title {
        ui.label(egui::RichText::new(t).color(c).strong());
    }
    let kind = preset.controller.kind;
    ui.label(format!("controller: {}", kind.name()));
    if kind == ControllerKind::SwingUp {
        let state = match history.switches.last() {
            Some(s) if s.to == pendulab_core::control::Mode::Catch => {
                format!(
                    "caught at t = {:.3} s ({})",
                    s.t,
                    preset.controller.catch.name()
                )
            }
            Some(s) => format!("swinging again since t = {:.3} s", s.t),
            None => "swinging (energy shaping)".to_string(),
        };
        ui.monospace(state);
        if history.switches.len() > 1 {
            ui.label(format!("{} switches", history.switches.len()));
        }
    }
    if let Some(l) = lqr {
        match l {
            Ok(l) => {
                let names = preset.machine.state_names();
                let k: Vec<String> = names
                    .iter()
                    .enumerate()
                    .map(|(i, name)| format!("{name} {:+.3e}", l.k[i]))
                    .collect();
                ui.label("gain K (u = u_f - K (x - x_f))");
                ui.add(egui::Label::new(egui::RichText::new(k.join("  ")).monospace()).wrap());
                let eig: Vec<String> = l
                    .eigenvalues
                    .iter()
                    .map(|(re, im)| {
                        if im.abs() < 1e-9 {
                            format!("{re:.3}")
                        } else {
                            format!("{re:.3}{im:+.3}i")
                        }
                    })
                    .collect();
                ui.label("closed-loop eigenvalues");
                ui.add(egui::Label::new(egui::RichText::new(eig.join("  ")).monospace()).wrap());
            }
            Err(e) => {
                ui.colored_label(egui::Color32::from_rgb(230, 70, 70), format!("no LQR: {e}"));
            }
        }
    }
    let decisions: Vec<_> = history.section.iter().filter_map(|s| s.decision).collect();
    let Some(last) = decisions.last() else {
        if preset.uses_nmpc() {
            ui.label("no NMPC decision yet");
        }
        return;
    };
    let unit = preset.machine.actuated().unit();
    let p: Vec<String> = (0..last.n_params)
        .map(|i| format!("{:+.5}", last.p[i]))
        .collect();
    let mut times: Vec<f64> = decisions.iter().map(|d| d.solve_us).collect();
    let max = times.iter().copied().fold(0.0, f64::max);
    let median = stats::median(&mut times);
    egui::Grid::new(ui.next_auto_id())
        .num_columns(2)
        .show(ui, |ui| {
            ui.label(format!("p ({unit})"));
            ui.monospace(p.join(" "));
            ui.end_row();
            ui.label("cost");
            ui.monospace(format!("{:.3e}", last.cost));
            ui.end_row();
            ui.label("iterations");
            ui.monospace(format!(
                "{} ({} predictions)",
                last.iterations, last.evaluations
            ));
            ui.end_row();
            ui.label("solve time");
            if show_timing {
                ui.monospace(format!(
                    "{:.1} us (median {:.1}, max {:.1})",
                    last.solve_us, median, max
                ));
            } else {
                ui.monospace("not shown in headless renders");
            }
            ui.end_row();
            ui.label("decisions");
            ui.monospace(format!("{}", decisions.len()));
            ui.end_row();
        });
}

//! The Analysis tab: pick a study, set its options, run it on a background thread with
//! progress and Cancel while the live simulation goes on, and draw the result.

use crate::study::{AnalysisResult, ComparedGrids};
use egui::Ui;
use pendulab_core::analysis::{
    self, AnalysisError, BasinOptions, ContractionOptions, DisturbanceOptions, Progress,
    RobustnessGridOptions,
};
use pendulab_core::preset::{split_list, variant_label, Preset};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::sync::Arc;

/// The studies offered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Proposition 1.
    Contraction,
    /// One trajectory's return map.
    ReturnMap,
    /// Basin of attraction.
    Basin,
    /// Robustness grid.
    Robustness,
    /// Disturbance margins.
    Disturbance,
}

impl Kind {
    const ALL: [Kind; 5] = [
        Kind::Contraction,
        Kind::ReturnMap,
        Kind::Basin,
        Kind::Robustness,
        Kind::Disturbance,
    ];

    fn label(&self) -> &'static str {
        match self {
            Kind::Contraction => "contraction test",
            Kind::ReturnMap => "return map",
            Kind::Basin => "basin of attraction",
            Kind::Robustness => "parameter robustness",
            Kind::Disturbance => "disturbance rejection",
        }
    }
}

/// A study running in the background.
struct Job {
    cancel: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    rx: Receiver<Result<AnalysisResult, AnalysisError>>,
}

/// The tab's state.
pub struct AnalysisTab {
    /// The selected study.
    pub kind: Kind,
    /// Contraction options.
    pub contraction: ContractionOptions,
    /// Basin options.
    pub basin: BasinOptions,
    /// Robustness grid options.
    pub robustness: RobustnessGridOptions,
    /// Disturbance options.
    pub disturbance: DisturbanceOptions,
    job: Option<Job>,
    /// The last result and the preset it was computed on.
    pub result: Option<(AnalysisResult, Preset)>,
    /// A status line (cancelled, error, exported).
    pub message: Option<String>,
    pending_preset: Option<Preset>,
    /// The machine the options were set for (their defaults follow the machine).
    machine: &'static str,
    /// A variant to study beside the preset's controller (basin and robustness): its
    /// overrides as typed; empty for none.
    pub with: String,
}

impl Default for AnalysisTab {
    fn default() -> Self {
        Self {
            kind: Kind::Contraction,
            contraction: ContractionOptions {
                radii: 24,
                angles: 64,
                k0: 2,
                ..ContractionOptions::default()
            },
            basin: BasinOptions {
                n_theta: 31,
                n_theta_dot: 31,
                ..BasinOptions::default()
            },
            robustness: RobustnessGridOptions {
                x: String::new(),
                y: String::new(),
                span_percent: 30.0,
                n: 15,
            },
            disturbance: DisturbanceOptions {
                magnitudes: 12,
                phases: 6,
                ..DisturbanceOptions::default()
            },
            job: None,
            result: None,
            message: None,
            pending_preset: None,
            machine: "",
            with: String::new(),
        }
    }
}

impl AnalysisTab {
    /// Is a study running?
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// Start the selected study on `preset` in the background (with the variant, if
    /// one is typed and the study is a grid); a variant that cannot be is refused.
    pub fn start(&mut self, preset: &Preset, ctx: &egui::Context) {
        let overrides = split_list(&self.with);
        let variant =
            if matches!(self.kind, Kind::Basin | Kind::Robustness) && !overrides.is_empty() {
                match preset.variant(&overrides) {
                    Ok(v) => Some((overrides, v)),
                    Err(e) => {
                        self.message = Some(format!("cannot compare: {e}"));
                        return;
                    }
                }
            } else {
                None
            };
        let cancel = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicUsize::new(0));
        let total = Arc::new(AtomicUsize::new(0));
        let (tx, rx) = mpsc::channel();
        let (kind, p) = (self.kind, preset.clone());
        let (c, b, r, d) = (
            self.contraction,
            self.basin,
            self.robustness.clone(),
            self.disturbance,
        );
        let (cancel2, done2, total2, ctx) =
            (cancel.clone(), done.clone(), total.clone(), ctx.clone());
        std::thread::spawn(move || {
            let report = |n: usize, of: usize| {
                done2.store(n, Ordering::Relaxed);
                total2.store(of, Ordering::Relaxed);
                if n % 16 == 0 || n == of {
                    ctx.request_repaint();
                }
            };
            let progress = Progress {
                cancel: &cancel2,
                report: &report,
            };
            let grid = |q: &Preset| match kind {
                Kind::Basin => analysis::basin(q, b, &progress),
                _ => analysis::robustness_grid(q, &r, &progress),
            };
            let result = match (kind, variant) {
                (Kind::Basin | Kind::Robustness, Some((with, q))) => grid(&p).and_then(|first| {
                    let second = grid(&q)?;
                    let name = if kind == Kind::Basin {
                        "basin"
                    } else {
                        "robustness"
                    };
                    let labels = [p.controller.kind.name().to_string(), variant_label(&with)];
                    ComparedGrids::new(name, labels, with, first, second)
                        .map(|c| AnalysisResult::Compared(Box::new(c)))
                }),
                (Kind::Contraction, _) => {
                    analysis::contraction(&p, c, &progress).map(AnalysisResult::Contraction)
                }
                (Kind::ReturnMap, _) => analysis::return_map(&p).map(AnalysisResult::ReturnMap),
                (Kind::Basin, None) => grid(&p).map(AnalysisResult::Basin),
                (Kind::Robustness, None) => grid(&p).map(AnalysisResult::Robustness),
                (Kind::Disturbance, _) => {
                    analysis::disturbance(&p, d, &progress).map(AnalysisResult::Disturbance)
                }
            };
            let _ = tx.send(result);
            ctx.request_repaint();
        });
        self.message = None;
        self.job = Some(Job {
            cancel,
            done,
            total,
            rx,
        });
        self.pending_preset = Some(preset.clone());
    }

    /// Wait for the running study (tests).
    pub fn wait(&mut self) {
        if let Some(job) = self.job.take() {
            let r = job
                .rx
                .recv()
                .map_err(|_| AnalysisError::Cancelled)
                .and_then(|r| r);
            self.finish(r);
        }
    }

    fn finish(&mut self, r: Result<AnalysisResult, AnalysisError>) {
        match r {
            Ok(result) => {
                let preset = self.pending_preset.take().unwrap_or_default();
                self.result = Some((result, preset));
            }
            Err(AnalysisError::Cancelled) => {
                self.message = Some("cancelled; the previous result is kept".into())
            }
            Err(e) => self.message = Some(format!("cannot run: {e}")),
        }
    }

    /// The preset of grid cell `(i, j)` of the current result, to load into the live run
    /// (of the preset's own controller in a comparison).
    pub fn case(&self, i: usize, j: usize) -> Option<Preset> {
        let (result, base) = self.result.as_ref()?;
        let (basin, g) = match result {
            AnalysisResult::Basin(g) => (true, g),
            AnalysisResult::Robustness(g) => (false, g),
            AnalysisResult::Compared(c) => (c.kind == "basin", &c.grids[0]),
            _ => return None,
        };
        let c = g.cell(i, j);
        if basin {
            let mut opts = self.basin;
            opts.decisions =
                ((base.simulation.duration / base.controller.tau_c).round() as usize).max(1);
            let mut p = analysis::basin_case(base, &opts, c.x, c.y);
            p.simulation.duration = base.simulation.duration;
            Some(p)
        } else {
            Some(analysis::perturbed(
                base,
                &[&self.robustness.x, &self.robustness.y],
                &[c.x, c.y],
            ))
        }
    }

    /// Follow the machine of `preset`: its robustness axes and angle range.
    fn follow_machine(&mut self, preset: &Preset) {
        let m = preset.machine;
        if self.machine == m.id {
            return;
        }
        self.machine = m.id;
        self.robustness.x = m.robustness_axes[0].into();
        self.robustness.y = m.robustness_axes[1].into();
        let limit = preset.limits().angle;
        self.basin.theta_max = self.basin.theta_max.min(0.8 * limit);
        if self
            .result
            .as_ref()
            .is_some_and(|(_, p)| p.machine.id != m.id)
        {
            self.result = None;
        }
    }

    /// Show the tab; returns a case to load into the live simulation, and whether the
    /// user asked to export the result.
    pub fn ui(&mut self, ui: &mut Ui, preset: &Preset) -> (Option<Preset>, bool) {
        self.follow_machine(preset);
        let mut export = false;
        if let Some(job) = &self.job {
            if let Ok(r) = job.rx.try_recv() {
                self.job = None;
                self.finish(r);
            }
        }
        let mut load = None;
        ui.horizontal(|ui| {
            let l = ui.label("study");
            egui::ComboBox::from_id_salt("analysis kind")
                .selected_text(self.kind.label())
                .show_ui(ui, |ui| {
                    for k in Kind::ALL {
                        ui.selectable_value(&mut self.kind, k, k.label());
                    }
                })
                .response
                .labelled_by(l.id);
            ui.label(
                egui::RichText::new(format!("on the settings in force ({})", preset.name))
                    .small()
                    .weak(),
            );
        });
        self.options_ui(ui, preset);
        if matches!(self.kind, Kind::Basin | Kind::Robustness) {
            ui.horizontal(|ui| {
                let l = ui.label("compare with").on_hover_text("Study a variant of the controller too (overrides of controller.* or model.*, as pendulab analyze --with) and draw where one converges and the other does not; empty: this controller alone");
                ui.add(
                    egui::TextEdit::singleline(&mut self.with)
                        .desired_width(280.0)
                        .hint_text("controller.kind=lqr"),
                )
                .labelled_by(l.id);
            });
        }
        ui.horizontal(|ui| {
            if let Some(job) = &self.job {
                let (d, t) = (
                    job.done.load(Ordering::Relaxed),
                    job.total.load(Ordering::Relaxed).max(1),
                );
                ui.add(
                    egui::ProgressBar::new(d as f32 / t as f32)
                        .text(format!("{d} / {t} runs"))
                        .desired_width(240.0),
                );
                if ui.button("Cancel").clicked() {
                    job.cancel.store(true, Ordering::Relaxed);
                }
            } else if ui.button("Run").clicked() {
                self.start(preset, ui.ctx());
            }
            if self.result.is_some() && ui.button("Export CSV and PNG...").clicked() {
                export = true;
            }
        });
        if let Some(m) = &self.message {
            ui.label(m);
        }
        if let Some((result, base)) = &self.result {
            let h = (ui.available_height() - 50.0).max(200.0);
            if let Some((i, j)) = result.plot(ui, h, base.machine) {
                load = self.case(i, j);
            }
        } else {
            ui.label("No result yet: pick a study and Run. Studies use every core; the live simulation keeps running.");
        }
        (load, export)
    }

    /// Write the current result's three files into `dir`.
    pub fn export(&self, dir: &std::path::Path) -> anyhow::Result<()> {
        let (result, base) = self
            .result
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no result to export"))?;
        crate::study::write_result(result, base.machine, dir)
    }

    fn options_ui(&mut self, ui: &mut Ui, preset: &Preset) {
        let m = preset.machine;
        let coord = m.unactuated()[0];
        let limit = preset.limits().angle;
        let drag = |ui: &mut Ui, label: &str, v: &mut usize, max: usize| {
            ui.horizontal(|ui| {
                let l = ui.label(label);
                ui.add(egui::DragValue::new(v).range(1..=max))
                    .labelled_by(l.id);
            });
        };
        let dragf = |ui: &mut Ui, label: &str, v: &mut f64, lo: f64, hi: f64| {
            ui.horizontal(|ui| {
                let l = ui.label(label);
                ui.add(egui::DragValue::new(v).range(lo..=hi).speed(0.01))
                    .labelled_by(l.id);
            });
        };
        ui.horizontal_wrapped(|ui| match self.kind {
            Kind::Contraction => {
                drag(ui, "k0", &mut self.contraction.k0, 20);
                drag(ui, "radii", &mut self.contraction.radii, 512);
                drag(ui, "angles", &mut self.contraction.angles, 4096);
                // The preset's own scale unless the user sets a radius.
                let mut auto = self.contraction.r_max.is_none();
                if ui
                    .checkbox(&mut auto, "r max from the preset")
                    .on_hover_text(
                        "The ellipse through the state the preset starts from, at most 0.05",
                    )
                    .changed()
                {
                    self.contraction.r_max = if auto { None } else { Some(0.05) };
                }
                if let Some(r) = self.contraction.r_max.as_mut() {
                    dragf(ui, "r max", r, 1e-4, 10.0);
                }
            }
            Kind::ReturnMap => {
                ui.label("the preset's own run");
            }
            Kind::Basin => {
                drag(ui, "cells per axis", &mut self.basin.n_theta, 201);
                self.basin.n_theta_dot = self.basin.n_theta;
                dragf(
                    ui,
                    &format!("{} max (rad)", coord.name),
                    &mut self.basin.theta_max,
                    0.01,
                    limit,
                );
                dragf(
                    ui,
                    &format!("{}' max (rad/s)", coord.name),
                    &mut self.basin.theta_dot_max,
                    0.01,
                    20.0,
                );
                drag(ui, "decisions", &mut self.basin.decisions, 1000);
            }
            Kind::Robustness => {
                for (label, v) in [("x", &mut self.robustness.x), ("y", &mut self.robustness.y)] {
                    let l = ui.label(label);
                    egui::ComboBox::from_id_salt(label)
                        .selected_text(v.as_str())
                        .show_ui(ui, |ui| {
                            for p in analysis::parameters(preset) {
                                ui.selectable_value(v, p.to_string(), p);
                            }
                        })
                        .response
                        .labelled_by(l.id);
                }
                dragf(ui, "span (%)", &mut self.robustness.span_percent, 0.1, 99.0);
                drag(ui, "cells per axis", &mut self.robustness.n, 201);
            }
            Kind::Disturbance => {
                dragf(
                    ui,
                    "max impulse (N m)",
                    &mut self.disturbance.max_magnitude,
                    0.01,
                    20.0,
                );
                drag(ui, "magnitudes", &mut self.disturbance.magnitudes, 500);
                drag(ui, "phases", &mut self.disturbance.phases, 200);
            }
        });
    }
}

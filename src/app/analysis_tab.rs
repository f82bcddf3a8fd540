//! The Analysis tab: pick a study, set its options, run it with progress and Cancel
//! while the live simulation goes on, and draw the result. On the desktop a study runs
//! on a background thread on every core; in the browser, which has no threads, it runs on
//! the page's thread in slices of a few milliseconds a frame ([`analysis::Slices`]): one
//! computation ([`compute`]), two drivers.

use egui::Ui;
use pendulab_core::analysis::{
    self, AnalysisError, BasinOptions, ContractionOptions, DisturbanceOptions, Progress,
    RobustnessGridOptions,
};
use pendulab_core::preset::{split_list, Preset};
use pendulab_lab::studies::{Sampling, Study, StudyError};
use pendulab_lab::study::AnalysisResult;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// Time a sliced study may take of each frame (the browser).
pub const SLICE: std::time::Duration = std::time::Duration::from_millis(8);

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

/// What a study is asked: the study with its options and variant, and its preset.
#[derive(Clone)]
pub struct Request {
    study: Study,
    preset: Preset,
}

/// Compute the study `r` asks for, reporting to `progress` (the command line's and
/// Python's studies, through the same code).
pub fn compute(r: &Request, progress: &Progress<'_>) -> Result<AnalysisResult, AnalysisError> {
    pendulab_lab::studies::study_of(&r.study, &r.preset, progress).map_err(|e| match e {
        StudyError::Analysis(e) => e,
        StudyError::Input(e) => AnalysisError::Invalid {
            option: "with".into(),
            value: String::new(),
            rule: e.to_string(),
        },
    })
}

/// How a study runs: on its own thread (the desktop), or in slices on this one.
enum Driver {
    #[cfg(not(target_arch = "wasm32"))]
    Thread(std::sync::mpsc::Receiver<Result<AnalysisResult, AnalysisError>>),
    Sliced {
        request: Box<Request>,
        slices: analysis::Slices,
    },
}

/// A study running.
struct Job {
    cancel: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    driver: Driver,
}

impl Job {
    /// The study's result if it has one now (a slice of work first, when sliced).
    fn poll(&mut self) -> Option<Result<AnalysisResult, AnalysisError>> {
        match &mut self.driver {
            #[cfg(not(target_arch = "wasm32"))]
            Driver::Thread(rx) => match rx.try_recv() {
                Ok(r) => Some(r),
                Err(std::sync::mpsc::TryRecvError::Empty) => None,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    Some(Err(AnalysisError::Cancelled))
                }
            },
            Driver::Sliced { request, slices } => {
                slices.begin(web_time::Instant::now() + SLICE);
                let (done, total) = (self.done.clone(), self.total.clone());
                let report = move |n: usize, of: usize| {
                    done.store(n, Ordering::Relaxed);
                    total.store(of, Ordering::Relaxed);
                };
                let progress = Progress {
                    cancel: &self.cancel,
                    report: &report,
                    slices: Some(slices),
                    #[cfg(not(target_arch = "wasm32"))]
                    shard: None,
                };
                match compute(request, &progress) {
                    Err(AnalysisError::Pending) => None,
                    r => Some(r),
                }
            }
        }
    }

    /// Wait for the result (tests; a sliced study is sliced until done).
    fn wait(mut self) -> Result<AnalysisResult, AnalysisError> {
        loop {
            #[cfg(not(target_arch = "wasm32"))]
            if let Driver::Thread(rx) = &self.driver {
                return rx
                    .recv()
                    .map_err(|_| AnalysisError::Cancelled)
                    .and_then(|r| r);
            }
            if let Some(r) = self.poll() {
                return r;
            }
        }
    }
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
    /// Run studies in slices on the calling thread (the browser; tests of it).
    pub sliced: bool,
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
            sliced: cfg!(target_arch = "wasm32"),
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
        let with = if matches!(self.kind, Kind::Basin | Kind::Robustness) && !overrides.is_empty() {
            if let Err(e) = preset.variant(&overrides) {
                self.message = Some(format!("cannot compare: {e}"));
                return;
            }
            Some(self.with.clone())
        } else {
            None
        };
        let cancel = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicUsize::new(0));
        let total = Arc::new(AtomicUsize::new(0));
        let study = match self.kind {
            Kind::Contraction => Study::Contraction(self.contraction),
            Kind::ReturnMap => Study::ReturnMap,
            Kind::Basin => Study::Basin {
                options: self.basin,
                with,
            },
            Kind::Robustness => Study::Robustness {
                span: self.robustness.span_percent,
                sampling: Sampling::Grid {
                    x: Some(self.robustness.x.clone()),
                    y: Some(self.robustness.y.clone()),
                    n: self.robustness.n,
                    with,
                },
            },
            Kind::Disturbance => Study::Disturbance(self.disturbance),
        };
        let request = Request {
            study,
            preset: preset.clone(),
        };
        let driver = if self.sliced {
            Driver::Sliced {
                request: Box::new(request),
                slices: analysis::Slices::default(),
            }
        } else {
            self.thread(request, &cancel, &done, &total, ctx)
        };
        self.message = None;
        self.job = Some(Job {
            cancel,
            done,
            total,
            driver,
        });
        self.pending_preset = Some(preset.clone());
    }

    /// Run the study on a thread of its own, on every core.
    #[cfg(not(target_arch = "wasm32"))]
    fn thread(
        &self,
        request: Request,
        cancel: &Arc<AtomicBool>,
        done: &Arc<AtomicUsize>,
        total: &Arc<AtomicUsize>,
        ctx: &egui::Context,
    ) -> Driver {
        let (tx, rx) = std::sync::mpsc::channel();
        let (cancel, done, total, ctx) = (cancel.clone(), done.clone(), total.clone(), ctx.clone());
        std::thread::spawn(move || {
            let report = |n: usize, of: usize| {
                done.store(n, Ordering::Relaxed);
                total.store(of, Ordering::Relaxed);
                if n % 16 == 0 || n == of {
                    ctx.request_repaint();
                }
            };
            let progress = Progress {
                cancel: &cancel,
                report: &report,
                slices: None,
                #[cfg(not(target_arch = "wasm32"))]
                shard: None,
            };
            let _ = tx.send(compute(&request, &progress));
            ctx.request_repaint();
        });
        Driver::Thread(rx)
    }

    #[cfg(target_arch = "wasm32")]
    fn thread(
        &self,
        request: Request,
        _: &Arc<AtomicBool>,
        _: &Arc<AtomicUsize>,
        _: &Arc<AtomicUsize>,
        _: &egui::Context,
    ) -> Driver {
        Driver::Sliced {
            request: Box::new(request),
            slices: analysis::Slices::default(),
        }
    }

    /// Wait for the running study (tests).
    pub fn wait(&mut self) {
        if let Some(job) = self.job.take() {
            let r = job.wait();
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
            Err(AnalysisError::Pending) => self.message = Some("stopped before the end".into()),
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
            let mut p =
                analysis::perturbed(base, &[&self.robustness.x, &self.robustness.y], &[c.x, c.y]);
            // The cell's own sensor noise, as the study ran it.
            analysis::case_seed(&mut p, j * g.nx + i);
            Some(p)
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
        if let Some(r) = self.job.as_mut().and_then(Job::poll) {
            self.job = None;
            self.finish(r);
        }
        if self
            .job
            .as_ref()
            .is_some_and(|j| matches!(j.driver, Driver::Sliced { .. }))
        {
            // The next slice comes with the next frame.
            ui.ctx().request_repaint();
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
            if let Some((i, j)) = crate::study_plot::plot(result, ui, h, base.machine) {
                load = self.case(i, j);
            }
        } else {
            ui.label("No result yet: pick a study and Run. Studies use every core; the live simulation keeps running.");
        }
        (load, export)
    }

    /// Write the current result's three files into `dir`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn export(&self, dir: &std::path::Path) -> anyhow::Result<()> {
        let (result, base) = self
            .result
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no result to export"))?;
        crate::study_plot::write_result(result, base.machine, dir)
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
                            // With sensors or an actuator, their settings are axes too.
                            for p in analysis::sensing_parameters(preset) {
                                ui.selectable_value(v, p.clone(), p);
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

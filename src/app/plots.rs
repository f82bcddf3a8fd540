//! Time plots and the Poincare section, drawn with egui_plot from the decimated history.

use super::history::{Channel, History};
use egui::{Color32, Id, Ui};
use egui_plot::{HLine, Legend, Line, LineStyle, Plot, PlotPoints, Points};
use pendulab_core::preset::Preset;

/// The time window shown by the plots.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Window {
    /// The last `n` seconds.
    Last(u32),
    /// The whole run.
    All,
}

impl Window {
    /// The choices of the plot window menu.
    pub const CHOICES: [Window; 4] = [
        Window::Last(5),
        Window::Last(10),
        Window::Last(30),
        Window::All,
    ];

    /// Menu label.
    pub fn label(&self) -> String {
        match self {
            Window::Last(n) => format!("{n} s"),
            Window::All => "all".into(),
        }
    }

    fn range(&self, now: f64) -> (f64, f64) {
        match self {
            Window::Last(n) => ((now - *n as f64).max(0.0), now.max(*n as f64)),
            Window::All => (0.0, now.max(1.0)),
        }
    }
}

const LIMIT: Color32 = Color32::from_rgb(210, 60, 60);

fn line<'a>(name: &str, pts: Vec<[f64; 2]>, color: Color32) -> Line<'a> {
    Line::new(name.to_string(), PlotPoints::from(pts)).color(color)
}

fn time_plot(id: &str, height: f32, (t0, t1): (f64, f64)) -> Plot<'static> {
    Plot::new(id.to_string())
        .height(height)
        .legend(Legend::default())
        .link_axis(Id::unique("time axis"), [true, false])
        .link_cursor(Id::unique("time axis"), [true, false])
        .include_x(t0)
        .include_x(t1)
        .auto_bounds([false, true])
        .default_x_bounds(t0, t1)
        .allow_scroll(false)
}

/// The four time plots, stacked.
pub fn time_plots(ui: &mut Ui, history: &History, preset: &Preset, now: f64, window: Window) {
    let range = window.range(now);
    let height = ((ui.available_height() - 24.0) / 4.0).max(60.0);
    let columns = (ui.available_width() as usize).max(100);
    let d = |c| history.decimated(c, range.0, range.1, columns);
    let reset_x =
        |plot_ui: &mut egui_plot::PlotUi<'_>| plot_ui.set_plot_bounds_x(range.0..=range.1);

    time_plot("theta", height, range).show(ui, |p| {
        reset_x(p);
        p.line(line(
            "theta (rad)",
            d(Channel::Theta),
            Color32::from_rgb(80, 160, 240),
        ));
        p.line(line(
            "theta' (rad/s)",
            d(Channel::ThetaDot),
            Color32::from_rgb(240, 160, 60),
        ));
    });
    time_plot("s", height, range).show(ui, |p| {
        reset_x(p);
        p.line(line(
            "s (m)",
            d(Channel::S),
            Color32::from_rgb(80, 200, 120),
        ));
        if preset.controller.kind == pendulab_core::preset::ControllerKind::Nmpc {
            p.line(
                line(
                    "s_ref (m)",
                    d(Channel::SRef),
                    Color32::from_rgb(160, 160, 160),
                )
                .style(LineStyle::dashed_dense()),
            );
        }
        for l in [-preset.plant.slide_limit, preset.plant.slide_limit] {
            p.hline(
                HLine::new("travel limit", l)
                    .color(LIMIT)
                    .style(LineStyle::dashed_loose()),
            );
        }
    });
    time_plot("force", height, range).show(ui, |p| {
        reset_x(p);
        p.line(line(
            "F (N)",
            d(Channel::Force),
            Color32::from_rgb(240, 150, 40),
        ));
        for l in [-preset.plant.force_limit, preset.plant.force_limit] {
            p.hline(
                HLine::new("force limit", l)
                    .color(LIMIT)
                    .style(LineStyle::dashed_loose()),
            );
        }
    });
    // Decisions: p_k and log10 of the cost, side by side (their scales differ).
    let in_range = history
        .section
        .iter()
        .filter(|s| s.t >= range.0 && s.t <= range.1);
    let mut ps: [Vec<[f64; 2]>; 3] = Default::default();
    let mut cost = Vec::new();
    for s in in_range {
        if let Some(dec) = s.decision {
            for (series, p) in ps.iter_mut().zip(dec.p).take(dec.n_params) {
                series.push([s.t, p]);
            }
            if dec.cost > 0.0 && dec.cost.is_finite() {
                cost.push([s.t, dec.cost.log10()]);
            }
        }
    }
    let colors = [
        Color32::from_rgb(200, 90, 200),
        Color32::from_rgb(90, 200, 200),
        Color32::from_rgb(200, 200, 90),
    ];
    ui.columns(2, |cols| {
        time_plot("decisions p", height, range).show(&mut cols[0], |p| {
            reset_x(p);
            for (i, pts) in ps.into_iter().enumerate() {
                if !pts.is_empty() {
                    p.points(
                        Points::new(format!("p{} (m)", i + 1), PlotPoints::from(pts))
                            .radius(3.0)
                            .color(colors[i]),
                    );
                }
            }
        });
        time_plot("decisions cost", height, range).show(&mut cols[1], |p| {
            reset_x(p);
            if !cost.is_empty() {
                p.points(
                    Points::new("log10 cost", PlotPoints::from(cost))
                        .radius(3.0)
                        .color(Color32::from_gray(170)),
                );
            }
        });
    });
}

/// The Poincare section: `eta(t_k)` in the (theta, theta') plane.
pub fn section_plot(ui: &mut Ui, history: &History, preset: &Preset, height: f32) {
    let pts: Vec<[f64; 2]> = history
        .section
        .iter()
        .map(|s| [s.state[2], s.state[3]])
        .collect();
    let q = preset.controller.q;
    let targets: Vec<[f64; 2]> = preset.controller.targets.iter().map(|t| t.eta_f).collect();
    Plot::new("poincare")
        .height(height)
        .legend(Legend::default())
        .x_axis_label("theta (rad)")
        .y_axis_label("theta' (rad/s)")
        .data_aspect((q[1] / q[0]).sqrt().max(1e-3) as f32)
        .show(ui, |p| {
            // Level sets of ||eta - eta_f||_Q around the first target.
            if let Some(tf) = targets.first() {
                let r0 = pts
                    .first()
                    .map(|e| (q[0] * (e[0] - tf[0]).powi(2) + q[1] * (e[1] - tf[1]).powi(2)).sqrt())
                    .filter(|r| *r > 1e-9)
                    .unwrap_or(0.1);
                for (i, f) in [1.0, 0.5, 0.25, 0.125].into_iter().enumerate() {
                    let r = r0 * f;
                    let ellipse: Vec<[f64; 2]> = (0..=96)
                        .map(|k| {
                            let a = k as f64 / 96.0 * std::f64::consts::TAU;
                            [
                                tf[0] + r / q[0].sqrt() * a.cos(),
                                tf[1] + r / q[1].sqrt() * a.sin(),
                            ]
                        })
                        .collect();
                    let name = if i == 0 {
                        "||eta - eta_f||_Q levels"
                    } else {
                        ""
                    };
                    p.line(
                        Line::new(name.to_string(), PlotPoints::from(ellipse))
                            .color(Color32::from_gray(110))
                            .style(LineStyle::dotted_dense())
                            .width(1.0),
                    );
                }
            }
            if pts.len() > 1 {
                p.line(line(
                    "eta(t_k), in order",
                    pts.clone(),
                    Color32::from_rgb(80, 160, 240),
                ));
            }
            p.points(
                Points::new("eta(t_k)", PlotPoints::from(pts.clone()))
                    .radius(2.5)
                    .color(Color32::from_rgb(80, 160, 240)),
            );
            p.points(
                Points::new("eta_f", PlotPoints::from(targets))
                    .radius(6.0)
                    .shape(egui_plot::MarkerShape::Cross)
                    .color(Color32::from_rgb(90, 200, 90)),
            );
            if let Some(last) = pts.last() {
                p.points(
                    Points::new("latest", PlotPoints::from(vec![*last]))
                        .radius(6.0)
                        .filled(false)
                        .color(Color32::from_rgb(240, 80, 80)),
                );
            }
        });
}

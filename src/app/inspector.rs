//! The inspector: one decision seen from inside (*Inside a decision*, key `D`).
//!
//! The worker computes it ([`super::worker::Command::Inspect`]): the cost landscape
//! over the box with the optimiser's iterates, the family's fan, and the prediction the
//! answer rests on. This module only draws it, beside what the run then did (from the
//! history), and asks for a member's prediction when the landscape is clicked. The same
//! drawing makes `pendulab inspect`'s `inspect.png`.

use super::request::Request;
use super::run::Run;
use super::views::Marks;
use super::worker::{Command, InspectRequest, InspectorResult, MemberResult};
use egui::{Color32, RichText, Ui};
use egui_plot::{
    Arrows, HLine, Heatmap, Line, LineStyle, MarkerShape, Plot, PlotPoint, PlotPoints, Points,
    Polygon, Text, VLine,
};
use pendulab_core::analysis::{InspectOptions, Inspection};
use pendulab_core::family::MAX_PARAMS;
use pendulab_core::machine::MachineSpec;
use pendulab_core::simulation::TrajectorySample;
use pendulab_core::SectionPoint;

/// The answer's colour (Okabe-Ito blue).
const ANSWER: Color32 = Color32::from_rgb(0, 114, 178);
/// The iterates' colour (vermillion).
const ITERATE: Color32 = Color32::from_rgb(213, 94, 0);
/// What was measured (grey).
const MEASURED: Color32 = Color32::from_rgb(150, 150, 150);
/// A member chosen on the landscape (reddish purple).
const MEMBER: Color32 = Color32::from_rgb(204, 121, 167);
/// Where a limit binds.
const BINDING: Color32 = Color32::from_rgba_premultiplied(90, 40, 0, 70);
/// Where a limit binds on the map (vermillion, translucent).
const SHADE: Color32 = Color32::from_rgba_premultiplied(94, 41, 0, 110);

/// The inspector's window state.
#[derive(Default)]
pub struct Inspector {
    /// Is the window open?
    pub open: bool,
    /// Grid, slice and fan.
    pub options: InspectOptions,
    /// The last inspection the worker sent.
    pub result: Option<Box<InspectorResult>>,
    /// The member chosen on the landscape, with its prediction.
    pub member: Option<MemberResult>,
    /// The request sent (which decision: `None` for the latest).
    sent: Option<InspectRequest>,
}

/// What the inspector draws: the inspection and what the run did over the interval.
pub struct InspectorView<'a> {
    /// The decision seen from inside.
    pub inspection: &'a Inspection,
    /// Captured as the run took it (else solved again from its recorded state).
    pub exact: bool,
    /// The run's samples over `[t_k, t_{k+1}]`.
    pub measured: &'a [TrajectorySample],
    /// The state reached at `t_{k+1}`, once the run got there.
    pub end: Option<pendulab_core::State>,
    /// A member chosen on the landscape.
    pub member: Option<&'a MemberResult>,
    /// The decision before it and its prediction's error, from the run's records (the
    /// latest decision's own is known only at the next decision).
    pub previous_error: Option<(u64, f64)>,
    /// The machine (names and units).
    pub machine: &'static MachineSpec,
    /// Show the landscape's wall time (off in headless renders, which must repeat).
    pub timing: bool,
}

/// `p` as text.
fn p_text(p: &[f64]) -> String {
    let v: Vec<String> = p.iter().map(|v| format!("{v:+.4}")).collect();
    format!("({})", v.join(", "))
}

/// Draw a decision seen from inside; returns the parameters of a point clicked on the
/// landscape.
pub fn draw(ui: &mut Ui, view: &InspectorView<'_>) -> Option<[f64; MAX_PARAMS]> {
    let ins = view.inspection;
    let d = &ins.decision;
    let np = ins.n_params;
    let r = &d.report;
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new(format!("decision k = {} at t_k = {:.3} s", d.k, d.t)).strong());
        ui.label(format!(
            "target {} · np = {np} · p = {} · J = {:.3e} · {:?}, {} iterations, {} predictions",
            r.target + 1,
            p_text(&r.p[..np]),
            r.cost,
            r.status,
            r.iterations,
            r.evaluations
        ));
    });
    let l = &ins.landscape;
    let grid = if l.axes.len() == 2 {
        format!("{} x {}", l.n(), l.n())
    } else {
        l.n().to_string()
    };
    ui.horizontal_wrapped(|ui| {
        let time = if view.timing {
            format!(" in {:.1} ms", l.seconds * 1e3)
        } else {
            String::new()
        };
        ui.label(RichText::new(format!("landscape: {grid} predictions{time}")).small());
        if !view.exact {
            ui.label(
                RichText::new(
                    "solved again from the recorded state with the settings in force (a cold start: the iterates may differ from the run's)",
                )
                .small()
                .italics(),
            );
        }
        if !ins.answer_predicted {
            ui.label(
                RichText::new("the last step was taken without a prediction (its J is the step's estimate)")
                    .small(),
            );
        }
    });
    let error = view.end.map(|end| ins.prediction_error(&end));
    ui.label(match error {
        Some(e) => RichText::new(format!(
            "prediction error at t_k+1: ||F(eta_k, p_k) - eta(t_k+1)||_Q = {e:.3e}"
        ))
        .strong(),
        None => RichText::new(match view.previous_error {
            Some((k, e)) => format!(
                "prediction error at t_k+1: the run has not got there yet (decision {k}'s was {e:.3e})"
            ),
            None => "prediction error at t_k+1: the run has not got there yet".into(),
        }),
    });

    let avail = ui.available_size();
    let w = ((avail.x - 16.0) / 3.0).max(120.0);
    let h = ((avail.y - 40.0) / 2.0).max(110.0);
    let mut clicked = None;
    ui.horizontal(|ui| {
        ui.vertical(|ui| {
            ui.label(RichText::new(landscape_title(ins)).small());
            clicked = landscape(ui, ins, view.member, view.machine.actuated().unit(), w, h);
        });
        ui.vertical(|ui| {
            ui.label(RichText::new("the family: q_a_ref over the interval").small());
            family(ui, view, w, h);
        });
        ui.vertical(|ui| {
            ui.label(RichText::new("predicted input against its limit").small());
            input(ui, view, w, h);
        });
    });
    ui.horizontal(|ui| {
        ui.vertical(|ui| {
            ui.label(RichText::new("eta: predicted (dashed) and measured").small());
            eta(ui, view, w, h);
        });
        ui.vertical(|ui| {
            ui.label(RichText::new("the section: eta(t_k) -> predicted F").small());
            section(ui, view, w, h);
        });
        ui.vertical(|ui| {
            ui.set_width(w);
            numbers(ui, view);
        });
    });
    clicked
}

fn landscape_title(ins: &Inspection) -> String {
    let names: Vec<String> = ins
        .landscape
        .axes
        .iter()
        .map(|a| format!("p{}", a + 1))
        .collect();
    let over = if ins.landscape.whole_box {
        "the box"
    } else {
        "where it varies"
    };
    match ins.landscape.axes.len() {
        1 => "log10 J(p) over the box (click: that member's prediction)".into(),
        _ if ins.n_params == 2 => format!("log10 J over {over} (click: that member's prediction)"),
        _ => format!(
            "log10 J over ({}) through the answer, {over} (click: that member)",
            names.join(", ")
        ),
    }
}

/// The cost over the box.
fn landscape(
    ui: &mut Ui,
    ins: &Inspection,
    member: Option<&MemberResult>,
    unit: &str,
    w: f32,
    h: f32,
) -> Option<[f64; MAX_PARAMS]> {
    let l = &ins.landscape;
    let b = ins.p_bound;
    let it = &ins.decision.iterates;
    let answer = ins.answer();
    let mut clicked = None;
    // Costs span many decades (dead-beat answers reach 0, walls 1e7): log10 J, floored
    // at the least positive cost on the grid or of the answer.
    let positive = l
        .cost
        .iter()
        .chain(std::iter::once(&ins.answer_cost))
        .copied()
        .filter(|c| c.is_finite() && *c > 0.0)
        .fold(f64::INFINITY, f64::min);
    let floor = if positive.is_finite() {
        positive
    } else {
        1e-30
    };
    let log = move |c: f64| {
        if c.is_finite() {
            c.max(floor).log10()
        } else {
            f64::NAN
        }
    };
    if l.axes.len() == 1 {
        let response = crate::plot_axes::with_ticks(Plot::new("inspector landscape"))
            .width(w)
            .height(h)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .x_axis_label(format!("p1 ({unit})"))
            .y_axis_label("log10 J")
            .show(ui, |plot| {
                let logs: Vec<f64> = l.cost.iter().map(|c| log(*c)).collect();
                let (lo, hi) = logs
                    .iter()
                    .filter(|v| v.is_finite())
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, z), v| {
                        (a.min(*v), z.max(*v))
                    });
                // Where a limit binds: shaded columns.
                let dx = l.values[0][1] - l.values[0][0];
                for (i, &pen) in l.penalty.iter().enumerate() {
                    if pen > 0.0 && lo.is_finite() {
                        let x = l.values[0][i];
                        plot.polygon(
                            Polygon::new(
                                "a limit binds",
                                PlotPoints::from(vec![
                                    [x - dx / 2.0, lo],
                                    [x + dx / 2.0, lo],
                                    [x + dx / 2.0, hi],
                                    [x - dx / 2.0, hi],
                                ]),
                            )
                            .fill_color(BINDING)
                            .stroke(egui::Stroke::NONE),
                        );
                    }
                }
                let pts: Vec<[f64; 2]> = l.values[0]
                    .iter()
                    .zip(&logs)
                    .filter(|(_, c)| c.is_finite())
                    .map(|(x, c)| [*x, *c])
                    .collect();
                plot.line(Line::new("J", PlotPoints::from(pts)).color(ANSWER));
                for e in [-b, b] {
                    plot.vline(
                        VLine::new("box", e)
                            .color(MEASURED)
                            .style(LineStyle::dashed_dense()),
                    );
                }
                iterates_1d(plot, it, &log);
                plot.points(
                    Points::new("answer", vec![[answer[0], log(ins.answer_cost)]])
                        .shape(MarkerShape::Diamond)
                        .radius(6.0)
                        .color(ANSWER),
                );
                if let Some(m) = member {
                    plot.vline(VLine::new("member", m.p[0]).color(MEMBER));
                }
            });
        if response.response.clicked() {
            if let Some(pos) = response.response.interact_pointer_pos() {
                let v = response.transform.value_from_position(pos);
                let mut p = answer;
                p[0] = v.x.clamp(-b, b);
                clicked = Some(p);
            }
        }
        return clicked;
    }
    let (a0, a1) = (l.axes[0], l.axes[1]);
    let n = l.n();
    let logs: Vec<f64> = l.cost.iter().map(|c| log(*c)).collect();
    // The colours span the cost where no limit binds (the walls' penalty would take
    // the whole scale), or everywhere when a limit binds everywhere.
    let free = l.penalty.contains(&0.0);
    let (lo, hi) = logs
        .iter()
        .zip(&l.penalty)
        .filter(|(v, p)| v.is_finite() && (!free || **p == 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, z), (v, _)| {
            (a.min(*v), z.max(*v))
        });
    // Six decades of colour below the top: a dead-beat minimum (1e-20) would otherwise
    // leave the whole valley in the top colour.
    let (lo, hi) = if lo < hi {
        (lo.max(hi - 6.0), hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let (xs, ys) = (&l.values[0], &l.values[1]);
    let (dx, dy) = (xs[1] - xs[0], ys[1] - ys[0]);
    let (x0, x1, y0, y1) = (xs[0], xs[n - 1], ys[0], ys[n - 1]);
    let corner = PlotPoint::new(x0 - dx / 2.0, y0 - dy / 2.0);
    let (sx, sy) = ((x1 - x0 + dx) as f32, (y1 - y0 + dy) as f32);
    let bar = 46.0;
    let mut hovered = None;
    let response = ui
        .horizontal(|ui| {
            let r = crate::plot_axes::with_ticks(Plot::new("inspector landscape"))
                .width((w - bar).max(80.0))
                .height(h - 18.0)
                .data_aspect(1.0)
                .allow_drag(false)
                .allow_zoom(false)
                .allow_scroll(false)
                .x_axis_label(format!("p{} ({unit})", a0 + 1))
                .y_axis_label(format!("p{} ({unit})", a1 + 1))
                .show(ui, |plot| {
                    let map = Heatmap::new(logs.clone(), n)
                        .custom_mapping(Box::new(move |v: f64| {
                            if !v.is_finite() {
                                return Color32::BLACK;
                            }
                            viridis(((v - lo) / (hi - lo)).clamp(0.0, 1.0))
                        }))
                        .show_labels(false)
                        .at(corner)
                        .size(sx, sy)
                        .name("log10 J");
                    plot.heatmap(map);
                    let binding: Vec<f64> = l.penalty.iter().map(|p| f64::from(*p > 0.0)).collect();
                    if binding.iter().any(|v| *v > 0.0) {
                        let shade = Heatmap::new(binding, n)
                            .custom_mapping(Box::new(|v: f64| {
                                if v > 0.0 {
                                    SHADE
                                } else {
                                    Color32::TRANSPARENT
                                }
                            }))
                            .show_labels(false)
                            .at(corner)
                            .size(sx, sy)
                            .name("a limit binds");
                        plot.heatmap(shade);
                    }
                    // The box's edges where they fall inside the region shown, labelled.
                    let (ex0, ex1) = (x0 - dx / 2.0, x1 + dx / 2.0);
                    let (ey0, ey1) = (y0 - dy / 2.0, y1 + dy / 2.0);
                    for (vertical, at) in [(true, -b), (true, b), (false, -b), (false, b)] {
                        let (inside, seg) = if vertical {
                            ((ex0..=ex1).contains(&at), vec![[at, ey0], [at, ey1]])
                        } else {
                            ((ey0..=ey1).contains(&at), vec![[ex0, at], [ex1, at]])
                        };
                        if inside {
                            plot.line(
                                Line::new("box", PlotPoints::from(seg.clone()))
                                    .color(Color32::WHITE)
                                    .width(1.5),
                            );
                            let axis = if vertical { a0 } else { a1 };
                            plot.text(
                                Text::new(
                                    "box",
                                    PlotPoint::new(seg[1][0], seg[1][1]),
                                    format!("p{} = {at:+}", axis + 1),
                                )
                                .color(Color32::WHITE)
                                .anchor(if vertical {
                                    egui::Align2::LEFT_TOP
                                } else {
                                    egui::Align2::RIGHT_BOTTOM
                                }),
                            );
                        }
                    }
                    let path: Vec<[f64; 2]> = it
                        .iter()
                        .map(|i| [i.p[a0], i.p[a1]])
                        .filter(|p| (ex0..=ex1).contains(&p[0]) && (ey0..=ey1).contains(&p[1]))
                        .collect();
                    plot.line(Line::new("iterates", PlotPoints::from(path.clone())).color(ITERATE));
                    plot.points(
                        Points::new("iterates", path.clone())
                            .radius(3.0)
                            .color(ITERATE)
                            .filled(true),
                    );
                    for (j, p) in path.iter().enumerate() {
                        plot.text(
                            Text::new(
                                "iterates",
                                PlotPoint::new(p[0], p[1]),
                                format!(" {}", j + 1),
                            )
                            .color(Color32::WHITE)
                            .anchor(egui::Align2::LEFT_BOTTOM),
                        );
                    }
                    plot.points(
                        Points::new("answer", vec![[answer[a0], answer[a1]]])
                            .shape(MarkerShape::Diamond)
                            .radius(7.0)
                            .color(Color32::WHITE),
                    );
                    if let Some(m) = member {
                        plot.points(
                            Points::new("member", vec![[m.p[a0], m.p[a1]]])
                                .shape(MarkerShape::Cross)
                                .radius(7.0)
                                .color(MEMBER),
                        );
                    }
                });
            colour_bar(ui, lo, hi, bar, h - 18.0);
            r
        })
        .inner;
    // The cell under the pointer: its p, J and penalty.
    if let Some(pos) = response.response.hover_pos() {
        let v = response.transform.value_from_position(pos);
        let i = ((v.x - x0) / dx).round();
        let j = ((v.y - y0) / dy).round();
        if (0.0..n as f64).contains(&i) && (0.0..n as f64).contains(&j) {
            hovered = Some(i as usize + n * j as usize);
        }
    }
    let swatch = |ui: &mut Ui, colour: Color32, text: &str| {
        let (r, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
        ui.painter().rect_filled(r, 1.0, colour);
        ui.label(RichText::new(text).small());
    };
    ui.horizontal(|ui| match hovered {
        Some(k) => {
            let p = l.point(k);
            ui.label(
                RichText::new(format!(
                    "p{} = {:+.4}, p{} = {:+.4} {unit}: J = {:.3e}, penalty = {:.3e}",
                    a0 + 1,
                    p[a0],
                    a1 + 1,
                    p[a1],
                    l.cost[k],
                    l.penalty[k]
                ))
                .small()
                .monospace(),
            );
        }
        None => {
            // The shade as it looks over the walls' colour (the map's top).
            swatch(ui, Color32::from_rgb(238, 168, 28), "a limit binds");
            swatch(ui, ITERATE, "iterates");
            swatch(ui, Color32::WHITE, "answer, box edges");
            let region = if l.whole_box {
                "the whole box".to_string()
            } else {
                format!(
                    "where the cost varies ({:.0} % free of limits)",
                    100.0 * l.free_share()
                )
            };
            ui.label(RichText::new(region).small().weak());
        }
    });
    if response.response.clicked() {
        if let Some(pos) = response.response.interact_pointer_pos() {
            let v = response.transform.value_from_position(pos);
            let mut p = answer;
            p[a0] = v.x.clamp(-b, b);
            p[a1] = v.y.clamp(-b, b);
            clicked = Some(p);
        }
    }
    clicked
}

/// The map's colours against their values of log10 J, `lo` (bottom) to `hi` (top).
fn colour_bar(ui: &mut Ui, lo: f64, hi: f64, width: f32, height: f32) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, height), egui::Sense::hover());
    let p = ui.painter_at(rect);
    let bar = egui::Rect::from_min_max(
        rect.left_top() + egui::vec2(2.0, 16.0),
        egui::pos2(rect.left() + 12.0, rect.bottom() - 24.0),
    );
    const STEPS: usize = 32;
    for k in 0..STEPS {
        let f0 = k as f32 / STEPS as f32;
        let f1 = (k + 1) as f32 / STEPS as f32;
        let r = egui::Rect::from_min_max(
            egui::pos2(bar.left(), bar.bottom() - f1 * bar.height()),
            egui::pos2(bar.right(), bar.bottom() - f0 * bar.height()),
        );
        p.rect_filled(r, 0.0, viridis((f0 + f1) as f64 / 2.0));
    }
    let text = ui.visuals().text_color();
    let font = egui::FontId::proportional(10.0);
    p.text(
        rect.left_top(),
        egui::Align2::LEFT_TOP,
        "log10 J",
        font.clone(),
        text,
    );
    for (f, v) in [(0.0, lo), (0.5, 0.5 * (lo + hi)), (1.0, hi)] {
        p.text(
            egui::pos2(bar.right() + 3.0, bar.bottom() - f * bar.height()),
            egui::Align2::LEFT_CENTER,
            format!("{v:.1}"),
            font.clone(),
            text,
        );
    }
}

/// The iterates of a one-parameter decision, numbered in order.
fn iterates_1d(
    plot: &mut egui_plot::PlotUi<'_>,
    it: &[pendulab_core::control::Iterate],
    log: &dyn Fn(f64) -> f64,
) {
    let pts: Vec<[f64; 2]> = it
        .iter()
        .filter(|i| i.cost.is_finite())
        .map(|i| [i.p[0], log(i.cost)])
        .collect();
    plot.points(
        Points::new("iterates", pts.clone())
            .radius(4.0)
            .color(ITERATE)
            .filled(true),
    );
    for (j, p) in pts.iter().enumerate() {
        plot.text(
            Text::new(
                "iterates",
                PlotPoint::new(p[0], p[1]),
                format!("{} ", j + 1),
            )
            .color(ITERATE)
            .anchor(egui::Align2::RIGHT_BOTTOM),
        );
    }
}

/// Viridis, from a few of its stops.
fn viridis(t: f64) -> Color32 {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])) as u8;
    Color32::from_rgb(c(0), c(1), c(2))
}

fn small_plot(id: &str, w: f32, h: f32) -> Plot<'static> {
    // Ticks that follow the grid step on both axes (the interval's times, the values).
    crate::plot_axes::with_ticks(Plot::new(id.to_string()))
        .width(w)
        .height(h)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .x_axis_label("t (s)")
}

/// The fan of members around the answer, and the measured actuated coordinate.
fn family(ui: &mut Ui, view: &InspectorView<'_>, w: f32, h: f32) {
    let ins = view.inspection;
    let t0 = ins.decision.t;
    let taus: Vec<f64> = ins.path.iter().map(|n| n.tau).collect();
    small_plot("inspector family", w, h).show(ui, |plot| {
        for m in ins.family.iter().skip(1) {
            let pts: Vec<[f64; 2]> = taus
                .iter()
                .zip(&m.q_a_ref)
                .map(|(t, q)| [t0 + t, *q])
                .collect();
            plot.line(
                Line::new("members", PlotPoints::from(pts))
                    .color(ANSWER.gamma_multiply(0.35))
                    .width(1.0),
            );
        }
        let answer: Vec<[f64; 2]> = taus
            .iter()
            .zip(&ins.family[0].q_a_ref)
            .map(|(t, q)| [t0 + t, *q])
            .collect();
        plot.line(
            Line::new("answer", PlotPoints::from(answer))
                .color(ANSWER)
                .width(2.5),
        );
        if let Some(m) = view.member {
            let pts: Vec<[f64; 2]> = m.path.iter().map(|n| [t0 + n.tau, n.q_a_ref]).collect();
            plot.line(
                Line::new("member", PlotPoints::from(pts))
                    .color(MEMBER)
                    .width(2.0),
            );
        }
        let measured: Vec<[f64; 2]> = view.measured.iter().map(|s| [s.t, s.state[0]]).collect();
        plot.line(Line::new("measured", PlotPoints::from(measured)).color(MEASURED));
        if let Some(s) = ins.stroke_limit {
            for v in [-s, s] {
                plot.hline(
                    HLine::new("limit", v)
                        .color(ITERATE)
                        .style(LineStyle::dashed_dense()),
                );
            }
        }
    });
}

/// The predicted input and the limit, with the input applied.
fn input(ui: &mut Ui, view: &InspectorView<'_>, w: f32, h: f32) {
    let ins = view.inspection;
    let t0 = ins.decision.t;
    let lim = ins.input_limit;
    small_plot("inspector input", w, h).show(ui, |plot| {
        let pred: Vec<[f64; 2]> = ins.path.iter().map(|n| [t0 + n.tau, n.input]).collect();
        plot.line(
            Line::new("predicted", PlotPoints::from(pred))
                .color(ANSWER)
                .style(LineStyle::dashed_loose())
                .width(2.0),
        );
        if let Some(m) = view.member {
            let pts: Vec<[f64; 2]> = m.path.iter().map(|n| [t0 + n.tau, n.input]).collect();
            plot.line(Line::new("member", PlotPoints::from(pts)).color(MEMBER));
        }
        let applied: Vec<[f64; 2]> = view
            .measured
            .iter()
            .filter(|s| s.input.is_finite())
            .map(|s| [s.t, s.input])
            .collect();
        plot.line(Line::new("applied", PlotPoints::from(applied)).color(MEASURED));
        for v in [-lim, lim] {
            plot.hline(
                HLine::new("limit", v)
                    .color(ITERATE)
                    .style(LineStyle::dashed_dense()),
            );
        }
    });
}

/// The unactuated positions: predicted (dashed) against measured.
fn eta(ui: &mut Ui, view: &InspectorView<'_>, w: f32, h: f32) {
    let ins = view.inspection;
    let t0 = ins.decision.t;
    let un = view.machine.unactuated();
    small_plot("inspector eta", w, h).show(ui, |plot| {
        for (c, coord) in un.iter().enumerate().take(ins.n_eta / 2) {
            let colour = [ANSWER, Color32::from_rgb(0, 158, 115)][c % 2];
            let pred: Vec<[f64; 2]> = ins
                .path
                .iter()
                .map(|n| [t0 + n.tau, n.eta[2 * c]])
                .collect();
            plot.line(
                Line::new(format!("{} predicted", coord.name), PlotPoints::from(pred))
                    .color(colour)
                    .style(LineStyle::dashed_loose())
                    .width(2.0),
            );
            if let Some(path) = &ins.true_path {
                // The same plan from the true state: the gap is the estimate's cost.
                let pts: Vec<[f64; 2]> = path.iter().map(|n| [t0 + n.tau, n.eta[2 * c]]).collect();
                plot.line(
                    Line::new(
                        format!("{} predicted from the true state", coord.name),
                        PlotPoints::from(pts),
                    )
                    .color(colour.gamma_multiply(0.8))
                    .style(LineStyle::dotted_loose())
                    .width(1.5),
                );
            }
            let meas: Vec<[f64; 2]> = view
                .measured
                .iter()
                .map(|s| [s.t, s.state[2 + 2 * c]])
                .collect();
            plot.line(
                Line::new(format!("{} measured", coord.name), PlotPoints::from(meas))
                    .color(colour.gamma_multiply(0.6)),
            );
            if let Some(m) = view.member {
                let pts: Vec<[f64; 2]> =
                    m.path.iter().map(|n| [t0 + n.tau, n.eta[2 * c]]).collect();
                plot.line(
                    Line::new("member", PlotPoints::from(pts))
                        .color(MEMBER)
                        .style(LineStyle::dotted_dense()),
                );
            }
        }
    });
}

/// The first unactuated coordinate's plane: measured `eta(t_k)`, an arrow to the
/// predicted `F`, the measured `eta(t_{k+1})` and the target.
fn section(ui: &mut Ui, view: &InspectorView<'_>, w: f32, h: f32) {
    let ins = view.inspection;
    let x = &ins.decision.measured;
    let from = [x[2], x[3]];
    let to = [ins.predicted_end()[0], ins.predicted_end()[1]];
    let name = view.machine.unactuated()[0].name;
    crate::plot_axes::with_ticks(Plot::new("inspector section"))
        .width(w)
        .height(h)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .x_axis_label(name.to_string())
        .y_axis_label(format!("{name}_dot"))
        .show(ui, |plot| {
            let path: Vec<[f64; 2]> = ins.path.iter().map(|n| [n.eta[0], n.eta[1]]).collect();
            plot.line(
                Line::new("predicted", PlotPoints::from(path))
                    .color(ANSWER.gamma_multiply(0.5))
                    .style(LineStyle::dashed_loose()),
            );
            let meas: Vec<[f64; 2]> = view
                .measured
                .iter()
                .map(|s| [s.state[2], s.state[3]])
                .collect();
            plot.line(Line::new("measured", PlotPoints::from(meas)).color(MEASURED));
            plot.arrows(Arrows::new("F(eta_k, p_k)", vec![from], vec![to]).color(ANSWER));
            plot.points(
                Points::new("eta(t_k)", vec![from])
                    .radius(4.0)
                    .color(MEASURED),
            );
            if let Some(end) = view.end {
                plot.points(
                    Points::new("eta(t_k+1)", vec![[end[2], end[3]]])
                        .shape(MarkerShape::Square)
                        .radius(4.0)
                        .color(ITERATE),
                );
            }
            let f = ins.target.eta_f;
            plot.points(
                Points::new("eta_f", vec![[f[0], f[1]]])
                    .shape(MarkerShape::Plus)
                    .radius(7.0)
                    .color(Color32::from_rgb(0, 158, 115)),
            );
            if let Some(m) = view.member {
                let e = m.path.last().map(|n| [n.eta[0], n.eta[1]]).unwrap_or(from);
                plot.arrows(Arrows::new("member", vec![from], vec![e]).color(MEMBER));
            }
        });
}

/// The numbers: the predicted and measured end, the iterates.
fn numbers(ui: &mut Ui, view: &InspectorView<'_>) {
    let ins = view.inspection;
    let names = view.machine.state_names();
    egui::ScrollArea::vertical()
        .id_salt("inspector numbers")
        .max_height(ui.available_height().max(100.0))
        .show(ui, |ui| {
            egui::Grid::new("inspector end")
                .striped(true)
                .show(ui, |ui| {
                    ui.label("");
                    ui.label("predicted");
                    ui.label("measured");
                    ui.end_row();
                    let pred = ins.predicted_end();
                    for i in 0..ins.n_eta {
                        ui.monospace(&names[2 + i]);
                        ui.monospace(format!("{:+.5}", pred[i]));
                        ui.monospace(view.end.map_or("-".into(), |e| format!("{:+.5}", e[2 + i])));
                        ui.end_row();
                    }
                });
            let peak = ins.path.iter().map(|n| n.input.abs()).fold(0.0, f64::max);
            ui.label(
                RichText::new(format!(
                    "predicted |{}| peaks at {:.3} {} (limit {})",
                    view.machine.input.symbol, peak, view.machine.input.unit, ins.input_limit
                ))
                .small(),
            );
            if let Some(m) = view.member {
                let end = m.path.last();
                ui.label(
                    RichText::new(format!(
                        "member {}: eta(t_k+1) = {}",
                        p_text(&m.p[..ins.n_params]),
                        end.map_or("-".into(), |n| p_text(&n.eta[..ins.n_eta]))
                    ))
                    .small()
                    .color(MEMBER),
                );
            }
            ui.label(RichText::new("iterates (p, J):").small());
            for (j, it) in ins.decision.iterates.iter().enumerate() {
                ui.label(
                    RichText::new(format!(
                        "{:>2}  {}  {:.3e}{}",
                        j + 1,
                        p_text(&it.p[..ins.n_params]),
                        it.cost,
                        if it.penalty > 0.0 {
                            "  (limit binds)"
                        } else {
                            ""
                        }
                    ))
                    .small()
                    .monospace(),
                );
            }
        });
}

impl Inspector {
    /// The inspected decision's marks on the live views at the moment shown (time
    /// `t`), while the window is open.
    pub fn marks(&self, t: f64) -> Marks {
        Marks {
            overlay: self.overlay(),
            family: self.family_ghosts(t),
        }
    }

    /// The inspection shown, while the window is open.
    fn shown(&self) -> Option<&Inspection> {
        if !self.open {
            return None;
        }
        self.result.as_ref()?.inspection.as_ref().ok()
    }

    /// The inspected decision's marks on the plots and the section.
    fn overlay(&self) -> Option<super::plots::Overlay> {
        let ins = self.shown()?;
        let t0 = ins.decision.t;
        let mut o = super::plots::Overlay::default();
        for i in 0..ins.n_eta {
            let pts = ins.path.iter().map(|n| [t0 + n.tau, n.eta[i]]).collect();
            o.eta.push((2 + i, pts));
        }
        let times: Vec<f64> = ins.path.iter().map(|n| t0 + n.tau).collect();
        for (j, m) in ins.family.iter().skip(1).enumerate() {
            let fwd = times.iter().zip(&m.q_a_ref).map(|(t, q)| [*t, *q]);
            if j % 2 == 0 {
                o.family.extend(fwd);
            } else {
                o.family.extend(fwd.rev());
            }
        }
        o.input = ins.path.iter().map(|n| [t0 + n.tau, n.input]).collect();
        let x = &ins.decision.measured;
        let end = ins.predicted_end();
        for c in 0..ins.n_eta / 2 {
            o.arrows
                .push(([x[2 + 2 * c], x[3 + 2 * c]], [end[2 * c], end[2 * c + 1]]));
        }
        Some(o)
    }

    /// The family's actuated positions at time `t` (the scene's ghosts), when `t` is
    /// inside the inspected interval.
    fn family_ghosts(&self, t: f64) -> Vec<f64> {
        let Some(ins) = self.shown() else {
            return Vec::new();
        };
        let tau = t - ins.decision.t;
        if !(0.0..=ins.tau_c).contains(&tau) || ins.path.len() < 2 {
            return Vec::new();
        }
        // Linear between the prediction's nodes.
        let h = ins.path[1].tau;
        let i = ((tau / h) as usize).min(ins.path.len() - 2);
        let f = (tau - ins.path[i].tau) / h;
        ins.family
            .iter()
            .skip(1)
            .map(|m| m.q_a_ref[i] + f * (m.q_a_ref[i + 1] - m.q_a_ref[i]))
            .collect()
    }

    /// The decision the inspector should show: the recorded one at the scrubbed moment,
    /// or `None` for the latest.
    fn inspected_point(run: &Run, scrub: Option<f64>) -> Option<SectionPoint> {
        let t = scrub?;
        let sec = &run.main.history.section;
        let i = sec.partition_point(|p| p.t <= t + 1e-9);
        sec.get(i.checked_sub(1)?).copied()
    }

    /// The window, when open, and its requests to the worker (`scrub`: the scrubbed
    /// time; `timing`: show wall times).
    pub fn window(
        &mut self,
        ctx: &egui::Context,
        run: &Run,
        scrub: Option<f64>,
        timing: bool,
    ) -> Vec<Request> {
        let mut out = Vec::new();
        let want = self.open.then(|| InspectRequest {
            options: self.options,
            at: Self::inspected_point(run, scrub),
        });
        if want != self.sent {
            self.sent = want.clone();
            self.member = None;
            if want.is_none() {
                self.result = None;
            }
            out.push(Request::Run(Command::Inspect(want.map(Box::new))));
        }
        if !self.open {
            return out;
        }
        let mut open = true;
        let mut ask = None;
        let size = ctx.content_rect().size();
        egui::Window::new("Inside a decision")
            .open(&mut open)
            .default_size([size.x * 0.8, size.y * 0.75])
            .anchor(egui::Align2::CENTER_CENTER, [0.0, 20.0])
            .show(ctx, |ui| ask = self.ui(ui, run, scrub.is_some(), timing));
        self.open = open;
        if let Some(p) = ask {
            out.push(Request::Run(Command::InspectMember(p)));
        }
        out
    }

    fn ui(
        &mut self,
        ui: &mut Ui,
        run: &Run,
        scrubbed: bool,
        timing: bool,
    ) -> Option<[f64; MAX_PARAMS]> {
        let preset = run.preset();
        let np = preset.controller.n_params;
        ui.horizontal(|ui| {
            let o = &mut self.options;
            let mut grid = o.grid.unwrap_or(if np >= 2 { 41 } else { 101 });
            let most = if np >= 2 {
                pendulab_core::analysis::MAX_GRID_2D
            } else {
                pendulab_core::analysis::MAX_GRID
            };
            let label = ui.label("grid");
            if ui
                .add(
                    egui::DragValue::new(&mut grid).range(pendulab_core::analysis::MIN_GRID..=most),
                )
                .labelled_by(label.id)
                .changed()
            {
                o.grid = Some(grid);
            }
            if np >= 3 {
                for (i, label) in ["slice over p", "and p"].iter().enumerate() {
                    let label = ui.label(*label);
                    let mut v = o.slice[i] + 1;
                    if ui
                        .add(egui::DragValue::new(&mut v).range(1..=np))
                        .labelled_by(label.id)
                        .changed()
                    {
                        o.slice[i] = v - 1;
                    }
                }
            }
            if np >= 2 {
                ui.checkbox(&mut o.whole_box, "whole box").on_hover_text(
                    "The map over the whole box of p; else over the region around the answer where the cost varies (no limit binds)",
                );
            }
            ui.label(
                RichText::new(if scrubbed {
                    "the decision at the scrubbed moment"
                } else {
                    "the latest decision"
                })
                .small(),
            );
        });
        ui.separator();
        let Some(result) = self.result.as_ref() else {
            ui.label("waiting for a decision (play the run)");
            return None;
        };
        let ins = match &result.inspection {
            Ok(ins) => ins,
            Err(e) => {
                ui.label(RichText::new(e).color(Color32::from_rgb(230, 70, 70)));
                return None;
            }
        };
        let t0 = ins.decision.t;
        let t1 = t0 + ins.tau_c;
        let history = &run.main.history;
        let measured = history_between(history, t0, t1);
        let sec = &history.section;
        let at_end = (run.time - t1).abs() < 0.5 * preset.simulation.dt;
        let end = sec
            .iter()
            .find(|p| p.k == ins.decision.k + 1 && (p.t - t1).abs() < 1e-6)
            .map(|p| p.state)
            .or(at_end.then_some(run.main.state));
        // The decision before: its predicted end against the state the run reached.
        let previous_error = ins.decision.k.checked_sub(1).and_then(|j| {
            let i = sec.iter().position(|p| p.k == j)?;
            let (before, then) = (sec[i], sec.get(i + 1)?);
            let d = before.decision?;
            (then.k == j + 1).then(|| {
                let mut e = pendulab_core::model::Eta::from(d.predicted_eta);
                for c in 0..ins.n_eta {
                    e[c] -= then.state[2 + c];
                }
                (j, pendulab_core::control::q_norm(&ins.q, &e, ins.n_eta))
            })
        });
        let view = InspectorView {
            inspection: ins,
            exact: result.exact,
            measured: &measured,
            end,
            member: self.member.as_ref(),
            previous_error,
            machine: preset.machine,
            timing,
        };
        draw(ui, &view)
    }
}

/// The history's samples in `[t0, t1]` (at most a few thousand: thinned beyond).
fn history_between(h: &super::history::History, t0: f64, t1: f64) -> Vec<TrajectorySample> {
    use super::history::Channel;
    let (Some(a), Some(b)) = (h.index_at(t0), h.index_at(t1)) else {
        return Vec::new();
    };
    let step = ((b.saturating_sub(a)) / 2000).max(1);
    (a..=b)
        .step_by(step)
        .filter(|&i| h.time(i) >= t0 - 1e-9 && h.time(i) <= t1 + 1e-9)
        .map(|i| TrajectorySample {
            t: h.time(i),
            state: h.state_at(i),
            input: h.value(Channel::Input, i),
            reference: h.value(Channel::Reference, i),
            push: h.value(Channel::Push, i),
        })
        .collect()
}

//! Time plots and the Poincare section, drawn with egui_plot from the decimated history,
//! labelled from the machine's description.
//!
//! The time axes are linked. They follow the run in a window of the last seconds until
//! the user drags or scrolls one of them (pan and zoom in time, while playing or
//! paused); a double click returns to following the run.
//!
//! Each plot's legend is a row above it, never over the data; while the pointer is on
//! any time plot (or a moment is scrubbed) every row reads out its traces' values at
//! that time. Hovering a point of the section shows its `k`, `t` and `eta`. Colours
//! come from the Okabe-Ito palette, and a comparison's traces are dashed as well as
//! coloured, so no pair is told apart by hue alone.

use super::history::{Channel, History};
use crate::plot_axes::{span, with_ticks};
use egui::{Color32, Id, Ui};
use egui_plot::{HLine, Line, LineStyle, MarkerShape, Plot, PlotPoints, Points, VLine};
use pendulab_core::control::{wrap_angle, Mode};
use pendulab_core::preset::Preset;
use pendulab_core::simulation::BoundKind;

/// The time window shown by the plots when following the run.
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

    /// The time range shown at time `now`.
    pub fn range(&self, now: f64) -> (f64, f64) {
        match self {
            Window::Last(n) => ((now - *n as f64).max(0.0), now.max(*n as f64)),
            Window::All => (0.0, now.max(1.0)),
        }
    }

    /// The range shown at `now`, moved to hold `cursor` (a scrubbed moment) in its
    /// middle when the window would leave it out.
    pub fn around(&self, now: f64, cursor: Option<f64>) -> (f64, f64) {
        let (a, b) = self.range(now);
        match cursor {
            Some(c) if c < a || c > b => {
                let w = b - a;
                let a = (c - 0.5 * w).max(0.0);
                (a, a + w)
            }
            _ => (a, b),
        }
    }

    /// The next choice (the key cycles through them).
    pub fn next(&self) -> Window {
        let i = Self::CHOICES.iter().position(|w| w == self).unwrap_or(0);
        Self::CHOICES[(i + 1) % Self::CHOICES.len()]
    }
}

/// Follow the run, or a time range the user chose; and where the pointer is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TimeAxis {
    /// The range when not following.
    pub manual: Option<(f64, f64)>,
    /// The time under the pointer on a time plot (last frame), for the read-outs.
    pub hover: Option<f64>,
}

/// The input plot's range for traces spanning `[a, b]` under input limit `limit`: the
/// inputs applied are saturated at the limit, a member's predicted input may be far
/// beyond it, so the range stops at three times the limit and the limit lines keep their
/// labels (+-10) after a click in the inspector.
fn input_range(a: f64, b: f64, limit: f64) -> (f64, f64) {
    let cap = 3.0 * limit;
    let (a, b) = if cap.is_finite() && cap > 0.0 && a <= cap && b >= -cap {
        (a.max(-cap), b.min(cap))
    } else {
        (a, b)
    };
    span(a, b, 0.02 * limit)
}

/// The time plots, in the order they are stacked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    /// The unactuated coordinates and their rates.
    Unactuated,
    /// The actuated coordinate (or its speed), its reference and its limit.
    Actuated,
    /// The input and its limit.
    Input,
    /// The decisions: `p_k` and `log10` of the cost.
    Decisions,
}

impl PlotKind {
    /// All of them, in order.
    pub const ALL: [PlotKind; 4] = [
        PlotKind::Unactuated,
        PlotKind::Actuated,
        PlotKind::Input,
        PlotKind::Decisions,
    ];

    /// The first `n` that fit, most telling first: the unactuated motion, the input,
    /// the actuated coordinate, the decisions; shown in their usual order.
    pub fn fitting(n: usize) -> Vec<PlotKind> {
        let priority = [
            PlotKind::Unactuated,
            PlotKind::Input,
            PlotKind::Actuated,
            PlotKind::Decisions,
        ];
        let chosen = &priority[..n.clamp(1, 4)];
        Self::ALL
            .into_iter()
            .filter(|k| chosen.contains(k))
            .collect()
    }
}

/// The smallest height of one time plot with its legend row (points).
pub const MIN_PLOT_HEIGHT: f32 = 84.0;
/// Height of a legend row.
const LEGEND_H: f32 = 16.0;

const LIMIT: Color32 = Color32::from_rgb(213, 94, 0);
/// Decision instants the section draws (the latest).
pub const SECTION_DRAWN: usize = 1000;
/// The floor of the cost plot: a cost below it (rounding noise, or exactly 0) is drawn
/// on it, with its own marker.
pub const COST_FLOOR: f64 = 1e-20;

pub use crate::palette::RUN_COLOURS;
/// The first run's channels: angles sky blue, rates orange, a second link's angle
/// bluish green and rate yellow.
const COLOURS: [Color32; 4] = [
    Color32::from_rgb(86, 180, 233),
    Color32::from_rgb(230, 159, 0),
    Color32::from_rgb(0, 158, 115),
    Color32::from_rgb(240, 228, 66),
];
const ACTUATED: Color32 = Color32::from_rgb(0, 158, 115);
const INPUT: Color32 = Color32::from_rgb(230, 159, 0);
const REFERENCE: Color32 = Color32::from_rgb(160, 160, 160);
const P_COLOURS: [Color32; 4] = [
    // Orange, not the comparison's reddish purple (`RUN_COLOURS[1]`).
    Color32::from_rgb(230, 159, 0),
    Color32::from_rgb(86, 180, 233),
    Color32::from_rgb(240, 228, 66),
    Color32::from_rgb(0, 158, 115),
];
/// The scrubbed moment's line.
const CURSOR: Color32 = Color32::from_rgb(240, 228, 66);

/// A trace of a time plot: what its legend says, how it looks, and its value at the
/// read-out time.
struct Trace {
    name: String,
    colour: Color32,
    style: LineStyle,
    points: Vec<[f64; 2]>,
    value: Option<f64>,
    unit: String,
    markers: bool,
}

/// `(min, max)` of the second column.
fn extent(pts: &[[f64; 2]]) -> (f64, f64) {
    pts.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[1]), b.max(p[1]))
        })
}

/// A value for a read-out: four significant figures, scientific when small or large.
pub fn readout(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:+.3e}")
    } else {
        let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:+.digits$}")
    }
}

/// The value of `channel` at time `t`, if `t` lies within the history.
fn value_at(history: &History, channel: Channel, t: f64) -> Option<f64> {
    let (t0, t1) = history.time_span()?;
    if t < t0 - 1e-9 || t > t1 + 1e-9 {
        return None;
    }
    history
        .index_at(t)
        .map(|i| history.value(channel, i))
        .filter(|v| v.is_finite())
}

fn time_plot<'a>(id: &str, height: f32, (t0, t1): (f64, f64), (y0, y1): (f64, f64)) -> Plot<'a> {
    with_ticks(Plot::new(id.to_string()))
        .show_background(false)
        .height(height)
        .link_axis(Id::unique("pendulab time axis"), [true, false])
        .link_cursor(Id::unique("pendulab time axis"), [true, false])
        .default_x_bounds(t0, t1)
        .include_y(y0)
        .include_y(y1)
        .auto_bounds([false, true])
        .allow_drag([true, false])
        .allow_zoom([true, false])
        .allow_scroll([true, false])
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .show_x(false)
        .show_y(false)
        .set_margin_fraction(egui::vec2(0.0, 0.08))
}

/// What the user did to the time axes this frame.
#[derive(Default)]
struct Interaction {
    moved: Option<(f64, f64)>,
    reset: bool,
    hover: Option<f64>,
}

/// A swing-up's switch as a plot marker: when, and whether it caught (else it swung).
type Marker = (f64, bool);

/// The switches of `history` inside `range` as markers.
fn markers(history: &History, range: (f64, f64)) -> Vec<Marker> {
    history
        .switches
        .iter()
        .filter(|s| s.t >= range.0 && s.t <= range.1)
        .map(|s| (s.t, s.to == Mode::Catch))
        .collect()
}

/// A legend row: coloured marks and names (with values at the read-out time), painted
/// in a fixed height and cut with an ellipsis where the row ends; the whole legend is
/// in its tooltip.
fn legend_row(ui: &mut Ui, items: &[(Color32, String)], time: Option<f64>) {
    let width = ui.available_width();
    let (rect, resp) = ui.allocate_exact_size(egui::vec2(width, LEGEND_H), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let font = egui::TextStyle::Small.resolve(ui.style());
    let text_colour = ui.visuals().text_color();
    let mut x = rect.left() + crate::plot_axes::Y_AXIS_WIDTH;
    let y = rect.center().y;
    let mut all = Vec::new();
    // The read-out's time goes last: on a narrow plot the traces' values come first.
    let time_text = time.map(|t| format!("t = {t:.3} s"));
    let n = items.len();
    for (i, (colour, text)) in items.iter().enumerate() {
        all.push(text.clone());
        let g = painter.layout_no_wrap(text.clone(), font.clone(), text_colour);
        let need = 16.0 + g.size().x + 12.0;
        if x + need > rect.right() {
            painter.text(
                egui::pos2(x, y),
                egui::Align2::LEFT_CENTER,
                "...",
                font.clone(),
                text_colour,
            );
            all.extend(items[i + 1..n].iter().map(|(_, t)| t.clone()));
            x = rect.right();
            break;
        }
        painter.line_segment(
            [egui::pos2(x, y), egui::pos2(x + 12.0, y)],
            egui::Stroke::new(3.0, *colour),
        );
        painter.galley(egui::pos2(x + 16.0, y - g.size().y / 2.0), g, text_colour);
        x += need;
    }
    if let Some(s) = time_text {
        all.push(s.clone());
        let g = painter.layout_no_wrap(s, font.clone(), text_colour);
        if x + g.size().x <= rect.right() {
            painter.galley(egui::pos2(x, y - g.size().y / 2.0), g, text_colour);
        }
    }
    // The row reads as one label (screen readers, and the UI tests).
    let text = all.join("   ");
    resp.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Label, true, &text));
    resp.on_hover_text(all.join("\n"));
}

/// One time plot: its legend row with read-outs, then the plot with its traces,
/// limit lines and markers; applies the range in force and notes the user's gestures.
#[allow(clippy::too_many_arguments)]
fn draw_time_plot(
    ui: &mut Ui,
    id: &str,
    height: f32,
    range: (f64, f64),
    y: (f64, f64),
    traces: Vec<Trace>,
    hlines: Vec<(String, f64)>,
    ctx: &PlotContext,
    act: &mut Interaction,
    time_label: bool,
) {
    let items: Vec<(Color32, String)> = traces
        .iter()
        .map(|tr| {
            let text = match (ctx.readout_at, tr.value) {
                (Some(_), Some(v)) if v == f64::NEG_INFINITY => {
                    format!("{} below the floor", tr.name)
                }
                (Some(_), Some(v)) => format!("{} {} {}", tr.name, readout(v), tr.unit),
                (Some(_), None) => format!("{} -", tr.name),
                (None, _) if tr.unit.is_empty() => tr.name.clone(),
                (None, _) => format!("{} ({})", tr.name, tr.unit),
            };
            (tr.colour, text)
        })
        .chain(hlines.iter().take(1).map(|(n, _)| (LIMIT, n.clone())))
        .collect();
    legend_row(ui, &items, if ctx.first { ctx.readout_at } else { None });
    let mut plot = time_plot(id, (height - LEGEND_H).max(40.0), range, y);
    if time_label {
        plot = plot.x_axis_label("t (s)");
    }
    let switches = ctx.switches.clone();
    let cursor = ctx.cursor;
    let resp = plot.show(ui, move |p| {
        p.set_plot_bounds_x(range.0..=range.1);
        // Solid: a dashed line is hundreds of segments, each costing a software
        // rasteriser as much as a whole trace.
        for (name, v) in hlines {
            p.hline(
                HLine::new(name, v)
                    .color(LIMIT.gamma_multiply(0.7))
                    .width(1.0),
            );
        }
        for tr in traces {
            if tr.markers {
                let radius = if tr.name.ends_with(" meas") { 1.2 } else { 3.0 };
                p.points(
                    Points::new(tr.name, PlotPoints::from(tr.points))
                        // A measurement every plant step is a cloud of small dots; a
                        // decision's marker is a point to read.
                        .radius(radius)
                        .shape(if tr.style == LineStyle::Solid {
                            MarkerShape::Circle
                        } else {
                            MarkerShape::Diamond
                        })
                        .color(tr.colour),
                );
            } else {
                p.line(
                    Line::new(tr.name, PlotPoints::from(tr.points))
                        .color(tr.colour)
                        .style(tr.style),
                );
            }
        }
        for (t, caught) in switches.iter() {
            let colour = if *caught {
                Color32::from_rgb(0, 158, 115)
            } else {
                Color32::from_gray(150)
            };
            p.vline(VLine::new("", *t).color(colour).width(1.5));
        }
        if let Some(t) = cursor {
            p.vline(VLine::new("", t).color(CURSOR).width(1.5));
        }
    });
    let r = &resp.response;
    crate::plot_axes::frame(ui, r.rect);
    if let Some(pos) = r.hover_pos() {
        act.hover = Some(resp.transform.value_from_position(pos).x);
    }
    // A quick third click (a triple click) counts as the double click it contains.
    if r.double_clicked() || r.triple_clicked() {
        act.reset = true;
    } else if r.dragged()
        || (r.hovered()
            && ui.input(|i| i.smooth_scroll_delta != egui::Vec2::ZERO || i.zoom_delta() != 1.0))
    {
        let b = resp.transform.bounds();
        act.moved = Some((b.min()[0], b.max()[0]));
    }
}

/// What every time plot of a frame shares.
struct PlotContext {
    readout_at: Option<f64>,
    /// The first plot's legend also says the read-out's time.
    first: bool,
    cursor: Option<f64>,
    switches: Vec<Marker>,
}

/// A second run drawn beside the first: its history and its label.
#[derive(Clone, Copy)]
pub struct Other<'a> {
    /// Its history.
    pub history: &'a History,
    /// Its short name.
    pub label: &'a str,
}

/// The inspected decision drawn over the live views: its prediction, its family and
/// its predicted input (see [`super::inspector`]).
#[derive(Clone, Debug, Default)]
pub struct Overlay {
    /// The predicted `eta` over the interval: `(state entry, points)`.
    pub eta: Vec<(usize, Vec<[f64; 2]>)>,
    /// The family's members, one polyline (they share both ends, so each is drawn back
    /// and forth after the last without a stray segment).
    pub family: Vec<[f64; 2]>,
    /// The predicted input.
    pub input: Vec<[f64; 2]>,
    /// On the section: `eta(t_k)` and the predicted `F` in each unactuated plane.
    pub arrows: Vec<([f64; 2], [f64; 2])>,
}

/// The overlay's colour (Okabe-Ito blue).
const PREDICTED: Color32 = Color32::from_rgb(86, 180, 233);

/// A trace of the overlay (dashed, no read-out).
fn predicted(name: String, points: Vec<[f64; 2]>, unit: &str) -> Trace {
    Trace {
        name,
        colour: PREDICTED,
        style: LineStyle::dashed_loose(),
        points,
        value: None,
        unit: unit.to_string(),
        markers: false,
    }
}

/// What the time plots draw.
pub struct TimePlots<'a> {
    /// The run's history.
    pub history: &'a History,
    /// Its settings (labels, limits, targets).
    pub preset: &'a Preset,
    /// Simulated time now (s).
    pub now: f64,
    /// The time the plots show.
    pub window: Window,
    /// The scrubbed moment's time, marked on every plot.
    pub cursor: Option<f64>,
    /// A comparison's run.
    pub other: Option<Other<'a>>,
    /// The plots, top to bottom.
    pub kinds: &'a [PlotKind],
    /// The inspected decision's marks.
    pub overlay: Option<&'a Overlay>,
}

/// The time plots `kinds`, stacked in the space left (with a comparison's traces
/// dashed in the second run's colour); the last carries the time axis' label.
pub fn time_plots(ui: &mut Ui, view: &TimePlots<'_>, axis: &mut TimeAxis) {
    let TimePlots {
        history,
        preset,
        now,
        window,
        cursor,
        other,
        kinds,
        overlay,
    } = *view;
    let m = preset.machine;
    let limits = preset.limits();
    let range = axis.manual.unwrap_or_else(|| {
        // A little room either side so markers at the ends are not cut.
        let (a, b) = window.around(now, cursor);
        let pad = 0.012 * (b - a);
        (a - pad, b + pad)
    });
    let n = kinds.len().max(1) as f32;
    let height = ((ui.available_height() - 20.0) / n).max(MIN_PLOT_HEIGHT * 0.75);
    // One min/max pair per two pixel columns: a trace is never more points than the
    // plot is pixels wide, and its envelope is kept.
    let columns = ((ui.available_width() - crate::plot_axes::Y_AXIS_WIDTH) as usize / 2).max(50);
    let d = |c| history.decimated(c, range.0, range.1, columns);
    let od = |c| other.map(|o| o.history.decimated(c, range.0, range.1, columns));
    let tag = other.map_or(String::new(), |o| format!(" [{}]", o.label));
    let second = RUN_COLOURS[1];
    let mut act = Interaction::default();
    let names = m.state_names();
    let mut switches = markers(history, range);
    if let Some(o) = other {
        switches.extend(markers(o.history, range));
    }
    let readout_at = axis.hover.or(cursor);
    let mut ctx = PlotContext {
        readout_at,
        first: true,
        cursor,
        switches,
    };
    let at = |h: &History, c| readout_at.and_then(|t| value_at(h, c, t));
    let last = kinds.len().saturating_sub(1);

    for (row, kind) in kinds.iter().enumerate() {
        let time_label = row == last;
        ctx.first = row == 0;
        match kind {
            PlotKind::Unactuated => {
                let mut traces = Vec::new();
                for i in 2..2 * m.dof() {
                    let name = if i % 2 == 0 {
                        names[i].clone()
                    } else {
                        format!("{}'", &names[i - 1])
                    };
                    traces.push(Trace {
                        name: name.clone(),
                        colour: COLOURS[(i - 2) % 4],
                        style: LineStyle::Solid,
                        points: d(Channel::State(i)),
                        value: at(history, Channel::State(i)),
                        unit: m.state_unit(i).to_string(),
                        markers: false,
                    });
                    if history.has_seen() {
                        // What the controller used, dashed beside the truth; the
                        // measurement in hand as dots.
                        let colour = COLOURS[(i - 2) % 4];
                        traces.push(Trace {
                            name: format!("{name} est"),
                            colour: colour.gamma_multiply(0.75),
                            style: LineStyle::dashed_loose(),
                            points: d(Channel::Estimate(i)),
                            value: at(history, Channel::Estimate(i)),
                            unit: m.state_unit(i).to_string(),
                            markers: false,
                        });
                        if preset.sensing.sensors.is_some_and(|s| s.measures(i)) {
                            traces.push(Trace {
                                name: format!("{name} meas"),
                                colour: colour.gamma_multiply(0.6),
                                style: LineStyle::Solid,
                                points: d(Channel::Measured(i)),
                                value: at(history, Channel::Measured(i)),
                                unit: m.state_unit(i).to_string(),
                                markers: true,
                            });
                        }
                    }
                    if let (Some(pts), Some(o)) = (od(Channel::State(i)), other) {
                        // The comparison's angles dashed, its rates dotted.
                        traces.push(Trace {
                            name: format!("{name}{tag}"),
                            colour: second,
                            style: if i % 2 == 0 {
                                LineStyle::dashed_loose()
                            } else {
                                LineStyle::dotted_loose()
                            },
                            points: pts,
                            value: at(o.history, Channel::State(i)),
                            unit: m.state_unit(i).to_string(),
                            markers: false,
                        });
                    }
                }
                for (i, pts) in overlay.map_or(&[][..], |o| &o.eta[..]) {
                    let name = if i % 2 == 0 {
                        names[*i].clone()
                    } else {
                        format!("{}'", &names[i - 1])
                    };
                    traces.push(predicted(
                        format!("{name} predicted"),
                        pts.clone(),
                        m.state_unit(*i),
                    ));
                }
                let (lo, hi) = traces
                    .iter()
                    .map(|t| extent(&t.points))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |x, y| {
                        (x.0.min(y.0), x.1.max(y.1))
                    });
                let y = span(lo, hi, 0.02 * limits.angle);
                draw_time_plot(
                    ui,
                    "unactuated",
                    height,
                    range,
                    y,
                    traces,
                    Vec::new(),
                    &ctx,
                    &mut act,
                    time_label,
                );
            }
            PlotKind::Actuated => {
                // Its position with the reference and the stroke, or its speed with the
                // speed limit.
                let qa = m.actuated();
                let speed = limits.actuated.filter(|b| b.kind == BoundKind::Speed);
                let (channel, name, unit) = if speed.is_some() {
                    (Channel::State(1), format!("{}'", qa.name), qa.rate_unit())
                } else {
                    (Channel::State(0), qa.name.to_string(), qa.unit())
                };
                let mut traces = vec![Trace {
                    name: name.clone(),
                    colour: ACTUATED,
                    style: LineStyle::Solid,
                    points: d(channel),
                    value: at(history, channel),
                    unit: unit.to_string(),
                    markers: false,
                }];
                if let (Some(pts), Some(o)) = (od(channel), other) {
                    traces.push(Trace {
                        name: format!("{name}{tag}"),
                        colour: second,
                        style: LineStyle::dashed_loose(),
                        points: pts,
                        value: at(o.history, channel),
                        unit: unit.to_string(),
                        markers: false,
                    });
                }
                if preset.uses_nmpc() && speed.is_none() {
                    traces.push(Trace {
                        name: format!("{}_ref", qa.name),
                        colour: REFERENCE,
                        style: LineStyle::Solid,
                        points: d(Channel::Reference),
                        value: at(history, Channel::Reference),
                        unit: unit.to_string(),
                        markers: false,
                    });
                    if let Some(o) = overlay.filter(|o| !o.family.is_empty()) {
                        let mut fan = predicted("the family".into(), o.family.clone(), unit);
                        fan.style = LineStyle::Solid;
                        fan.colour = PREDICTED.gamma_multiply(0.45);
                        traces.push(fan);
                    }
                }
                let (a, b) = traces
                    .iter()
                    .map(|t| extent(&t.points))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |x, y| {
                        (x.0.min(y.0), x.1.max(y.1))
                    });
                let scale = limits.actuated.map_or(1.0, |b| b.value);
                let mut y = span(a, b, 0.05 * scale.clamp(0.02, 1.0));
                let mut hlines = Vec::new();
                if let Some(b) = limits.actuated {
                    // The limit is always in view, so the axis has labels at its scale.
                    y = (y.0.min(-b.value), y.1.max(b.value));
                    for l in [-b.value, b.value] {
                        hlines.push((format!("{} +-{}", b.name.replace('_', " "), b.value), l));
                    }
                }
                draw_time_plot(
                    ui, "actuated", height, range, y, traces, hlines, &ctx, &mut act, time_label,
                );
            }
            PlotKind::Input => {
                let mut traces = vec![Trace {
                    name: m.input.symbol.to_string(),
                    colour: INPUT,
                    style: LineStyle::Solid,
                    points: d(Channel::Input),
                    value: at(history, Channel::Input),
                    unit: m.input.unit.to_string(),
                    markers: false,
                }];
                if let (Some(pts), Some(o)) = (od(Channel::Input), other) {
                    traces.push(Trace {
                        name: format!("{}{tag}", m.input.symbol),
                        colour: second,
                        style: LineStyle::dashed_loose(),
                        points: pts,
                        value: at(o.history, Channel::Input),
                        unit: m.input.unit.to_string(),
                        markers: false,
                    });
                }
                if let Some(o) = overlay.filter(|o| !o.input.is_empty()) {
                    traces.push(predicted(
                        format!("{} predicted", m.input.symbol),
                        o.input.clone(),
                        m.input.unit,
                    ));
                }
                let (a, b) = traces
                    .iter()
                    .map(|t| extent(&t.points))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |x, y| {
                        (x.0.min(y.0), x.1.max(y.1))
                    });
                let y = input_range(a, b, limits.input);
                let hlines = [-limits.input, limits.input]
                    .into_iter()
                    .map(|l| (format!("{} limit +-{}", m.input.name, limits.input), l))
                    .collect();
                draw_time_plot(
                    ui, "input", height, range, y, traces, hlines, &ctx, &mut act, time_label,
                );
            }
            PlotKind::Decisions => {
                decision_plots(
                    ui, history, preset, other, &tag, height, range, &ctx, &mut act, time_label,
                );
            }
        }
    }
    axis.hover = act.hover;
    if act.reset {
        axis.manual = None;
    } else if let Some(r) = act.moved {
        axis.manual = Some(r);
    }
}

/// `p_k` and `log10` of the cost, side by side (their scales differ); a cost under
/// [`COST_FLOOR`] (or exactly 0) sits on the floor with its own marker.
#[allow(clippy::too_many_arguments)]
fn decision_plots(
    ui: &mut Ui,
    history: &History,
    preset: &Preset,
    other: Option<Other<'_>>,
    tag: &str,
    height: f32,
    range: (f64, f64),
    ctx: &PlotContext,
    act: &mut Interaction,
    time_label: bool,
) {
    let qa = preset.machine.actuated();
    let floor = COST_FLOOR.log10();
    let runs = std::iter::once((history, "")).chain(other.map(|o| (o.history, tag)));
    let mut p_traces = Vec::new();
    let mut cost_traces = Vec::new();
    for (run, (h, tag)) in runs.enumerate() {
        let mut ps: [Vec<[f64; 2]>; 4] = Default::default();
        let (mut cost, mut floored) = (Vec::new(), Vec::new());
        let mut n_params = 0;
        // The section is in time order: only the points in range are looked at.
        let i0 = h.section.partition_point(|s| s.t < range.0);
        let i1 = h.section.partition_point(|s| s.t <= range.1);
        for s in &h.section[i0..i1.max(i0)] {
            if let Some(dec) = s.decision {
                n_params = n_params.max(dec.n_params);
                for (series, p) in ps.iter_mut().zip(dec.p).take(dec.n_params) {
                    series.push([s.t, p]);
                }
                if dec.cost.is_finite() && dec.cost >= 0.0 {
                    if dec.cost > COST_FLOOR {
                        cost.push([s.t, dec.cost.log10()]);
                    } else {
                        floored.push([s.t, floor]);
                    }
                }
            }
        }
        // The decision in force at the read-out time.
        let dec_at = ctx.readout_at.and_then(|t| {
            h.section
                .iter()
                .rev()
                .find(|s| s.t <= t + 1e-9)
                .and_then(|s| s.decision)
        });
        let style = if run == 0 {
            LineStyle::Solid
        } else {
            LineStyle::dashed_loose()
        };
        for (i, pts) in ps.into_iter().enumerate().take(n_params) {
            p_traces.push(Trace {
                name: format!("p{}{tag}", i + 1),
                colour: if run == 0 {
                    P_COLOURS[i]
                } else {
                    RUN_COLOURS[1]
                },
                style,
                points: pts,
                value: dec_at.map(|d| d.p[i]),
                unit: qa.unit().to_string(),
                markers: true,
            });
        }
        let colour = if run == 0 {
            Color32::from_gray(170)
        } else {
            RUN_COLOURS[1]
        };
        cost_traces.push(Trace {
            name: format!("log10 cost{tag}"),
            colour,
            style,
            points: cost,
            value: dec_at.map(|d| {
                if d.cost > COST_FLOOR {
                    d.cost.log10()
                } else {
                    f64::NEG_INFINITY
                }
            }),
            unit: String::new(),
            markers: true,
        });
        if !floored.is_empty() {
            cost_traces.push(Trace {
                name: format!("below 1e-20{tag}"),
                colour: RUN_COLOURS[4],
                style: LineStyle::dashed_loose(),
                points: floored,
                value: None,
                unit: String::new(),
                markers: true,
            });
        }
    }
    let yp = p_traces
        .iter()
        .map(|t| extent(&t.points))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |x, y| {
            (x.0.min(y.0), x.1.max(y.1))
        });
    let yp = span(yp.0, yp.1, 0.01 * preset.controller.p_bound);
    let yc = cost_traces
        .iter()
        .map(|t| extent(&t.points))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |x, y| {
            (x.0.min(y.0), x.1.max(y.1))
        });
    let yc = span(yc.0, yc.1, 1.0);
    let cost_floor_line = if yc.0 <= floor + 1.0 {
        vec![("floor 1e-20".to_string(), floor)]
    } else {
        Vec::new()
    };
    ui.columns(2, |cols| {
        draw_time_plot(
            &mut cols[0],
            "decisions p",
            height,
            range,
            yp,
            p_traces,
            Vec::new(),
            ctx,
            act,
            time_label,
        );
        draw_time_plot(
            &mut cols[1],
            "decisions cost",
            height,
            range,
            yc,
            cost_traces,
            cost_floor_line,
            ctx,
            act,
            time_label,
        );
    });
}

/// What the Poincare section draws.
pub struct SectionPlot<'a> {
    /// The run's history.
    pub history: &'a History,
    /// Its settings (names, targets, `Q`).
    pub preset: &'a Preset,
    /// The plot's height (points).
    pub height: f32,
    /// The unactuated coordinate whose plane is shown.
    pub pair: usize,
    /// The scrubbed moment's time, marked.
    pub cursor: Option<f64>,
    /// A comparison's run.
    pub other: Option<Other<'a>>,
    /// The inspected decision's marks.
    pub overlay: Option<&'a Overlay>,
}

/// The Poincare section: `eta(t_k)` in the plane of unactuated coordinate `pair`
/// (its angle and rate), with the level sets of `||eta - eta_f||_Q` around every target.
/// Hovering near a point shows its `k`, `t` and `eta`.
pub fn section_plot(ui: &mut Ui, view: &SectionPlot<'_>) -> Option<egui_plot::PlotTransform> {
    let SectionPlot {
        history,
        preset,
        height,
        pair,
        cursor,
        other,
        overlay,
    } = *view;
    let arrow = overlay.and_then(|o| o.arrows.get(pair).copied());
    let m = preset.machine;
    let (a, b) = (2 + 2 * pair, 3 + 2 * pair);
    // A swing-up turns through the bottom: whole turns do not count on the section.
    let wrap = !preset.limits().angles_bounded;
    let at = |s: &pendulab_core::SectionPoint| {
        let target = preset.targets().first().map_or(0.0, |t| t.eta_f[2 * pair]);
        let angle = if wrap {
            target + wrap_angle(s.state[a] - target)
        } else {
            s.state[a]
        };
        [angle, s.state[b]]
    };
    // The latest SECTION_DRAWN decision instants: a long run's tens of thousands of
    // points piled on the target would cost every frame a marker each.
    let latest_of = |h: &'_ History| h.section.len().saturating_sub(SECTION_DRAWN);
    let first = latest_of(history);
    let pts: Vec<[f64; 2]> = history.section[first..].iter().map(at).collect();
    let other_pts: Option<(Vec<[f64; 2]>, String)> = other.map(|o| {
        (
            o.history.section[latest_of(o.history)..]
                .iter()
                .map(at)
                .collect(),
            o.label.to_string(),
        )
    });
    let q = preset.eta_q();
    let (qa, qb) = (q[2 * pair], q[2 * pair + 1]);
    let targets: Vec<[f64; 2]> = preset
        .targets()
        .iter()
        .map(|t| [t.eta_f[2 * pair], t.eta_f[2 * pair + 1]])
        .collect();
    let coord = &m.unactuated()[pair];
    let limits = preset.limits();
    // The radius of the first point from its target sets the levels' scale.
    let r0 = history
        .section
        .first()
        .map(at)
        .zip(targets.last())
        .map(|(e, tf)| (qa * (e[0] - tf[0]).powi(2) + qb * (e[1] - tf[1]).powi(2)).sqrt())
        .filter(|r| *r > 1e-9)
        .unwrap_or(0.1 * limits.angle * qa.sqrt());
    let all: Vec<[f64; 2]> = pts
        .iter()
        .chain(other_pts.iter().flat_map(|o| o.0.iter()))
        .map(|p| [0.0, p[0]])
        .collect();
    let (x0, x1) = extent(&all);
    let xs = span(x0, x1, 0.02 * limits.angle);
    let items: Vec<(Color32, String)> = [
        (RUN_COLOURS[0], "eta(t_k)".to_string()),
        (Color32::from_rgb(0, 158, 115), "eta_f".to_string()),
        (
            Color32::from_gray(110),
            "||eta - eta_f||_Q levels".to_string(),
        ),
    ]
    .into_iter()
    .chain(
        other_pts
            .as_ref()
            .map(|(_, l)| (RUN_COLOURS[1], format!("eta(t_k) [{l}]"))),
    )
    .collect();
    legend_row(ui, &items, None);
    let at_cursor = cursor.and_then(|t| history.section.iter().rev().find(|s| s.t <= t + 1e-9));
    let latest = at_cursor.map(at).or(pts.last().copied());
    let marked = pts.clone();
    let resp = with_ticks(Plot::new("poincare"))
        .show_background(false)
        .height((height - LEGEND_H).max(60.0))
        .x_axis_label(format!("{} ({})", coord.name, coord.unit()))
        .y_axis_label(format!("{}' ({})", coord.name, coord.rate_unit()))
        .data_aspect((qb / qa).sqrt().max(1e-3) as f32)
        .include_x(xs.0)
        .include_x(xs.1)
        .show_x(false)
        .show_y(false)
        .set_margin_fraction(egui::vec2(0.1, 0.1))
        .show(ui, |p| {
            for tf in &targets {
                for f in [1.0, 0.5, 0.25, 0.125] {
                    let r = r0 * f;
                    let ellipse: Vec<[f64; 2]> = (0..=48)
                        .map(|j| {
                            let t = j as f64 / 48.0 * std::f64::consts::TAU;
                            [
                                tf[0] + r / qa.sqrt() * t.cos(),
                                tf[1] + r / qb.sqrt() * t.sin(),
                            ]
                        })
                        .collect();
                    p.line(
                        Line::new("", PlotPoints::from(ellipse))
                            .color(Color32::from_gray(90))
                            .width(1.0),
                    );
                }
            }
            if pts.len() > 1 {
                p.line(Line::new("", PlotPoints::from(pts.clone())).color(RUN_COLOURS[0]));
            }
            p.points(
                Points::new("eta(t_k)", PlotPoints::from(pts))
                    .radius(2.5)
                    .color(RUN_COLOURS[0]),
            );
            if let Some((from, to)) = arrow {
                p.arrows(
                    egui_plot::Arrows::new("predicted F(eta_k, p_k)", vec![from], vec![to])
                        .color(PREDICTED),
                );
                p.points(
                    Points::new("predicted F(eta_k, p_k)", vec![to])
                        .shape(MarkerShape::Diamond)
                        .radius(4.0)
                        .color(PREDICTED),
                );
            }
            if let Some((o, _)) = &other_pts {
                if o.len() > 1 {
                    p.line(
                        Line::new("", PlotPoints::from(o.clone()))
                            .color(RUN_COLOURS[1])
                            .style(LineStyle::dashed_loose()),
                    );
                }
                p.points(
                    Points::new("", PlotPoints::from(o.clone()))
                        .radius(2.5)
                        .shape(MarkerShape::Diamond)
                        .color(RUN_COLOURS[1]),
                );
            }
            p.points(
                Points::new("eta_f", PlotPoints::from(targets.clone()))
                    .radius(6.0)
                    .shape(MarkerShape::Cross)
                    .color(Color32::from_rgb(0, 158, 115)),
            );
            if let Some(last) = latest {
                p.points(
                    Points::new("", PlotPoints::from(vec![last]))
                        .radius(6.0)
                        .filled(false)
                        .color(LIMIT),
                );
            }
        });
    crate::plot_axes::frame(ui, resp.response.rect);
    // The point under the pointer (within 12 px), read out.
    if let Some(pos) = resp.response.hover_pos() {
        let nearest = marked
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = resp
                    .transform
                    .position_from_point(&egui_plot::PlotPoint::new(p[0], p[1]));
                (i, s.distance(pos))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .filter(|(_, d)| *d <= 12.0);
        if let Some((i, _)) = nearest {
            let s = &history.section[first + i];
            let names = m.state_names();
            let eta: Vec<String> = (2..2 * m.dof())
                .map(|j| {
                    let name = if j % 2 == 0 {
                        names[j].clone()
                    } else {
                        format!("{}'", names[j - 1])
                    };
                    format!("{name} = {} {}", readout(s.state[j]), m.state_unit(j))
                })
                .collect();
            let text = format!(
                "k = {}\nt = {:.3} s\n{}\n||eta - eta_f||_Q = {}",
                s.k,
                s.t,
                eta.join("\n"),
                readout(s.eta_error_q)
            );
            resp.response.clone().on_hover_text_at_pointer(text);
        }
    }
    Some(resp.transform)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readouts_have_four_figures_and_a_sign() {
        assert_eq!(readout(0.012346), "+0.01235");
        assert_eq!(readout(-1.5), "-1.500");
        assert_eq!(readout(123.456), "+123.5");
        assert_eq!(readout(0.0), "0");
        assert_eq!(readout(5e-104), "+5.000e-104");
        assert_eq!(readout(-25000.0), "-2.500e4");
    }

    #[test]
    fn fewer_plots_keep_the_most_telling_in_their_order() {
        assert_eq!(PlotKind::fitting(4), PlotKind::ALL.to_vec());
        // A member's prediction far beyond the limit leaves the input plot its scale.
        let (lo, hi) = input_range(-10.0, 4000.0, 10.0);
        assert!(lo >= -33.0 && (10.0..=33.0).contains(&hi), "{lo} {hi}");
        let (lo, hi) = input_range(-2.0, 3.0, 10.0);
        assert!(lo <= -2.0 && (3.0..10.0).contains(&hi), "{lo} {hi}");
        // A scrubbed moment outside the window is brought into it, in its middle.
        let w = Window::Last(10);
        assert_eq!(w.around(100.0, None), (90.0, 100.0));
        assert_eq!(w.around(100.0, Some(95.0)), (90.0, 100.0));
        assert_eq!(w.around(100.0, Some(40.0)), (35.0, 45.0));
        assert_eq!(w.around(100.0, Some(2.0)), (0.0, 10.0));
        // A comparison's traces are never mistaken for the first run's parameters.
        assert!(P_COLOURS.iter().all(|c| *c != RUN_COLOURS[1]));
        assert_eq!(
            PlotKind::fitting(2),
            vec![PlotKind::Unactuated, PlotKind::Input]
        );
        assert_eq!(
            PlotKind::fitting(3),
            vec![PlotKind::Unactuated, PlotKind::Actuated, PlotKind::Input]
        );
        assert_eq!(PlotKind::fitting(0), vec![PlotKind::Unactuated]);
    }

    #[test]
    fn the_window_key_cycles_through_the_choices() {
        let mut w = Window::Last(5);
        let mut seen = vec![w];
        for _ in 0..4 {
            w = w.next();
            seen.push(w);
        }
        assert_eq!(&seen[..4], &Window::CHOICES);
        assert_eq!(seen[4], Window::Last(5));
    }
}

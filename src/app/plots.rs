//! Time plots and the Poincare section, drawn with egui_plot from the decimated history,
//! labelled from the machine's description.
//!
//! The time axes are linked. They follow the run in a window of the last seconds until
//! the user drags or scrolls one of them (pan and zoom in time, while playing or
//! paused); a double click returns to following the run.

use super::history::{Channel, History};
use crate::plot_axes::{span, with_ticks};
use egui::{Color32, Id, Ui};
use egui_plot::{HLine, Legend, Line, LineStyle, Plot, PlotPoints, Points, VLine};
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
}

/// Follow the run, or a time range the user chose.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TimeAxis {
    /// The range when not following.
    pub manual: Option<(f64, f64)>,
}

const LIMIT: Color32 = Color32::from_rgb(210, 60, 60);

/// One colour per run where runs are overlaid (a comparison): the first run's, then
/// the others'.
pub const RUN_COLOURS: [Color32; 5] = [
    Color32::from_rgb(80, 160, 240),
    Color32::from_rgb(235, 90, 130),
    Color32::from_rgb(90, 200, 120),
    Color32::from_rgb(240, 170, 50),
    Color32::from_rgb(170, 110, 240),
];
const COLOURS: [Color32; 4] = [
    Color32::from_rgb(80, 160, 240),
    Color32::from_rgb(240, 160, 60),
    Color32::from_rgb(90, 200, 120),
    Color32::from_rgb(200, 90, 200),
];

fn line<'a>(name: &str, pts: Vec<[f64; 2]>, color: Color32) -> Line<'a> {
    Line::new(name.to_string(), PlotPoints::from(pts)).color(color)
}

/// `(min, max)` of the second column.
fn extent(pts: &[[f64; 2]]) -> (f64, f64) {
    pts.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[1]), b.max(p[1]))
        })
}

fn time_plot<'a>(id: &str, height: f32, (t0, t1): (f64, f64), (y0, y1): (f64, f64)) -> Plot<'a> {
    with_ticks(Plot::new(id.to_string()))
        .height(height)
        .legend(Legend::default())
        .link_axis(Id::unique("time axis"), [true, false])
        .link_cursor(Id::unique("time axis"), [true, false])
        .default_x_bounds(t0, t1)
        .include_y(y0)
        .include_y(y1)
        .auto_bounds([false, true])
        .allow_drag([true, false])
        .allow_zoom([true, false])
        .allow_scroll([true, false])
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .set_margin_fraction(egui::vec2(0.0, 0.08))
}

/// What the user did to the time axes this frame.
#[derive(Default)]
struct Interaction {
    moved: Option<(f64, f64)>,
    reset: bool,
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

/// Draw one time plot, applying the range in force and noting the user's gestures.
fn show_time_plot<'a>(
    ui: &mut Ui,
    plot: Plot<'a>,
    range: (f64, f64),
    cursor: Option<f64>,
    switches: &[Marker],
    act: &mut Interaction,
    add: impl FnOnce(&mut egui_plot::PlotUi<'a>) + 'a,
) {
    let switches = switches.to_vec();
    let resp = plot.show(ui, move |p| {
        p.set_plot_bounds_x(range.0..=range.1);
        add(p);
        for (i, (t, caught)) in switches.iter().enumerate() {
            // One legend entry per kind of marker.
            let first = switches[..i].iter().all(|m| m.1 != *caught);
            let name = match (first, caught) {
                (true, true) => "catch",
                (true, false) => "swing",
                _ => "",
            };
            let colour = if *caught {
                Color32::from_rgb(90, 200, 120)
            } else {
                Color32::from_gray(150)
            };
            p.vline(
                VLine::new(name, *t)
                    .color(colour)
                    .style(LineStyle::dashed_dense())
                    .width(1.5),
            );
        }
        if let Some(t) = cursor {
            p.vline(
                VLine::new("", t)
                    .color(Color32::from_rgb(230, 80, 160))
                    .width(1.5),
            );
        }
    });
    let r = &resp.response;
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

/// A second run drawn beside the first: its history and its label.
#[derive(Clone, Copy)]
pub struct Other<'a> {
    /// Its history.
    pub history: &'a History,
    /// Its short name.
    pub label: &'a str,
}

/// The four time plots, stacked (with a comparison's traces in the second run colour).
#[allow(clippy::too_many_arguments)]
pub fn time_plots(
    ui: &mut Ui,
    history: &History,
    preset: &Preset,
    now: f64,
    window: Window,
    axis: &mut TimeAxis,
    cursor: Option<f64>,
    other: Option<Other<'_>>,
) {
    let m = preset.machine;
    let limits = preset.limits();
    let range = axis.manual.unwrap_or_else(|| {
        // A little room either side so markers at the ends are not cut.
        let (a, b) = window.range(now);
        let pad = 0.012 * (b - a);
        (a - pad, b + pad)
    });
    let height = ((ui.available_height() - 24.0) / 4.0).max(60.0);
    let columns = (ui.available_width() as usize).max(100);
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

    // The unactuated coordinates and their rates.
    let mut lines = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 2..2 * m.dof() {
        let pts = d(Channel::State(i));
        let (a, b) = extent(&pts);
        lo = lo.min(a);
        hi = hi.max(b);
        let name = if i % 2 == 0 {
            names[i].clone()
        } else {
            format!("{}'", &names[i - 1])
        };
        lines.push((
            format!("{name} ({})", m.state_unit(i)),
            pts,
            COLOURS[(i - 2) % 4],
        ));
        if let Some(pts) = od(Channel::State(i)) {
            let (a, b) = extent(&pts);
            lo = lo.min(a);
            hi = hi.max(b);
            // The comparison's angles in its colour, its rates a shade lighter.
            let c = if i % 2 == 0 {
                second
            } else {
                second.gamma_multiply(0.6)
            };
            lines.push((format!("{name}{tag}"), pts, c));
        }
    }
    let y = span(lo, hi, 0.02 * limits.angle);
    show_time_plot(
        ui,
        time_plot("unactuated", height, range, y),
        range,
        cursor,
        &switches,
        &mut act,
        move |p| {
            for (name, pts, c) in lines {
                p.line(line(&name, pts, c));
            }
        },
    );

    // The actuated coordinate: its position with the reference and the stroke, or its
    // speed with the speed limit.
    let qa = m.actuated();
    let speed = limits.actuated.filter(|b| b.kind == BoundKind::Speed);
    let (pts, name, unit) = if speed.is_some() {
        (
            d(Channel::State(1)),
            format!("{}'", qa.name),
            qa.rate_unit(),
        )
    } else {
        (d(Channel::State(0)), qa.name.to_string(), qa.unit())
    };
    let reference = (preset.uses_nmpc() && speed.is_none()).then(|| d(Channel::Reference));
    let other_pts = od(Channel::State(if speed.is_some() { 1 } else { 0 }));
    let (mut a, mut b) = extent(&pts);
    if let Some(o) = &other_pts {
        let (c, d) = extent(o);
        a = a.min(c);
        b = b.max(d);
    }
    let other_name = format!("{name}{tag}");
    let scale = limits.actuated.map_or(1.0, |b| b.value);
    let y = span(a, b, 0.05 * scale.clamp(0.02, 1.0));
    show_time_plot(
        ui,
        time_plot("actuated", height, range, y),
        range,
        cursor,
        &switches,
        &mut act,
        move |p| {
            p.line(line(&format!("{name} ({unit})"), pts, COLOURS[2]));
            if let Some(o) = other_pts {
                p.line(line(&other_name, o, second));
            }
            if let Some(r) = reference {
                p.line(
                    line(
                        &format!("{}_ref ({unit})", qa.name),
                        r,
                        Color32::from_rgb(160, 160, 160),
                    )
                    .style(LineStyle::dashed_dense()),
                );
            }
            if let Some(b) = limits.actuated {
                for l in [-b.value, b.value] {
                    p.hline(
                        HLine::new(b.name.replace('_', " "), l)
                            .color(LIMIT)
                            .style(LineStyle::dashed_loose()),
                    );
                }
            }
        },
    );

    // The input with its limits.
    let pts = d(Channel::Input);
    let other_pts = od(Channel::Input);
    let (mut a, mut b) = extent(&pts);
    if let Some(o) = &other_pts {
        let (c, d) = extent(o);
        a = a.min(c);
        b = b.max(d);
    }
    let y = span(a, b, 0.02 * limits.input);
    let other_name = format!("{}{tag}", m.input.symbol);
    show_time_plot(
        ui,
        time_plot("input", height, range, y),
        range,
        cursor,
        &switches,
        &mut act,
        move |p| {
            p.line(line(
                &format!("{} ({})", m.input.symbol, m.input.unit),
                pts,
                Color32::from_rgb(240, 150, 40),
            ));
            if let Some(o) = other_pts {
                p.line(line(&other_name, o, second));
            }
            for l in [-limits.input, limits.input] {
                p.hline(
                    HLine::new(format!("{} limit", m.input.name), l)
                        .color(LIMIT)
                        .style(LineStyle::dashed_loose()),
                );
            }
        },
    );

    // Decisions: p_k and log10 of the cost, side by side (their scales differ).
    let mut ps: [Vec<[f64; 2]>; 4] = Default::default();
    let mut cost = Vec::new();
    let mut other_ps: [Vec<[f64; 2]>; 4] = Default::default();
    let mut other_cost = Vec::new();
    let runs = std::iter::once((history, &mut ps, &mut cost))
        .chain(other.map(|o| (o.history, &mut other_ps, &mut other_cost)));
    for (h, ps, cost) in runs {
        for s in h
            .section
            .iter()
            .filter(|s| s.t >= range.0 && s.t <= range.1)
        {
            if let Some(dec) = s.decision {
                for (series, p) in ps.iter_mut().zip(dec.p).take(dec.n_params) {
                    series.push([s.t, p]);
                }
                if dec.cost > 0.0 && dec.cost.is_finite() {
                    cost.push([s.t, dec.cost.log10()]);
                }
            }
        }
    }
    let other_tag = tag.clone();
    let (a, b) = ps
        .iter()
        .chain(other_ps.iter())
        .map(|v| extent(v))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |x, y| {
            (x.0.min(y.0), x.1.max(y.1))
        });
    let yp = span(a, b, 0.01 * preset.controller.p_bound);
    let (mut a, mut b) = extent(&cost);
    let (c, d) = extent(&other_cost);
    a = a.min(c);
    b = b.max(d);
    let yc = span(a, b, 1.0);
    let colors = [
        Color32::from_rgb(200, 90, 200),
        Color32::from_rgb(90, 200, 200),
        Color32::from_rgb(200, 200, 90),
        Color32::from_rgb(120, 200, 90),
    ];
    ui.columns(2, |cols| {
        show_time_plot(
            &mut cols[0],
            time_plot("decisions p", height, range, yp),
            range,
            cursor,
            &switches,
            &mut act,
            move |p| {
                for (i, pts) in ps.into_iter().enumerate() {
                    if !pts.is_empty() {
                        p.points(
                            Points::new(
                                format!("p{} ({})", i + 1, qa.unit()),
                                PlotPoints::from(pts),
                            )
                            .radius(3.0)
                            .color(colors[i]),
                        );
                    }
                }
                for (i, pts) in other_ps.into_iter().enumerate() {
                    if !pts.is_empty() {
                        p.points(
                            Points::new(format!("p{}{other_tag}", i + 1), PlotPoints::from(pts))
                                .radius(3.0)
                                .shape(egui_plot::MarkerShape::Diamond)
                                .color(second),
                        );
                    }
                }
            },
        );
        show_time_plot(
            &mut cols[1],
            time_plot("decisions cost", height, range, yc),
            range,
            cursor,
            &switches,
            &mut act,
            move |p| {
                if !cost.is_empty() {
                    p.points(
                        Points::new("log10 cost", PlotPoints::from(cost))
                            .radius(3.0)
                            .color(Color32::from_gray(170)),
                    );
                }
                if !other_cost.is_empty() {
                    p.points(
                        Points::new(format!("log10 cost{tag}"), PlotPoints::from(other_cost))
                            .radius(3.0)
                            .shape(egui_plot::MarkerShape::Diamond)
                            .color(second),
                    );
                }
            },
        );
    });
    if act.reset {
        axis.manual = None;
    } else if let Some(r) = act.moved {
        axis.manual = Some(r);
    }
}

/// The Poincare section: `eta(t_k)` in the plane of unactuated coordinate `pair`
/// (its angle and rate), with the level sets of `||eta - eta_f||_Q` around every target.
pub fn section_plot(
    ui: &mut Ui,
    history: &History,
    preset: &Preset,
    height: f32,
    pair: usize,
    cursor: Option<f64>,
    other: Option<Other<'_>>,
) {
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
    let pts: Vec<[f64; 2]> = history.section.iter().map(at).collect();
    let other_pts: Option<(Vec<[f64; 2]>, String)> = other.map(|o| {
        (
            o.history.section.iter().map(at).collect(),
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
    let r0 = pts
        .first()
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
    with_ticks(Plot::new("poincare"))
        .height(height)
        .legend(Legend::default())
        .x_axis_label(format!("{} ({})", coord.name, coord.unit()))
        .y_axis_label(format!("{}' ({})", coord.name, coord.rate_unit()))
        .data_aspect((qb / qa).sqrt().max(1e-3) as f32)
        .include_x(xs.0)
        .include_x(xs.1)
        .set_margin_fraction(egui::vec2(0.1, 0.1))
        .show(ui, |p| {
            for (k, tf) in targets.iter().enumerate() {
                for (i, f) in [1.0, 0.5, 0.25, 0.125].into_iter().enumerate() {
                    let r = r0 * f;
                    let ellipse: Vec<[f64; 2]> = (0..=96)
                        .map(|j| {
                            let t = j as f64 / 96.0 * std::f64::consts::TAU;
                            [
                                tf[0] + r / qa.sqrt() * t.cos(),
                                tf[1] + r / qb.sqrt() * t.sin(),
                            ]
                        })
                        .collect();
                    let name = if i == 0 && k == 0 {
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
                p.line(line("eta(t_k), in order", pts.clone(), COLOURS[0]));
            }
            p.points(
                Points::new("eta(t_k)", PlotPoints::from(pts.clone()))
                    .radius(2.5)
                    .color(COLOURS[0]),
            );
            if let Some((o, label)) = &other_pts {
                if o.len() > 1 {
                    p.line(line(
                        &format!("[{label}] in order"),
                        o.clone(),
                        RUN_COLOURS[1].gamma_multiply(0.7),
                    ));
                }
                p.points(
                    Points::new(format!("eta(t_k) [{label}]"), PlotPoints::from(o.clone()))
                        .radius(2.5)
                        .shape(egui_plot::MarkerShape::Diamond)
                        .color(RUN_COLOURS[1]),
                );
            }
            p.points(
                Points::new("eta_f", PlotPoints::from(targets.clone()))
                    .radius(6.0)
                    .shape(egui_plot::MarkerShape::Cross)
                    .color(Color32::from_rgb(90, 200, 90)),
            );
            let at_cursor =
                cursor.and_then(|t| history.section.iter().rev().find(|s| s.t <= t + 1e-9));
            let latest = at_cursor.map(at).or(pts.last().copied());
            if let Some(last) = latest {
                p.points(
                    Points::new(
                        if at_cursor.is_some() {
                            "at the cursor"
                        } else {
                            "latest"
                        },
                        PlotPoints::from(vec![last]),
                    )
                    .radius(6.0)
                    .filled(false)
                    .color(Color32::from_rgb(240, 80, 80)),
                );
            }
        });
}

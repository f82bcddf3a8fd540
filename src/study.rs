//! Study results as data files, summaries and plots: shared by the app's Analysis tab
//! and `pendulab analyze`, on every machine (axes and columns named from its
//! description).

#[cfg(not(target_arch = "wasm32"))]
use crate::output::ResultSet;
use crate::plot_axes;
use egui::{Color32, Ui};
use egui_plot::{Heatmap, Legend, Line, LineStyle, Plot, PlotPoint, PlotPoints, Points};
use pendulab_core::analysis::{
    CaseResult, ContractionResult, Difference, DisturbanceMargin, GridResult, Outcome, ReturnPoint,
    Sample,
};
use pendulab_core::machine::MachineSpec;
use serde_json::json;
use std::fmt::Write;

/// The sampled estimate's disclaimer, written wherever `mu` and `rho` appear.
pub const NOT_A_PROOF: &str = "sampled estimate on a finite grid of radii and angles, not a proof";

/// The result of one study.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisResult {
    /// Proposition 1's test.
    Contraction(ContractionResult),
    /// `|eta_{k+1} - eta_f|_Q` against `|eta_k - eta_f|_Q`.
    ReturnMap(Vec<ReturnPoint>),
    /// A basin of attraction.
    Basin(GridResult),
    /// A robustness grid over two parameters.
    Robustness(GridResult),
    /// Monte-Carlo robustness samples, with the parameter names.
    MonteCarlo(Vec<String>, Vec<Sample>),
    /// Disturbance margins.
    Disturbance(Vec<DisturbanceMargin>),
    /// The same grid study of two controllers and where they differ.
    Compared(Box<ComparedGrids>),
}

/// A grid study (basin or robustness) of the preset's controller and of a variant.
#[derive(Clone, Debug, PartialEq)]
pub struct ComparedGrids {
    /// `basin` or `robustness`.
    pub kind: &'static str,
    /// The two controllers' labels (the preset's own first).
    pub labels: [String; 2],
    /// The variant's overrides.
    pub with: Vec<String>,
    /// Their grids, over the same cells.
    pub grids: [GridResult; 2],
    /// Cell by cell, where one converges and the other does not.
    pub difference: Vec<Difference>,
}

impl ComparedGrids {
    /// Compare `first` (the preset's own) with `second` (the variant `with`).
    pub fn new(
        kind: &'static str,
        labels: [String; 2],
        with: Vec<String>,
        first: GridResult,
        second: GridResult,
    ) -> Result<Self, pendulab_core::analysis::AnalysisError> {
        let difference = pendulab_core::analysis::difference(&first, &second)?;
        Ok(Self {
            kind,
            labels,
            with,
            grids: [first, second],
            difference,
        })
    }

    /// Cells of each kind of difference.
    pub fn count(&self, d: Difference) -> usize {
        self.difference.iter().filter(|x| **x == d).count()
    }
}

/// Text in a CSV cell: quoted when it holds a comma or a quote.
fn csv_text(t: &str) -> String {
    if t.contains([',', '"', '\n']) {
        format!("\"{}\"", t.replace('"', "\"\""))
    } else {
        t.to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or(String::new(), |x| x.to_string())
}

/// CSV columns of one closed-loop case on machine `m`.
fn case_header(m: &MachineSpec) -> String {
    format!(
        "outcome,settling_time,contraction_rate,max_abs_{},max_abs_{},final_error",
        m.actuated().name,
        m.input.name
    )
}

/// The [`case_header`] fields of a case.
fn case_fields(r: &CaseResult) -> String {
    format!(
        "{},{},{},{},{},{}",
        r.outcome.name(),
        opt(r.settling_time),
        opt(r.contraction_rate),
        r.max_abs_qa,
        r.max_abs_input,
        opt(r.final_error)
    )
}

fn outcome_value(c: &CaseResult) -> f64 {
    // Converged cells carry their settling time; failures negative codes.
    match c.outcome {
        Outcome::Converged => c.settling_time.unwrap_or(0.0),
        Outcome::NotConverged => -1.0,
        Outcome::HitLimit => -2.0,
        Outcome::Fell => -3.0,
        Outcome::Diverged => -4.0,
    }
}

/// Colour of a grid cell: green shades by settling time, failures by kind.
fn cell_colour(v: f64, t_max: f64) -> Color32 {
    if v >= 0.0 {
        let f = (v / t_max.max(1e-9)).clamp(0.0, 1.0) as f32;
        // Bright green when fast, towards dark teal when slow (clear of the failure hues).
        Color32::from_rgb(
            (60.0 - 30.0 * f) as u8,
            (205.0 - 95.0 * f) as u8,
            (90.0 + 60.0 * f) as u8,
        )
    } else if v > -1.5 {
        Color32::from_rgb(150, 150, 150)
    } else if v > -2.5 {
        Color32::from_rgb(235, 150, 40)
    } else if v > -3.5 {
        Color32::from_rgb(210, 60, 60)
    } else {
        Color32::from_rgb(150, 60, 200)
    }
}

/// One line describing a case, for hover text.
pub fn describe_case(r: &CaseResult) -> String {
    match r.settling_time {
        Some(t) if r.outcome == Outcome::Converged => format!("converged, settled at t = {t:.2} s"),
        _ => r.outcome.name().replace('_', " "),
    }
}

impl AnalysisResult {
    /// The study's name as on the command line.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Contraction(_) => "contraction",
            Self::ReturnMap(_) => "return-map",
            Self::Basin(_) => "basin",
            Self::Robustness(_) | Self::MonteCarlo(..) => "robustness",
            Self::Disturbance(_) => "disturbance",
            Self::Compared(c) => c.kind,
        }
    }

    /// The results as CSV, with columns named for machine `m`.
    pub fn csv(&self, m: &MachineSpec) -> Vec<u8> {
        let mut s = String::new();
        let case = case_header(m);
        match self {
            Self::Contraction(c) => {
                let worst = if c.n_eta == 2 {
                    "worst_angle".to_string()
                } else {
                    m.eta_names()
                        .iter()
                        .map(|n| format!("worst_{n}"))
                        .collect::<Vec<_>>()
                        .join(",")
                };
                let _ = writeln!(
                    s,
                    "r,psi,ratio,psi_completed,{worst},directions,failed,failure"
                );
                for row in &c.rows {
                    let _ = write!(
                        s,
                        "{},{},{},{}",
                        row.r,
                        row.psi,
                        row.ratio(),
                        row.psi_completed
                            .map_or("none".to_string(), |v| v.to_string())
                    );
                    if c.n_eta == 2 {
                        let _ = write!(s, ",{}", row.worst_angle);
                    } else {
                        for d in &row.worst_direction[..c.n_eta] {
                            let _ = write!(s, ",{d}");
                        }
                    }
                    let _ = writeln!(
                        s,
                        ",{},{},{}",
                        row.directions,
                        row.failed,
                        csv_text(row.failure.as_deref().unwrap_or("none"))
                    );
                }
            }
            Self::ReturnMap(points) => {
                s.push_str("k,error_k,error_k1\n");
                for p in points {
                    let _ = writeln!(s, "{},{},{}", p.k, p.now, p.next);
                }
            }
            Self::Basin(g) | Self::Robustness(g) => {
                let x = g.x_name.replace(',', ";");
                let y = g.y_name.replace(',', ";");
                let _ = writeln!(s, "i,j,{x},{y},{case}");
                for c in &g.cells {
                    let _ = writeln!(
                        s,
                        "{},{},{},{},{}",
                        c.i,
                        c.j,
                        c.x,
                        c.y,
                        case_fields(&c.result)
                    );
                }
            }
            Self::MonteCarlo(names, samples) => {
                let cols: Vec<String> =
                    names.iter().map(|n| format!("{n}_error_percent")).collect();
                let _ = writeln!(s, "sample,{},{case}", cols.join(","));
                for (k, smp) in samples.iter().enumerate() {
                    let e: Vec<String> = smp.errors.iter().map(|v| v.to_string()).collect();
                    let _ = writeln!(s, "{k},{},{}", e.join(","), case_fields(&smp.result));
                }
            }
            Self::Compared(c) => {
                let [a, b] = &c.grids;
                let x = a.x_name.replace(',', ";");
                let y = a.y_name.replace(',', ";");
                let first: Vec<String> = case.split(',').map(|f| format!("first_{f}")).collect();
                let second: Vec<String> = case.split(',').map(|f| format!("second_{f}")).collect();
                let _ = writeln!(
                    s,
                    "i,j,{x},{y},{},{},difference",
                    first.join(","),
                    second.join(",")
                );
                for ((p, q), d) in a.cells.iter().zip(&b.cells).zip(&c.difference) {
                    let _ = writeln!(
                        s,
                        "{},{},{},{},{},{},{}",
                        p.i,
                        p.j,
                        p.x,
                        p.y,
                        case_fields(&p.result),
                        case_fields(&q.result),
                        d.name()
                    );
                }
            }
            Self::Disturbance(margins) => {
                s.push_str("phase,magnitude,outcome,max_recovered\n");
                for m in margins {
                    for (mag, o) in &m.outcomes {
                        let _ = writeln!(s, "{},{},{},{}", m.phase, mag, o.name(), m.max_recovered);
                    }
                }
            }
        }
        s.into_bytes()
    }

    /// The key figures (never a non-finite number: those are written `null`).
    pub fn summary(&self, m: &MachineSpec) -> serde_json::Value {
        let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
        let mut v = match self {
            Self::Contraction(c) => json!({
                "analysis": "contraction",
                "k0": c.k0,
                "mu": finite(c.mu),
                "rho": finite(c.rho),
                "radii": c.rows.len(),
                "r_max": c.r_max,
                "directions": c.samples.len(),
                "failed_directions": c.samples.iter().filter(|d| d.outcome != "completed").count(),
                "radii_with_failures": c.rows.iter().filter(|r| r.failed > 0).count(),
                "note": NOT_A_PROOF,
            }),
            Self::ReturnMap(points) => {
                let worst = points
                    .iter()
                    .filter(|p| p.now > 1e-12)
                    .map(|p| p.next / p.now)
                    .fold(0.0, f64::max);
                json!({ "analysis": "return-map", "points": points.len(), "max_ratio": finite(Some(worst)), "note": "one trajectory's own section; a ratio below 1 at each step means it contracted" })
            }
            Self::Basin(g) | Self::Robustness(g) => {
                let count = |o: Outcome| g.cells.iter().filter(|c| c.result.outcome == o).count();
                json!({
                    "analysis": self.kind(),
                    "x": g.x_name, "y": g.y_name, "nx": g.nx, "ny": g.ny,
                    "converged_fraction": g.converged_fraction(),
                    "converged": count(Outcome::Converged),
                    "not_converged": count(Outcome::NotConverged),
                    "fell": count(Outcome::Fell),
                    "hit_limit": count(Outcome::HitLimit),
                    "diverged": count(Outcome::Diverged),
                })
            }
            Self::MonteCarlo(names, samples) => {
                let ok = samples
                    .iter()
                    .filter(|s| s.result.outcome == Outcome::Converged)
                    .count();
                json!({ "analysis": "robustness", "mode": "monte-carlo", "params": names, "samples": samples.len(), "converged_fraction": ok as f64 / samples.len().max(1) as f64 })
            }
            Self::Compared(c) => {
                let [a, b] = &c.grids;
                json!({
                    "analysis": c.kind,
                    "first": c.labels[0], "second": c.labels[1], "with": c.with,
                    "x": a.x_name, "y": a.y_name, "nx": a.nx, "ny": a.ny,
                    "first_converged_fraction": a.converged_fraction(),
                    "second_converged_fraction": b.converged_fraction(),
                    "both": c.count(Difference::Both),
                    "only_first": c.count(Difference::OnlyFirst),
                    "only_second": c.count(Difference::OnlySecond),
                    "neither": c.count(Difference::Neither),
                })
            }
            Self::Disturbance(d) => {
                let margins: Vec<f64> = d.iter().map(|x| x.max_recovered).collect();
                json!({
                    "analysis": "disturbance",
                    "phases": d.iter().map(|x| x.phase).collect::<Vec<_>>(),
                    "max_recovered": margins,
                    "min_margin": margins.iter().copied().fold(f64::INFINITY, f64::min),
                    "note": "largest impulse (N m) recovered from, with every smaller one on the grid",
                })
            }
        };
        v["machine"] = json!(m.id);
        v
    }

    /// Draw the result; returns the grid cell `(i, j)` the user clicked, if any.
    pub fn plot(&self, ui: &mut Ui, height: f32, m: &MachineSpec) -> Option<(usize, usize)> {
        let mut clicked = None;
        match self {
            Self::Contraction(c) => {
                let pts = |f: &dyn Fn(&pendulab_core::analysis::ContractionRow) -> Option<f64>| -> Vec<[f64; 2]> {
                    c.rows.iter().filter_map(|r| f(r).filter(|v| v.is_finite()).map(|v| [r.r, v])).collect()
                };
                // Radii where a direction failed: Psi is infinite there, drawn on the axis.
                let failed: Vec<[f64; 2]> = c
                    .rows
                    .iter()
                    .filter(|r| r.failed > 0)
                    .map(|r| [r.r, 0.0])
                    .collect();
                let r_max = c.rows.last().map_or(1.0, |r| r.r);
                plot_axes::with_ticks(Plot::new("contraction"))
                    .height(height)
                    .legend(Legend::default())
                    .x_axis_label("r = ||eta - eta_f||^2_Q")
                    .y_axis_label("Psi(r)")
                    .include_x(0.0)
                    .include_y(0.0)
                    .show(ui, |p| {
                        p.line(
                            Line::new(
                                "bisector Psi = r",
                                PlotPoints::from(vec![[0.0, 0.0], [r_max, r_max]]),
                            )
                            .color(Color32::from_gray(140))
                            .style(LineStyle::dashed_loose()),
                        );
                        if let Some(mu) = c.mu.filter(|m| m.is_finite()) {
                            p.line(
                                Line::new(
                                    format!("mu r (mu = {mu:.4})"),
                                    PlotPoints::from(vec![[0.0, 0.0], [r_max, mu * r_max]]),
                                )
                                .color(Color32::from_rgb(90, 200, 90)),
                            );
                        }
                        if let Some(rho) = c.rho {
                            p.vline(
                                egui_plot::VLine::new(format!("rho = {rho:.4}"), rho)
                                    .color(Color32::from_rgb(90, 160, 240))
                                    .style(LineStyle::dotted_dense()),
                            );
                        }
                        p.line(
                            Line::new(
                                format!("Psi(r), k0 = {}", c.k0),
                                PlotPoints::from(pts(&|r| Some(r.psi))),
                            )
                            .color(Color32::from_rgb(240, 150, 40)),
                        );
                        p.points(
                            Points::new("samples", PlotPoints::from(pts(&|r| Some(r.psi))))
                                .radius(2.5)
                                .color(Color32::from_rgb(240, 150, 40)),
                        );
                        if !failed.is_empty() {
                            p.points(
                                Points::new(
                                    "a direction failed: Psi infinite (directions.csv)",
                                    PlotPoints::from(failed.clone()),
                                )
                                .radius(4.0)
                                .shape(egui_plot::MarkerShape::Cross)
                                .color(Color32::from_rgb(213, 94, 0)),
                            );
                        }
                    });
                ui.label(
                    egui::RichText::new(format!(
                        "mu = {}, rho = {}: {NOT_A_PROOF}",
                        c.mu.map_or("none".into(), |m| format!("{m:.4}")),
                        c.rho.map_or("none".into(), |r| format!("{r:.4}"))
                    ))
                    .small(),
                );
            }
            Self::ReturnMap(points) => {
                let top = points.iter().map(|p| p.now.max(p.next)).fold(0.0, f64::max);
                plot_axes::with_ticks(Plot::new("return map"))
                    .height(height)
                    .legend(Legend::default())
                    .data_aspect(1.0)
                    .x_axis_label("|eta(t_k) - eta_f|_Q")
                    .y_axis_label("|eta(t_k+1) - eta_f|_Q")
                    .include_x(0.0)
                    .include_y(0.0)
                    .show(ui, |p| {
                        p.line(
                            Line::new("bisector", PlotPoints::from(vec![[0.0, 0.0], [top, top]]))
                                .color(Color32::from_gray(140))
                                .style(LineStyle::dashed_loose()),
                        );
                        let pts: Vec<[f64; 2]> = points.iter().map(|p| [p.now, p.next]).collect();
                        p.line(
                            Line::new("steps", PlotPoints::from(pts.clone()))
                                .color(Color32::from_rgb(80, 160, 240)),
                        );
                        p.points(
                            Points::new("", PlotPoints::from(pts))
                                .radius(3.0)
                                .color(Color32::from_rgb(80, 160, 240)),
                        );
                    });
            }
            Self::Basin(g) | Self::Robustness(g) => {
                clicked = grid_plot(ui, g, height, m);
            }
            Self::Compared(c) => {
                clicked = difference_plot(ui, c, height);
            }
            Self::MonteCarlo(names, samples) => {
                let (xn, yn) = (
                    names.first().cloned().unwrap_or_default(),
                    names.get(1).cloned().unwrap_or_else(|| "-".into()),
                );
                let t_max = samples
                    .iter()
                    .filter_map(|s| s.result.settling_time)
                    .fold(0.0, f64::max);
                plot_axes::with_ticks(Plot::new("monte carlo"))
                    .height(height)
                    .legend(Legend::default())
                    .x_axis_label(format!("{xn} error (%)"))
                    .y_axis_label(format!("{yn} error (%)"))
                    .show(ui, |p| {
                        for s in samples {
                            let y = s.errors.get(1).copied().unwrap_or(0.0);
                            let v = outcome_value(&s.result);
                            p.points(
                                Points::new("", PlotPoints::from(vec![[s.errors[0], y]]))
                                    .radius(3.0)
                                    .color(cell_colour(v, t_max)),
                            );
                        }
                    });
                legend_row(ui, t_max, m);
            }
            Self::Disturbance(d) => {
                plot_axes::with_ticks(Plot::new("disturbance"))
                    .height(height)
                    .legend(Legend::default())
                    .x_axis_label("impulse time after t_k (s)")
                    .y_axis_label("largest recovered impulse (N m)")
                    .include_y(0.0)
                    .show(ui, |p| {
                        let pts: Vec<[f64; 2]> =
                            d.iter().map(|x| [x.phase, x.max_recovered]).collect();
                        p.line(
                            Line::new("margin", PlotPoints::from(pts.clone()))
                                .color(Color32::from_rgb(240, 150, 40)),
                        );
                        p.points(
                            Points::new("", PlotPoints::from(pts))
                                .radius(3.0)
                                .color(Color32::from_rgb(240, 150, 40)),
                        );
                    });
            }
        }
        clicked
    }
}

fn legend_row(ui: &mut Ui, t_max: f64, m: &MachineSpec) {
    let limit = match m.actuated_limit {
        pendulab_core::machine::ActuatedLimit::Stroke(p)
        | pendulab_core::machine::ActuatedLimit::Speed(p) => {
            format!("hit {}", p.name.replace('_', " "))
        }
        pendulab_core::machine::ActuatedLimit::None => "hit a limit".into(),
    };
    ui.horizontal_wrapped(|ui| {
        for (v, name) in [
            (0.0, "converged fast".to_string()),
            (t_max, format!("converged in {t_max:.1} s")),
            (-1.0, "not converged".into()),
            (-2.0, limit),
            (-3.0, "fell".into()),
            (-4.0, "diverged".into()),
        ] {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 2.0, cell_colour(v, t_max));
            ui.label(egui::RichText::new(name).small());
        }
    });
}

/// The grid cell under a plot coordinate.
fn cell_at(g: &GridResult, x: f64, y: f64) -> Option<(usize, usize)> {
    let (x0, y0) = (g.cell(0, 0).x, g.cell(0, 0).y);
    let (dx, dy) = steps(g);
    let i = ((x - x0) / dx).round();
    let j = ((y - y0) / dy).round();
    (i >= 0.0 && j >= 0.0 && (i as usize) < g.nx && (j as usize) < g.ny)
        .then_some((i as usize, j as usize))
}

/// Cell sizes of a grid.
fn steps(g: &GridResult) -> (f64, f64) {
    let (x0, x1) = (g.cell(0, 0).x, g.cell(g.nx - 1, 0).x);
    let (y0, y1) = (g.cell(0, 0).y, g.cell(0, g.ny - 1).y);
    let dx = if g.nx > 1 {
        (x1 - x0) / (g.nx - 1) as f64
    } else {
        1.0
    };
    let dy = if g.ny > 1 {
        (y1 - y0) / (g.ny - 1) as f64
    } else {
        1.0
    };
    (dx, dy)
}

/// A grid study as a heat map with its colour legend; hovering a cell shows its case,
/// clicking returns it.
fn grid_plot(ui: &mut Ui, g: &GridResult, height: f32, m: &MachineSpec) -> Option<(usize, usize)> {
    let t_max = g
        .cells
        .iter()
        .filter_map(|c| c.result.settling_time)
        .fold(0.0, f64::max);
    // egui_plot's heat map puts its first row at `at` (the bottom): rows go up in y.
    let mut values = Vec::with_capacity(g.cells.len());
    for j in 0..g.ny {
        for i in 0..g.nx {
            values.push(outcome_value(&g.cell(i, j).result));
        }
    }
    let (x0, y0) = (g.cell(0, 0).x, g.cell(0, 0).y);
    let (dx, dy) = steps(g);
    let mut clicked = None;
    let mut hovered = None;
    let resp = plot_axes::with_ticks(Plot::new(format!("grid {}", g.x_name)))
        .height(height)
        .x_axis_label(g.x_name.clone())
        .y_axis_label(g.y_name.clone())
        .allow_drag(false)
        .show(ui, |p| {
            let hm = Heatmap::new(values, g.nx)
                .at(PlotPoint::new(x0 - dx / 2.0, y0 - dy / 2.0))
                .tile_size(dx as f32, dy as f32)
                .custom_mapping(Box::new(move |v| cell_colour(v, t_max)))
                .show_labels(false);
            p.heatmap(hm);
            if let Some(pt) = p.pointer_coordinate() {
                hovered = cell_at(g, pt.x, pt.y);
                if p.response().clicked() {
                    clicked = hovered;
                }
            }
        });
    if let Some((i, j)) = hovered {
        let c = g.cell(i, j);
        resp.response.on_hover_text_at_pointer(format!(
            "{} = {:.4}, {} = {:.4}\n{}\nmax |{}| = {:.3}, max |{}| = {:.3}\nclick to load this case",
            g.x_name,
            c.x,
            g.y_name,
            c.y,
            describe_case(&c.result),
            m.actuated().name,
            c.result.max_abs_qa,
            m.input.name,
            c.result.max_abs_input
        ));
    }
    legend_row(ui, t_max, m);
    ui.label(
        egui::RichText::new(format!(
            "converged: {:.1} % of {} cells; hover a cell for its case, click to load it into the live simulation",
            100.0 * g.converged_fraction(),
            g.cells.len()
        ))
        .small(),
    );
    clicked
}

/// Colours of the difference map: both, only the first, only the second, neither.
fn difference_colour(d: Difference) -> Color32 {
    let [first, second, ..] = crate::app::plots::RUN_COLOURS;
    match d {
        Difference::Both => Color32::from_rgb(70, 150, 90),
        Difference::OnlyFirst => first,
        Difference::OnlySecond => second,
        Difference::Neither => Color32::from_gray(70),
    }
}

/// The difference map of two grids: where both, one or neither converges.
fn difference_plot(ui: &mut Ui, c: &ComparedGrids, height: f32) -> Option<(usize, usize)> {
    let g = &c.grids[0];
    let code = |d: Difference| match d {
        Difference::Both => 0.0,
        Difference::OnlyFirst => 1.0,
        Difference::OnlySecond => 2.0,
        Difference::Neither => 3.0,
    };
    let mut values = Vec::with_capacity(g.cells.len());
    for j in 0..g.ny {
        for i in 0..g.nx {
            values.push(code(c.difference[j * g.nx + i]));
        }
    }
    let (x0, y0) = (g.cell(0, 0).x, g.cell(0, 0).y);
    let (dx, dy) = steps(g);
    let mut clicked = None;
    let mut hovered = None;
    let resp = plot_axes::with_ticks(Plot::new(format!("difference {}", g.x_name)))
        .height(height)
        .x_axis_label(g.x_name.clone())
        .y_axis_label(g.y_name.clone())
        .allow_drag(false)
        .show(ui, |p| {
            let hm = Heatmap::new(values, g.nx)
                .at(PlotPoint::new(x0 - dx / 2.0, y0 - dy / 2.0))
                .tile_size(dx as f32, dy as f32)
                .custom_mapping(Box::new(|v| {
                    difference_colour(match v.round() as i32 {
                        0 => Difference::Both,
                        1 => Difference::OnlyFirst,
                        2 => Difference::OnlySecond,
                        _ => Difference::Neither,
                    })
                }))
                .show_labels(false);
            p.heatmap(hm);
            if let Some(pt) = p.pointer_coordinate() {
                hovered = cell_at(g, pt.x, pt.y);
                if p.response().clicked() {
                    clicked = hovered;
                }
            }
        });
    let [a, b] = [&c.labels[0], &c.labels[1]];
    if let Some((i, j)) = hovered {
        let (p, q) = (c.grids[0].cell(i, j), c.grids[1].cell(i, j));
        resp.response.on_hover_text_at_pointer(format!(
            "{} = {:.4}, {} = {:.4}
{a}: {}
{b}: {}
click to load this case ({a})",
            g.x_name,
            p.x,
            g.y_name,
            p.y,
            describe_case(&p.result),
            describe_case(&q.result)
        ));
    }
    ui.horizontal_wrapped(|ui| {
        for (d, name) in [
            (Difference::Both, "both converge".to_string()),
            (Difference::OnlyFirst, format!("only {a}")),
            (Difference::OnlySecond, format!("only {b}")),
            (Difference::Neither, "neither".to_string()),
        ] {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 2.0, difference_colour(d));
            ui.label(egui::RichText::new(format!("{name} ({})", c.count(d))).small());
        }
    });
    ui.label(
        egui::RichText::new(format!(
            "{a} converges in {:.1} %, {b} in {:.1} % of {} cells; hover a cell for both cases",
            100.0 * c.grids[0].converged_fraction(),
            100.0 * c.grids[1].converged_fraction(),
            g.cells.len()
        ))
        .small(),
    );
    clicked
}

#[cfg(not(target_arch = "wasm32"))]
/// Render a result's plot into a PNG (offscreen wgpu).
pub fn plot_png(
    result: &AnalysisResult,
    m: &'static MachineSpec,
    (width, height): (u32, u32),
) -> anyhow::Result<Vec<u8>> {
    let r = result.clone();
    let image = crate::render::render_ui((width, height), move |ui| {
        let h = ui.available_height() - 60.0;
        r.plot(ui, h, m);
    })?;
    crate::render::png(&image)
}

#[cfg(not(target_arch = "wasm32"))]
/// Write `results.csv`, `plot.png` and `summary.json` into `dir`, all or nothing.
pub fn write_result(
    result: &AnalysisResult,
    m: &'static MachineSpec,
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    let png = plot_png(result, m, (900, 640))?;
    let mut summary = serde_json::to_vec_pretty(&result.summary(m))?;
    summary.push(b'\n');
    let mut set = ResultSet::new(dir)?;
    set.write("results.csv", &result.csv(m))?;
    set.write("plot.png", &png)?;
    set.write("summary.json", &summary)?;
    if let AnalysisResult::Contraction(c) = result {
        set.write("directions.csv", &directions_csv(c, m))?;
    }
    set.commit()
}

/// Every direction of a contraction test: where it started on its ellipse and how its
/// closed loop ended (`completed`, or the failure and its reason; `psi` is then `inf`).
pub fn directions_csv(c: &ContractionResult, m: &MachineSpec) -> Vec<u8> {
    let mut s = String::new();
    let dirs: Vec<String> = m.eta_names().iter().map(|n| format!("d_{n}")).collect();
    let _ = writeln!(s, "r,direction,{},psi,outcome", dirs.join(","));
    for d in &c.samples {
        let _ = write!(s, "{},{}", d.r, d.index);
        for v in &d.direction[..c.n_eta] {
            let _ = write!(s, ",{v}");
        }
        let _ = writeln!(s, ",{},{}", d.psi, csv_text(&d.outcome));
    }
    s.into_bytes()
}

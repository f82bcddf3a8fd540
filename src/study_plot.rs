//! Study results drawn with egui_plot: the Analysis tab's plots and the `plot.png` of
//! `pendulab analyze` (offscreen). The data, its files and summaries are the lab's
//! ([`pendulab_lab::study`]).

use crate::plot_axes;
use egui::{Color32, Ui};
use egui_plot::{Heatmap, Legend, Line, LineStyle, Plot, PlotPoint, PlotPoints, Points};
use pendulab_core::analysis::{Difference, GridResult};
use pendulab_core::machine::MachineSpec;
use pendulab_lab::study::{
    describe_case, outcome_value, AnalysisResult, ComparedGrids, NOT_A_PROOF,
};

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

/// Draw the result; returns the grid cell `(i, j)` the user clicked, if any.
pub fn plot(
    result: &AnalysisResult,
    ui: &mut Ui,
    height: f32,
    m: &MachineSpec,
) -> Option<(usize, usize)> {
    let mut clicked = None;
    match result {
        AnalysisResult::Contraction(c) => {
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
        AnalysisResult::ReturnMap(points) => {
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
        AnalysisResult::Basin(g) | AnalysisResult::Robustness(g) => {
            clicked = grid_plot(ui, g, height, m);
        }
        AnalysisResult::Compared(c) => {
            clicked = difference_plot(ui, c, height);
        }
        AnalysisResult::MonteCarlo(names, samples) => {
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
        AnalysisResult::Disturbance(d) => {
            plot_axes::with_ticks(Plot::new("disturbance"))
                .height(height)
                .legend(Legend::default())
                .x_axis_label("impulse time after t_k (s)")
                .y_axis_label("largest recovered impulse (N m)")
                .include_y(0.0)
                .show(ui, |p| {
                    let pts: Vec<[f64; 2]> = d.iter().map(|x| [x.phase, x.max_recovered]).collect();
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
    let [first, second, ..] = crate::palette::RUN_COLOURS;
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
        plot(&r, ui, h, m);
    })?;
    crate::render::png(&image)
}

#[cfg(not(target_arch = "wasm32"))]
/// Write a study's files (`results.csv`, `summary.json`, `directions.csv` of a
/// contraction test) and `plot.png` into `dir`, all or nothing.
pub fn write_result(
    result: &AnalysisResult,
    m: &'static MachineSpec,
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    let png = plot_png(result, m, (900, 640))?;
    pendulab_lab::study::write_files(result, m, dir, &[("plot.png", png)])
}

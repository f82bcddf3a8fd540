//! Analysis results as data files, summaries and plots: shared by the app's Analysis tab
//! and `pendulab analyze`.

use egui::{Color32, Ui};
use egui_plot::{Heatmap, Legend, Line, LineStyle, Plot, PlotPoint, PlotPoints, Points};
use pendulab_core::analysis::{
    ContractionResult, DisturbanceMargin, GridResult, Outcome, ReturnPoint, Sample,
};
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
}

fn opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or(String::new(), |x| x.to_string())
}

/// CSV columns of one closed-loop case.
const CASE_HEADER: &str =
    "outcome,settling_time,contraction_rate,max_abs_s,max_abs_force,final_error";

/// The [`CASE_HEADER`] fields of a case.
fn case_fields(r: &pendulab_core::analysis::CaseResult) -> String {
    format!(
        "{},{},{},{},{},{}",
        r.outcome.name(),
        opt(r.settling_time),
        opt(r.contraction_rate),
        r.max_abs_s,
        r.max_abs_force,
        opt(Some(r.final_error))
    )
}

fn outcome_value(c: &pendulab_core::analysis::CaseResult) -> f64 {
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

impl AnalysisResult {
    /// The study's name as on the command line.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Contraction(_) => "contraction",
            Self::ReturnMap(_) => "return-map",
            Self::Basin(_) => "basin",
            Self::Robustness(_) | Self::MonteCarlo(..) => "robustness",
            Self::Disturbance(_) => "disturbance",
        }
    }

    /// The results as CSV.
    pub fn csv(&self) -> Vec<u8> {
        let mut s = String::new();
        match self {
            Self::Contraction(c) => {
                s.push_str("r,psi,ratio,worst_angle\n");
                for row in &c.rows {
                    let _ = writeln!(
                        s,
                        "{},{},{},{}",
                        row.r,
                        opt(row.psi),
                        opt(row.ratio()),
                        row.worst_angle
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
                let _ = writeln!(s, "i,j,{x},{y},{CASE_HEADER}");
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
                let _ = writeln!(s, "sample,{},{CASE_HEADER}", cols.join(","));
                for (k, smp) in samples.iter().enumerate() {
                    let e: Vec<String> = smp.errors.iter().map(|v| v.to_string()).collect();
                    let _ = writeln!(s, "{k},{},{}", e.join(","), case_fields(&smp.result));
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

    /// The key figures.
    pub fn summary(&self) -> serde_json::Value {
        let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
        match self {
            Self::Contraction(c) => json!({
                "analysis": "contraction",
                "k0": c.k0,
                "mu": finite(c.mu),
                "rho": finite(c.rho),
                "radii": c.rows.len(),
                "r_max": c.rows.last().map(|r| r.r),
                "note": NOT_A_PROOF,
            }),
            Self::ReturnMap(points) => {
                let worst = points
                    .iter()
                    .filter(|p| p.now > 1e-12)
                    .map(|p| p.next / p.now)
                    .fold(0.0, f64::max);
                json!({ "analysis": "return-map", "points": points.len(), "max_ratio": worst, "note": "one trajectory's own section; a ratio below 1 at each step means it contracted" })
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
            Self::Disturbance(m) => {
                let margins: Vec<f64> = m.iter().map(|x| x.max_recovered).collect();
                json!({
                    "analysis": "disturbance",
                    "phases": m.iter().map(|x| x.phase).collect::<Vec<_>>(),
                    "max_recovered": margins,
                    "min_margin": margins.iter().copied().fold(f64::INFINITY, f64::min),
                    "note": "largest impulse (N m) recovered from, with every smaller one on the grid",
                })
            }
        }
    }

    /// Draw the result; returns the grid cell `(i, j)` the user clicked, if any.
    pub fn plot(&self, ui: &mut Ui, height: f32) -> Option<(usize, usize)> {
        let mut clicked = None;
        match self {
            Self::Contraction(c) => {
                let pts = |f: &dyn Fn(&pendulab_core::analysis::ContractionRow) -> Option<f64>| -> Vec<[f64; 2]> {
                    c.rows.iter().filter_map(|r| f(r).filter(|v| v.is_finite()).map(|v| [r.r, v])).collect()
                };
                let r_max = c.rows.last().map_or(1.0, |r| r.r);
                Plot::new("contraction")
                    .height(height)
                    .legend(Legend::default())
                    .x_axis_label("r = ||eta - eta_f||^2_Q")
                    .y_axis_label("Psi(r)")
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
                                PlotPoints::from(pts(&|r| r.psi)),
                            )
                            .color(Color32::from_rgb(240, 150, 40)),
                        );
                        p.points(
                            Points::new("samples", PlotPoints::from(pts(&|r| r.psi)))
                                .radius(2.5)
                                .color(Color32::from_rgb(240, 150, 40)),
                        );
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
                let m = points.iter().map(|p| p.now.max(p.next)).fold(0.0, f64::max);
                Plot::new("return map")
                    .height(height)
                    .legend(Legend::default())
                    .data_aspect(1.0)
                    .x_axis_label("|eta(t_k) - eta_f|_Q")
                    .y_axis_label("|eta(t_k+1) - eta_f|_Q")
                    .show(ui, |p| {
                        p.line(
                            Line::new("bisector", PlotPoints::from(vec![[0.0, 0.0], [m, m]]))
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
                clicked = grid_plot(ui, g, height);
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
                Plot::new("monte carlo")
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
                legend_row(ui, t_max);
            }
            Self::Disturbance(m) => {
                Plot::new("disturbance")
                    .height(height)
                    .legend(Legend::default())
                    .x_axis_label("impulse time after t_k (s)")
                    .y_axis_label("largest recovered impulse (N m)")
                    .show(ui, |p| {
                        let pts: Vec<[f64; 2]> =
                            m.iter().map(|x| [x.phase, x.max_recovered]).collect();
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

fn legend_row(ui: &mut Ui, t_max: f64) {
    ui.horizontal_wrapped(|ui| {
        for (v, name) in [
            (0.0, "converged fast".to_string()),
            (t_max, format!("converged in {t_max:.1} s")),
            (-1.0, "not converged".into()),
            (-2.0, "hit slide limit".into()),
            (-3.0, "fell".into()),
            (-4.0, "diverged".into()),
        ] {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 2.0, cell_colour(v, t_max));
            ui.label(egui::RichText::new(name).small());
        }
    });
}

/// A grid study as a heat map with its colour legend; returns the clicked cell.
fn grid_plot(ui: &mut Ui, g: &GridResult, height: f32) -> Option<(usize, usize)> {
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
    let mut clicked = None;
    let resp = Plot::new(format!("grid {}", g.x_name))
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
            if p.response().clicked() {
                if let Some(pt) = p.pointer_coordinate() {
                    let i = ((pt.x - x0) / dx).round();
                    let j = ((pt.y - y0) / dy).round();
                    if i >= 0.0 && j >= 0.0 && (i as usize) < g.nx && (j as usize) < g.ny {
                        clicked = Some((i as usize, j as usize));
                    }
                }
            }
        });
    let _ = resp;
    legend_row(ui, t_max);
    ui.label(
        egui::RichText::new(format!(
            "converged: {:.1} % of {} cells; click a cell to load it into the live simulation",
            100.0 * g.converged_fraction(),
            g.cells.len()
        ))
        .small(),
    );
    clicked
}

/// Render a result's plot into a PNG (offscreen wgpu).
pub fn plot_png(result: &AnalysisResult, width: u32, height: u32) -> anyhow::Result<Vec<u8>> {
    crate::screenshot::ensure_adapter()?;
    let r = result.clone();
    let mut harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_ui(move |ui| {
            egui::CentralPanel::default().show(ui, |ui| {
                let h = ui.available_height() - 60.0;
                r.plot(ui, h);
            });
        });
    harness.run_steps(3);
    let img = harness
        .render()
        .map_err(|e| anyhow::anyhow!("rendering the plot failed: {e}"))?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
    Ok(png)
}

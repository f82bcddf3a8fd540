//! Study results as data files and summaries: shared by the app's Analysis tab,
//! `pendulab analyze` and Python, on every machine (columns named from its
//! description). The app draws them (`study_plot` in the app's crate).

#[cfg(not(target_arch = "wasm32"))]
use crate::output::ResultSet;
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

/// A case as one number: its settling time when it converged, else a negative code
/// of its failure (-1 not converged, -2 a limit, -3 fell, -4 diverged).
pub fn outcome_value(c: &CaseResult) -> f64 {
    // Converged cells carry their settling time; failures negative codes.
    match c.outcome {
        Outcome::Converged => c.settling_time.unwrap_or(0.0),
        Outcome::NotConverged => -1.0,
        Outcome::HitLimit => -2.0,
        Outcome::Fell => -3.0,
        Outcome::Diverged => -4.0,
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

#[cfg(not(target_arch = "wasm32"))]
/// Write a study's files (`results.csv`, `summary.json`, and `directions.csv` of a
/// contraction test) with `extra` ones (a front end's `plot.png`) into `dir`, all or
/// nothing.
pub fn write_files(
    result: &AnalysisResult,
    m: &MachineSpec,
    dir: &std::path::Path,
    extra: &[(&str, Vec<u8>)],
) -> anyhow::Result<()> {
    let mut summary = serde_json::to_vec_pretty(&result.summary(m))?;
    summary.push(b'\n');
    let mut set = ResultSet::new(dir)?;
    set.write("results.csv", &result.csv(m))?;
    for (name, bytes) in extra {
        set.write(name, bytes)?;
    }
    set.write("summary.json", &summary)?;
    if let AnalysisResult::Contraction(c) = result {
        set.write("directions.csv", &directions_csv(c, m))?;
    }
    set.commit()
}

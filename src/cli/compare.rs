//! `pendulab compare`: the preset's controller and each `--with` variant on the same
//! machine, from the same state, with the same disturbances; one subfolder of run files
//! per controller, `comparison.csv` (one row each) and `plot.png` (the first unactuated
//! angle and the input of all of them, overlaid), committed as one set.

use super::run::progress_bar;
use super::{PresetArgs, RunOutput};
use anyhow::Result;
use clap::Args;
use pendulab_core::control::wrap_angle;
use pendulab_core::machine::MachineSpec;
use pendulab_core::preset::{split_list, variant_label, Preset};
use pendulab_core::simulation::{RecordSink, SectionPoint, Summary, TrajectorySample};
use pendulab_lab::input::{escape, shown, BadInput};
use pendulab_lab::output::run_files::Row;
use pendulab_lab::output::{OutputOptions, ResultSet};
use pendulab_lab::run::simulate_files;

/// Arguments of `pendulab compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// A variant to run beside the preset's own controller: overrides of `controller.*`
    /// or `model.*`, comma-separated, e.g. `--with controller.kind=lqr`. Repeat for more.
    #[arg(long = "with", value_name = "KEY=VALUE[,KEY=VALUE]", required = true)]
    pub with: Vec<String>,
    #[command(flatten)]
    pub output: RunOutput,
}

/// A few thousand points of the first unactuated angle and the input, for the plot.
#[derive(Default)]
pub struct Trace {
    every: u64,
    seen: u64,
    /// `(t, angle, input)`.
    pub points: Vec<[f64; 3]>,
}

impl Trace {
    /// A trace keeping about 4000 of `steps` samples.
    pub fn new(steps: u64) -> Self {
        Self {
            every: (steps / 4000).max(1),
            ..Self::default()
        }
    }
}

impl RecordSink for Trace {
    fn sample(&mut self, s: &TrajectorySample) {
        if self.seen % self.every == 0 {
            self.points.push([s.t, s.state[2], s.input]);
        }
        self.seen += 1;
    }
    fn section(&mut self, _: &SectionPoint) {}
}

/// One controller of a comparison.
pub struct Entry {
    /// Its subfolder and label.
    pub label: String,
    /// The overrides that make it (empty for the preset's own).
    pub with: Vec<String>,
    /// Its preset.
    pub preset: Preset,
}

/// Most characters of a variant's folder name (file systems allow 255 bytes; a
/// `-2` suffix and the files' names must still fit).
const MAX_FOLDER_NAME: usize = 120;

/// A file-name-safe label.
fn folder_name(label: &str) -> String {
    let s: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '-'
            }
        })
        .collect();
    let s = s.trim_matches('-').to_string();
    if s.is_empty() {
        "variant".into()
    } else {
        s
    }
}

/// The preset's own controller and each variant, with unique labels; a variant that
/// cannot be is refused naming its field.
pub fn entries(base: &Preset, with: &[String]) -> Result<Vec<Entry>> {
    let mut out = vec![Entry {
        label: base.controller.kind.name().to_string(),
        with: Vec::new(),
        preset: base.clone(),
    }];
    for spec in with {
        let overrides = split_list(spec);
        if overrides.is_empty() {
            return Err(BadInput(format!(
                "--with {}: give KEY=VALUE overrides, e.g. --with controller.kind=lqr",
                shown(spec)
            ))
            .into());
        }
        let preset = base
            .variant(&overrides)
            .map_err(|e| BadInput(format!("--with {}: {e}", shown(spec))))?;
        let label = variant_label(&overrides);
        let n = folder_name(&label).len();
        if n > MAX_FOLDER_NAME {
            return Err(BadInput(format!(
                "--with {}: its folder name would be {n} characters, at most {MAX_FOLDER_NAME}; write the values shorter",
                shown(spec)
            ))
            .into());
        }
        out.push(Entry {
            label,
            with: overrides,
            preset,
        });
    }
    // Unique folder names: a second `lqr` is `lqr-2`.
    let mut seen: Vec<String> = Vec::new();
    for e in &mut out {
        let stem = folder_name(&e.label);
        let mut name = stem.clone();
        let mut k = 2;
        while seen.contains(&name) {
            name = format!("{stem}-{k}");
            k += 1;
        }
        seen.push(name.clone());
        e.label = name;
    }
    Ok(out)
}

/// The header of `comparison.csv`.
pub fn comparison_header(m: &MachineSpec) -> String {
    format!(
        "controller,with,status,converged,settling_time,max_abs_{},max_abs_{},input_energy,decision_us_median,catch_at",
        m.actuated().name,
        m.input.name
    )
}

/// A CSV field, quoted when it holds a comma or a quote.
fn field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A number as the result files write it (shortest round trip; empty when absent).
fn num(v: Option<f64>) -> String {
    let mut row = Row::default();
    if let Some(v) = v {
        row.float(v);
    }
    String::from_utf8_lossy(row.bytes()).into_owned()
}

/// One row of `comparison.csv`.
pub fn comparison_row(e: &Entry, s: &Summary, no_timing: bool) -> String {
    let median = if no_timing { 0.0 } else { s.decision_us_median };
    format!(
        "{},{},{},{},{},{},{},{},{},{}\n",
        field(&e.label),
        field(&e.with.join(",")),
        s.status,
        s.converged,
        num(s.settling_time),
        num(Some(s.peaks.actuated)),
        num(Some(s.peaks.input)),
        num(Some(s.input_energy)),
        num(Some(median)),
        num(s.catch_at)
    )
}

/// The overlay plot of every controller's first unactuated angle and input.
fn plot_png(
    m: &'static MachineSpec,
    runs: Vec<(String, Vec<[f64; 3]>)>,
    wrap: bool,
) -> Result<Vec<u8>> {
    use egui_plot::{Legend, Line, Plot, PlotPoints};
    let coord = &m.unactuated()[0];
    let img = crate::render::render_ui((1000, 700), move |ui| {
        let colours = crate::palette::RUN_COLOURS;
        let h = (ui.available_height() - 30.0) / 2.0;
        let angle = if wrap {
            format!("{} wrapped into (-pi, pi] ({})", coord.name, coord.unit())
        } else {
            format!("{} ({})", coord.name, coord.unit())
        };
        ui.label(&angle);
        crate::plot_axes::with_ticks(Plot::new("angle"))
            .height(h)
            .legend(Legend::default())
            .x_axis_label("t (s)")
            .show(ui, |p| {
                for (i, (label, pts)) in runs.iter().enumerate() {
                    let line: Vec<[f64; 2]> = pts
                        .iter()
                        .map(|q| [q[0], if wrap { wrap_angle(q[1]) } else { q[1] }])
                        .collect();
                    // A wrapped angle jumps by a turn: each piece is drawn apart, under
                    // one legend entry.
                    let mut start = 0;
                    for k in 1..=line.len() {
                        if k == line.len()
                            || (line[k][1] - line[k - 1][1]).abs() > std::f64::consts::PI
                        {
                            let name = if start == 0 {
                                label.clone()
                            } else {
                                String::new()
                            };
                            p.line(
                                Line::new(name, PlotPoints::from(line[start..k].to_vec()))
                                    .color(colours[i % colours.len()]),
                            );
                            start = k;
                        }
                    }
                }
            });
        ui.label(format!("{} ({})", m.input.symbol, m.input.unit));
        crate::plot_axes::with_ticks(Plot::new("input"))
            .height(h)
            .legend(Legend::default())
            .x_axis_label("t (s)")
            .show(ui, |p| {
                for (i, (label, pts)) in runs.iter().enumerate() {
                    let line: Vec<[f64; 2]> = pts.iter().map(|q| [q[0], q[2]]).collect();
                    p.line(
                        Line::new(label.clone(), PlotPoints::from(line))
                            .color(colours[i % colours.len()]),
                    );
                }
            });
    })?;
    crate::render::png(&img)
}

/// `pendulab compare`.
pub fn run(args: CompareArgs) -> Result<()> {
    let extra = args.output.sets()?;
    let base = args.preset.load(&extra)?;
    let list = entries(&base, &args.with)?;
    let m = base.machine;
    let opts = OutputOptions {
        no_timing: args.output.no_timing,
        every: 1,
    };
    let steps = (base.simulation.duration / base.simulation.dt).round() as u64;
    let mut set = ResultSet::new(&args.output.out)?;
    let mut table = comparison_header(m);
    table.push('\n');
    let mut traces = Vec::new();
    let mut wrap = false;
    let bar = progress_bar();
    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    let n = list.len() as f64;
    for (i, e) in list.iter().enumerate() {
        let mut trace = Trace::new(steps);
        let summary = simulate_files(&mut set, &e.label, &e.preset, opts, &mut trace, |f| {
            bar.set_position(((i as f64 + f) / n * 1000.0) as u64);
            true
        })?;
        wrap |= !e.preset.limits().angles_bounded;
        table.push_str(&comparison_row(e, &summary, args.output.no_timing));
        eprintln!(
            "{}: {}, converged: {}, max |{}| {:.4}, energy {:.4}",
            escape(&e.label),
            summary.status,
            summary.converged,
            m.input.symbol,
            summary.peaks.input,
            summary.input_energy
        );
        traces.push((e.label.clone(), trace.points));
    }
    bar.finish_and_clear();
    set.write("comparison.csv", table.as_bytes())?;
    set.write("plot.png", &plot_png(m, traces, wrap)?)?;
    set.commit()?;
    eprintln!(
        "compared {} controllers on {}; wrote {}",
        list.len(),
        escape(&base.name),
        args.output.out.display()
    );
    Ok(())
}

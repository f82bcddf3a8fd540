//! A run's files: `trajectory.csv` and `section.csv` streamed to their temporary files
//! while the simulation goes, then `summary.json`, all in one result set (the caller
//! commits it). `pendulab run`, `pendulab compare` and Python write runs through here.

use crate::output::run_files::CsvSink;
use crate::output::{summary_json, OutputOptions, ResultSet};
use anyhow::Result;
use pendulab_core::preset::Preset;
use pendulab_core::simulation::{RecordSink, SectionPoint, Summary, TrajectorySample};

/// Two sinks fed the same records.
pub struct Tee<'a, A: RecordSink + ?Sized, B: RecordSink + ?Sized>(pub &'a mut A, pub &'a mut B);

impl<A: RecordSink + ?Sized, B: RecordSink + ?Sized> RecordSink for Tee<'_, A, B> {
    fn wants_trajectory(&self) -> bool {
        self.0.wants_trajectory() || self.1.wants_trajectory()
    }
    fn sample(&mut self, s: &TrajectorySample) {
        if self.0.wants_trajectory() {
            self.0.sample(s);
        }
        if self.1.wants_trajectory() {
            self.1.sample(s);
        }
    }
    fn section(&mut self, p: &SectionPoint) {
        self.0.section(p);
        self.1.section(p);
    }
    fn seen(&mut self, s: &pendulab_core::sensing::Seen) {
        if self.0.wants_trajectory() {
            self.0.seen(s);
        }
        if self.1.wants_trajectory() {
            self.1.seen(s);
        }
    }
}

/// Simulate `preset` into `prefix/trajectory.csv`, `prefix/section.csv` (streamed) and
/// `prefix/summary.json` of `set` (not committed), handing the records to `also` too.
pub fn simulate_files(
    set: &mut ResultSet,
    prefix: &str,
    preset: &Preset,
    opts: OutputOptions,
    also: &mut dyn RecordSink,
    progress: impl FnMut(f64) -> bool,
) -> Result<Summary> {
    simulate_files_with(set, prefix, preset, None, opts, also, progress)
}

/// [`simulate_files`] with `controller` in place of the preset's (a Python controller:
/// the plant, limits, disturbances and section stay the preset's).
pub fn simulate_files_with(
    set: &mut ResultSet,
    prefix: &str,
    preset: &Preset,
    controller: Option<pendulab_core::Controller>,
    opts: OutputOptions,
    also: &mut dyn RecordSink,
    progress: impl FnMut(f64) -> bool,
) -> Result<Summary> {
    let setup = |sim: &mut pendulab_core::Simulation| {
        if let Some(c) = controller {
            sim.controller = c;
        }
    };
    simulate_files_custom(
        set,
        prefix,
        preset,
        setup,
        |_| Ok(Vec::new()),
        opts,
        also,
        progress,
    )
}

/// [`simulate_files`] with `setup` applied to the simulation before it runs (another
/// controller, a board's) and the fields `more` gives after it appended to
/// `summary.json`; an error from `more` leaves the set uncommitted.
#[allow(clippy::too_many_arguments)]
pub fn simulate_files_custom(
    set: &mut ResultSet,
    prefix: &str,
    preset: &Preset,
    setup: impl FnOnce(&mut pendulab_core::Simulation),
    more: impl FnOnce(&pendulab_core::Simulation) -> Result<Vec<(String, serde_json::Value)>>,
    opts: OutputOptions,
    also: &mut dyn RecordSink,
    progress: impl FnMut(f64) -> bool,
) -> Result<Summary> {
    let m = preset.machine;
    let np = preset.output_params();
    let name = |f: &str| {
        if prefix.is_empty() {
            f.to_string()
        } else {
            format!("{prefix}/{f}")
        }
    };
    let files = (
        set.create(&name("trajectory.csv"))?,
        set.create(&name("section.csv"))?,
    );
    let paths = [
        set.path(&name("trajectory.csv")),
        set.path(&name("section.csv")),
    ];
    let layout = crate::records::TrajectoryLayout::of(preset);
    let mut sink = CsvSink::new(m, layout, np, opts, files, paths);
    let mut sim = preset.build();
    setup(&mut sim);
    sim.run_to_end(&mut Tee(&mut sink, also), progress);
    sink.finish()?;
    let summary = Summary::new(&sim, preset.simulation.tolerance);
    let extra = more(&sim)?;
    set.write(
        &name("summary.json"),
        &crate::records::summary_json_with(
            &summary,
            m,
            &preset.name,
            &preset.target_warnings(),
            opts,
            extra,
        ),
    )?;
    Ok(summary)
}

/// A run's trajectory as columns under `trajectory.csv`'s names, every `every`-th plant
/// step as the file keeps them, filled in place: nothing else holds the samples (Python
/// hands each column to numpy as it is).
#[derive(Clone, Debug, Default)]
pub struct Columns {
    /// Keep every `every`-th plant step (the first included).
    pub every: u64,
    seen: u64,
    n_state: usize,
    /// Time (s).
    pub t: Vec<f64>,
    /// The state's entries, CSV order.
    pub state: Vec<Vec<f64>>,
    /// The input.
    pub input: Vec<f64>,
    /// The tracked reference for `q_a`.
    pub reference: Vec<f64>,
    /// The external torque on the first unactuated joint.
    pub push: Vec<f64>,
    /// The columns past the machine's (measured, estimate, command), named by
    /// `layout`.
    pub extra: Vec<Vec<f64>>,
    /// The file's columns (`None`: the machine's only).
    pub layout: Option<crate::records::TrajectoryLayout>,
}

impl Columns {
    /// Columns for `n_state` state entries with room for `rows` rows (reserved exactly:
    /// a run's columns take their own size and no more).
    pub fn with_capacity(n_state: usize, rows: usize, every: u64) -> Self {
        let col = || Vec::with_capacity(rows);
        Self {
            every: every.max(1),
            seen: 0,
            n_state,
            t: col(),
            state: (0..n_state).map(|_| col()).collect(),
            input: col(),
            reference: col(),
            push: col(),
            extra: Vec::new(),
            layout: None,
        }
    }

    /// Columns of `layout` with room for `rows` rows.
    pub fn for_layout(layout: crate::records::TrajectoryLayout, rows: usize, every: u64) -> Self {
        let mut c = Self::with_capacity(layout.n_state, rows, every);
        let extra = layout.names().len() - (layout.n_state + 4);
        c.extra = (0..extra).map(|_| Vec::with_capacity(rows)).collect();
        c.layout = Some(layout);
        c
    }

    /// The names of the columns past the machine's.
    pub fn extra_names(&self) -> &[String] {
        self.layout
            .as_ref()
            .map_or(&[], |l| &l.names()[l.n_state + 4..])
    }

    /// Rows kept.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// No row kept?
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Row `i` as the sample it was.
    pub fn row(&self, i: usize) -> TrajectorySample {
        let mut state = pendulab_core::State::zeros();
        for (j, c) in self.state.iter().enumerate() {
            state[j] = c[i];
        }
        TrajectorySample {
            t: self.t[i],
            state,
            input: self.input[i],
            reference: self.reference[i],
            push: self.push[i],
        }
    }

    /// `trajectory.csv` of these rows, byte for byte the file `pendulab run` writes.
    pub fn csv(&self, m: &pendulab_core::machine::MachineSpec) -> Vec<u8> {
        let mut row = crate::records::Row::default();
        let header = match &self.layout {
            Some(l) => l.header(),
            None => crate::records::trajectory_header(m),
        };
        let mut out = header.into_bytes();
        out.push(b'\n');
        out.reserve(self.len() * 16 * (self.n_state + 4 + self.extra.len()));
        for i in 0..self.len() {
            row.clear();
            crate::records::trajectory_row(&mut row, &self.row(i), self.n_state);
            if !self.extra.is_empty() {
                // The row's newline goes after the extra columns.
                row.unend();
                for c in &self.extra {
                    row.sep();
                    row.float(c[i]);
                }
                row.end();
            }
            out.extend_from_slice(row.bytes());
        }
        out
    }
}

impl RecordSink for Columns {
    fn wants_trajectory(&self) -> bool {
        true
    }

    fn sample(&mut self, s: &TrajectorySample) {
        let keep = self.seen % self.every == 0;
        self.seen += 1;
        if keep {
            self.t.push(s.t);
            for (j, c) in self.state.iter_mut().enumerate() {
                c.push(s.state[j]);
            }
            self.input.push(s.input);
            self.reference.push(s.reference);
            self.push.push(s.push);
        }
    }

    fn seen(&mut self, seen: &pendulab_core::sensing::Seen) {
        // The sample it belongs to was just counted.
        if (self.seen - 1) % self.every == 0 {
            if let Some(l) = &self.layout {
                for (c, v) in self.extra.iter_mut().zip(l.extra_values(seen)) {
                    c.push(v);
                }
            }
        }
    }

    fn section(&mut self, _: &SectionPoint) {}
}

/// The rows a run of `preset` keeps at every `every`-th plant step, and the bytes of
/// their numpy columns (`t`, the state, input, reference, push and any measured,
/// estimate and command columns: 8 bytes each).
pub fn trajectory_size(preset: &Preset, every: u64) -> (u64, u64) {
    let steps = (preset.simulation.duration / preset.simulation.dt)
        .round()
        .max(0.0) as u64;
    let rows = steps / every.max(1) + 1;
    let columns = crate::records::TrajectoryLayout::of(preset).names().len() as u64;
    (rows, rows.saturating_mul(columns).saturating_mul(8))
}

/// A run of `preset` (with `controller` in place of its own) into memory: the
/// trajectory into `columns`, and `section.csv` and `summary.json` as bytes; `progress`
/// as [`Simulation::run_to_end`] calls it (false stops the run: `None`).
pub fn run_to_memory(
    preset: &Preset,
    controller: Option<pendulab_core::Controller>,
    opts: OutputOptions,
    columns: &mut Columns,
    mut progress: impl FnMut(f64) -> bool,
) -> Option<(Summary, Vec<u8>, Vec<u8>)> {
    use crate::records::{section_header, section_row, Row};
    let m = preset.machine;
    let mut sim = preset.build();
    if let Some(c) = controller {
        sim.controller = c;
    }
    let mut points = pendulab_core::Records::default();
    let mut stopped = false;
    sim.run_to_end(&mut Tee(columns, &mut SectionOnly(&mut points)), |f| {
        stopped = !progress(f);
        !stopped
    });
    if stopped {
        return None;
    }
    let np = preset.output_params();
    let mut section = section_header(m, np).into_bytes();
    section.push(b'\n');
    let mut row = Row::default();
    for p in &points.section {
        row.clear();
        section_row(&mut row, p, 2 * m.dof(), np, opts.no_timing);
        section.extend_from_slice(row.bytes());
    }
    let summary = Summary::new(&sim, preset.simulation.tolerance);
    let json = summary_json(&summary, m, &preset.name, &preset.target_warnings(), opts);
    Some((summary, section, json))
}

/// The section points of a run, and no trajectory.
struct SectionOnly<'a>(&'a mut pendulab_core::Records);

impl RecordSink for SectionOnly<'_> {
    fn wants_trajectory(&self) -> bool {
        false
    }
    fn sample(&mut self, _: &TrajectorySample) {}
    fn section(&mut self, p: &SectionPoint) {
        self.0.section.push(*p);
    }
}

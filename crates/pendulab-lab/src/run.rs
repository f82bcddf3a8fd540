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
    let mut sink = CsvSink::new(m, np, opts, files, paths);
    let mut sim = preset.build();
    if let Some(c) = controller {
        sim.controller = c;
    }
    sim.run_to_end(&mut Tee(&mut sink, also), progress);
    sink.finish()?;
    let summary = Summary::new(&sim, preset.simulation.tolerance);
    set.write(
        &name("summary.json"),
        &summary_json(&summary, m, &preset.name, &preset.target_warnings(), opts),
    )?;
    Ok(summary)
}

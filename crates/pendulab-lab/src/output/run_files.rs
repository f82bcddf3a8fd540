//! The files of a run: `trajectory.csv` and `section.csv` streamed to their temporary
//! files while the simulation goes (formatted on a second thread with the shortest
//! round-trip float formatter), and `summary.json`. Memory does not grow with the run:
//! samples travel in a few recycled chunks.

use crate::input::IoFailure;
pub use crate::records::*;
use anyhow::Result;
use pendulab_core::machine::MachineSpec;
use pendulab_core::sensing::Seen;
use pendulab_core::simulation::{RecordSink, SectionPoint, TrajectorySample};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

/// Samples per chunk sent to the writer thread.
const CHUNK: usize = 4096;
/// Chunks in flight: memory stays at a few hundred kilobytes whatever the run's length.
const IN_FLIGHT: usize = 4;

enum Msg {
    Samples(Vec<TrajectorySample>, Vec<Seen>),
    Section(Vec<SectionPoint>),
}

/// A [`RecordSink`] that streams `trajectory.csv` and `section.csv` to files.
pub struct CsvSink {
    /// Samples sent to the writer and not yet written.
    in_flight: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    /// The most samples held at once (buffered and in flight).
    peak_held: usize,
    tx: Option<SyncSender<Msg>>,
    back: Receiver<Vec<TrajectorySample>>,
    samples: Vec<TrajectorySample>,
    /// What was seen at each buffered sample (with sensing set; else empty).
    seen_buf: Vec<Seen>,
    section: Vec<SectionPoint>,
    every: u64,
    seen: u64,
    writer: Option<JoinHandle<std::io::Result<()>>>,
    paths: [PathBuf; 2],
}

impl CsvSink {
    /// Stream into `trajectory` and `section` (temporary files of a result set).
    pub fn new(
        m: &'static MachineSpec,
        layout: TrajectoryLayout,
        n_params: usize,
        opts: OutputOptions,
        (trajectory, section): (File, File),
        paths: [PathBuf; 2],
    ) -> Self {
        let (tx, rx) = mpsc::sync_channel::<Msg>(IN_FLIGHT);
        let (back_tx, back) = mpsc::sync_channel::<Vec<TrajectorySample>>(IN_FLIGHT + 1);
        let n_state = 2 * m.dof();
        let (th, sh) = (layout.header(), section_header(m, n_params));
        let in_flight = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let written = in_flight.clone();
        let writer = std::thread::Builder::new()
            .name("pendulab-csv".into())
            .spawn(move || -> std::io::Result<()> {
                let mut t = BufWriter::with_capacity(1 << 16, trajectory);
                let mut s = BufWriter::with_capacity(1 << 14, section);
                writeln!(t, "{th}")?;
                writeln!(s, "{sh}")?;
                let mut row = Row::default();
                for msg in rx {
                    row.clear();
                    match msg {
                        Msg::Samples(mut chunk, seen) => {
                            for (i, x) in chunk.iter().enumerate() {
                                layout.row(&mut row, x, seen.get(i));
                                if row.bytes().len() > 1 << 15 {
                                    t.write_all(row.bytes())?;
                                    row.clear();
                                }
                            }
                            t.write_all(row.bytes())?;
                            written.fetch_sub(chunk.len(), std::sync::atomic::Ordering::Relaxed);
                            chunk.clear();
                            let _ = back_tx.try_send(chunk);
                        }
                        Msg::Section(points) => {
                            for p in &points {
                                section_row(&mut row, p, n_state, n_params, opts.no_timing);
                            }
                            s.write_all(row.bytes())?;
                        }
                    }
                }
                t.into_inner().map_err(|e| e.into_error())?.sync_all()?;
                s.into_inner().map_err(|e| e.into_error())?.sync_all()?;
                Ok(())
            })
            .expect("the writer thread starts");
        Self {
            in_flight,
            peak_held: 0,
            tx: Some(tx),
            back,
            samples: Vec::with_capacity(CHUNK),
            seen_buf: Vec::new(),
            section: Vec::with_capacity(64),
            every: opts.every.max(1),
            seen: 0,
            writer: Some(writer),
            paths,
        }
    }

    fn flush_samples(&mut self) {
        if self.samples.is_empty() {
            return;
        }
        let next = self
            .back
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(CHUNK));
        let full = std::mem::replace(&mut self.samples, next);
        let seen = std::mem::take(&mut self.seen_buf);
        self.in_flight
            .fetch_add(full.len(), std::sync::atomic::Ordering::Relaxed);
        if let Some(tx) = &self.tx {
            // A send fails only if the writer stopped on an error; finish() reports it.
            if tx.send(Msg::Samples(full, seen)).is_err() {
                self.tx = None;
            }
        }
    }

    fn flush_section(&mut self) {
        if self.section.is_empty() {
            return;
        }
        let points = std::mem::take(&mut self.section);
        if let Some(tx) = &self.tx {
            if tx.send(Msg::Section(points)).is_err() {
                self.tx = None;
            }
        }
    }

    /// The most trajectory samples this sink held at once (buffered here and in flight
    /// to the writer): bounded by a few chunks whatever the run's length.
    pub fn peak_held(&self) -> usize {
        self.peak_held
    }

    /// Write what is left, close both files and report any write error with its path.
    pub fn finish(mut self) -> Result<()> {
        self.flush_samples();
        self.flush_section();
        self.tx = None;
        let result = self
            .writer
            .take()
            .expect("finished once")
            .join()
            .unwrap_or_else(|_| Err(std::io::Error::other("the CSV writer panicked")));
        result.map_err(|e| IoFailure::new(&self.paths[0], "cannot write", e).into())
    }
}

impl RecordSink for CsvSink {
    fn sample(&mut self, s: &TrajectorySample) {
        let keep = self.seen % self.every == 0;
        self.seen += 1;
        if keep {
            // A full chunk goes when the next sample comes, so that what was seen at its
            // last sample (handed over after it) travels with it.
            if self.samples.len() >= CHUNK {
                let held =
                    self.samples.len() + self.in_flight.load(std::sync::atomic::Ordering::Relaxed);
                self.peak_held = self.peak_held.max(held);
                self.flush_samples();
            }
            self.samples.push(*s);
        }
    }

    fn seen(&mut self, seen: &Seen) {
        if (self.seen - 1) % self.every == 0 {
            self.seen_buf.push(*seen);
        }
    }

    fn section(&mut self, p: &SectionPoint) {
        self.section.push(*p);
        if self.section.len() >= 64 {
            self.flush_section();
        }
    }
}

impl Drop for CsvSink {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

/// Estimated size of a run's files (bytes), from its steps and columns: 22 bytes per
/// number is a little above what shortest round-trip floats take on average.
pub fn estimate_bytes(
    steps: u64,
    decisions: u64,
    m: &MachineSpec,
    n_params: usize,
    every: u64,
) -> u64 {
    let rows = steps / every.max(1) + 1;
    let traj_cols = (2 * m.dof() + 4) as u64;
    let sect_cols = (2 * m.dof() + 8 + n_params) as u64;
    rows * traj_cols * 22 + (decisions + 1) * sect_cols * 22 + 4096
}

/// Free space (bytes) of the file system holding `dir` (or its nearest existing
/// ancestor), if the system can tell.
pub fn free_space(dir: &std::path::Path) -> Option<u64> {
    let mut probe = Some(dir);
    while let Some(p) = probe {
        if p.exists() {
            return free_space_of(p);
        }
        probe = p.parent().filter(|q| !q.as_os_str().is_empty());
    }
    free_space_of(std::path::Path::new("."))
}

#[cfg(unix)]
fn free_space_of(p: &std::path::Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(p.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::statvfs(c.as_ptr(), &mut s) };
    (r == 0).then(|| s.f_bavail as u64 * s.f_frsize as u64)
}

#[cfg(not(unix))]
fn free_space_of(_: &std::path::Path) -> Option<u64> {
    None
}

/// Human-readable bytes.
pub fn human(bytes: u64) -> String {
    let units = ["B", "KB", "MB", "GB", "TB", "PB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    format!("{v:.1} {}", units[u])
}

#[cfg(test)]
mod tests {
    use super::*;
    use pendulab_core::preset::Preset;

    /// The records a run holds in memory while it streams, for a run of `seconds`.
    fn peak_held(seconds: f64) -> (usize, u64) {
        let dir = tempfile::tempdir().unwrap();
        let preset = Preset::load(
            "ecp505-stabilize",
            &[format!("simulation.duration={seconds}")],
        )
        .unwrap();
        let files = (
            File::create(dir.path().join("t.csv")).unwrap(),
            File::create(dir.path().join("s.csv")).unwrap(),
        );
        let paths = [dir.path().join("t.csv"), dir.path().join("s.csv")];
        let mut sink = CsvSink::new(
            preset.machine,
            TrajectoryLayout::of(&preset),
            1,
            OutputOptions::default(),
            files,
            paths,
        );
        let mut sim = preset.build();
        sim.run_to_end(&mut sink, |_| true);
        let peak = sink.peak_held();
        sink.finish().unwrap();
        let rows = std::fs::read_to_string(dir.path().join("t.csv"))
            .unwrap()
            .lines()
            .count() as u64;
        (peak, rows)
    }

    #[test]
    fn a_long_run_holds_no_more_records_than_a_short_one() {
        let (short, rows_short) = peak_held(10.0);
        let (long, rows_long) = peak_held(1000.0);
        assert_eq!(rows_short, 1 + 10_000);
        assert_eq!(rows_long, 1 + 1_000_000, "every row was written");
        // A few chunks at most, whatever the length: the bound, not the run, sets it.
        let bound = (IN_FLIGHT + 2) * CHUNK;
        assert!(short <= bound && long <= bound, "{short} {long} > {bound}");
        assert!(long > 0);
    }
}

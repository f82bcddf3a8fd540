//! The text of a run's records, the same on the desktop and in the browser: the CSV
//! headers and rows of `trajectory.csv` and `section.csv` (shortest round-trip floats)
//! and `summary.json`.

use pendulab_core::machine::MachineSpec;
use pendulab_core::sensing::Seen;
use pendulab_core::simulation::{SectionPoint, Summary, TrajectorySample};
use std::io::Write;

/// Options for the files written.
#[derive(Clone, Copy, Debug)]
pub struct OutputOptions {
    /// Write decision wall times as 0 so that repeated runs give byte-identical files.
    pub no_timing: bool,
    /// Write every `every`-th plant step of the trajectory (the section is always whole).
    pub every: u64,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            no_timing: false,
            every: 1,
        }
    }
}

/// Header of `trajectory.csv`: `t`, the state, the input, the reference, the push.
pub fn trajectory_header(m: &MachineSpec) -> String {
    format!(
        "t,{},{},{}_ref,{}",
        m.state_names().join(","),
        m.input.name,
        m.actuated().name,
        m.push_column
    )
}

/// The columns of a run's `trajectory.csv`: the machine's, and, with sensing set, the
/// measured quantities (`<quantity>_meas`), the estimate (`<state>_est`) and, with an
/// actuator, the command (`<input>_cmd`), in that order after the machine's.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryLayout {
    /// State entries (`2 dof`).
    pub n_state: usize,
    /// The measured state entries (CSV order).
    pub measured: Vec<usize>,
    /// Are the estimate's columns written?
    pub estimate: bool,
    /// Is the command's column written?
    pub command: bool,
    names: Vec<String>,
}

impl TrajectoryLayout {
    /// The columns of a run of `preset`.
    pub fn of(preset: &pendulab_core::Preset) -> Self {
        let m = preset.machine;
        let s = &preset.sensing;
        let measured: Vec<usize> = s
            .sensors
            .as_ref()
            .map(|c| c.measured().collect())
            .unwrap_or_default();
        let estimate = s.is_set();
        let command = s.actuator.is_some();
        let states = m.state_names();
        let mut names = vec!["t".to_string()];
        names.extend(states.iter().cloned());
        names.push(m.input.name.to_string());
        names.push(format!("{}_ref", m.actuated().name));
        names.push(m.push_column.to_string());
        names.extend(measured.iter().map(|&i| format!("{}_meas", states[i])));
        if estimate {
            names.extend(states.iter().map(|n| format!("{n}_est")));
        }
        if command {
            names.push(format!("{}_cmd", m.input.name));
        }
        Self {
            n_state: 2 * m.dof(),
            measured,
            estimate,
            command,
            names,
        }
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The header line (no newline).
    pub fn header(&self) -> String {
        self.names.join(",")
    }

    /// Does this layout have columns past the machine's?
    pub fn has_extra(&self) -> bool {
        self.estimate || self.command || !self.measured.is_empty()
    }

    /// The values of the extra columns of what was seen, in order.
    pub fn extra_values<'a>(&'a self, seen: &'a Seen) -> impl Iterator<Item = f64> + 'a {
        let meas = self.measured.iter().map(move |&i| seen.measured[i]);
        let est = (0..if self.estimate { self.n_state } else { 0 }).map(move |i| seen.estimate[i]);
        let cmd = self.command.then_some(seen.command).into_iter();
        meas.chain(est).chain(cmd)
    }

    /// One `trajectory.csv` row (`seen`: what the controller saw at it, with sensing).
    pub fn row(&self, row: &mut Row, s: &TrajectorySample, seen: Option<&Seen>) {
        row.float(s.t);
        for v in &s.state.as_slice()[..self.n_state] {
            row.sep();
            row.float(*v);
        }
        for v in [s.input, s.reference, s.push] {
            row.sep();
            row.float(v);
        }
        if self.has_extra() {
            let seen = seen.copied().unwrap_or_default();
            for v in self.extra_values(&seen) {
                row.sep();
                row.float(v);
            }
        }
        row.end();
    }
}

/// Header of `section.csv` with `n_params` parameter columns.
pub fn section_header(m: &MachineSpec, n_params: usize) -> String {
    let mut cols = vec!["k".to_string(), "t".to_string()];
    cols.extend(m.state_names());
    cols.extend((1..=n_params).map(|i| format!("p{i}")));
    cols.extend(
        [
            "cost",
            "iterations",
            "solve_us",
            "evaluations",
            "target",
            "eta_error_q",
        ]
        .map(String::from),
    );
    cols.join(",")
}

/// Appends numbers to a line without allocating per value.
pub struct Row {
    buf: Vec<u8>,
    ryu: ryu::Buffer,
}

impl Default for Row {
    fn default() -> Self {
        Self {
            buf: Vec::with_capacity(256),
            ryu: ryu::Buffer::new(),
        }
    }
}

impl Row {
    /// A float in its shortest round-trip form (non-finite values never reach here: the
    /// simulation ends a run before it records one; they would be written empty).
    #[inline]
    pub fn float(&mut self, v: f64) {
        if v.is_finite() {
            self.buf
                .extend_from_slice(self.ryu.format_finite(v).as_bytes());
        }
    }

    /// A single-precision float (values held by the app's history).
    #[inline]
    pub fn float32(&mut self, v: f32) {
        if v.is_finite() {
            self.buf
                .extend_from_slice(self.ryu.format_finite(v).as_bytes());
        }
    }

    /// An integer.
    #[inline]
    pub fn int(&mut self, v: u64) {
        let _ = write!(self.buf, "{v}");
    }

    /// A comma.
    #[inline]
    pub fn sep(&mut self) {
        self.buf.push(b',');
    }

    /// End the line.
    #[inline]
    pub fn end(&mut self) {
        self.buf.push(b'\n');
    }

    /// Take back the line's end (to append more columns to it).
    #[inline]
    pub fn unend(&mut self) {
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        }
    }

    /// The text so far.
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Forget the text (keeping the buffer).
    pub fn clear(&mut self) {
        self.buf.clear();
    }
}

/// One `trajectory.csv` row of the machine's columns.
pub fn trajectory_row(row: &mut Row, s: &TrajectorySample, n_state: usize) {
    row.float(s.t);
    for v in &s.state.as_slice()[..n_state] {
        row.sep();
        row.float(*v);
    }
    for v in [s.input, s.reference, s.push] {
        row.sep();
        row.float(v);
    }
    row.end();
}

/// One `section.csv` row with `n_params` parameter columns.
pub fn section_row(
    row: &mut Row,
    p: &SectionPoint,
    n_state: usize,
    n_params: usize,
    no_timing: bool,
) {
    row.int(p.k);
    row.sep();
    row.float(p.t);
    for v in &p.state.as_slice()[..n_state] {
        row.sep();
        row.float(*v);
    }
    // No decision at this instant (open loop, or a swing-up still swinging): its
    // fields are left empty rather than written as zeros a reader could take for one.
    match p.decision {
        Some(d) => {
            for i in 0..n_params {
                row.sep();
                row.float(d.p[i]);
            }
            row.sep();
            row.float(d.cost);
            row.sep();
            row.int(d.iterations as u64);
            row.sep();
            row.float(if no_timing { 0.0 } else { d.solve_us });
            row.sep();
            row.int(d.evaluations as u64);
            row.sep();
            row.int(d.target as u64);
        }
        None => {
            for _ in 0..n_params + 5 {
                row.sep();
            }
        }
    }
    row.sep();
    row.float(p.eta_error_q);
    row.end();
}

/// `summary.json` as text, with the machine's names for its figures.
pub fn summary_json(
    summary: &Summary,
    m: &MachineSpec,
    preset_name: &str,
    warnings: &[String],
    opts: OutputOptions,
) -> Vec<u8> {
    summary_json_with(summary, m, preset_name, warnings, opts, Vec::new())
}

/// [`summary_json`] with `extra` fields at the end (a board's `mcu`).
pub fn summary_json_with(
    summary: &Summary,
    m: &MachineSpec,
    preset_name: &str,
    warnings: &[String],
    opts: OutputOptions,
    extra: Vec<(String, serde_json::Value)>,
) -> Vec<u8> {
    use serde_json::{json, Map, Value};
    let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    let mut o = Map::new();
    o.insert("status".into(), json!(summary.status));
    if let Some(r) = summary.reason {
        o.insert("reason".into(), json!(r));
    }
    o.insert("controller".into(), json!(summary.controller));
    o.insert("ended_at".into(), json!(summary.ended_at));
    o.insert("converged".into(), json!(summary.converged));
    o.insert("tolerance".into(), json!(summary.tolerance));
    o.insert("decisions".into(), json!(summary.decisions));
    o.insert("final_time".into(), finite(summary.final_time));
    o.insert("final_state".into(), json!(summary.final_state));
    o.insert("state".into(), json!(m.state_names()));
    o.insert(
        format!("max_abs_{}", m.actuated().name),
        finite(summary.peaks.actuated),
    );
    o.insert(
        format!("max_abs_{}", m.input.name),
        finite(summary.peaks.input),
    );
    for (i, c) in m.unactuated().iter().enumerate() {
        o.insert(
            format!("max_abs_{}", c.name),
            finite(summary.peaks.unactuated[i]),
        );
    }
    let (median, max) = if opts.no_timing {
        (0.0, 0.0)
    } else {
        (summary.decision_us_median, summary.decision_us_max)
    };
    o.insert("decision_us_median".into(), finite(median));
    o.insert("decision_us_max".into(), finite(max));
    o.insert(
        "final_eta_error_q".into(),
        json!(summary.final_eta_error_q.filter(|v| v.is_finite())),
    );
    o.insert("settling_time".into(), json!(summary.settling_time));
    o.insert("input_energy".into(), finite(summary.input_energy));
    if summary.controller == "swing-up" {
        o.insert("catch_at".into(), json!(summary.catch_at));
        o.insert("switch_count".into(), json!(summary.switch_count));
        o.insert(
            "switches".into(),
            summary
                .switches
                .iter()
                .map(|s| json!({ "t": s.t, "to": s.to.name() }))
                .collect(),
        );
    }
    if let Some(l) = &summary.lqr {
        o.insert(
            "lqr".into(),
            json!({
                "k": l.k,
                "u_f": l.u_f,
                "eigenvalues": l.eigenvalues.iter().map(|e| [e.0, e.1]).collect::<Vec<_>>(),
                "riccati_residual": l.residual,
            }),
        );
    }
    if let Some(e) = &summary.estimation {
        let names = m.state_names();
        let by_name = |v: &[f64]| {
            let mut map = Map::new();
            for (n, x) in names.iter().zip(v) {
                map.insert(n.clone(), finite(*x));
            }
            Value::Object(map)
        };
        o.insert(
            "estimation".into(),
            json!({ "kind": e.kind, "rms": by_name(&e.rms), "max": by_name(&e.max) }),
        );
    }
    o.insert("warnings".into(), json!(warnings));
    o.insert("machine".into(), json!(m.id));
    o.insert("preset".into(), json!(preset_name));
    o.extend(extra);
    let mut text = serde_json::to_vec_pretty(&Value::Object(o)).expect("a summary serialises");
    text.push(b'\n');
    text
}

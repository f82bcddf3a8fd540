//! `pendulab._pendulab`: the extension under the `pendulab` Python package. It is built
//! on the library the command line is built on ([`pendulab_lab`]: preset loading and
//! `--set`, a run's files, the studies from typed options), never on the command line
//! itself, so what Python gets is what the command line writes, bit for bit, and no
//! window, terminal or signal handler of the command line comes with it;
//! `py/pendulab/__init__.py` wraps it in Python objects.

use numpy::{PyArray1, PyArray2};
use pendulab_core::control::ExternalControl;
use pendulab_core::machine::{MachineSpec, MACHINES};
use pendulab_core::preset::{Preset, SHIPPED};
use pendulab_core::simulation::{RecordSink, TrajectorySample};
use pendulab_core::{Controller, State};
use pendulab_lab::output::{OutputOptions, ResultSet};
use pendulab_lab::run::{simulate_files_with, Columns};
use pendulab_lab::studies::Study;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

create_exception!(
    _pendulab,
    ControllerError,
    PyRuntimeError,
    "A Python controller failed: it raised, or its input was not one finite number."
);

/// An error of the user's input as the command line says it, as a `ValueError`.
fn value_error(e: anyhow::Error) -> PyErr {
    PyValueError::new_err(pendulab_lab::input::message(&e))
}

/// The preset `name_or_path` with `--set` overrides, validated as the command line does.
fn load(preset: &str, set: &[String]) -> PyResult<Preset> {
    pendulab_lab::input::load_preset(preset, set).map_err(value_error)
}

/// A state given from Python (`what` names it in the error): one finite number per
/// state entry of `m`, in CSV order.
fn state_of(m: &MachineSpec, what: &str, x: &[f64]) -> PyResult<State> {
    let n = 2 * m.dof();
    if x.len() != n || x.iter().any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: {n} finite numbers ({}), got {} values",
            m.state_names().join(", "),
            x.len()
        )));
    }
    let mut s = State::zeros();
    s.as_mut_slice()[..n].copy_from_slice(x);
    Ok(s)
}

/// A JSON value as a Python object (through the `json` module, exactly).
fn json_to_py(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    let json = py.import("json")?;
    Ok(json.call_method1("loads", (text,))?.unbind())
}

/// The catalogue: every machine with its coordinates, state, input, parameters and presets.
#[pyfunction]
fn machines(py: Python<'_>) -> PyResult<Py<PyAny>> {
    let list = PyList::empty(py);
    for m in MACHINES {
        let d = PyDict::new(py);
        d.set_item("id", m.id)?;
        d.set_item("name", m.name)?;
        d.set_item("about", m.about)?;
        d.set_item("source", m.source)?;
        d.set_item("state", m.state_names())?;
        d.set_item(
            "units",
            (0..2 * m.dof())
                .map(|i| m.state_unit(i))
                .collect::<Vec<_>>(),
        )?;
        d.set_item("actuated", m.actuated().name)?;
        d.set_item(
            "unactuated",
            m.unactuated().iter().map(|c| c.name).collect::<Vec<_>>(),
        )?;
        let input = PyDict::new(py);
        input.set_item("name", m.input.name)?;
        input.set_item("symbol", m.input.symbol)?;
        input.set_item("unit", m.input.unit)?;
        d.set_item("input", input)?;
        let params = PyList::empty(py);
        for p in m.params.iter() {
            let q = PyDict::new(py);
            q.set_item("name", p.name)?;
            q.set_item("unit", p.unit)?;
            q.set_item("default", p.default)?;
            q.set_item("min", p.min)?;
            q.set_item("max", p.max)?;
            params.append(q)?;
        }
        d.set_item("parameters", params)?;
        d.set_item("default_preset", m.default_preset)?;
        let presets: Vec<&str> = SHIPPED
            .iter()
            .filter(|s| preset_machine(s.name) == Some(m.id))
            .map(|s| s.name)
            .collect();
        d.set_item("presets", presets)?;
        list.append(d)?;
    }
    Ok(list.into_any().unbind())
}

/// The machine a shipped preset is for.
fn preset_machine(name: &str) -> Option<&'static str> {
    Preset::load(name, &[]).ok().map(|p| p.machine.id)
}

/// Every setting of `[controller]` and `[simulation]`, from their one description:
/// key, label, unit, range, rule, default, help, which runs read it and when a change
/// acts in the app.
#[pyfunction]
fn settings(py: Python<'_>) -> PyResult<Py<PyAny>> {
    use pendulab_core::preset::settings::{Acts, SETTINGS};
    let list = PyList::empty(py);
    for s in SETTINGS {
        let d = PyDict::new(py);
        d.set_item("key", s.key)?;
        d.set_item("label", s.label)?;
        d.set_item("unit", s.unit.words())?;
        d.set_item("range", s.domain.text())?;
        d.set_item("rule", s.rule)?;
        d.set_item("default", s.default)?;
        d.set_item("help", s.help)?;
        d.set_item("read_by", s.uses.words())?;
        d.set_item(
            "acts",
            match s.acts {
                Acts::Now => "at once",
                Acts::NextDecision => "at the next decision instant",
                Acts::Reset => "on Reset",
            },
        )?;
        list.append(d)?;
    }
    Ok(list.into_any().unbind())
}

/// The shipped presets' names.
#[pyfunction]
fn presets() -> Vec<&'static str> {
    SHIPPED.iter().map(|s| s.name).collect()
}

/// The preset with its overrides applied, as TOML (what `pendulab run` simulates).
#[pyfunction]
#[pyo3(signature = (preset, set = Vec::new()))]
fn preset_toml(preset: &str, set: Vec<String>) -> PyResult<String> {
    Ok(load(preset, &set)?.to_toml())
}

/// What stopped a Python controller's run.
enum Failure {
    /// It raised an exception, returned something that is no input: `ControllerError`
    /// with the step and the cause.
    Controller(String, Option<PyErr>),
    /// It raised what is not an `Exception` (`KeyboardInterrupt`, `SystemExit`): raised
    /// again as it is.
    Raise(PyErr),
}

/// A Python callable as pendulab's controller: `u = f(t, x)` once per plant step.
struct PyControl {
    f: Py<PyAny>,
    n: usize,
    t0: f64,
    dt: f64,
    input: &'static str,
    /// The first failure.
    failure: Mutex<Option<Failure>>,
    calls: AtomicU64,
}

impl PyControl {
    fn new(f: Py<PyAny>, preset: &Preset) -> Self {
        Self {
            f,
            n: 2 * preset.machine.dof(),
            t0: preset.start_time,
            dt: preset.simulation.dt,
            input: preset.machine.input.name,
            failure: Mutex::new(None),
            calls: AtomicU64::new(0),
        }
    }

    fn fail(&self, failure: Failure) -> f64 {
        let mut slot = self.failure.lock().unwrap_or_else(|e| e.into_inner());
        if slot.is_none() {
            *slot = Some(failure);
        }
        f64::NAN
    }

    /// Has it failed?
    fn failed(&self) -> bool {
        self.failure
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_some()
    }

    /// Raise the failure, if there was one.
    fn check(&self, py: Python<'_>) -> PyResult<()> {
        let taken = self
            .failure
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        match taken {
            None => Ok(()),
            Some(Failure::Raise(e)) => Err(e),
            Some(Failure::Controller(why, cause)) => {
                let e = ControllerError::new_err(why);
                if let Some(c) = cause {
                    e.set_cause(py, Some(c));
                }
                Err(e)
            }
        }
    }

    /// Call `reset()` on the controller, if it has one.
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        let f = self.f.bind(py);
        if f.hasattr("reset")? {
            f.call_method0("reset")?;
        }
        Ok(())
    }
}

/// `v` in short words for a message: its type, and its shape for an array.
fn described(v: &Bound<'_, PyAny>) -> String {
    let kind = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    match v.getattr("shape") {
        Ok(shape) => format!("a {kind} of shape {shape}"),
        Err(_) => format!("a {kind}"),
    }
}

impl ExternalControl for PyControl {
    fn input(&self, x: &State, t: f64) -> f64 {
        if self.failed() {
            return f64::NAN;
        }
        self.calls.fetch_add(1, Ordering::Relaxed);
        let step = ((t - self.t0) / self.dt).round() as u64;
        let at = format!("at step {step} (t = {t} s)");
        Python::attach(|py| {
            let state = PyArray1::from_slice(py, &x.as_slice()[..self.n]);
            let out = match self.f.bind(py).call1((t, state)) {
                Ok(v) => v,
                // Ctrl+C and sys.exit() are not the controller's failures: raised as they are.
                Err(e) if !e.is_instance_of::<PyException>(py) => {
                    return self.fail(Failure::Raise(e));
                }
                Err(e) => {
                    let what = e.to_string();
                    return self.fail(Failure::Controller(
                        format!("the controller raised {at}: {}", shorten(&what)),
                        Some(e),
                    ));
                }
            };
            let not_one = |out: &Bound<'_, PyAny>| {
                Failure::Controller(
                    format!(
                        "the controller returned {} {at}: the input ({}) is one number",
                        described(out),
                        self.input
                    ),
                    None,
                )
            };
            let value = match out.extract::<f64>() {
                Ok(v) => v,
                Err(_) => {
                    // One number, or an array holding exactly one.
                    let size = out.getattr("size").and_then(|s| s.extract::<usize>()).ok();
                    let one = (size == Some(1))
                        .then(|| {
                            out.call_method1("reshape", (1,))
                                .and_then(|a| a.get_item(0))
                                .and_then(|v| v.extract::<f64>())
                                .ok()
                        })
                        .flatten();
                    match one {
                        Some(v) => v,
                        None => return self.fail(not_one(&out)),
                    }
                }
            };
            if !value.is_finite() {
                return self.fail(Failure::Controller(
                    format!(
                        "the controller returned {value} {at}: the input ({}) must be a finite number",
                        self.input
                    ),
                    None,
                ));
            }
            value
        })
    }
}

/// A message's value shortened to fit a line.
fn shorten(text: &str) -> String {
    let one: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if one.chars().count() > 120 {
        format!("{}...", one.chars().take(117).collect::<String>())
    } else {
        one
    }
}

/// The controller for a run: the preset's, or a Python callable.
fn controller_for(
    py: Python<'_>,
    preset: &Preset,
    f: Option<Py<PyAny>>,
) -> PyResult<Option<(Controller, Arc<PyControl>)>> {
    let Some(f) = f else {
        return Ok(None);
    };
    if !f.bind(py).is_callable() {
        return Err(PyValueError::new_err(
            "controller: give a callable u = f(t, x) (or an object with __call__ and optional reset)",
        ));
    }
    let ctl = Arc::new(PyControl::new(f, preset));
    ctl.reset(py)?;
    let control = Box::new(Shared(ctl.clone()));
    Ok(Some((
        Controller::External {
            control,
            tau_c: preset.controller.tau_c,
        },
        ctl,
    )))
}

/// A shared Python controller (the run holds one end, the caller the other).
struct Shared(Arc<PyControl>);

impl ExternalControl for Shared {
    fn input(&self, x: &State, t: f64) -> f64 {
        self.0.input(x, t)
    }
}

/// Least wall time between two looks for Ctrl+C during a long call (well under the
/// 0.2 s a `KeyboardInterrupt` may take to be raised).
const SIGNAL_EVERY: std::time::Duration = std::time::Duration::from_millis(40);

/// Ctrl+C while a long call runs: every [`SIGNAL_EVERY`] at most, it asks Python
/// whether a signal came (`PyErr_CheckSignals`), and keeps the exception to raise.
struct Signals {
    last: Mutex<std::time::Instant>,
    raised: Mutex<Option<PyErr>>,
}

impl Signals {
    fn new() -> Self {
        Self {
            last: Mutex::new(std::time::Instant::now()),
            raised: Mutex::new(None),
        }
    }

    /// Has a signal's exception been raised (asking Python when it is time)?
    fn interrupted(&self) -> bool {
        {
            let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
            if last.elapsed() < SIGNAL_EVERY {
                return self.raised().is_some();
            }
            *last = std::time::Instant::now();
        }
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            let mut r = self.raised.lock().unwrap_or_else(|e| e.into_inner());
            if r.is_none() {
                *r = Some(e);
            }
        }
        self.raised().is_some()
    }

    fn raised(&self) -> std::sync::MutexGuard<'_, Option<PyErr>> {
        self.raised.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The exception to raise, if a signal came.
    fn take(&self) -> Option<PyErr> {
        self.raised().take()
    }
}

/// The default budget of a run's trajectory columns (bytes).
const MAX_BYTES: u64 = 2 << 30;

/// `n` bytes as people read them.
fn human(n: u64) -> String {
    pendulab_lab::output::run_files::human(n)
}

/// Columns of a CSV text as numpy arrays under its header's names: whole numbers as
/// int64, numbers as float64 (an empty cell is NaN), parsed exactly; words as strings.
fn pycolumns(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut cols: Vec<Vec<&str>> = vec![Vec::new(); header.len()];
    for line in lines {
        for (c, v) in cols.iter_mut().zip(line.split(',')) {
            c.push(v);
        }
    }
    let d = PyDict::new(py);
    let np = py.import("numpy")?;
    for (name, c) in header.iter().zip(&cols) {
        let ints: Option<Vec<i64>> = c.iter().map(|v| v.parse::<i64>().ok()).collect();
        let floats: Option<Vec<f64>> = c
            .iter()
            .map(|v| {
                if v.is_empty() {
                    Some(f64::NAN)
                } else {
                    v.parse::<f64>().ok()
                }
            })
            .collect();
        match (ints, floats) {
            (Some(v), _) if !v.is_empty() => d.set_item(*name, PyArray1::from_vec(py, v))?,
            (_, Some(v)) => d.set_item(*name, PyArray1::from_vec(py, v))?,
            // Words (an outcome, a failure): an array of strings.
            _ => d.set_item(*name, np.call_method1("array", (c.clone(),))?)?,
        }
    }
    Ok(d.into_any().unbind())
}

/// A trajectory's columns as numpy arrays under `trajectory.csv`'s names, moved into
/// numpy without a copy.
fn trajectory_columns(py: Python<'_>, m: &MachineSpec, c: Columns) -> PyResult<Py<PyAny>> {
    let d = PyDict::new(py);
    let names: Vec<String> = c.extra_names().to_vec();
    let Columns {
        t,
        state,
        input,
        reference,
        push,
        extra,
        ..
    } = c;
    d.set_item("t", PyArray1::from_vec(py, t))?;
    for (name, col) in m.state_names().iter().zip(state) {
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    d.set_item(m.input.name, PyArray1::from_vec(py, input))?;
    d.set_item(
        format!("{}_ref", m.actuated().name),
        PyArray1::from_vec(py, reference),
    )?;
    d.set_item(m.push_column, PyArray1::from_vec(py, push))?;
    for (name, col) in names.iter().zip(extra) {
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(d.into_any().unbind())
}

/// `pendulab run` from Python: the three files' bytes (and their columns), written to
/// `out` too when given. The trajectory is kept every `record_every`-th plant step, in
/// numpy columns filled in place; a run whose columns would pass `max_bytes` is refused
/// before it starts.
#[pyfunction]
#[pyo3(signature = (preset, set = Vec::new(), duration = None, controller = None, out = None, no_timing = false, record_every = 1, max_bytes = MAX_BYTES))]
#[allow(clippy::too_many_arguments)]
fn run_files(
    py: Python<'_>,
    preset: &str,
    mut set: Vec<String>,
    duration: Option<f64>,
    controller: Option<Py<PyAny>>,
    out: Option<PathBuf>,
    no_timing: bool,
    record_every: u64,
    max_bytes: u64,
) -> PyResult<Py<PyAny>> {
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(PyValueError::new_err(format!(
                "duration {}: a positive number of seconds",
                pendulab_core::fmt::number(d)
            )));
        }
        set.push(format!("simulation.duration={d:?}"));
    }
    if !(1..=1_000_000_000).contains(&record_every) {
        return Err(PyValueError::new_err(format!(
            "record_every {record_every}: a whole number of plant steps, 1 to 1000000000"
        )));
    }
    let preset = load(preset, &set)?;
    let (rows, bytes) = pendulab_lab::run::trajectory_size(&preset, record_every);
    if bytes > max_bytes {
        let every = bytes
            .div_ceil(max_bytes.max(1))
            .saturating_mul(record_every);
        return Err(PyValueError::new_err(format!(
            "the run keeps {rows} trajectory rows, {} of numpy columns: more than max_bytes = {}; keep fewer with record_every={every}, or raise max_bytes",
            human(bytes),
            human(max_bytes)
        )));
    }
    let ctl = controller_for(py, &preset, controller)?;
    if let Some(dir) = &out {
        pendulab_lab::output::atomic::check_result_dir(dir).map_err(value_error)?;
    }
    let opts = OutputOptions {
        no_timing,
        every: record_every,
    };
    let mut columns = Columns::for_layout(
        pendulab_lab::records::TrajectoryLayout::of(&preset),
        usize::try_from(rows).unwrap_or(usize::MAX),
        record_every,
    );
    let signals = Signals::new();
    let (controller, handle) = match ctl {
        Some((c, h)) => (Some(c), Some(h)),
        None => (None, None),
    };
    let failed = || handle.as_ref().is_some_and(|h| h.failed());
    // Stop at a failure of the Python controller, or at Ctrl+C.
    let go_on = |_: f64| !failed() && !signals.interrupted();
    let written = {
        let run = || match &out {
            Some(dir) => write_run(dir, &preset, controller, opts, &mut columns, &go_on),
            None => Ok(pendulab_lab::run::run_to_memory(
                &preset,
                controller,
                opts,
                &mut columns,
                go_on,
            )
            .map(|(_, section, summary)| (section, summary))),
        };
        // A Python controller needs the interpreter on this thread at every step.
        if handle.is_some() {
            run()
        } else {
            py.detach(run)
        }
    };
    if let Some(h) = &handle {
        h.check(py)?;
    }
    if let Some(e) = signals.take() {
        return Err(e);
    }
    let Some((section, summary)) =
        written.map_err(|e| PyRuntimeError::new_err(pendulab_lab::input::message(&e)))?
    else {
        // Stopped, and neither a failure nor a signal says why: a signal Python has
        // not raised yet.
        py.check_signals()?;
        return Err(PyRuntimeError::new_err("the run was stopped"));
    };
    let d = PyDict::new(py);
    let sec = String::from_utf8_lossy(&section).into_owned();
    let m = preset.machine;
    let text = TrajectoryText {
        machine: m,
        layout: pendulab_lab::records::TrajectoryLayout::of(&preset),
        every: record_every,
    };
    // trajectory.csv is written from the columns when asked for (`Run.files`): the same
    // rows by the same code as the file's; the columns are numpy's, read back from it.
    d.set_item("trajectory", trajectory_columns(py, m, columns)?)?;
    d.set_item("section", pycolumns(py, &sec)?)?;
    let summary_text = String::from_utf8_lossy(&summary).into_owned();
    d.set_item("summary", json_to_py(py, &summary_text)?)?;
    d.set_item("trajectory_text", Py::new(py, text)?)?;
    let files = PyDict::new(py);
    files.set_item("section.csv", pyo3::types::PyBytes::new(py, &section))?;
    files.set_item("summary.json", pyo3::types::PyBytes::new(py, &summary))?;
    d.set_item("files", files)?;
    d.set_item("preset", preset.to_toml())?;
    Ok(d.into_any().unbind())
}

/// A run's trajectory, to write as `trajectory.csv` on demand from its numpy columns.
#[pyclass(frozen)]
struct TrajectoryText {
    machine: &'static MachineSpec,
    layout: pendulab_lab::records::TrajectoryLayout,
    every: u64,
}

#[pymethods]
impl TrajectoryText {
    /// `trajectory.csv`'s bytes, as `pendulab run` writes them, from the columns
    /// (a dict of numpy arrays under the file's names).
    fn csv<'py>(
        &self,
        py: Python<'py>,
        trajectory: Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        let m = self.machine;
        let names = self.layout.names().to_vec();
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(names.len());
        for n in &names {
            let a = trajectory
                .get_item(n)?
                .ok_or_else(|| PyValueError::new_err(format!("trajectory: no column {n}")))?;
            cols.push(a.extract::<Vec<f64>>()?);
        }
        let n_state = 2 * m.dof();
        let mut c = Columns::for_layout(self.layout.clone(), 0, self.every);
        let mut it = cols.into_iter();
        c.t = it.next().unwrap_or_default();
        c.state = (0..n_state)
            .map(|_| it.next().unwrap_or_default())
            .collect();
        c.input = it.next().unwrap_or_default();
        c.reference = it.next().unwrap_or_default();
        c.push = it.next().unwrap_or_default();
        c.extra = it.collect();
        Ok(pyo3::types::PyBytes::new(py, &c.csv(m)))
    }
}

/// The run's files into `dir`, committed together (the trajectory into `columns` too);
/// nothing (not even the folder, if it was not there) when `go_on` stopped it. `None`:
/// stopped.
fn write_run(
    dir: &Path,
    preset: &Preset,
    controller: Option<Controller>,
    opts: OutputOptions,
    columns: &mut Columns,
    go_on: &dyn Fn(f64) -> bool,
) -> anyhow::Result<Option<(Vec<u8>, Vec<u8>)>> {
    let existed = dir.exists();
    let mut set = ResultSet::new(dir)?;
    let mut stopped = false;
    let r = simulate_files_with(&mut set, "", preset, controller, opts, columns, |f| {
        stopped = !go_on(f);
        !stopped
    });
    if r.is_err() || stopped {
        drop(set);
        if !existed {
            let _ = std::fs::remove_dir(dir);
        }
        r?;
        return Ok(None);
    }
    let read = |name: &str| set.read(name);
    let (section, summary) = (read("section.csv")?, read("summary.json")?);
    set.commit()?;
    Ok(Some((section, summary)))
}

/// Rows a `Simulation` keeps by default (the latest; older ones go).
const HISTORY: usize = 100_000;

/// A closed loop stepped from Python.
#[pyclass(unsendable)]
struct Simulation {
    preset: Preset,
    sim: pendulab_core::Simulation,
    history: History,
    control: Option<Arc<PyControl>>,
    f: Option<Py<PyAny>>,
}

/// The latest rows of a stepped run: at most `keep` (0: none).
struct History {
    keep: usize,
    rows: std::collections::VecDeque<TrajectorySample>,
}

impl RecordSink for History {
    fn wants_trajectory(&self) -> bool {
        self.keep > 0
    }

    fn sample(&mut self, s: &TrajectorySample) {
        if self.rows.len() == self.keep {
            self.rows.pop_front();
        }
        self.rows.push_back(*s);
    }

    fn section(&mut self, _: &pendulab_core::SectionPoint) {}
}

impl Simulation {
    fn build(
        py: Python<'_>,
        preset: Preset,
        f: Option<Py<PyAny>>,
    ) -> PyResult<(pendulab_core::Simulation, Option<Arc<PyControl>>)> {
        let mut sim = preset.build();
        sim.set_duration(f64::INFINITY);
        let ctl = controller_for(py, &preset, f.as_ref().map(|f| f.clone_ref(py)))?;
        let handle = ctl.map(|(c, h)| {
            sim.controller = c;
            h
        });
        Ok((sim, handle))
    }

    fn state_array<'py>(&self, py: Python<'py>, x: &State) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &x.as_slice()[..2 * self.preset.machine.dof()])
    }
}

/// Most plant steps one call may ask for (as `simulation.duration / dt` is bounded).
const MAX_STEPS: u64 = 1_000_000_000;

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (preset, set = Vec::new(), controller = None, history = HISTORY))]
    fn new(
        py: Python<'_>,
        preset: &str,
        set: Vec<String>,
        controller: Option<Py<PyAny>>,
        history: usize,
    ) -> PyResult<Self> {
        if history > 100_000_000 {
            return Err(PyValueError::new_err(format!(
                "history {history}: the rows kept, 0 (none) to 100000000"
            )));
        }
        let preset = load(preset, &set)?;
        let (sim, control) = Self::build(
            py,
            preset.clone(),
            controller.as_ref().map(|f| f.clone_ref(py)),
        )?;
        Ok(Self {
            preset,
            sim,
            history: History {
                keep: history,
                rows: std::collections::VecDeque::new(),
            },
            control,
            f: controller,
        })
    }

    /// Advance `n` plant steps; returns the state. Ctrl+C raises `KeyboardInterrupt`
    /// within a few hundredths of a second, the steps taken so far kept.
    #[pyo3(signature = (n = 1))]
    fn step<'py>(&mut self, py: Python<'py>, n: u64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if n > MAX_STEPS {
            return Err(PyValueError::new_err(format!(
                "step({n}): at most {MAX_STEPS} plant steps a call"
            )));
        }
        let mut last = std::time::Instant::now();
        for i in 0..n {
            if self.sim.status().is_finished() {
                break;
            }
            self.sim.step(&mut self.history);
            if let Some(c) = &self.control {
                c.check(py)?;
            }
            if i % 1024 == 1023 && last.elapsed() >= SIGNAL_EVERY {
                last = std::time::Instant::now();
                py.check_signals()?;
            }
        }
        Ok(self.state_array(py, &self.sim.state()))
    }

    /// Advance `seconds` of simulated time; returns the state.
    fn run<'py>(&mut self, py: Python<'py>, seconds: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let dt = self.sim.dt();
        if !(seconds.is_finite() && seconds >= 0.0 && seconds / dt <= MAX_STEPS as f64) {
            return Err(PyValueError::new_err(format!(
                "run({}): a number of seconds, 0 to {} (1e9 plant steps of dt = {dt} s)",
                pendulab_core::fmt::number(seconds),
                pendulab_core::fmt::number(MAX_STEPS as f64 * dt)
            )));
        }
        let steps = (seconds / dt).round() as u64;
        self.step(py, steps)
    }

    /// The true state (CSV order).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.state_array(py, &self.sim.state())
    }

    /// The latest measurement the controller had (CSV order; unmeasured entries are
    /// NaN), or None without ``[sensors]``.
    #[getter]
    fn measurement<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let sensors = self.sim.sensing()?.sensors.as_ref()?;
        let mut z = *sensors.measurement();
        for i in 0..z.len() {
            if !sensors.config().measures(i) {
                z[i] = f64::NAN;
            }
        }
        Some(self.state_array(py, &z))
    }

    /// The state the controller used at the latest step (the estimator's), or None
    /// without sensors, an actuator or an estimator (then it used the true state).
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.sim.seen().map(|s| self.state_array(py, &s.estimate))
    }

    /// Simulated time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.sim.time()
    }

    /// Plant step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.dt()
    }

    /// "running", "fell", the limit's name or "diverged".
    #[getter]
    fn status(&self) -> &'static str {
        self.sim.status().name()
    }

    /// State names (CSV order).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.preset.machine.state_names()
    }

    /// Start again from the preset's initial state, or from `state` at time 0, with the
    /// same settings (the controller starts fresh; its `reset` is called). A state is
    /// checked as a preset's `[initial]` is.
    #[pyo3(signature = (state = None))]
    fn reset(&mut self, py: Python<'_>, state: Option<Vec<f64>>) -> PyResult<()> {
        let mut preset = self.preset.clone();
        if let Some(x) = state {
            preset.initial = state_of(preset.machine, "state", &x)?;
            preset.start_time = 0.0;
            valid_start(&preset, "state")?;
        }
        let f = self.f.as_ref().map(|f| f.clone_ref(py));
        let (sim, control) = Self::build(py, preset, f)?;
        self.sim = sim;
        self.control = control;
        self.history.rows.clear();
        Ok(())
    }

    /// A torque impulse on the first unactuated joint, now (N m for `length` s), in the
    /// ranges a preset's impulse takes.
    #[pyo3(signature = (magnitude, length = 0.05))]
    fn kick(&mut self, magnitude: f64, length: f64) -> PyResult<()> {
        if !(magnitude.is_finite() && magnitude.abs() <= MAX_TORQUE) {
            return Err(PyValueError::new_err(format!(
                "kick({}): a torque in [-1e4, 1e4] N m",
                pendulab_core::fmt::number(magnitude)
            )));
        }
        if !(length.is_finite() && length > 0.0 && length <= 1e9) {
            return Err(PyValueError::new_err(format!(
                "kick(length = {}): a length in (0, 1e9] s",
                pendulab_core::fmt::number(length)
            )));
        }
        self.sim.kick(magnitude, length);
        Ok(())
    }

    /// A torque held on the first unactuated joint until changed (N m, in [-1e4, 1e4]).
    #[getter]
    fn get_torque(&self) -> f64 {
        self.sim.user_torque
    }

    #[setter]
    fn set_torque(&mut self, v: f64) -> PyResult<()> {
        if !(v.is_finite() && v.abs() <= MAX_TORQUE) {
            return Err(PyValueError::new_err(format!(
                "torque {}: a torque in [-1e4, 1e4] N m",
                pendulab_core::fmt::number(v)
            )));
        }
        self.sim.user_torque = v;
        Ok(())
    }

    /// The rows kept (the latest `history` plant steps): `t`, the state columns, the
    /// input, the reference, the push.
    fn trajectory(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let n = 2 * self.preset.machine.dof();
        let mut c = Columns::with_capacity(n, self.history.rows.len(), 1);
        for s in &self.history.rows {
            RecordSink::sample(&mut c, s);
        }
        trajectory_columns(py, self.preset.machine, c)
    }
}

/// Largest torque of a kick or a held torque (N m), as a preset's impulse or step.
const MAX_TORQUE: f64 = 1e4;

/// A preset whose initial state `what` gave is one a preset could start from.
fn valid_start(preset: &Preset, what: &str) -> PyResult<()> {
    preset
        .validate()
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// `(A, B)` as numpy arrays.
type Pair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// A machine's model (the plant's, or the controller's own).
#[pyclass(frozen)]
struct Model {
    model: Box<dyn pendulab_core::Model>,
    machine: &'static MachineSpec,
}

impl Model {
    fn state(&self, x: &[f64]) -> PyResult<State> {
        state_of(self.machine, "x", x)
    }

    fn of_q(&self, q: &[f64], qd: Option<&[f64]>) -> PyResult<State> {
        let n = self.machine.dof();
        let bad = |what: &str, len: usize| {
            PyValueError::new_err(format!("{what}: {n} finite numbers, got {len} values"))
        };
        if q.len() != n || q.iter().any(|v| !v.is_finite()) {
            return Err(bad("q", q.len()));
        }
        let mut s = State::zeros();
        for i in 0..n {
            s[2 * i] = q[i];
        }
        if let Some(qd) = qd {
            if qd.len() != n || qd.iter().any(|v| !v.is_finite()) {
                return Err(bad("qd", qd.len()));
            }
            for i in 0..n {
                s[2 * i + 1] = qd[i];
            }
        }
        Ok(s)
    }
}

#[pymethods]
impl Model {
    /// Degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.machine.dof()
    }

    /// `M(q)` (coordinates in order `q_a, q_na...`).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = self.of_q(&q, None)?;
        let m = self.model.mass_matrix(&x);
        let n = self.dof();
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| m[(i, j)]).collect())
            .collect();
        Ok(PyArray2::from_vec2(py, &rows).expect("square"))
    }

    /// `h(q, q')`: Coriolis, centrifugal, gravity and friction forces.
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        qd: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = self.of_q(&q, Some(&qd))?;
        let h = self.model.bias(&x);
        Ok(PyArray1::from_slice(py, &h.as_slice()[..self.dof()]))
    }

    /// The partial feedback linearisation at `x` for `q_a'' = v`: `(Psi(x, v), Z)`, the
    /// input that gives it and the unactuated accelerations that follow.
    fn pfl<'py>(
        &self,
        py: Python<'py>,
        x: Vec<f64>,
        v: f64,
    ) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
        let s = self.state(&x)?;
        let p = self.model.pfl(&s, v);
        Ok((p.u, PyArray1::from_slice(py, &p.z[..self.dof() - 1])))
    }

    /// The accelerations `q''` under input `u`.
    #[pyo3(signature = (x, u = 0.0))]
    fn acceleration<'py>(
        &self,
        py: Python<'py>,
        x: Vec<f64>,
        u: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = self.state(&x)?;
        let a = self
            .model
            .acceleration(&s, u, &pendulab_core::model::Vec3::zeros());
        Ok(PyArray1::from_slice(py, &a.as_slice()[..self.dof()]))
    }

    /// `(A, B)` of `x' = f(x, u)` at `(x, u)`, exact (dual numbers), for python-control
    /// or scipy: `A` is `2 dof x 2 dof`, `B` is `2 dof x 1`.
    #[pyo3(signature = (x, u = 0.0))]
    fn linearize<'py>(&self, py: Python<'py>, x: Vec<f64>, u: f64) -> PyResult<Pair<'py>> {
        if !u.is_finite() {
            return Err(PyValueError::new_err(format!("u {u}: a finite number")));
        }
        let s = self.state(&x)?;
        let (a, b) = self.model.linearisation_exact(&s, u);
        let n = 2 * self.dof();
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| a[(i, j)]).collect())
            .collect();
        let col: Vec<Vec<f64>> = (0..n).map(|i| vec![b[i]]).collect();
        Ok((
            PyArray2::from_vec2(py, &rows).expect("square"),
            PyArray2::from_vec2(py, &col).expect("a column"),
        ))
    }
}

/// The model of `preset` (`which`: "plant", or "controller" for the controller's own).
#[pyfunction]
#[pyo3(signature = (preset, set = Vec::new(), which = "plant"))]
fn model(preset: &str, set: Vec<String>, which: &str) -> PyResult<Model> {
    let p = load(preset, &set)?;
    let model = match which {
        "plant" => p.plant_model(),
        "controller" => p.controller_model(),
        other => {
            return Err(PyValueError::new_err(format!(
                "which {other:?}: \"plant\" or \"controller\""
            )))
        }
    };
    Ok(Model {
        model,
        machine: p.machine,
    })
}

/// The NMPC's decision from state `x` towards target `target` with the preset's
/// settings, as a run's first decision takes it (no warm start).
#[pyfunction]
#[pyo3(signature = (preset, x, set = Vec::new(), target = 0))]
fn decision(
    py: Python<'_>,
    preset: &str,
    x: Vec<f64>,
    set: Vec<String>,
    target: usize,
) -> PyResult<Py<PyAny>> {
    let mut p = load(preset, &set)?;
    let n = 2 * p.machine.dof();
    let s = state_of(p.machine, "x", &x)?;
    // A state a run could start from: as a preset's `[initial]` is checked.
    p.initial = s;
    p.start_time = 0.0;
    valid_start(&p, "x")?;
    let c = p.build_controller();
    let Some(nmpc) = c.nmpc() else {
        return Err(PyValueError::new_err(format!(
            "controller.kind = {}: only the NMPC takes decisions",
            p.controller.kind.name()
        )));
    };
    let m = nmpc.config().targets.len();
    if target >= m {
        return Err(PyValueError::new_err(format!(
            "target {target}: the preset has {m} target(s) (0 to {})",
            m - 1
        )));
    }
    let (r, iterates) = nmpc.decision_traced(&s, target);
    let np = r.n_params;
    let d = PyDict::new(py);
    d.set_item("p", PyArray1::from_slice(py, &r.p[..np]))?;
    d.set_item("cost", r.cost)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("predictions", r.evaluations)?;
    d.set_item("status", format!("{:?}", r.status).to_lowercase())?;
    let ne = n - 2;
    d.set_item(
        "predicted_eta",
        PyArray1::from_slice(py, &r.predicted_eta[..ne]),
    )?;
    d.set_item("max_abs_input_pred", r.max_abs_input_pred)?;
    let it: Vec<Vec<f64>> = iterates.iter().map(|i| i.p[..np].to_vec()).collect();
    d.set_item(
        "iterates",
        PyArray2::from_vec2(py, &it).unwrap_or_else(|_| PyArray2::zeros(py, [0, np], false)),
    )?;
    Ok(d.into_any().unbind())
}

/// The LQR of the preset's linearisation: `K`, `x_f`, `u_f` (`u = u_f - K (x - x_f)`)
/// and the weights it was designed with (`Q`'s diagonal, `R`).
#[pyfunction]
#[pyo3(signature = (preset, set = Vec::new()))]
fn lqr(py: Python<'_>, preset: &str, set: Vec<String>) -> PyResult<Py<PyAny>> {
    let p = load(preset, &set)?;
    let l = p
        .build_lqr()
        .map_err(|(field, why)| PyValueError::new_err(format!("{field}: {why}")))?;
    let n = 2 * p.machine.dof();
    let d = PyDict::new(py);
    d.set_item("K", PyArray1::from_slice(py, &l.k[..n]))?;
    d.set_item("x_f", PyArray1::from_slice(py, &l.x_f.as_slice()[..n]))?;
    d.set_item("u_f", l.u_f)?;
    let (q, r) = p.lqr_weights();
    d.set_item("Q", PyArray1::from_vec(py, q))?;
    d.set_item("R", r)?;
    Ok(d.into_any().unbind())
}

/// The keyword options of a study, read once each: an unknown one, or one of the wrong
/// type, is a `ValueError` naming it.
struct Options<'py> {
    study: &'static str,
    given: Option<Bound<'py, PyDict>>,
    known: Vec<&'static str>,
}

impl<'py> Options<'py> {
    fn value(&mut self, key: &'static str) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.known.push(key);
        match &self.given {
            None => Ok(None),
            Some(d) => Ok(d.get_item(key)?.filter(|v| !v.is_none())),
        }
    }

    fn typed<T: for<'a> FromPyObject<'a, 'py>>(
        &mut self,
        key: &'static str,
        what: &str,
    ) -> PyResult<Option<T>> {
        match self.value(key)? {
            None => Ok(None),
            Some(v) => v.extract::<T>().map(Some).map_err(|_| {
                PyValueError::new_err(format!(
                    "{}: {key} = {}: {what}",
                    self.study,
                    v.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            }),
        }
    }

    fn count(&mut self, key: &'static str, default: usize) -> PyResult<usize> {
        Ok(self
            .typed::<usize>(key, "a whole number (a count: 0, 1, 2, ...)")?
            .unwrap_or(default))
    }

    fn number(&mut self, key: &'static str, default: f64) -> PyResult<f64> {
        Ok(self.typed::<f64>(key, "a number")?.unwrap_or(default))
    }

    fn word(&mut self, key: &'static str) -> PyResult<Option<String>> {
        self.typed::<String>(key, "a string")
    }

    /// Refuse options this study does not take.
    fn finish(self) -> PyResult<()> {
        let Some(d) = self.given else { return Ok(()) };
        for (k, _) in d.iter() {
            let k: String = k.extract()?;
            if !self.known.contains(&k.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "{}: unknown option {k:?}; it takes {}",
                    self.study,
                    self.known.join(", ")
                )));
            }
        }
        Ok(())
    }
}

/// The study `kind` with the keyword `options` Python gave, defaults where none was
/// given (the same defaults as the command line's).
fn study_of(kind: &str, options: Option<Bound<'_, PyDict>>) -> PyResult<Study> {
    use pendulab_core::analysis::{
        BasinOptions, ContractionOptions, DisturbanceOptions, RobustnessGridOptions,
        MONTE_CARLO_SEED,
    };
    let study = match kind {
        "contraction" => "contraction",
        "basin" => "basin",
        "robustness" => "robustness",
        "disturbance" => "disturbance",
        "return-map" => "return-map",
        other => {
            return Err(PyValueError::new_err(format!(
                "study {other:?}: contraction, basin, robustness, disturbance or return-map"
            )))
        }
    };
    let mut o = Options {
        study,
        given: options,
        known: Vec::new(),
    };
    let s = match study {
        "contraction" => {
            let d = ContractionOptions::default();
            Study::Contraction(ContractionOptions {
                k0: o.count("k0", d.k0)?,
                radii: o.count("radii", d.radii)?,
                angles: o.count("angles", d.angles)?,
                r_max: o.typed::<f64>("r_max", "a number")?,
            })
        }
        "basin" => {
            let d = BasinOptions::default();
            let n = o.count("n", d.n_theta)?;
            Study::Basin {
                options: BasinOptions {
                    n_theta: n,
                    n_theta_dot: n,
                    theta_max: o.number("theta_max", d.theta_max)?,
                    theta_dot_max: o.number("theta_dot_max", d.theta_dot_max)?,
                    s0: o.number("s0", d.s0)?,
                    decisions: o.count("decisions", d.decisions)?,
                },
                with: o.word("with")?,
            }
        }
        "robustness" => {
            let d = RobustnessGridOptions::default();
            let x = o.word("x")?;
            let y = o.word("y")?;
            let span = o.number("span", d.span_percent)?;
            let n = o.count("n", d.n)?;
            let samples = o.typed::<usize>("samples", "a whole number of samples")?;
            let params = match o.value("params")? {
                None => None,
                Some(v) => Some(match v.extract::<String>() {
                    Ok(text) => text.split(',').map(|p| p.trim().to_string()).collect(),
                    Err(_) => v.extract::<Vec<String>>().map_err(|_| {
                        PyValueError::new_err(
                            "robustness: params: parameter names (a list of strings)",
                        )
                    })?,
                }),
            };
            let seed = o
                .typed::<u64>(
                    "seed",
                    "a seed (a whole number from 0 to 18446744073709551615)",
                )?
                .unwrap_or(MONTE_CARLO_SEED);
            let with = o.word("with")?;
            Study::robustness(x, y, span, n, samples, params, seed, with).map_err(value_error)?
        }
        "disturbance" => {
            let d = DisturbanceOptions::default();
            Study::Disturbance(DisturbanceOptions {
                max_magnitude: o.number("max_magnitude", d.max_magnitude)?,
                magnitudes: o.count("magnitudes", d.magnitudes)?,
                phases: o.count("phases", d.phases)?,
                ..d
            })
        }
        _ => Study::ReturnMap,
    };
    o.finish()?;
    Ok(s)
}

/// A study from Python: the `results.csv` columns, `summary.json` and (a contraction
/// test) `directions.csv`, exactly as `pendulab analyze` computes them, from typed
/// keyword options (the command line's defaults where none is given).
#[pyfunction]
#[pyo3(signature = (kind, preset, set = Vec::new(), options = None, progress = None))]
fn study(
    py: Python<'_>,
    kind: &str,
    preset: &str,
    set: Vec<String>,
    options: Option<Bound<'_, PyDict>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Py<PyAny>> {
    let study = study_of(kind, options)?;
    let p = load(preset, &set)?;
    let cancel = AtomicBool::new(false);
    // A callback's own failure (a Ctrl+C raised in it too), raised as it is.
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let last = Mutex::new(std::time::Instant::now());
    let report = |done: usize, total: usize| {
        let Some(cb) = &progress else { return };
        {
            let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
            if done < total && l.elapsed() < std::time::Duration::from_millis(50) {
                return;
            }
            *l = std::time::Instant::now();
        }
        Python::attach(|py| {
            if let Err(e) = cb.call1(py, (done, total)) {
                let mut r = raised.lock().unwrap_or_else(|e| e.into_inner());
                if r.is_none() {
                    *r = Some(e);
                }
                cancel.store(true, Ordering::Relaxed);
            }
        });
    };
    // The study on a thread of its own (and rayon's); this, the main thread, where
    // Python handles signals, looks for Ctrl+C meanwhile and cancels the study at one.
    let computed = std::thread::scope(|scope| {
        let job = scope.spawn(|| {
            let progress = pendulab_core::analysis::Progress {
                cancel: &cancel,
                report: &report,
                slices: None,
                shard: None,
            };
            pendulab_lab::studies::compute(&study, &p, &progress)
        });
        loop {
            if job.is_finished() {
                break job.join();
            }
            if let Err(e) = py.check_signals() {
                let mut r = raised.lock().unwrap_or_else(|e| e.into_inner());
                if r.is_none() {
                    *r = Some(e);
                }
                cancel.store(true, Ordering::Relaxed);
            }
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(20)));
        }
    })
    .map_err(|_| PyRuntimeError::new_err("the study panicked"))?;
    if let Some(e) = raised.lock().unwrap_or_else(|e| e.into_inner()).take() {
        return Err(e);
    }
    if cancel.load(Ordering::Relaxed) {
        return Err(PyRuntimeError::new_err("the study was stopped"));
    }
    let result = computed.map_err(value_error)?;
    let m = p.machine;
    let d = PyDict::new(py);
    let csv = String::from_utf8_lossy(&result.csv(m)).into_owned();
    d.set_item("results", pycolumns(py, &csv)?)?;
    let summary = serde_json::to_string(&result.summary(m)).unwrap_or_default();
    d.set_item("summary", json_to_py(py, &summary)?)?;
    if let pendulab_lab::study::AnalysisResult::Contraction(c) = &result {
        let dirs = String::from_utf8_lossy(&pendulab_lab::study::directions_csv(c, m)).into_owned();
        d.set_item("directions", pycolumns(py, &dirs)?)?;
    }
    d.set_item("kind", result.kind())?;
    Ok(d.into_any().unbind())
}

/// The extension module.
#[pymodule]
fn _pendulab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // numpy's C API once, now: taken later, its import would run Python code, where a
    // pending Ctrl+C would be raised inside the import.
    let _ = PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_function(wrap_pyfunction!(machines, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(settings, m)?)?;
    m.add_function(wrap_pyfunction!(preset_toml, m)?)?;
    m.add_function(wrap_pyfunction!(run_files, m)?)?;
    m.add_function(wrap_pyfunction!(model, m)?)?;
    m.add_function(wrap_pyfunction!(decision, m)?)?;
    m.add_function(wrap_pyfunction!(lqr, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add_class::<Simulation>()?;
    m.add_class::<Model>()?;
    m.add("ControllerError", m.py().get_type::<ControllerError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

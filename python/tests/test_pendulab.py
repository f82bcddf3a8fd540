"""pendulab from Python against the command line: the same files, the same messages,
your own controller on the same simulation, the model's derivatives, the studies."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import pendulab

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("PENDULAB_BIN", str(ROOT / "target" / "debug" / "pendulab"))


def cli(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True)


def cli_run(preset, sets, duration, out):
    """`pendulab run PRESET --set ... --duration D --no-timing --out OUT`, which must succeed."""
    args = ["run", preset, "--duration", str(duration), "--no-timing", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    done = cli(*args)
    assert done.returncode == 0, done.stderr


def csv_columns(path):
    lines = pathlib.Path(path).read_text().splitlines()
    head = lines[0].split(",")
    rows = [l.split(",") for l in lines[1:]]
    return {h: [r[i] for r in rows] for i, h in enumerate(head)}


def test_a_run_is_the_command_lines_files_byte_for_byte(tmp_path):
    sets = ["controller.tau_c=0.4", "plant.m2=1.7"]
    cli_run("ecp505-stabilize", sets, 3, tmp_path / "cli")
    r = pendulab.run("ecp505-stabilize", set=sets, duration=3, no_timing=True, out=tmp_path / "py")
    for name in ["trajectory.csv", "section.csv", "summary.json"]:
        want = (tmp_path / "cli" / name).read_bytes()
        assert r.files[name] == want, name
        assert (tmp_path / "py" / name).read_bytes() == want, name
    assert r.summary == json.loads((tmp_path / "cli" / "summary.json").read_text())
    # The columns are the files' numbers, exactly.
    cols = csv_columns(tmp_path / "cli" / "trajectory.csv")
    assert list(r.trajectory) == list(cols)
    for name, values in cols.items():
        got = r.trajectory[name]
        assert len(got) == len(values)
        assert all(float(v) == g for v, g in zip(values, got)), name
    assert r.section["k"].dtype == np.int64
    assert r.section["k"][-1] == r.summary["decisions"] - 1


def test_a_bad_override_is_the_command_lines_message():
    done = cli("run", "ecp505-stabilize", "--set", "plant.m2=-1", "--out", "/nonexistent/x")
    assert done.returncode == 2
    message = done.stderr.strip().removeprefix("error: ")
    with pytest.raises(ValueError) as e:
        pendulab.run("ecp505-stabilize", set=["plant.m2=-1"])
    assert str(e.value) == message
    with pytest.raises(ValueError) as e:
        pendulab.Simulation("ecp505-stabilize", set=["plant.m2=-1"])
    assert str(e.value) == message
    with pytest.raises(ValueError, match="unknown preset"):
        pendulab.preset("ecp505-stabilise")


def lqr_controller(preset, sets):
    g = pendulab.lqr(preset, set=sets)
    K, x_f, u_f = g["K"], g["x_f"], g["u_f"]

    def u(t, x):
        return u_f - K @ (x - x_f)

    return u


@pytest.mark.parametrize(
    "preset,sets",
    [
        ("ecp505-stabilize", ["controller.kind=lqr"]),
        # The force limit binds at the start: held and saturated as the built-in one.
        ("cart-pole-stabilize", ["controller.kind=lqr", "plant.force_limit=3", "initial.theta=0.2"]),
    ],
)
def test_a_python_lqr_reproduces_the_built_in_lqr(preset, sets):
    builtin = pendulab.run(preset, set=sets, duration=4, no_timing=True)
    mine = pendulab.run(preset, set=sets, duration=4, no_timing=True, controller=lqr_controller(preset, sets))
    names = [n for n in builtin.trajectory if n != "t"]
    assert mine.summary["status"] == builtin.summary["status"] == "completed"
    np.testing.assert_array_equal(mine.trajectory["t"], builtin.trajectory["t"])
    for n in names:
        np.testing.assert_allclose(mine.trajectory[n], builtin.trajectory[n], rtol=0, atol=1e-9, err_msg=n)
    inp = "force"
    assert inp in builtin.trajectory
    if "plant.force_limit=3" in sets:
        assert np.max(np.abs(builtin.trajectory[inp])) == 3.0
        assert np.max(np.abs(mine.trajectory[inp])) == 3.0
    np.testing.assert_array_equal(mine.section["t"], builtin.section["t"])


class Failing:
    def __init__(self, at):
        self.at, self.calls, self.resets = at, 0, 0

    def reset(self):
        self.resets += 1

    def __call__(self, t, x):
        self.calls += 1
        if self.calls > self.at:
            return 1.0 / 0.0
        return 0.0


def test_a_controller_that_raises_names_the_step_and_nothing_is_written(tmp_path):
    c = Failing(250)
    with pytest.raises(pendulab.ControllerError) as e:
        pendulab.run("ecp505-stabilize", controller=c, out=tmp_path / "out")
    assert "the controller raised at step 250 (t = 0.25 s): ZeroDivisionError" in str(e.value)
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    assert c.resets == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "value,want",
    [
        (float("nan"), "the controller returned NaN at step 0 (t = 0 s): the input (force) must be a finite number"),
        (np.array([1.0, 2.0]), "of shape (2,) at step 0 (t = 0 s): the input (force) is one number"),
        ("hello", "at step 0 (t = 0 s): the input (force) is one number"),
    ],
)
def test_a_controller_that_returns_no_number_is_refused(tmp_path, value, want):
    with pytest.raises(pendulab.ControllerError) as e:
        pendulab.run("ecp505-stabilize", controller=lambda t, x: value, out=tmp_path / "o")
    assert want in str(e.value)
    assert not (tmp_path / "o").exists()
    sim = pendulab.Simulation("ecp505-stabilize", controller=lambda t, x: value)
    with pytest.raises(pendulab.ControllerError):
        sim.step(10)


def test_one_number_in_an_array_is_an_input():
    r = pendulab.run("ecp505-open-loop", duration=0.2, controller=lambda t, x: np.array([0.5]))
    assert np.all(r.trajectory["force"] == 0.5)


def test_a_simulation_stepped_from_python_is_the_run():
    r = pendulab.run("ecp505-stabilize", duration=1, no_timing=True)
    sim = pendulab.Simulation("ecp505-stabilize")
    assert sim.names == ["s", "s_dot", "theta", "theta_dot"]
    sim.step()
    sim.step(499)
    assert sim.t == pytest.approx(0.5)
    i = 500
    want = np.array([r.trajectory[n][i] for n in sim.names])
    np.testing.assert_array_equal(sim.state, want)
    tr = sim.trajectory()
    assert len(tr["t"]) == 500
    np.testing.assert_array_equal(tr["theta"], r.trajectory["theta"][:500])
    # A kick moves it off the run; reset brings the preset's start back.
    sim.kick(0.5)
    sim.step(100)
    assert sim.state[2] != r.trajectory["theta"][600]
    sim.reset()
    assert sim.t == 0.0
    np.testing.assert_array_equal(sim.state, [0.0, 0.0, 0.3, 0.0])
    sim.reset([0.0, 0.0, 0.1, 0.0])
    assert sim.state[2] == 0.1
    with pytest.raises(ValueError, match="4 finite numbers"):
        sim.reset([0.0, 0.1])
    sim.torque = 0.2
    assert sim.torque == 0.2


def test_the_linearisation_is_the_models_derivative():
    for m in pendulab.machines():
        model = pendulab.model(m["default_preset"])
        n = 2 * model.dof
        x = np.array([0.1 + 0.07 * i for i in range(n)])
        u = 0.3
        A, B = model.linearize(x, u)
        assert A.shape == (n, n) and B.shape == (n, 1)

        def f(x, u):
            a = model.acceleration(x, u)
            out = np.empty(n)
            out[0::2] = x[1::2]
            out[1::2] = a
            return out

        h = 1e-6
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            col = (f(x + e, u) - f(x - e, u)) / (2 * h)
            np.testing.assert_allclose(A[:, j], col, rtol=1e-6, atol=1e-6, err_msg=f"{m['id']} column {j}")
        np.testing.assert_allclose(B[:, 0], (f(x, u + h) - f(x, u - h)) / (2 * h), rtol=1e-6, atol=1e-6)
        M = model.mass_matrix(x[0::2])
        np.testing.assert_allclose(M, M.T)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        # The PFL's input gives q_a'' = v, and its Z is what the model then does.
        v = 0.7
        psi, Z = model.pfl(x, v)
        a = model.acceleration(x, psi)
        assert a[0] == pytest.approx(v, abs=1e-9)
        np.testing.assert_allclose(a[1:], Z, atol=1e-9)
        # M q'' + h = B u.
        np.testing.assert_allclose(M @ a + model.bias(x[0::2], x[1::2]), [psi] + [0.0] * (model.dof - 1), atol=1e-9)


def test_the_nmpc_decision_is_the_runs_first():
    r = pendulab.run("cart-pole-stabilize", duration=2, no_timing=True)
    x0 = [r.trajectory[n][0] for n in ["x", "x_dot", "theta", "theta_dot"]]
    d = pendulab.decision("cart-pole-stabilize", x0)
    assert d["p"][0] == r.section["p1"][0] and d["p"][1] == r.section["p2"][0]
    assert d["cost"] == r.section["cost"][0]
    assert d["predictions"] == r.section["evaluations"][0] == len(d["iterates"])
    with pytest.raises(ValueError, match="only the NMPC"):
        pendulab.decision("ecp505-stabilize", [0, 0, 0.1, 0], set=["controller.kind=lqr"])


def test_the_catalogue_names_every_machine_and_preset():
    ms = pendulab.machines()
    # The command line's catalogue, machine by machine (an added machine is in both).
    listed = [l.split()[0] for l in cli("presets").stdout.splitlines() if l and not l.startswith(" ")]
    assert [m["id"] for m in ms] == listed and len(ms) >= 7
    e = pendulab.machine("ecp505")
    assert e["state"] == ["s", "s_dot", "theta", "theta_dot"]
    assert e["input"]["name"] == "force"
    assert any(p["name"] == "m2" and p["unit"] == "kg" for p in e["parameters"])
    assert "ecp505-stabilize" in e["presets"]
    assert sorted(sum((m["presets"] for m in ms), [])) == sorted(pendulab.presets())
    assert 'tau_c = 0.4' in pendulab.preset("ecp505-stabilize", set=["controller.tau_c=0.4"])


def test_the_studies_are_the_command_lines(tmp_path):
    cases = [
        ("basin", ["--n", "3", "--decisions", "4"], dict(n=3, decisions=4)),
        ("contraction", ["--k0", "1", "--radii", "3", "--angles", "8"], dict(k0=1, radii=3, angles=8)),
        ("robustness", ["--n", "3", "--set", "simulation.duration=2"], dict(n=3)),
        ("disturbance", ["--magnitudes", "3", "--phases", "2"], dict(magnitudes=3, phases=2)),
    ]
    for kind, flags, options in cases:
        out = tmp_path / kind
        done = cli("analyze", kind, "ecp505-stabilize", *flags, "--out", str(out))
        assert done.returncode == 0, done.stderr
        sets = ["simulation.duration=2"] if kind == "robustness" else None
        seen = []
        got = getattr(pendulab, kind)("ecp505-stabilize", set=sets, progress=lambda d, t: seen.append((d, t)), **options)
        assert got["summary"] == json.loads((out / "summary.json").read_text()), kind
        cols = csv_columns(out / "results.csv")
        assert list(got["results"]) == list(cols), kind
        for name, values in cols.items():
            col = got["results"][name]
            assert len(col) == len(values), (kind, name)
            if col.dtype.kind in "if":
                for v, g in zip(values, col):
                    assert (v == "" and np.isnan(g)) or float(v) == g, (kind, name, v, g)
            else:
                assert list(col) == values, (kind, name)
        assert seen and seen[-1][0] == seen[-1][1], kind
    with pytest.raises(ValueError, match="basin: n = 'many': a whole number"):
        pendulab.basin("ecp505-stabilize", n="many")
    with pytest.raises(ValueError, match='basin: unknown option "radii"; it takes n, theta_max'):
        pendulab.basin("ecp505-stabilize", radii=3)


def test_the_students_lqr_example_matches_pendulabs(tmp_path):
    import importlib.util

    path = ROOT / "examples" / "python" / "student_lqr.py"
    spec = importlib.util.spec_from_file_location("student_lqr", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    png = tmp_path / "student_lqr.png"
    K, theirs, runs = example.main(str(png))
    # pendulab's LQR linearises by central differences, the student's exactly.
    np.testing.assert_allclose(K, theirs, rtol=1e-5)
    assert png.stat().st_size > 10_000
    for name, r in runs.items():
        assert r.summary["status"] == "completed", name
        assert r.summary["converged"], name
    student, builtin = runs["student LQR (numpy)"], runs["pendulab LQR"]
    np.testing.assert_allclose(student.trajectory["theta"], builtin.trajectory["theta"], atol=1e-6)
    assert student.summary["controller"] == "external"


def test_python_keeps_its_own_sigint_after_runs_and_studies(tmp_path):
    # The command line's handler (exit 130, "interrupted after...") is the binary's:
    # after a run written to a folder and a study, Ctrl+C is still KeyboardInterrupt.
    code = f"""
import os, signal, sys, time
import pendulab
pendulab.run("ecp505-stabilize", duration=0.5, out={str(tmp_path / 'run')!r})
pendulab.basin("ecp505-stabilize", n=3, decisions=2, progress=False)
try:
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(2)
    print("not interrupted")
except KeyboardInterrupt:
    print("KeyboardInterrupt")
"""
    done = subprocess.run([os.sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "KeyboardInterrupt", (done.stdout, done.stderr)
    assert "interrupted after" not in done.stderr


def test_settings_describe_every_field_a_preset_writes_and_the_docstring_lists_them():
    import tomllib

    keys = {s["key"] for s in pendulab.settings()}
    for name in pendulab.presets():
        t = tomllib.loads(pendulab.preset(name))
        for table in ("controller", "simulation"):
            for k in t[table]:
                assert f"{table}.{k}" in keys, (name, table, k)
    for s in pendulab.settings():
        assert s["key"] in pendulab.run.__doc__
        assert s["help"] and s["range"] and s["default"]


def _interrupt_after(call, wait=0.3, set_up=""):
    """Run `call` in a fresh interpreter, send it SIGINT after `wait` s from outside (as
    Ctrl+C does), and return what it printed and how long the interrupt took. The wait
    falls inside every call below on any build: a release build of the package takes
    0.8 s for the shortest (the 5000 s run) and 1.3 s for the basin, which at a wait of
    1.5 s had finished before the signal."""
    import signal
    import sys
    import time

    code = f"""
import sys, time, pendulab
{set_up}
print("ready", flush=True)
try:
    {call}
    print("done", flush=True)
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
print("alive", flush=True)
"""
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(wait)
    t0 = time.time()
    p.send_signal(signal.SIGINT)
    line = p.stdout.readline().strip()
    took = time.time() - t0
    rest = p.stdout.read()
    p.wait(timeout=60)
    return line, took, rest, p.returncode


@pytest.mark.parametrize(
    "call",
    [
        'pendulab.basin("ecp505-stabilize", n=60, decisions=20, progress=False)',
        'pendulab.Simulation("ecp505-stabilize").step(10**8)',
        'pendulab.run("ecp505-stabilize", duration=5000)',
        'pendulab.run("ecp505-stabilize", set=["initial.theta=0"], duration=5000, controller=lambda t, x: 0.0)',
        'pendulab.run("ecp505-stabilize", duration=1); time.sleep(30)',
    ],
)
def test_ctrl_c_during_a_long_call_is_keyboard_interrupt_within_two_tenths_and_python_goes_on(call):
    line, took, rest, code = _interrupt_after(call)
    assert line == "KeyboardInterrupt", (call, line, rest)
    assert took < 0.2, (call, took)
    assert "alive" in rest and code == 0, (call, rest, code)


def test_a_controllers_keyboard_interrupt_and_system_exit_are_raised_as_they_are(tmp_path):
    for exc in (KeyboardInterrupt, SystemExit):
        calls = [0]

        def f(t, x):
            calls[0] += 1
            if calls[0] == 100:
                raise exc
            return 0.0

        with pytest.raises(exc):
            pendulab.run("ecp505-stabilize", set=["initial.theta=0"], duration=2, controller=f, out=tmp_path / "o")
        assert not (tmp_path / "o").exists(), "nothing is written"
    # An ordinary exception is still the controller's failure.
    with pytest.raises(pendulab.ControllerError):
        pendulab.run("ecp505-stabilize", duration=1, controller=lambda t, x: 1 / 0)


def test_a_runs_columns_take_their_own_size_and_a_run_past_the_budget_is_refused():
    import resource

    pendulab.run("ecp505-stabilize", duration=1)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    r = pendulab.run("ecp505-stabilize", duration=400)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    cols = sum(v.nbytes for v in r.trajectory.values())
    assert cols == len(r.trajectory["t"]) * 8 * 8 and len(r.trajectory["t"]) == 400000
    assert after - before <= 1.5 * cols + 8e6, (after - before, cols)
    # Refused before it starts, naming the budget and how to keep fewer rows.
    with pytest.raises(ValueError, match=r"more than max_bytes = .*record_every=\d+"):
        pendulab.run("ecp505-stabilize", duration=1e5)
    with pytest.raises(ValueError, match="record_every"):
        pendulab.run("ecp505-stabilize", duration=1, record_every=0)
    thin = pendulab.run("ecp505-stabilize", duration=2, record_every=10, no_timing=True)
    assert len(thin.trajectory["t"]) == 200
    done = cli("run", "ecp505-stabilize", "--duration", "2", "--every", "10", "--no-timing", "--out", "/tmp/pendulab-every-test")
    assert done.returncode == 0, done.stderr
    assert thin.files["trajectory.csv"] == pathlib.Path("/tmp/pendulab-every-test/trajectory.csv").read_bytes()


def test_a_simulation_keeps_a_bounded_history_and_checks_what_it_is_given():
    s = pendulab.Simulation("ecp505-stabilize", history=1000)
    s.step(5000)
    tr = s.trajectory()
    assert len(tr["t"]) == 1000 and tr["t"][-1] == pytest.approx(s.t - s.dt)
    assert len(pendulab.Simulation("ecp505-stabilize", history=0).trajectory()["t"]) == 0
    with pytest.raises(ValueError, match="run"):
        s.run(1e300)
    with pytest.raises(ValueError, match="step"):
        s.step(10**10)
    with pytest.raises(ValueError, match="state: .*initial"):
        s.reset([10, 0, 3.0, 0])
    with pytest.raises(ValueError, match="kick"):
        s.kick(1e300)
    with pytest.raises(ValueError, match="torque"):
        s.torque = 1e300
    with pytest.raises(ValueError, match="x: .*initial"):
        pendulab.decision("ecp505-stabilize", [0, 0, 1e300, 0])
    with pytest.raises(ValueError, match="progress=5"):
        pendulab.basin("ecp505-stabilize", n=3, decisions=2, progress=5)


def test_the_stub_and_py_typed_are_installed_and_name_what_the_extension_has():
    import ast
    import inspect
    import pathlib

    from pendulab import _pendulab

    here = pathlib.Path(pendulab.__file__).parent
    assert (here / "py.typed").is_file(), "py.typed is not installed"
    stub = ast.parse((here / "_pendulab.pyi").read_text())
    declared = {}
    for node in stub.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            declared[node.name] = node
        elif isinstance(node, ast.AnnAssign):
            declared[node.target.id] = node
    public = {n for n in dir(_pendulab) if not n.startswith("_")} | {"__version__"}
    assert public == set(declared), f"only in the extension: {public - set(declared)}; only in the stub: {set(declared) - public}"
    for name in ("Simulation", "Model"):
        real = {n for n in dir(getattr(_pendulab, name)) if not n.startswith("_")}
        stubbed = set()
        for item in declared[name].body:
            if isinstance(item, ast.FunctionDef) and not item.name.startswith("_"):
                stubbed.add(item.name)
            elif isinstance(item, ast.AnnAssign):
                stubbed.add(item.target.id)
        assert real == stubbed, f"{name}: only in the extension {real - stubbed}, only in the stub {stubbed - real}"
    # The functions' parameters in the stub are the extension's, in order.
    for name, node in declared.items():
        if isinstance(node, ast.FunctionDef):
            sig = inspect.signature(getattr(_pendulab, name))
            assert [a.arg for a in node.args.args] == list(sig.parameters), name


def test_a_run_with_sensors_has_the_measured_and_estimated_columns_of_the_files(tmp_path):
    sets = ["actuator.lag=0.005", "sensors.seed=3"]
    cli_run("ecp505-encoders", sets, 2, tmp_path / "cli")
    r = pendulab.run("ecp505-encoders", set=sets, duration=2, no_timing=True)
    for name in ["trajectory.csv", "section.csv", "summary.json"]:
        assert r.files[name] == (tmp_path / "cli" / name).read_bytes(), name
    for col in ["s_meas", "theta_meas", "theta_dot_est", "force_cmd"]:
        assert col in r.trajectory, col
    assert "theta_dot_meas" not in r.trajectory
    # A measurement is a whole number of encoder counts; the estimate is near the truth.
    counts = r.trajectory["theta_meas"] / (2 * np.pi / 4096)
    assert np.all(np.abs(counts - np.round(counts)) < 1e-6)
    err = r.trajectory["theta_dot_est"] - r.trajectory["theta_dot"]
    rms = float(np.sqrt(np.mean(err**2)))
    assert rms == pytest.approx(r.summary["estimation"]["rms"]["theta_dot"], rel=1e-9)
    assert r.summary["estimation"]["kind"] == "ekf"


def test_a_stepped_simulation_shows_its_measurement_and_estimate():
    sim = pendulab.Simulation("ecp505-encoders")
    sim.step(50)
    z, xe, x = sim.measurement, sim.estimate, sim.state
    assert np.isnan(z[1]) and np.isnan(z[3]) and np.isfinite(z[0]) and np.isfinite(z[2])
    assert abs(xe[2] - x[2]) < 0.01 and abs(z[2] - x[2]) < 0.02
    plain = pendulab.Simulation("ecp505-stabilize")
    plain.step(5)
    assert plain.measurement is None and plain.estimate is None


def test_a_python_controller_receives_the_estimate_the_built_in_one_would_use():
    seen = []

    def f(t, x):
        seen.append(x.copy())
        return 0.0

    r = pendulab.run("ecp505-encoders", duration=0.05, controller=f, no_timing=True)
    est = np.column_stack([r.trajectory[n + "_est"] for n in ["s", "s_dot", "theta", "theta_dot"]])
    assert len(seen) >= len(est) - 1
    for k in range(len(est) - 1):
        assert np.array_equal(seen[k], est[k]), k
    # Not the truth: the encoders' counts and the filter's velocities.
    assert not np.array_equal(seen[5], np.array([r.trajectory[n][5] for n in ["s", "s_dot", "theta", "theta_dot"]]))

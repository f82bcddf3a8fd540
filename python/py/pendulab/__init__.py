"""pendulab from Python: the machines, the low-dimensional NMPC of Chemori & Alamir,
your own controller on the same simulation the app uses, and the studies.

    >>> import pendulab
    >>> r = pendulab.run("ecp505-stabilize", set=["controller.tau_c=0.4"])
    >>> r.summary["status"], r.trajectory["theta"][-1]

Everything goes through pendulab's own code: `run` gives exactly the files
`pendulab run` writes, the studies exactly `pendulab analyze`'s, and a bad override the
command line's message (as a ValueError).
"""

from __future__ import annotations

import os
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from . import _pendulab
from ._pendulab import ControllerError, Model, Simulation, __version__

__all__ = [
    "ControllerError",
    "Model",
    "Run",
    "Simulation",
    "__version__",
    "basin",
    "contraction",
    "decision",
    "disturbance",
    "lqr",
    "machine",
    "machines",
    "model",
    "preset",
    "presets",
    "robustness",
    "run",
    "settings",
]

Controller = Callable[[float, np.ndarray], float]


def machines() -> List[dict]:
    """Every machine: its coordinates, state names and units, input, parameters (names,
    units, ranges, defaults) and shipped presets."""
    return _pendulab.machines()


def machine(id: str) -> dict:
    """One machine by its id (`ecp505`, `cart-pole`, ...)."""
    for m in _pendulab.machines():
        if m["id"] == id:
            return m
    ids = ", ".join(m["id"] for m in _pendulab.machines())
    raise ValueError(f"unknown machine `{id}`: the machines are {ids}")


def settings() -> List[dict]:
    """Every field of `[controller]`, `[simulation]`, `[sensors]`, `[actuator]` and
    `[estimator]` a preset and `set=` take: its
    `key`, `label`, `unit`, `range`, `rule`, `default`, `help`, which runs read it
    (`read_by`) and when a change acts in the app (`acts`). The same description the
    command line validates against and the app's Parameters panel draws."""
    return _pendulab.settings()


def _settings_doc() -> str:
    """The settings as a numpydoc-style list, for the docstrings that take `set`."""
    lines = []
    for s in _pendulab.settings():
        unit = f" {s['unit']}" if s["unit"] else ""
        rule = f"; {s['rule']}" if s["rule"] else ""
        lines.append(f"    {s['key']} : {s['range']}{unit}{rule}, default {s['default']}")
        lines.append(f"        {s['help']}")
    return "\n".join(lines)


def presets() -> List[str]:
    """The shipped presets' names."""
    return list(_pendulab.presets())


def preset(name: str, set: Sequence[str] = ()) -> str:
    """The preset `name` (a shipped name or a TOML file) with `--set` overrides, as the
    TOML `pendulab run` simulates; a bad override raises ValueError with the command
    line's message."""
    return _pendulab.preset_toml(name, list(set))


def _set_list(set: Union[Sequence[str], str, None]) -> List[str]:
    if set is None:
        return []
    if isinstance(set, str):
        return [set]
    return list(set)


class Run:
    """A run's results: `trajectory` and `section` (numpy columns under the CSV's names),
    `summary` (the dict of `summary.json`), `files` (the files' exact bytes)."""

    def __init__(self, d: dict):
        self.trajectory: Dict[str, np.ndarray] = d["trajectory"]
        self.section: Dict[str, np.ndarray] = d["section"]
        self.summary: dict = d["summary"]
        self.preset: str = d["preset"]
        self._files: Dict[str, bytes] = d["files"]
        self._trajectory_text = d["trajectory_text"]

    @property
    def files(self) -> Dict[str, bytes]:
        """The files `pendulab run` writes, name to exact bytes (trajectory.csv is
        formatted from the run's records when first asked for)."""
        if "trajectory.csv" not in self._files:
            text = self._trajectory_text.csv(self.trajectory)
            self._files = {"trajectory.csv": text, **self._files}
        return self._files

    def save(self, out: Union[str, os.PathLike]) -> None:
        """Write the three files into the folder `out` (as `pendulab run --out` does)."""
        os.makedirs(out, exist_ok=True)
        for name, data in self.files.items():
            with open(os.path.join(out, name), "wb") as f:
                f.write(data)

    def __repr__(self) -> str:
        s = self.summary
        return f"<pendulab.Run {s.get('status')} after {s.get('final_time')} s, {s.get('decisions')} decisions>"


def run(
    preset: str,
    set: Union[Sequence[str], str, None] = None,
    duration: Optional[float] = None,
    controller: Optional[Controller] = None,
    out: Union[str, os.PathLike, None] = None,
    no_timing: bool = False,
    record_every: int = 1,
    max_bytes: int = 2 << 30,
) -> Run:
    """Simulate `preset` as `pendulab run` does.

    Parameters
    ----------
    preset : str
        A shipped preset's name (`pendulab.presets()`) or a TOML file.
    set : list of str, optional
        `--set` overrides, `["controller.tau_c=0.5", "plant.m2=1.7"]` (see below).
    duration : float, optional
        Overrides `simulation.duration` (s).
    controller : callable, optional
        Your own controller: `u = f(t, x)` (`x` in the CSV's state order, a fresh numpy
        array each call: the true state, or, with `[sensors]`, the estimate the
        built-in controller would use, from the preset's `[estimator]`) or an object with `__call__` and optional `reset()`, asked once
        per plant step and held over it, saturated at the machine's input limit like the
        built-in controllers; it replaces the preset's controller (the section is still
        marked every `tau_c`). If it raises an `Exception`, or returns NaN or more than
        one number, `ControllerError` names the step and nothing is written; a
        `KeyboardInterrupt` or `SystemExit` it raises is raised as it is.
    out : path, optional
        Also write the files there, whole (as `pendulab run --out`).
    no_timing : bool
        Write decision times as 0 (byte-identical repeats).
    record_every : int
        Keep every `record_every`-th plant step of the trajectory (`--every`).
    max_bytes : int
        The most the trajectory's numpy columns may take (default 2 GiB): a run that
        would keep more is refused before it starts, saying how to keep fewer rows.

    Returns
    -------
    Run
        `trajectory` and `section` (numpy columns under the CSV's names), `summary`,
        `files` (the exact bytes `pendulab run` writes).

    Raises
    ------
    ValueError
        A bad preset, override or option, with the command line's message.
    ControllerError
        Your controller failed.
    KeyboardInterrupt
        Ctrl+C during the run (within a few hundredths of a second; nothing written)."""
    d = _pendulab.run_files(
        preset,
        _set_list(set),
        duration,
        controller,
        None if out is None else os.fspath(out),
        no_timing,
        record_every,
        max_bytes,
    )
    return Run(d)


def model(preset: str, set: Union[Sequence[str], str, None] = None, which: str = "plant") -> Model:
    """The model of `preset` (`which="controller"` for the controller's own): `M(q)`,
    `h(q, q')`, the PFL's `(Psi, Z)`, accelerations and the exact linearisation `(A, B)`."""
    return _pendulab.model(preset, _set_list(set), which)


def decision(preset: str, x: Sequence[float], set: Union[Sequence[str], str, None] = None, target: int = 0) -> dict:
    """The NMPC's decision from state `x` with the preset's settings: `p`, `cost`,
    `iterations`, `predictions`, `status`, `predicted_eta`, the optimiser's `iterates`."""
    return _pendulab.decision(preset, [float(v) for v in x], _set_list(set), target)


def lqr(preset: str, set: Union[Sequence[str], str, None] = None) -> dict:
    """The preset's LQR: `K`, `x_f`, `u_f` with `u = u_f - K (x - x_f)`."""
    return _pendulab.lqr(preset, _set_list(set))


def _progress(progress):
    """A callback `(done, total)`: the caller's, a tqdm bar when tqdm is installed
    (`progress=None` or `True`), or none (`progress=False`)."""
    if progress is False:
        return None, None
    if callable(progress):
        return progress, None
    if progress is not None and progress is not True:
        raise ValueError(
            f"progress={progress!r}: a callable (done, total), True or None for a tqdm bar, or False for none"
        )
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None, None
    bar = tqdm(total=0, unit="runs", leave=False)

    def update(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar


def _study(kind: str, preset: str, set, progress, **options) -> dict:
    if "with_" in options:
        options["with"] = options.pop("with_")
    cb, bar = _progress(progress)
    try:
        return _pendulab.study(kind, preset, _set_list(set), options, cb)
    finally:
        if bar is not None:
            bar.close()


def contraction(preset: str, set=None, progress=None, **options) -> dict:
    """Proposition 1's contraction test (`pendulab analyze contraction`): options
    `k0`, `radii`, `angles`, `r_max`. Returns `results` (columns of results.csv),
    `directions` (of directions.csv) and `summary`."""
    return _study("contraction", preset, set, progress, **options)


def basin(preset: str, set=None, progress=None, **options) -> dict:
    """The basin of attraction (`pendulab analyze basin`): options `n`, `theta_max`,
    `theta_dot_max`, `s0`, `decisions`, `with_` (a variant, `"controller.kind=lqr"`)."""
    return _study("basin", preset, set, progress, **options)


def robustness(preset: str, set=None, progress=None, **options) -> dict:
    """Robustness to plant parameters (`pendulab analyze robustness`): a grid (`x`, `y`,
    `span`, `n`) or Monte-Carlo (`samples`, `params`, `seed`)."""
    return _study("robustness", preset, set, progress, **options)


def disturbance(preset: str, set=None, progress=None, **options) -> dict:
    """Disturbance margins (`pendulab analyze disturbance`): options `max_magnitude`,
    `magnitudes`, `phases`."""
    return _study("disturbance", preset, set, progress, **options)


# The settings `set=` takes, written into the docstrings from their one description.
run.__doc__ = (run.__doc__ or "") + "\n\n    Settings of `set` (and the machine's `plant.*`, `model.*`, `initial.*`):\n\n" + _settings_doc()

"""Type stub of the compiled extension `pendulab._pendulab` (the public API is `pendulab`)."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class ControllerError(RuntimeError):
    """Your controller raised an `Exception`, returned NaN or more than one number."""

class Simulation:
    """A simulation stepped from Python: the preset's plant and controller (or yours)."""

    def __init__(
        self,
        preset: str,
        set: Sequence[str] = ...,
        controller: Optional[Callable[[float, npt.NDArray[np.float64]], float]] = ...,
        history: int = ...,
    ) -> None: ...
    def step(self, n: int = 1) -> npt.NDArray[np.float64]:
        """Advance `n` plant steps; returns the state."""
    def run(self, seconds: float) -> npt.NDArray[np.float64]:
        """Advance `seconds` of simulated time; returns the state."""
    @property
    def state(self) -> npt.NDArray[np.float64]:
        """The true state (CSV order)."""
    @property
    def measurement(self) -> Optional[npt.NDArray[np.float64]]:
        """The latest measurement the controller had (CSV order, NaN where not
        measured), or None without `[sensors]`."""
    @property
    def estimate(self) -> Optional[npt.NDArray[np.float64]]:
        """The state the controller used at the latest step (the estimator's), or None
        without sensors, an actuator or an estimator."""
    @property
    def t(self) -> float:
        """Simulated time (s)."""
    @property
    def dt(self) -> float:
        """Plant step (s)."""
    @property
    def status(self) -> str:
        """"running", "fell", the limit's name or "diverged"."""
    @property
    def names(self) -> List[str]:
        """State names (CSV order)."""
    def reset(self, state: Optional[Sequence[float]] = None) -> None:
        """Start again from the preset's initial state, or from `state` at time 0."""
    def kick(self, magnitude: float, length: float = 0.05) -> None:
        """A torque impulse on the first unactuated joint, now (N m for `length` s)."""
    torque: float
    """A torque held on the first unactuated joint until changed (N m, in [-1e4, 1e4])."""
    def trajectory(self) -> Dict[str, npt.NDArray[np.float64]]:
        """The rows kept: `t`, the state columns, the input, the reference, the push."""

class Model:
    """A machine's model (the plant's, or the controller's own)."""

    @property
    def dof(self) -> int:
        """Degrees of freedom."""
    def mass_matrix(self, q: Sequence[float]) -> npt.NDArray[np.float64]:
        """`M(q)` (coordinates in order `q_a, q_na...`)."""
    def bias(self, q: Sequence[float], qd: Sequence[float]) -> npt.NDArray[np.float64]:
        """`h(q, q')`: Coriolis, centrifugal, gravity and friction forces."""
    def pfl(self, x: Sequence[float], v: float) -> Tuple[float, npt.NDArray[np.float64]]:
        """`(Psi(x, v), Z)` of the partial feedback linearisation for `q_a'' = v`."""
    def acceleration(self, x: Sequence[float], u: float = 0.0) -> npt.NDArray[np.float64]:
        """The accelerations `q''` under input `u`."""
    def linearize(
        self, x: Sequence[float], u: float = 0.0
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """`(A, B)` of `x' = f(x, u)` at `(x, u)`, exact (dual numbers)."""

def machines() -> List[Dict[str, Any]]: ...
def presets() -> List[str]: ...
def settings() -> List[Dict[str, Any]]: ...
def preset_toml(preset: str, set: Sequence[str] = ...) -> str: ...
def run_files(
    preset: str,
    set: Sequence[str] = ...,
    duration: Optional[float] = ...,
    controller: Optional[Callable[[float, npt.NDArray[np.float64]], float]] = ...,
    out: Optional[str] = ...,
    no_timing: bool = ...,
    record_every: int = ...,
    max_bytes: int = ...,
) -> Dict[str, Any]: ...
def model(preset: str, set: Sequence[str] = ..., which: str = ...) -> Model: ...
def decision(preset: str, x: Sequence[float], set: Sequence[str] = ..., target: int = ...) -> Dict[str, Any]: ...
def lqr(preset: str, set: Sequence[str] = ...) -> Dict[str, Any]: ...
def study(
    kind: str,
    preset: str,
    set: Sequence[str] = ...,
    options: Optional[Dict[str, Any]] = ...,
    progress: Optional[Callable[[int, int], None]] = ...,
) -> Dict[str, Any]: ...

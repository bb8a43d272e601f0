"""The typed results of `simulate`, `design` and `diagnose`: the library's own results (the
Rust structs behind `gimbal simulate --json`, `gimbal design --json` and `gimbal diagnose
--json`), field for field, in SI units. `as_dict()` gives each as the command's JSON has it, key
for key and number for number.

A figure the run cannot give (no gain crossover, a settling time not reached, the step
metrics of a sine command) is None, as the command's JSON writes it null.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

import numpy as np


def plain(value: Any) -> Any:
    """The library's objects as the command's JSON holds them: a number that is not finite is
    None (JSON's null), pairs and tuples are lists."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


@dataclass(frozen=True)
class LoopMetrics:
    """The loop's linear figures (`margins=True`): margins of the sampled loop broken at the
    plant input and the closed loop's bandwidth, on the plant's linearisation at rest with the
    run's parameters. Saturation and friction are absent from them."""

    #: Phase margin at the gain crossover (deg); None when the loop gain never crosses 1.
    phase_margin_deg: float | None
    #: Gain margin at the phase crossover (dB); None when the phase never crosses -180 deg.
    gain_margin_db: float | None
    #: Gain crossover (Hz).
    crossover_hz: float | None
    #: -3 dB bandwidth of the closed loop from rate command to measured rate (Hz).
    bandwidth_hz: float | None


@dataclass(frozen=True, eq=False)
class Trace:
    """The recorded closed-loop run (`arrays=True`): row k at `time[k]`, the plant's outputs
    there and the command applied from there on."""

    #: Time (s).
    time: np.ndarray
    #: Commanded rate (rad/s).
    rate_cmd: np.ndarray
    #: True load rate (rad/s).
    omega: np.ndarray
    #: Measured rate (rad/s).
    omega_meas: np.ndarray
    #: Controller output applied from this time on (V).
    u_cmd: np.ndarray
    #: Winding current (A).
    current: np.ndarray
    #: Whether the amplifier was at the bus voltage.
    amp_saturated: np.ndarray

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trace):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in dataclasses.fields(self))


@dataclass(frozen=True)
class Simulation:
    """A run of the closed loop (`simulate`): its step-response metrics, the plant parameters
    the design model does not share, and, when asked for, the loop's linear figures and the
    trace."""

    #: Law that ran (classical, pole_placement or lqr).
    law: str
    #: Filterset of the classical law; None for the state-feedback laws.
    filterset: str | None
    #: Stepping order of the master (gauss-seidel or jacobi).
    master: str
    #: Commanded step (rad/s); None for other commands, and so are the step metrics.
    step_rad_s: float | None
    #: 10-90 % rise time against the command (s).
    rise_time_s: float | None
    #: Overshoot above the command (%).
    overshoot_percent: float | None
    #: 2 % settling time against the command (s); None when not reached.
    settling_time_s: float | None
    #: RMS of the rate's error against the command over the run (rad/s).
    tracking_error_rms_rad_s: float | None
    #: Largest |rate - command| over the run (rad/s).
    tracking_error_max_rad_s: float | None
    #: Largest |current| (A).
    peak_current_a: float | None
    #: Whether the amplifier reached the bus voltage.
    saturated: bool
    #: Rate at the end (rad/s).
    final_rate_rad_s: float | None
    #: Plant parameters set that the state-feedback design model keeps at other values.
    design_model_differs: list[str]
    #: With `margins=True`: the loop's linear figures.
    linear: LoopMetrics | None = None
    #: With `arrays=True`: the recorded run.
    trace: Trace | None = field(default=None, repr=False)

    @classmethod
    def of(cls, figures: dict, columns: list[tuple[str, list[float]]] | None) -> Simulation:
        """From the library's run (its figures, and the trace's columns when recorded)."""
        figures = plain(figures)
        linear = figures.pop("linear", None)
        trace = None
        if columns is not None:
            arrays = {name: np.asarray(values) for name, values in columns}
            arrays["amp_saturated"] = arrays["amp_saturated"].astype(bool)
            trace = Trace(**arrays)
        return cls(**figures, linear=None if linear is None else LoopMetrics(**linear), trace=trace)

    def as_dict(self) -> dict:
        """The run as `gimbal simulate --json` prints it (the trace is not part of it)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in ("linear", "trace")}
        if self.linear is not None:
            out["linear"] = dataclasses.asdict(self.linear)
        return out


def _poles(pairs: list[list[float]]) -> np.ndarray:
    return np.array([complex(re, im) for re, im in pairs], dtype=complex)


@dataclass(frozen=True, eq=False)
class Design:
    """A state-feedback and observer design (`design`): `u = -K x + N r`, the observer
    `x' = A x + B u + L (y - C x)`, their poles and the checks."""

    #: Design model description.
    model: str
    #: State names.
    states: list[str]
    #: place or lqr.
    method: str
    #: State-feedback gain.
    K: np.ndarray
    #: Observer gain.
    L: np.ndarray
    #: Reference scaling H_k(0)^-1.
    N: float
    #: Eigenvalues of A - B K (rad/s).
    closed_loop_poles: np.ndarray
    #: Eigenvalues of A - L C (rad/s).
    observer_poles: np.ndarray
    #: PBH controllability of (A, B).
    controllable: bool
    #: Smallest relative singular value of the PBH test for (A, B).
    controllability_margin: float
    #: PBH observability of (A, C).
    observable: bool
    #: Smallest relative singular value of the PBH test for (A, C).
    observability_margin: float
    #: Relative residual of the Riccati equation (LQR only).
    riccati_residual: float | None
    #: The LQR state weights used (LQR only).
    q: list[float] | None
    #: The LQR input weight used (LQR only).
    r: float | None

    @classmethod
    def of(cls, design: dict) -> Design:
        """From the library's design."""
        d = plain(design)
        d["K"], d["L"] = np.asarray(d["K"], dtype=float), np.asarray(d["L"], dtype=float)
        d["closed_loop_poles"] = _poles(d["closed_loop_poles"])
        d["observer_poles"] = _poles(d["observer_poles"])
        return cls(**d)

    def as_dict(self) -> dict:
        """The design as `gimbal design --json` prints it."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["K"], out["L"] = self.K.tolist(), self.L.tolist()
        for name in ("closed_loop_poles", "observer_poles"):
            out[name] = [[p.real, p.imag] for p in out[name]]
        return out

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Design):
            return NotImplemented
        return self.as_dict() == other.as_dict()


def _view(value: Any) -> Any:
    """A nested result as a `Fields` (a dict) or a list of them; anything else as it is."""
    if isinstance(value, dict):
        return Fields(value)
    if isinstance(value, list):
        return [_view(v) for v in value]
    return value


class Fields(Mapping[str, Any]):
    """A result of the library, read-only, its fields as attributes (`finding.effect`) and by
    key (a parameter's dotted name, `extended_parameters[PlantParam.X.value]`, where the name is no
identifier); nested results
    likewise. Equal to the dict of the command's JSON it mirrors."""

    __slots__ = ("_fields",)

    def __init__(self, fields: Mapping[str, Any]):
        object.__setattr__(self, "_fields", dict(fields))

    def __getattr__(self, name: str) -> Any:
        try:
            return _view(self._fields[name])
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no field {name!r} (it has {', '.join(self._fields)})") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is read-only")

    def __getitem__(self, key: str) -> Any:
        return _view(self._fields[key])

    def __iter__(self) -> Iterator[str]:
        return iter(self._fields)

    def __len__(self) -> int:
        return len(self._fields)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(self._fields)})"

    def as_dict(self) -> dict:
        """The result as the command's JSON has it (a copy)."""
        return plain(self._fields)


class Diagnosis(Fields):
    """A diagnosis (`diagnose`): `kind` is `frf` for a measured frequency response (its
    `findings`, `baseline` and `extended` errors, `unexplained`, `data_findings`,
    `uncertainty`, ...) or `time` for time records (`records`, `findings`,
    `calibrated_parameters`, `gain`, `validation`, `rigid_body`, `uncertainty`, ...), the fields
    of `gimbal diagnose --json` (docs/diagnosis.md says what each means)."""

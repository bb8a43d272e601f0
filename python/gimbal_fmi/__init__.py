"""The gimbal azimuth drive's FMUs from Python.

Each function runs the `gimbal` command of the same name in-process (the Rust code of the
command line, through the native module): its keyword arguments become the command's typed
arguments (read with the command line's own readers of law names, choices and rate commands; no
argv), and it returns the library's typed result, not text read back: `simulate` a
`Simulation`, `design` a `Design`, `diagnose` a `Diagnosis` (their `as_dict()` is what `gimbal
... --json` prints, bit for bit), `frf` and `frf_estimate` the response as numpy arrays (the
numbers the command's CSV holds). A refused input raises `GimbalError` with the command
line's reason, the setting named by its keyword argument (`law="lqx": ... is none of`,
`params load.inerta: neither FMU has ...`) where the library or the argument parser names it.
The FMUs are loaded once per process.

    >>> import gimbal_fmi
    >>> gimbal_fmi.simulate(law="lqr", params={"load.inertia": 0.3}).rise_time_s

Units are SI: rad/s, s, A, V, Hz for frequencies.
"""

from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from . import _native
from ._native import GimbalError
from .results import Design, Diagnosis, Fields, LoopMetrics, Simulation, Trace, plain
from .vocabulary import PARAMETERS, ControllerParam, Parameter, PlantParam

__all__ = [
    "GimbalError", "simulate", "design", "frf", "frf_estimate", "diagnose", "fmu_folder",
    "Simulation", "LoopMetrics", "Trace", "Design", "Diagnosis", "Fields",
    "PARAMETERS", "Parameter", "PlantParam", "ControllerParam",
]

_PACKAGED_FMUS = Path(__file__).with_name("fmus")


def fmu_folder(path: str | os.PathLike | None = None) -> str:
    """The folder the FMUs are loaded from: `path`, else $GIMBAL_FMU_DIR, else the FMUs packaged
    with this module, else `build/fmus` of the working directory (the repository's)."""
    if path is not None:
        return os.fspath(path)
    if os.environ.get("GIMBAL_FMU_DIR"):
        return os.environ["GIMBAL_FMU_DIR"]
    if (_PACKAGED_FMUS / "GimbalAzimuthPlant.fmu").is_file():
        return str(_PACKAGED_FMUS)
    return "build/fmus"


Params = Mapping[str, "float | int | bool | str"]


def _params(params: Params | None) -> list[tuple[str, float | int | bool | str]]:
    """Parameter settings in the order given: numbers as they are, a choice by name or value."""
    return list((params or {}).items())


def _said(value: object) -> str:
    """A keyword argument's value as a call cites it (a path as its text)."""
    return repr(os.fspath(value) if isinstance(value, os.PathLike) else value)


def _path(path: str | os.PathLike | None) -> str | None:
    return None if path is None else os.fspath(path)


def simulate(
    law: str | int | None = None,
    params: Mapping[str, float | int | bool | str] | None = None,
    *,
    step: float = 1.0,
    rate_cmd: str | None = None,
    duration: float = 2.0,
    step_size: float | None = None,
    master: str = "gauss-seidel",
    filterset: str | int | None = None,
    redesign: bool = False,
    params_file: str | os.PathLike | None = None,
    margins: bool = False,
    arrays: bool = False,
    fmu_dir: str | os.PathLike | None = None,
    model_exchange: bool = False,
    tolerance: float = 1e-8,
) -> Simulation:
    """A rate step (or `rate_cmd`) through the closed loop of both FMUs: `gimbal simulate`.

    law: classical, pole_placement or lqr (any spelling the command line takes, or 1, 2, 3).
    params: plant or controller parameters by name (SI units), as `--set NAME=VALUE`.
    step: commanded step (rad/s); rate_cmd: `sine:A:F`, `ramp:S`, `step:R` or a CSV path instead.
    duration, step_size: simulated time and communication step (s).
    model_exchange: run the plant's Model Exchange interface under the master's integrator at
    relative tolerance `tolerance`, as `--model-exchange --tolerance`; fmu_dir: the folder of the
    FMUs (the FMI 3.0 ones: its `fmi3` subfolder).
    margins: add `linear`, a `LoopMetrics` (phase and gain margins, crossover and bandwidth of
    the sampled loop on the plant's linearisation with these parameters).
    arrays: add `trace`, a `Trace` of numpy arrays (time, rate_cmd, omega, omega_meas, u_cmd,
    current, amp_saturated).

    Returns a `Simulation`: rise_time_s, overshoot_percent, settling_time_s (None when not
    reached), tracking errors, peak_current_a, saturated, final_rate_rad_s,
    design_model_differs, and `linear` and `trace` when asked for.
    """
    return Simulation.of(*_native.simulate(
        law=law, filterset=filterset, params=_params(params), params_file=_path(params_file),
        step=float(step), rate_cmd=rate_cmd, duration=float(duration),
        step_size=None if step_size is None else float(step_size), master=master,
        model_exchange=bool(model_exchange), tolerance=float(tolerance), redesign=bool(redesign),
        margins=bool(margins), fmu_dir=fmu_folder(fmu_dir), trace=bool(arrays)))


def design(
    model: str = "plant",
    method: str = "place",
    *,
    poles_hz: Sequence[float] | None = None,
    q: Sequence[float] | None = None,
    r: float | str | None = None,
    observer_hz: Sequence[float] | None = None,
    params: Mapping[str, float] | None = None,
    write_params: str | os.PathLike | None = None,
) -> Design:
    """A state-feedback and observer design (`gimbal design`), a `Design`: K, L, N, the
    closed-loop and observer poles (complex, rad/s), controllability and observability. Poles
    asked for in Hz (negative, real); `write_params` writes the controller FMU's parameters for
    the design (.ssv)."""
    return Design.of(_native.design(
        model=model, method=method, poles_hz=_floats(poles_hz), q=_floats(q),
        r=None if r is None or isinstance(r, str) else repr(float(r)),
        observer_hz=_floats(observer_hz), params=_params(params), write_params=_path(write_params)))


def _floats(values: Sequence[float] | None) -> list[float] | None:
    return None if values is None else [float(v) for v in values]


def frf(
    from_hz: float,
    to_hz: float,
    *,
    points: int = 100,
    method: str = "analytic",
    signal: str = "omega_meas",
    params: Mapping[str, float] | None = None,
    fmu_dir: str | os.PathLike | None = None,
) -> dict:
    """The plant's frequency response from u_cmd (`gimbal frf`): analytic, or `stepped-sine`
    through the FMU. Returns numpy arrays freq_hz, mag_db, phase_deg and the `input`/`output`,
    as the library computes them (no text read back)."""
    return _response(*_native.frf(
        from_hz=float(from_hz), to_hz=float(to_hz), points=int(points), method=method, signal=signal,
        params=_params(params), fmu_dir=fmu_folder(fmu_dir)))


def _columns(columns: str | Mapping[str, str] | None) -> str | None:
    """Where the signals are: the command line's text, or a mapping SIGNAL -> COLUMN[*SCALE]."""
    if columns is None or isinstance(columns, str):
        return columns
    return ",".join(f"{k}={v}" for k, v in columns.items())


def frf_estimate(
    record: str | os.PathLike,
    input: str,
    output: str,
    *,
    columns: str | Mapping[str, str] | None = None,
    sample_time: float | None = None,
    differentiate: bool = False,
    window: str = "hann",
    segment: int | None = None,
    overlap: int | None = None,
    periodic: str | int = "auto",
    points: str | int = 200,
    from_hz: float | None = None,
    to_hz: float | None = None,
) -> dict:
    """A frequency response from a time record (`gimbal frf-estimate`): H1 with coherence, by
    Welch's averaging or over whole periods of a periodic input. `record` is a CSV or MATLAB
    (v4, v5, v7.3) file; `columns` maps signals to its columns. Returns numpy arrays freq_hz,
    mag_db, phase_deg, coherence and the spectra pxx, pyy, pxy_re, pxy_im, with `input`,
    `output` and `estimated_from` (how: the averaging and its segments or periods), as the
    library computes them (no text read back)."""
    input_name, output_name, how, estimated = _native.frf_estimate(
        record=os.fspath(record), input=input, output=output, columns=_columns(columns),
        sample_time=_float(sample_time), differentiate=bool(differentiate), window=window,
        segment=None if segment is None else int(segment), overlap=None if overlap is None else int(overlap),
        periodic=periodic, points=points, from_hz=_float(from_hz), to_hz=_float(to_hz))
    return {"estimated_from": how, **_response(input_name, output_name, estimated)}


def _float(value: float | None) -> float | None:
    return None if value is None else float(value)


def _response(input_name: str, output_name: str, columns: list[tuple[str, list[float]]]) -> dict:
    """A response's signal names and its columns as numpy arrays."""
    return {"input": input_name, "output": output_name, **{n: np.asarray(v) for n, v in columns}}


def diagnose(
    measured: str | os.PathLike | Sequence[str | os.PathLike] | Mapping[str, Sequence[float]],
    *,
    law: str | int | None = None,
    params: Mapping[str, float] | None = None,
    validate: str | os.PathLike | None = None,
    rerun_fmu: bool = False,
    write_params: str | os.PathLike | None = None,
    columns: str | Mapping[str, str] | None = None,
    sample_time: float | None = None,
    segments: float | None = None,
    report: str | os.PathLike | None = None,
    fmu_dir: str | os.PathLike | None = None,
) -> Diagnosis:
    """Diagnose a measured frequency response or time records (`gimbal diagnose`): what the
    model gets wrong, the named causes, the extended model and its gain, a `Diagnosis`: the
    library's diagnosis with its fields as attributes (`d.findings[0].effect`), equal to the
    dict `gimbal diagnose --json` prints (`as_dict()` is that dict).

    measured: a CSV or MATLAB path (or several records), or columns as arrays by name (freq_hz,
    mag_db, phase_deg[, coherence] for a response; time with u_cmd or rate_cmd and the measured
    signals for a record), written to a temporary CSV for the command (`file` is then None).
    columns, sample_time: where the signals are in the files (`--columns`, `--sample-time`).
    segments: replay open-loop records in segments of this many seconds, each from the measured
    motion (`--segments`: multiple shooting, for a drive held by a loop).
    report: write the diagnosis as one self-contained HTML page there (`--report`), also when
    the data are refused (the page then says why, and the error is raised)."""
    with tempfile.TemporaryDirectory() as scratch:
        if isinstance(measured, Mapping):
            path = Path(scratch) / "measured.csv"
            names = list(measured)
            arrays = [np.asarray(measured[n], dtype=float) for n in names]
            with open(path, "w", newline="") as f:
                out = csv.writer(f)
                out.writerow(names)
                out.writerows(zip(*(map(repr, map(float, c)) for c in arrays)))
            paths = [str(path)]
        elif isinstance(measured, (str, os.PathLike)):
            paths = [os.fspath(measured)]
        else:
            paths = [os.fspath(p) for p in measured]
        settings = dict(law=law, params=params, validate=validate, rerun_fmu=rerun_fmu,
                        write_params=write_params, columns=columns, sample_time=sample_time,
                        segments=segments, report=report)
        if isinstance(measured, Mapping):
            given = ["{" + ", ".join(f"{n!r}: [...]" for n in measured) + "}"]
        else:
            given = [_said(paths[0] if isinstance(measured, (str, os.PathLike)) else paths)]
        given += [f"{k}={_said(v)}" for k, v in settings.items() if v is not None and v is not False]
        result = plain(_native.diagnose(
            measured=paths, law=law, params=_params(params), validate=_path(validate),
            rerun_fmu=bool(rerun_fmu), write_params=_path(write_params), columns=_columns(columns),
            sample_time=_float(sample_time), segments=_float(segments), report=_path(report),
            fmu_dir=fmu_folder(fmu_dir), invocation=f"gimbal_fmi.diagnose({', '.join(given)})"))
    if isinstance(measured, Mapping) and "file" in result:
        result["file"] = None  # the temporary CSV is gone: the data came as arrays
    return Diagnosis(result)


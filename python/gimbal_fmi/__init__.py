"""The gimbal azimuth drive's FMUs from Python.

Each function runs the `gimbal` command of the same name in-process (the Rust code of the
command line, through the native module), with keyword arguments for its options, and returns
the library's typed result, not text read back: `simulate` a `Simulation`, `design` a `Design`
(their `as_dict()` is what `gimbal ... --json` prints, bit for bit), `frf` and `frf_estimate`
the response as numpy arrays (the numbers the command's CSV holds), `diagnose` the diagnosis
as the dicts and lists of its JSON. A refused input raises `GimbalError` with the command
line's reason, the setting named by its keyword argument (`law="lqx": invalid value`,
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
from .results import Design, LoopMetrics, Simulation, Trace, plain

__all__ = [
    "GimbalError", "simulate", "design", "frf", "frf_estimate", "diagnose", "fmu_folder",
    "Simulation", "LoopMetrics", "Trace", "Design",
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


def _number(value: float | int | bool | str) -> str:
    """A value as the command line reads it: floats by their shortest exact repr, so the
    Rust side parses the very same double; choice names pass as they are."""
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return repr(float(value))


def _sets(params: Mapping[str, float | int | bool | str] | None) -> list[str]:
    out: list[str] = []
    for name, value in (params or {}).items():
        out += ["--set", f"{name}={_number(value)}"]
    return out


def _list(values: Sequence[float]) -> str:
    """A list option's value, given as `--option=a,b,c` (a leading minus is then no flag)."""
    return ",".join(_number(v) for v in values)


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
) -> Simulation:
    """A rate step (or `rate_cmd`) through the closed loop of both FMUs: `gimbal simulate`.

    law: classical, pole_placement or lqr (any spelling the command line takes, or 1, 2, 3).
    params: plant or controller parameters by name (SI units), as `--set NAME=VALUE`.
    step: commanded step (rad/s); rate_cmd: `sine:A:F`, `ramp:S`, `step:R` or a CSV path instead.
    duration, step_size: simulated time and communication step (s).
    margins: add `linear`, a `LoopMetrics` (phase and gain margins, crossover and bandwidth of
    the sampled loop on the plant's linearisation with these parameters).
    arrays: add `trace`, a `Trace` of numpy arrays (time, rate_cmd, omega, omega_meas, u_cmd,
    current, amp_saturated).

    Returns a `Simulation`: rise_time_s, overshoot_percent, settling_time_s (None when not
    reached), tracking errors, peak_current_a, saturated, final_rate_rad_s,
    design_model_differs, and `linear` and `trace` when asked for.
    """
    argv = ["--duration", _number(duration), "--master", master]
    argv += ["--fmu-dir", fmu_folder(fmu_dir)]
    argv += ["--step", _number(step)] if rate_cmd is None else ["--rate-cmd", rate_cmd]
    for option, value in (("--law", law), ("--filterset", filterset), ("--step-size", step_size)):
        if value is not None:
            argv += [option, _number(value)]
    if params_file is not None:
        argv += ["--params", os.fspath(params_file)]
    argv += [flag for flag, on in (("--redesign", redesign), ("--margins", margins)) if on]
    argv += _sets(params)
    return Simulation.of(*_native.simulate(argv, arrays))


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
    argv = ["--model", model, "--method", method]
    if poles_hz is not None:
        argv.append(f"--poles-hz={_list(poles_hz)}")
    if q is not None:
        argv.append(f"--q={_list(q)}")
    if r is not None:
        argv += ["--r", _number(r)]
    if observer_hz is not None:
        argv.append(f"--observer-hz={_list(observer_hz)}")
    if write_params is not None:
        argv += ["--write-params", os.fspath(write_params)]
    return Design.of(_native.design(argv + _sets(params)))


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
    argv = ["--from-hz", _number(from_hz), "--to-hz", _number(to_hz)]
    argv += ["--points", str(int(points)), "--method", method, "--signal", signal]
    argv += ["--fmu-dir", fmu_folder(fmu_dir)]
    return _response(*_native.frf(argv + _sets(params)))


def _layout(columns: str | Mapping[str, str] | None, sample_time: float | None) -> list[str]:
    """`--columns` and `--sample-time` from keyword arguments: columns as the command line's
    text, or a mapping SIGNAL -> COLUMN[*SCALE]."""
    argv: list[str] = []
    if columns is not None:
        text = columns if isinstance(columns, str) else ",".join(f"{k}={v}" for k, v in columns.items())
        argv += ["--columns", text]
    if sample_time is not None:
        argv += ["--sample-time", _number(sample_time)]
    return argv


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
    argv = [os.fspath(record), "--input", input, "--output", output]
    argv += _layout(columns, sample_time)
    argv += ["--window", window, "--periodic", str(periodic), "--points", str(points)]
    for flag, count in [("--segment", segment), ("--overlap", overlap)]:
        if count is not None:
            argv += [flag, str(int(count))]
    for flag, hz in [("--from-hz", from_hz), ("--to-hz", to_hz)]:
        if hz is not None:
            argv += [flag, _number(hz)]
    if differentiate:
        argv.append("--differentiate")
    input_name, output_name, how, estimated = _native.frf_estimate(argv)
    return {"estimated_from": how, **_response(input_name, output_name, estimated)}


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
) -> dict:
    """Diagnose a measured frequency response or time records (`gimbal diagnose`): what the
    model gets wrong, the named causes, the extended model and its gain, as the dicts and lists
    of `gimbal diagnose --json` (the library's diagnosis, not its text read back).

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
        argv = [*paths, "--fmu-dir", fmu_folder(fmu_dir)]
        if law is not None:
            argv += ["--law", _number(law)]
        if validate is not None:
            argv += ["--validate", os.fspath(validate)]
        if rerun_fmu:
            argv.append("--rerun-fmu")
        if write_params is not None:
            argv += ["--write-params", os.fspath(write_params)]
        if segments is not None:
            argv += ["--segments", _number(segments)]
        if report is not None:
            argv += ["--report", os.fspath(report)]
        argv += _layout(columns, sample_time)
        result = plain(_native.diagnose(argv + _sets(params)))
    if isinstance(measured, Mapping) and "file" in result:
        result["file"] = None  # the temporary CSV is gone: the data came as arrays
    return result


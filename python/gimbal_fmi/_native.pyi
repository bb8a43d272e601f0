"""Type stubs of the native module (Rust, PyO3): the `gimbal` commands in-process, called with
their settings as typed keyword arguments (a setting left None is the command's default)."""

from typing import Sequence

Columns = list[tuple[str, list[float]]]
Params = Sequence[tuple[str, float | int | bool | str]]

class GimbalError(Exception):
    """A command refused its input or failed; the message names the keyword argument."""

def simulate(*, law: str | int | None, filterset: str | int | None, params: Params,
             params_file: str | None, step: float, rate_cmd: str | None, duration: float,
             step_size: float | None, master: str, model_exchange: bool, tolerance: float,
             redesign: bool, margins: bool, fmu_dir: str, trace: bool) -> tuple[dict, Columns | None]:
    """`gimbal simulate`: the run's figures (the fields of its JSON, numbers not finite as NaN
    or infinity) and, with `trace`, the trace's columns by name."""

def design(*, model: str, method: str | int, poles_hz: list[float] | None, q: list[float] | None,
           r: str | None, observer_hz: list[float] | None, params: Params,
           write_params: str | None) -> dict:
    """`gimbal design`'s design: the fields of its JSON (poles as [re, im] pairs)."""

def diagnose(*, measured: list[str], law: str | int | None, params: Params, validate: str | None,
             rerun_fmu: bool, write_params: str | None, columns: str | None,
             sample_time: float | None, segments: float | None, report: str | None, fmu_dir: str,
             invocation: str) -> dict:
    """`gimbal diagnose`'s diagnosis: the fields of its JSON (numbers not finite as NaN or
    infinity); `invocation` is the call the report page cites."""

def start_values(fmu_dir: str) -> list[tuple[str, float]]:
    """The start values of both FMUs in `fmu_dir` by name (a Boolean as 0 or 1)."""

def parameters() -> list[dict]:
    """Both FMUs' parameters as their models declare them: model, id, name, kind, choices,
    unit, display_unit, min, max, doc (the plant's first)."""

def law_name(text: str) -> str | None:
    """The one name of the control law `text` spells (`place` is `pole_placement`), or None."""

def frf(*, from_hz: float, to_hz: float, points: int, method: str, signal: str, params: Params,
        fmu_dir: str) -> tuple[str, str, Columns]:
    """`gimbal frf`'s response: input and output names, and the columns by name."""

def frf_estimate(*, record: str, input: str, output: str, columns: str | None,
                 sample_time: float | None, differentiate: bool, window: str,
                 segment: int | None, overlap: int | None, periodic: str | int, points: str | int,
                 from_hz: float | None, to_hz: float | None) -> tuple[str, str, str, Columns]:
    """`gimbal frf-estimate`'s estimate: input and output names, how it was estimated, and the
    columns by name (with the spectra)."""

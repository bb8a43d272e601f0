"""A study file (TOML): what to vary, how to drive the loop, what to measure and what passes.

    [study]
    name = "tolerances"
    runs = 500              # Monte Carlo draws per law (sampler "sobol": the base sample N)
    seed = 1
    sampler = "random"      # "random", "sobol" (Saltelli's design, gives Sobol indices)
    batch = 100             # runs per Dask task [default: about eight tasks per worker, at most 500 runs]
    rank_by = "rise_time_s" # the summary lists the five best passing runs by this metric (lowest first)

    [stimulus]              # one of step (rad/s) or rate_cmd (as `gimbal simulate --rate-cmd`)
    step = 1.0
    duration = 2.0

    [controller]
    laws = ["classical", "pole_placement", "lqr"]
    settings = { "classical.filterset" = "model" }     # fixed controller parameters

    [parameters."motor.kt"]                             # one table per varied parameter
    tolerance_percent = 5                               # uniform within +-5 % of nominal
    tied = ["motor.kb"]                                 # moved by the same ratio (Kb = Kt in SI)
    [parameters."load.inertia"]
    normal = { sigma_percent = 10 }                     # or { mean = .., sigma = .. }
    [parameters."friction.coulomb"]
    uniform = { low = 0.3, high = 0.6 }
    [parameters."amp.gain"]
    grid = [17.0, 18.67, 20.0]                          # every value, crossed with the draws

    [grid]                                              # a design grid over several names
    names = ["pole_placement.pole1_freq", "pole_placement.pole2_freq"]
    values = [-5.0, -10.0, -15.0]
    combinations = "distinct"                           # each set of distinct values once

    [metrics]
    names = ["rise_time_s", "overshoot_percent", "phase_margin_deg"]

    [specs]
    overshoot_percent = { max = 10 }
    phase_margin_deg = { min = 30 }

Nominal values are the FMUs' start values. Every error names the file, the line and the key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import tomllib
import zlib
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .results import LoopMetrics

#: Metrics of the nonlinear run (`gimbal simulate --json`).
RUN_METRICS = (
    "rise_time_s",
    "overshoot_percent",
    "settling_time_s",
    "tracking_error_rms_rad_s",
    "tracking_error_max_rad_s",
    "peak_current_a",
    "saturated",
    "final_rate_rad_s",
)
#: Metrics of the linearised loop (`gimbal simulate --margins`).
LOOP_METRICS = tuple(f.name for f in dataclasses.fields(LoopMetrics))
METRICS = RUN_METRICS + LOOP_METRICS
SAMPLERS = ("random", "sobol")
LAWS = ("classical", "pole_placement", "lqr")


class StudyError(ValueError):
    """A study file that cannot run: the message names the file, line and key."""


@dataclass(frozen=True)
class Distribution:
    """How one parameter varies: `kind` is normal, uniform or grid."""

    name: str
    kind: str
    nominal: float
    a: float = math.nan  # normal: mean; uniform: low
    b: float = math.nan  # normal: sigma; uniform: high
    values: tuple[float, ...] = ()
    tied: tuple[str, ...] = ()


@dataclass(frozen=True)
class Spec:
    """A pass/fail limit on a metric; a missing (NaN) metric fails."""

    metric: str
    low: float = -math.inf
    high: float = math.inf

    def passes(self, value: float) -> bool:
        return (not math.isnan(value)) and self.low <= value <= self.high


@dataclass(frozen=True)
class Run:
    """One simulation: its index, law, draw, seed and parameter values by name."""

    run: int
    law: str
    draw: int
    seed: int
    params: dict[str, float]


@dataclass
class Study:
    """A parsed, checked study."""

    path: Path
    name: str
    runs: int
    seed: int
    sampler: str
    batch: int | None
    stimulus: dict[str, Any]
    laws: list[str]
    settings: dict[str, float | str]
    varied: list[Distribution]
    grid_names: list[str]
    grid_points: list[tuple[float, ...]]
    metrics: list[str]
    specs: list[Spec]
    rank_by: str | None = None
    fmu_dir: str | None = None
    nominals: dict[str, float] = field(default_factory=dict)

    @property
    def random(self) -> list[Distribution]:
        """The parameters drawn at random (not on a grid)."""
        return [d for d in self.varied if d.kind != "grid"]

    @property
    def needs_margins(self) -> bool:
        return any(m in LOOP_METRICS for m in self.metrics)

    def fingerprint(self) -> str:
        """A hash of what decides the rows: a results file written for another study is refused
        on --resume."""
        text = json.dumps(
            {
                "runs": self.runs,
                "seed": self.seed,
                "sampler": self.sampler,
                "stimulus": self.stimulus,
                "laws": self.laws,
                "settings": self.settings,
                "varied": [d.__dict__ for d in self.varied],
                "grid": [self.grid_names, self.grid_points],
                "metrics": self.metrics,
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def parameter_names(self) -> list[str]:
        """Every parameter column of the results, in order."""
        names = [d.name for d in self.varied]
        names += [t for d in self.varied for t in d.tied]
        return names + [n for n in self.grid_names if n not in names]

    def problem(self) -> dict:
        """The SALib problem of the randomly drawn parameters."""
        dists, bounds = [], []
        for d in self.random:
            dists.append("norm" if d.kind == "normal" else "unif")
            bounds.append([d.a, d.b])
        return {
            "num_vars": len(self.random),
            "names": [d.name for d in self.random],
            "bounds": bounds,
            "dists": dists,
        }

    def draws(self) -> np.ndarray:
        """The random parameters of every draw (rows) in the order of `random`."""
        if not self.random:
            return np.zeros((1, 0))
        if self.sampler == "sobol":
            from SALib.sample import sobol

            return sobol.sample(self.problem(), self.runs, calc_second_order=False, seed=self.seed)
        # One stream per parameter, seeded by the study's seed and the parameter's name, read
        # in draw order: draw k of a parameter is the same whatever the number of runs and
        # whatever other parameters the study varies.
        columns = []
        for d in self.random:
            rng = np.random.default_rng([self.seed, zlib.crc32(d.name.encode())])
            if d.kind == "normal":
                columns.append(d.a + d.b * rng.standard_normal(self.runs))
            else:
                columns.append(d.a + (d.b - d.a) * rng.random(self.runs))
        return np.column_stack(columns)

    def plan(self) -> list[Run]:
        """Every run: each law, each grid point (the product of the parameter grids and the
        `[grid]` table), each draw. The draws are shared between laws and grid points (common
        random numbers), so designs are compared on the same gimbals."""
        grids = [d for d in self.varied if d.kind == "grid"]
        product = list(itertools.product(*(d.values for d in grids))) or [()]
        points = self.grid_points or [()]
        draws = self.draws()
        out: list[Run] = []
        for law in self.laws:
            for point in points:
                for values in product:
                    for draw, row in enumerate(draws):
                        params = dict(zip(self.grid_names, point))
                        params.update({d.name: v for d, v in zip(grids, values)})
                        params.update({d.name: float(v) for d, v in zip(self.random, row)})
                        for d in self.varied:
                            for tied in d.tied:
                                ratio = params[d.name] / d.nominal
                                params[tied] = self.nominals[tied] * ratio
                        out.append(Run(len(out), law, draw, self.seed, params))
        return out


def nominal_values(fmu_dir: str) -> dict[str, float]:
    """Start values of every Real, Integer and Boolean variable of both FMUs in `fmu_dir`, as
    the project's master reads them."""
    from ._native import GimbalError, start_values

    try:
        values = start_values(fmu_dir)
    except GimbalError as e:
        raise StudyError(str(e)) from None
    out: dict[str, float] = {}
    for name, value in values:
        out.setdefault(name, value)
    return out


def _law(loc: "_Located", text: Any) -> str:
    """The one name of the law `text` spells, as the command line reads it (`place`, `PP`,
    `pole-placement`: pole_placement)."""
    from ._native import law_name

    name = law_name(text) if isinstance(text, str) else None
    if name is None:
        raise loc.error(f"{text!r} is not one of {', '.join(LAWS)} (or a spelling the command line reads)",
                        "controller", "laws")
    return name


class _Located:
    """Finds the line of a key in the study text, for error messages."""

    def __init__(self, path: Path, text: str):
        self.path = path
        self.lines = text.splitlines()

    def line_of(self, *keys: str) -> int | None:
        """The line of the last key under the tables of the others (1-based), best effort."""
        table: list[str] = []
        want_table, want_key = list(keys[:-1]), keys[-1]
        header = re.compile(r"^\s*\[+\s*(.+?)\s*\]+\s*(#.*)?$")
        for number, line in enumerate(self.lines, 1):
            m = header.match(line)
            if m:
                table = _split_key(m.group(1))
                if table == list(keys):
                    return number
                continue
            m = re.match(r'^\s*("[^"]*"|[A-Za-z0-9_.-]+)\s*=', line)
            if m and _split_key(m.group(1)) == [want_key] and table == want_table:
                return number
        return None

    def error(self, message: str, *keys: str) -> StudyError:
        line = self.line_of(*keys) if keys else None
        where = f"{self.path}:{line}" if line else f"{self.path}"
        key = ".".join(f'"{k}"' if "." in k else k for k in keys)
        return StudyError(f"{where}: {key}: {message}" if keys else f"{where}: {message}")


def _split_key(text: str) -> list[str]:
    parts = re.findall(r'"([^"]*)"|([^.\s"]+)', text)
    return [a or b for a, b in parts]


def _number(loc: _Located, value: Any, *keys: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise loc.error(f"{value!r} is not a finite number", *keys)
    return float(value)


def _only(loc: _Located, table: dict, allowed: set[str], *keys: str) -> None:
    for key in table:
        if key not in allowed:
            raise loc.error(f"unknown key (expected one of {', '.join(sorted(allowed))})", *keys, key)


def load(path: str | Path, fmu_dir: str | None = None) -> Study:
    """Read and check the study at `path`; nominal values come from the FMUs in `fmu_dir`."""
    from . import fmu_folder

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise StudyError(f"{path}: {e.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise StudyError(f"{path}: {e}") from None
    loc = _Located(path, text)
    _only(loc, doc, {"study", "stimulus", "controller", "parameters", "grid", "metrics", "specs"})
    head = doc.get("study", {})
    _only(loc, head, {"name", "runs", "seed", "sampler", "batch", "fmu_dir", "rank_by"}, "study")
    runs = head.get("runs", 100)
    if not isinstance(runs, int) or isinstance(runs, bool) or runs < 1:
        raise loc.error(f"{runs!r} must be a whole number >= 1", "study", "runs")
    seed = head.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise loc.error(f"{seed!r} must be a whole number >= 0", "study", "seed")
    sampler = head.get("sampler", "random")
    if sampler not in SAMPLERS:
        raise loc.error(f"{sampler!r} is not one of {', '.join(SAMPLERS)}", "study", "sampler")
    batch = head.get("batch")
    if batch is not None and (not isinstance(batch, int) or isinstance(batch, bool) or batch < 1):
        raise loc.error(f"{batch!r} must be a whole number >= 1", "study", "batch")
    folder = fmu_dir or head.get("fmu_dir")
    if folder is not None and not Path(folder).is_absolute() and "fmu_dir" in head and not fmu_dir:
        folder = str(path.parent / folder)
    nominals = nominal_values(fmu_folder(folder))

    stimulus = dict(doc.get("stimulus", {}))
    _only(loc, stimulus, {"step", "rate_cmd", "duration", "step_size", "master"}, "stimulus")
    if "step" in stimulus and "rate_cmd" in stimulus:
        raise loc.error("give step or rate_cmd, not both", "stimulus", "rate_cmd")
    for key in ("step", "duration", "step_size"):
        if key in stimulus:
            stimulus[key] = _number(loc, stimulus[key], "stimulus", key)

    ctl = doc.get("controller", {})
    _only(loc, ctl, {"laws", "settings"}, "controller")
    laws = ctl.get("laws", ["classical"])
    if not isinstance(laws, list) or not laws:
        raise loc.error("must be a list of laws", "controller", "laws")
    laws = [_law(loc, law) for law in laws]
    settings = dict(ctl.get("settings", {}))
    for name, value in settings.items():
        if name not in nominals:
            raise loc.error("neither FMU has this parameter", "controller", "settings")
        if not isinstance(value, str):
            settings[name] = _number(loc, value, "controller", "settings")

    varied = [
        _distribution(loc, name, spec, nominals)
        for name, spec in doc.get("parameters", {}).items()
    ]
    grid_names, grid_points = _grid(loc, doc.get("grid"), nominals)

    metrics_table = doc.get("metrics", {})
    _only(loc, metrics_table, {"names"}, "metrics")
    metrics = metrics_table.get("names", list(RUN_METRICS))
    for m in metrics:
        if m not in METRICS:
            raise loc.error(f"{m!r} is not one of {', '.join(METRICS)}", "metrics", "names")
    rank_by = head.get("rank_by")
    if rank_by is not None and rank_by not in metrics:
        raise loc.error(f"{rank_by!r} is not among [metrics] names", "study", "rank_by")
    specs = []
    for metric, limits in doc.get("specs", {}).items():
        if metric not in metrics:
            raise loc.error("is not among [metrics] names", "specs", metric)
        if not isinstance(limits, dict) or not limits:
            raise loc.error("must be a table with min and/or max", "specs", metric)
        _only(loc, limits, {"min", "max"}, "specs", metric)
        low = _number(loc, limits.get("min", -math.inf), "specs", metric) if "min" in limits else -math.inf
        high = _number(loc, limits.get("max", math.inf), "specs", metric) if "max" in limits else math.inf
        specs.append(Spec(metric, low, high))
    names = [d.name for d in varied] + grid_names
    duplicated = {n for n in names if names.count(n) > 1}
    if duplicated:
        raise loc.error(f"{', '.join(sorted(duplicated))} varied twice", "parameters")
    if sampler == "sobol" and not any(d.kind != "grid" for d in varied):
        raise loc.error("sobol needs parameters drawn at random (normal, uniform, tolerance)", "study", "sampler")
    if sampler == "sobol" and (grid_names or any(d.kind == "grid" for d in varied)):
        raise loc.error("sobol indices are of random parameters only: run each grid point as its own study", "study", "sampler")
    return Study(
        path=path,
        name=head.get("name", path.stem),
        runs=runs,
        seed=seed,
        sampler=sampler,
        batch=batch,
        stimulus=stimulus,
        laws=laws,
        settings=settings,
        varied=varied,
        grid_names=grid_names,
        grid_points=grid_points,
        metrics=metrics,
        specs=specs,
        rank_by=rank_by,
        fmu_dir=folder,
        nominals=nominals,
    )


def _distribution(loc: _Located, name: str, spec: Any, nominals: dict[str, float]) -> Distribution:
    keys = ("parameters", name)
    if name not in nominals:
        raise loc.error("neither FMU has this parameter", *keys)
    if not isinstance(spec, dict):
        raise loc.error("must be a table", *keys)
    kinds = [k for k in ("normal", "uniform", "tolerance_percent", "grid") if k in spec]
    if len(kinds) != 1:
        raise loc.error("give exactly one of normal, uniform, tolerance_percent, grid", *keys)
    _only(loc, spec, {kinds[0], "tied", "nominal"}, *keys)
    nominal = _number(loc, spec["nominal"], *keys, "nominal") if "nominal" in spec else nominals[name]
    tied = spec.get("tied", [])
    if not isinstance(tied, list) or any(t not in nominals for t in tied):
        raise loc.error("must list parameters of the FMUs", *keys, "tied")
    if tied and nominal == 0.0:
        raise loc.error("a tied parameter moves by the ratio to a nominal of 0", *keys, "tied")
    kind = kinds[0]
    if kind == "tolerance_percent":
        pct = _number(loc, spec[kind], *keys, kind)
        if pct <= 0:
            raise loc.error(f"{pct} must be > 0", *keys, kind)
        low, high = sorted((nominal * (1 - pct / 100), nominal * (1 + pct / 100)))
        return Distribution(name, "uniform", nominal, low, high, tied=tuple(tied))
    if kind == "uniform":
        table = spec[kind]
        if not isinstance(table, dict):
            raise loc.error("must be { low = .., high = .. }", *keys, kind)
        _only(loc, table, {"low", "high"}, *keys, kind)
        low = _number(loc, table.get("low"), *keys, kind)
        high = _number(loc, table.get("high"), *keys, kind)
        if not low < high:
            raise loc.error(f"low {low} must be below high {high}", *keys, kind)
        return Distribution(name, "uniform", nominal, low, high, tied=tuple(tied))
    if kind == "normal":
        table = spec[kind]
        if not isinstance(table, dict):
            raise loc.error("must be { mean = .., sigma = .. } or { sigma_percent = .. }", *keys, kind)
        _only(loc, table, {"mean", "sigma", "sigma_percent"}, *keys, kind)
        mean = _number(loc, table["mean"], *keys, kind) if "mean" in table else nominal
        if ("sigma" in table) == ("sigma_percent" in table):
            raise loc.error("give sigma or sigma_percent", *keys, kind)
        sigma = (
            _number(loc, table["sigma"], *keys, kind)
            if "sigma" in table
            else abs(mean) * _number(loc, table["sigma_percent"], *keys, kind) / 100
        )
        if sigma <= 0:
            raise loc.error(f"sigma {sigma} must be > 0", *keys, kind)
        return Distribution(name, "normal", nominal, mean, sigma, tied=tuple(tied))
    values = spec[kind]
    if not isinstance(values, list) or not values:
        raise loc.error("must be a list of numbers", *keys, kind)
    return Distribution(
        name, "grid", nominal, values=tuple(_number(loc, v, *keys, kind) for v in values), tied=tuple(tied)
    )


def _grid(loc: _Located, table: Any, nominals: dict[str, float]) -> tuple[list[str], list[tuple[float, ...]]]:
    if table is None:
        return [], []
    _only(loc, table, {"names", "values", "combinations"}, "grid")
    names = table.get("names")
    if not isinstance(names, list) or not names or any(n not in nominals for n in names):
        raise loc.error("must list parameters of the FMUs", "grid", "names")
    values = table.get("values")
    if not isinstance(values, list) or not values:
        raise loc.error("must be a list of numbers", "grid", "values")
    values = [_number(loc, v, "grid", "values") for v in values]
    how = table.get("combinations", "all")
    if how == "distinct":
        points = list(itertools.combinations(values, len(names)))
    elif how == "all":
        points = list(itertools.product(values, repeat=len(names)))
    else:
        raise loc.error(f"{how!r} is not one of distinct, all", "grid", "combinations")
    return names, points

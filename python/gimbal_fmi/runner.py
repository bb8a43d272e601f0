"""`gimbal-study STUDY.toml`: run a study's simulations on Dask and keep every row.

The client plans the runs, sends them to the workers in batches (one Dask task each), and
writes each finished batch at once as a part file beside the results; at the end (and when a
study is resumed) the parts become the one Parquet file. Nothing here assumes one machine: the
workers need only the package installed (it carries the FMUs), and the results are written by
the client.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Iterable

import dask
import pyarrow as pa
import pyarrow.parquet as pq
from distributed import Client, LocalCluster, as_completed
from tqdm import tqdm

from . import GimbalError, simulate
from .study import LOOP_METRICS, Run, Study, StudyError, load
from .summary import plots, summarise
from .summary import table as summary_text

#: Margins the command reports as null when their crossover does not exist: a loop gain that
#: never reaches 1 has no phase limit, a phase that never reaches -180 deg no gain limit. In
#: the results they are +inf, which passes any `min` spec.
UNBOUNDED_WHEN_ABSENT = ("phase_margin_deg", "gain_margin_db")

#: Schema metadata key of the study's fingerprint.
FINGERPRINT = b"gimbal_study"


def run_one(run: Run, study: Study) -> dict:
    """Simulate `run`; a run the FMUs refuse keeps its row, with the message in `error`."""
    params = dict(study.settings)
    params.update(run.params)
    stim = study.stimulus
    row: dict = {"run": run.run, "law": run.law, "draw": run.draw, "seed": run.seed}
    row.update({name: run.params.get(name, math.nan) for name in study.parameter_names()})
    try:
        result = simulate(
            law=run.law,
            params=params,
            step=stim.get("step", 1.0),
            rate_cmd=stim.get("rate_cmd"),
            duration=stim.get("duration", 2.0),
            step_size=stim.get("step_size"),
            master=stim.get("master", "gauss-seidel"),
            margins=study.needs_margins,
            fmu_dir=study.fmu_dir,
        )
        error = None
    except GimbalError as e:
        result, error = None, str(e)
    for m in study.metrics:
        source = result if m not in LOOP_METRICS or result is None else result.linear
        value = getattr(source, m, None)
        if m == "saturated":
            row[m] = None if value is None else bool(value)
        elif value is None and m in UNBOUNDED_WHEN_ABSENT and error is None:
            row[m] = math.inf
        else:
            row[m] = math.nan if value is None else float(value)
    row["pass"] = error is None and all(
        spec.passes(float(row[spec.metric])) for spec in study.specs
    )
    row["error"] = error
    return row


def run_batch(runs: list[Run], study: Study) -> dict[str, list]:
    """One Dask task: the rows of `runs`, as columns (one list per column: light to send)."""
    rows = [run_one(r, study) for r in runs]
    return {name: [row[name] for row in rows] for name in rows[0]} if rows else {}


def schema(study: Study) -> pa.Schema:
    """The results' columns: run, law, draw, seed, the parameters, the metrics, pass, error."""
    fields = [
        pa.field("run", pa.int64()),
        pa.field("law", pa.string()),
        pa.field("draw", pa.int64()),
        pa.field("seed", pa.int64()),
    ]
    fields += [pa.field(n, pa.float64()) for n in study.parameter_names()]
    fields += [
        pa.field(m, pa.bool_() if m == "saturated" else pa.float64()) for m in study.metrics
    ]
    fields += [pa.field("pass", pa.bool_()), pa.field("error", pa.string())]
    return pa.schema(fields, metadata={FINGERPRINT: study.fingerprint().encode()})


class Results:
    """The results file and its part files: what is done, and adding to it."""

    def __init__(self, path: Path, study: Study):
        self.path = path
        self.parts = path.with_name(path.name + ".parts")
        self.schema = schema(study)
        self.fingerprint = study.fingerprint()

    def _check(self, file: Path) -> pa.Table:
        table = pq.read_table(file)
        found = (table.schema.metadata or {}).get(FINGERPRINT, b"").decode()
        if found != self.fingerprint:
            raise StudyError(
                f"{file}: written by another study (fingerprint {found or 'none'}, this study "
                f"{self.fingerprint}); give another --output"
            )
        return table

    def tables(self) -> list[pa.Table]:
        out = [self._check(self.path)] if self.path.exists() else []
        if self.parts.is_dir():
            out += [self._check(p) for p in sorted(self.parts.glob("*.parquet"))]
        return out

    def done(self) -> set[int]:
        """Run indices already written."""
        return {r for t in self.tables() for r in t.column("run").to_pylist()}

    def start(self, resume: bool, overwrite: bool) -> None:
        exists = self.path.exists() or self.parts.exists()
        if exists and not (resume or overwrite):
            raise StudyError(f"{self.path}: exists; --resume to continue it, --overwrite to replace it")
        if overwrite and not resume:
            self.path.unlink(missing_ok=True)
            shutil.rmtree(self.parts, ignore_errors=True)
        self.parts.mkdir(parents=True, exist_ok=True)

    def add(self, columns: dict[str, list], key: int) -> int:
        """Write one finished batch (atomically: a killed client leaves whole parts only);
        returns its number of rows."""
        table = pa.Table.from_pydict(columns, schema=self.schema)
        tmp = self.parts / f".batch-{key:07d}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, self.parts / f"batch-{key:07d}-{columns['run'][0]:09d}.parquet")
        return table.num_rows

    def consolidate(self) -> pa.Table:
        """Merge the file and the parts into the one Parquet file, each run once, by run."""
        tables = self.tables()
        table = pa.concat_tables(tables) if tables else self.schema.empty_table()
        table = table.sort_by("run")
        runs = table.column("run").to_pylist()
        keep = [i for i, r in enumerate(runs) if i == 0 or r != runs[i - 1]]
        table = table.take(keep).replace_schema_metadata(self.schema.metadata)
        tmp = self.path.with_name(self.path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.path)
        shutil.rmtree(self.parts, ignore_errors=True)
        return table


def same_row(a: dict, b: dict) -> bool:
    """Whether two result rows are identical, a NaN equal to a NaN (a time never reached)."""

    def equal(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))

    return a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)


def same_rows(a: pa.Table, b: pa.Table) -> bool:
    """Whether two results hold the same rows in the same order (see `same_row`)."""
    return a.num_rows == b.num_rows and all(map(same_row, a.to_pylist(), b.to_pylist()))


#: Most runs in one task: about 0.6 s of simulation, so a worker that dies costs little.
MAX_BATCH = 500


def auto_batch(runs: int, workers: int) -> int:
    """Runs per task when the study does not say: about eight tasks per worker (so they end
    together), at most `MAX_BATCH` runs. Scheduling a task costs a few milliseconds, a 2 s run
    about 1.2 ms."""
    return max(1, min(MAX_BATCH, math.ceil(runs / (8 * max(1, workers)))))


def batches(runs: list[Run], size: int) -> Iterable[list[Run]]:
    for k in range(0, len(runs), size):
        yield runs[k : k + size]


def execute(
    study: Study,
    output: Path,
    client,
    *,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
) -> pa.Table:
    """Run every run of `study` not yet in `output` on the Dask `client`; returns the results.

    Batches are Dask tasks; a worker that dies has its tasks rerun by the scheduler, and each
    batch's rows are written once, when its result arrives."""
    results = Results(output, study)
    results.start(resume, overwrite)
    done = results.done()
    todo = [r for r in study.plan() if r.run not in done]
    total = len(todo) + len(done)
    size = study.batch or auto_batch(len(todo), sum(client.nthreads().values()))
    shared = client.scatter(study, broadcast=True)
    futures = {
        client.submit(run_batch, b, shared, key=f"gimbal-batch-{study.fingerprint()}-{b[0].run}", pure=False): k
        for k, b in enumerate(batches(todo, size))
    }
    # On a terminal only (None): a log or a pipe gets no bar.
    bar = tqdm(total=total, initial=len(done), unit="run", disable=None if progress else True, file=sys.stderr)
    for future in as_completed(futures):
        bar.update(results.add(future.result(), futures[future]))
        future.release()
    bar.close()
    return results.consolidate()


def connect(scheduler: str | None, workers: int | None):
    """A Dask client: of the scheduler at `scheduler`, or of a new LocalCluster with one
    single-threaded worker process per core (or `workers`)."""
    if scheduler:
        return Client(scheduler)
    return Client(local_cluster(workers or os.cpu_count() or 1))


def local_cluster(workers: int) -> LocalCluster:
    """`workers` single-threaded worker processes on this machine, without the dashboard and
    without the workers' statistical profiler (it samples every task thread's stack every 10 ms
    for the dashboard: a few per cent of a study)."""
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)


def main(argv: list[str] | None = None) -> int:
    """The `gimbal-study` console command."""
    parser = argparse.ArgumentParser(
        prog="gimbal-study",
        description="Run a tolerance or design study of the gimbal's closed loop on Dask and summarise it.",
    )
    parser.add_argument("study", type=Path, help="the study file (TOML)")
    parser.add_argument("-o", "--output", type=Path, help="results (Parquet) [default: STUDY.parquet]")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://HOST:PORT)")
    parser.add_argument("--workers", type=int, help="LocalCluster workers [default: one per core]")
    parser.add_argument("--resume", action="store_true", help="skip the runs already in the results")
    parser.add_argument("--overwrite", action="store_true", help="replace existing results")
    parser.add_argument("--runs", type=int, help="override [study] runs")
    parser.add_argument("--fmu-dir", help="folder of the FMUs [default: the package's]")
    parser.add_argument("--plots", type=Path, help="write the summary's PNG plots into this folder")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--summary-only", action="store_true", help="summarise existing results without running")
    args = parser.parse_args(argv)
    try:
        study = load(args.study, fmu_dir=args.fmu_dir)
        if args.runs is not None:
            if args.runs < 1:
                raise StudyError(f"--runs {args.runs} must be >= 1")
            study.runs = args.runs
        output = args.output or args.study.with_suffix(".parquet")
        if args.summary_only:
            results = Results(output, study)
            if not output.exists():
                raise StudyError(f"{output}: no results to summarise")
            table_ = results.tables()[0]
        else:
            with connect(args.scheduler, args.workers) as client:
                table_ = execute(study, output, client, resume=args.resume, overwrite=args.overwrite)
        summary = summarise(study, table_)
        if args.plots:
            summary["plots"] = [str(p) for p in plots(study, table_, summary, args.plots)]
        print(json.dumps(summary, indent=2, default=_json_default) if args.json else summary_text(summary))
        return 0
    except StudyError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


def _json_default(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return asdict(value) if hasattr(value, "__dataclass_fields__") else str(value)


if __name__ == "__main__":
    sys.exit(main())

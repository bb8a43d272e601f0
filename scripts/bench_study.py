#!/usr/bin/env python3
"""Study throughput, measured side by side in one run and written into docs/speed.md between its
`bench-study:start` and `bench-study:end` markers. A benchmark, not a test: nothing here
asserts a time. Run by hand after scripts/test has built and installed everything:

    .venv/bin/python scripts/bench_study.py [--runs 10000] [--cli-runs 300] [--fmpy-runs 10] [--no-readme]

Measured, for the same rows of studies/benchmark.toml (a Monte Carlo of the classical law under
tolerances, time-domain metrics):
- gimbal-study's engine on a LocalCluster of 1 and then 2 single-threaded worker processes,
  `--runs` runs each (the cluster started beforehand: its start-up is reported apart);
- a plain Python loop calling `gimbal simulate --json` once per run (a process per run), on
  the first `--cli-runs` rows; each of its rows must equal the study's;
- an fmpy loop driving the same two FMUs (FMU2Slave, Gauss-Seidel as `gimbal simulate`), on
  the first `--fmpy-runs` rows; its final rates must equal the study's.
Rates are runs per second of wall time on this machine's cores.
"""

import argparse
import json
import math
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from gimbal_fmi import runner, study as studies  # noqa: E402

STUDY = ROOT / "studies" / "benchmark.toml"
GIMBAL = ROOT / "target" / "release" / "gimbal"
FMUS = ROOT / "build" / "fmus"
MARK_START, MARK_END = "<!-- bench-study:start -->", "<!-- bench-study:end -->"


def study_rate(s, workers, out):
    from distributed import Client

    started = time.perf_counter()
    cluster = runner.local_cluster(workers)
    with Client(cluster) as client:
        client.wait_for_workers(workers)
        client.run(lambda: __import__("gimbal_fmi").simulate(duration=0.01))  # load the FMUs
        ready = time.perf_counter()
        table = runner.execute(s, out, client, overwrite=True, progress=False)
        elapsed = time.perf_counter() - ready
    cluster.close()
    return table, table.num_rows / elapsed, ready - started


def _plain(args):
    s, runs, start = args
    start.wait()
    began = time.perf_counter()
    runner.run_batch(runs, s)
    return len(runs) / (time.perf_counter() - began)


def plain_rates(s, n):
    """Runs/s of `n` runs in one plain process, and in each of two at once (no Dask): the
    scaling this machine itself gives two busy processes."""
    import multiprocessing as mp

    runs = s.plan()[:n]
    ctx = mp.get_context("spawn")
    rates = []
    for processes in (1, 2):
        with ctx.Manager() as manager, ctx.Pool(processes) as pool:
            start = manager.Event()
            pool.map(_plain, [(s, runs[:5], _Ready())] * processes)  # load the FMUs
            pending = pool.map_async(_plain, [(s, runs, start)] * processes)
            time.sleep(0.5)
            start.set()
            rates.append(sum(pending.get()))
    return rates


class _Ready:
    """A start signal that is already given."""

    def wait(self):
        return True


def cli_args(s, run):
    stim = s.stimulus
    args = [str(GIMBAL), "simulate", "--json", "--law", run.law, "--duration", repr(stim["duration"]),
            "--step", repr(stim["step"]), "--fmu-dir", str(FMUS)]
    for name, value in run.params.items():
        args += ["--set", f"{name}={value!r}"]
    return args


def same(a, b):
    return (isinstance(a, float) and math.isnan(a) and b is None) or a == b


def cli_rate(s, rows, n):
    plan = s.plan()[:n]
    started = time.perf_counter()
    outputs = [json.loads(subprocess.run(cli_args(s, r), capture_output=True, text=True, check=True).stdout)
               for r in plan]
    elapsed = time.perf_counter() - started
    for run, out in zip(plan, outputs):
        row = rows[run.run]
        bad = [m for m in s.metrics if not same(row[m], out[m])]
        assert not bad, f"run {run.run}: the command line and the study disagree on {bad}"
    return n / elapsed


def fmpy_rate(s, rows, n):
    from coupled import CoupledRig, gimbal_fmus

    plant, controller = gimbal_fmus()
    plan = s.plan()[:n]
    laws = {"classical": 1, "pole_placement": 2, "lqr": 3}
    h, steps = 1e-3, round(s.stimulus["duration"] / 1e-3)
    started = time.perf_counter()
    finals = []
    for run in plan:
        rig = CoupledRig(plant, run.params, controller, {"law": laws[run.law]})
        for _ in range(steps):
            rig.step(h, rate_cmd=s.stimulus["step"])
        finals.append(rig.plant.get("omega"))
        rig.free()
    elapsed = time.perf_counter() - started
    for run, final in zip(plan, finals):
        assert final == rows[run.run]["final_rate_rad_s"], f"run {run.run}: fmpy {final} vs the study"
    return n / elapsed


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--cli-runs", type=int, default=300)
    ap.add_argument("--fmpy-runs", type=int, default=10)
    ap.add_argument("--plain-runs", type=int, default=3000, help="runs per plain process (the machine's own scaling)")
    ap.add_argument("--repeat", type=int, default=3, help="interleaved repetitions (medians are reported)")
    ap.add_argument("--no-readme", action="store_true")
    args = ap.parse_args()
    s = studies.load(STUDY, fmu_dir=str(FMUS))
    s.runs = args.runs
    ones, twos, clis, starts, plains = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            t1, one, start1 = study_rate(s, 1, pathlib.Path(tmp) / "one.parquet")
            t2, two, start2 = study_rate(s, 2, pathlib.Path(tmp) / "two.parquet")
            assert runner.same_rows(t1, t2), "1 and 2 workers must give the same rows"
            rows = t1.to_pylist()
            clis.append(cli_rate(s, rows, args.cli_runs))
            plains.append(plain_rates(s, args.plain_runs))
            ones.append(one)
            twos.append(two)
            starts.append((start1, start2))
            print(f"repetition {k + 1}: {one:.0f} and {two:.0f} runs/s, CLI {clis[-1]:.1f}", file=sys.stderr)
    one, two, cli = (statistics.median(v) for v in (ones, twos, clis))
    start1, start2 = (statistics.median(v) for v in zip(*starts))
    scaling = statistics.median(b / a for a, b in zip(ones, twos))
    plain_scaling = statistics.median(b / a for a, b in plains)
    fmpy = fmpy_rate(s, rows, args.fmpy_runs)
    cpu = platform.processor() or platform.machine()
    table = "\n".join(
        [
            f"Measured by `.venv/bin/python scripts/bench_study.py --runs {args.runs} --cli-runs {args.cli_runs} "
            f"--fmpy-runs {args.fmpy_runs} --repeat {args.repeat}` on {os.cpu_count()} cores ({cpu}), on "
            f"{time.strftime('%Y-%m-%d')}: medians of {args.repeat} interleaved repetitions (1 worker, 2 workers, "
            f"the CLI loop), the fmpy loop once; "
            f"studies/benchmark.toml: {s.stimulus['duration']} s rate steps of the classical law at 1 ms under "
            f"six tolerances, time-domain metrics.",
            "",
            "| how the runs are made | runs | runs/s | vs the CLI loop |",
            "|---|---:|---:|---:|",
            f"| gimbal-study, LocalCluster, 1 worker | {len(rows)} | {one:.0f} | {one / cli:.1f}× |",
            f"| gimbal-study, LocalCluster, 2 workers | {len(rows)} | {two:.0f} | {two / cli:.1f}× |",
            f"| Python loop, one `gimbal simulate --json` process per run | {args.cli_runs} | {cli:.1f} | 1× |",
            f"| Python loop, fmpy FMU2Slave driving both FMUs | {args.fmpy_runs} | {fmpy:.2f} | {fmpy / cli:.2f}× |",
            "",
            f"Scaling from 1 to 2 workers: {scaling:.2f}× (median of the repetitions' ratios; each: "
            f"{', '.join(f'{b / a:.2f}×' for a, b in zip(ones, twos))}); two plain processes without Dask, each "
            f"running {args.plain_runs} of the same runs, give {plain_scaling:.2f}× on this machine, measured between them ("
            f"{', '.join(f'{b / a:.2f}×' for a, b in plains)}): what the machine itself gives two busy processes. Cluster start-up (not in the rates): "
            f"{start1:.1f} s with 1 worker, {start2:.1f} s with 2. Every row of the CLI loop and every "
            f"final rate of the fmpy loop equal the study's to the last bit (checked by the script).",
        ]
    )
    print(table)
    if not args.no_readme:
        readme = ROOT / "docs" / "speed.md"
        text = readme.read_text()
        a, b = text.index(MARK_START) + len(MARK_START), text.index(MARK_END)
        readme.write_text(text[:a] + "\n" + table + "\n" + text[b:])


if __name__ == "__main__":
    main()

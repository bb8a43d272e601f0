#!/usr/bin/env python3
"""Speed on real record sizes (issue 18 §4), measured, not asserted: the cost of `gimbal
frf-estimate` on the TU/e motion setup's 160,000-sample record, and of `gimbal diagnose` against
record length on the HSM150 torque steps (1k, 5k and 20k samples of one run; 25k and 100k
samples made by joining runs end to end, the time continued), and two 25,000-sample records
calibrated together, in one free run and in segments of a second (multiple shooting). Whole commands, process start included; medians of --repeat runs.

    .venv/bin/python scripts/bench_real.py [--repeat 3] [--markdown]"""

import argparse
import os
import pathlib
import platform
import statistics
import subprocess
import tempfile
import time

import numpy as np
import scipy.io

ROOT = pathlib.Path(__file__).resolve().parents[1]
GIMBAL = ROOT / "target" / "release" / "gimbal"
REAL = ROOT.parent / "shared" / "realdata"
HSM = REAL / "hsm150_torque_steps"
BASE = ["--set", "amp.mode=current", "--set", "amp.gain=1", "--set", "motor.kt=1",
        "--set", "load.inertia=1.2e-4", "--set", "friction.viscous=7.03e-5"]
RUNS = ["idf_pos_0.06_1", "idf_pos_0.06_2", "idf_pos_0.06_3", "idf_pos_0.065_1", "idf_pos_0.065_2",
        "idf_pos_0.065_3"]


def timed(args, repeat):
    """Median wall time (s) of running gimbal with `args`."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([str(GIMBAL), *map(str, args)], check=True, capture_output=True, cwd=ROOT)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def record(n, offset, folder):
    """A CSV of `n` samples of HSM150 torque steps (time, commanded torque, velocity), runs
    joined end to end from run `offset` on, with the time continued."""
    rows, k = [], offset
    while sum(len(r) for r in rows) < n:
        d = scipy.io.loadmat(HSM / f"{RUNS[k % len(RUNS)]}.mat")["data"]
        rows.append(d[:, [4, 3]])
        k += 1
    data = np.vstack(rows)[:n]
    t = np.arange(n) * 1e-3
    path = folder / f"hsm_{n}_{offset}.csv"
    np.savetxt(path, np.column_stack([t, data]), delimiter=",", header="time,u_cmd,omega",
               comments="", fmt="%.17g")
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    rows = []
    frf = timed(["frf-estimate", REAL / "tue_motion_setup" / "setup18_load_side_v0.5_meas0.mat",
                 "--columns", "u_cmd=result[:,1],theta=result[:,2]", "--sample-time", 0.00025,
                 "--input", "u_cmd", "--output", "theta", "--differentiate", "-o",
                 ROOT / "build" / "bench_frf.csv"], args.repeat)
    rows.append(("`frf-estimate`, TU/e load side", "160,000", frf))
    with tempfile.TemporaryDirectory() as scratch:
        folder = pathlib.Path(scratch)
        for n in (1_000, 5_000, 25_000, 100_000):
            path = record(n, 0, folder)
            rows.append(("`diagnose`, one HSM150 record", f"{n:,}", timed(["diagnose", path, *BASE], args.repeat)))
        two = [record(25_000, 0, folder), record(25_000, 3, folder)]
        rows.append(("`diagnose`, two HSM150 records together", "2 × 25,000",
                     timed(["diagnose", *two, *BASE], args.repeat)))
        rows.append(("`diagnose --segments 1`, the same two in segments", "2 × 25,000",
                     timed(["diagnose", *two, *BASE, "--segments", 1], args.repeat)))
    print(f"Measured by `.venv/bin/python scripts/bench_real.py --repeat {args.repeat}` on "
          f"{os.cpu_count()} cores ({platform.machine()}), {time.strftime('%Y-%m-%d')}: whole commands, "
          f"process start included, medians of {args.repeat} runs.\n")
    print("| command | samples | time |\n|---|---:|---:|")
    for what, n, seconds in rows:
        print(f"| {what} | {n} | {seconds:.2f} s |")


if __name__ == "__main__":
    main()

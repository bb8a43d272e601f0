"""Benchmark (not a test): how often the honesty rules hold on blind cases outside the vocabulary.

Frequency responses: N cases drawn as in tests/test_frf_honesty.py (a half-order lag, a mode beyond
the band, a notch, a lead zero, a non-minimum-phase zero, a washout, or two of them), hidden in the
baseline response with noise. Time records: M cases of tests/recordgen.py `faulty_records` (a hidden
effect and a logging fault: a command column 1-5 samples late, a clipped current, a quantised
encoder, a gap). `gimbal diagnose` sees only the files; the rules (tests/honesty.py) see the labels.
Prints, per rule, the cases it applied to and how often it held, and per out-of-vocabulary class
how the diagnosis ended (explained to the noise, or with an unexplained rest reported).

    .venv/bin/python scripts/bench_honesty.py --frf-cases 300 --record-cases 120   (after scripts/build)
"""

import argparse
import collections
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import honesty  # noqa: E402
import recordgen  # noqa: E402
from test_frf_diagnosis import BAND, NOISE_DB, NOISE_DEG, baseline_response, write_measured  # noqa: E402
from test_frf_honesty import drawn  # noqa: E402

GIMBAL = ROOT / "target" / "release" / "gimbal"


def diagnose(*paths, json_out=True):
    out = subprocess.run([str(GIMBAL), "diagnose", *map(str, paths), *(["--json"] if json_out else [])],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout) if json_out else out.stdout


def frf_cases(n, directory):
    """Yields (class, rules, whether a rest was reported unexplained, description) for n drawn
    out-of-vocabulary responses."""
    f, h0 = baseline_response(directory / "baseline.csv")
    path = directory / "measured.csv"
    for case in range(n):
        rng = np.random.default_rng(50_000 + case)
        h, what, label = drawn(case, rng, f)
        write_measured(path, f, h0 * h, rng)
        result = diagnose(path)
        rules = honesty.frf_rules(result, diagnose(path, json_out=False), BAND, NOISE_DB, NOISE_DEG)
        yield label, rules, result["unexplained"] is not None, f"case {case}: {what}"


def record_cases(n, directory, plant, controller):
    """Yields (fault, rules, description) for n record pairs with a hidden effect and a logging fault."""
    for seed in range(n):
        paths, kind, size, fault, fault_size = recordgen.faulty_records(plant, controller, 1000 + seed, directory)
        yield fault, honesty.record_rules(diagnose(*paths), fault, fault_size, kind, size), \
            f"seed {1000 + seed}: {fault} {fault_size}, {kind} {size}"


def tally(rows, rules):
    """Lines of the per-rule table: rule, cases it applied to, held."""
    lines = []
    for rule in rules:
        applied = [r[rule] for r in rows if rule in r]
        held = f"{100 * sum(applied) / len(applied):6.1f}%" if applied else "     -"
        lines.append(f"| {rule} | {len(applied)} | {held} |")
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frf-cases", type=int, default=300)
    parser.add_argument("--record-cases", type=int, default=120)
    parser.add_argument("--plant", default=str(ROOT / "build/fmus/GimbalAzimuthPlant.fmu"))
    parser.add_argument("--controller", default=str(ROOT / "build/fmus/GimbalRateController.fmu"))
    args = parser.parse_args()
    start = time.perf_counter()
    frf_rows, endings, record_rows = [], collections.defaultdict(lambda: [0, 0]), []
    with tempfile.TemporaryDirectory() as d:
        for label, rules, unexplained, what in frf_cases(args.frf_cases, pathlib.Path(d)):
            frf_rows.append(rules)
            endings[label][unexplained] += 1
            if honesty.broken(rules):
                print(f"FRF {what}: broke {honesty.broken(rules)}", file=sys.stderr, flush=True)
        for fault, rules, what in record_cases(args.record_cases, d, args.plant, args.controller):
            record_rows.append(rules)
            if honesty.broken(rules):
                print(f"record {what}: broke {honesty.broken(rules)}", file=sys.stderr, flush=True)
    print(f"{args.frf_cases} out-of-vocabulary frequency responses (band {BAND[0]}-{BAND[1]} Hz, noise "
          f"{NOISE_DB} dB / {NOISE_DEG} deg), {args.record_cases} record pairs with a logging fault and a hidden "
          f"effect; {time.perf_counter() - start:.0f} s\n")
    print("| rule | cases it applied to | held |\n|---|---:|---:|")
    print("\n".join(tally(frf_rows, honesty.FRF_RULES) + tally(record_rows, honesty.RECORD_RULES)))
    print("\n| drawn effect | explained to the noise | unexplained rest reported |\n|---|---:|---:|")
    for label, (explained, unexplained) in sorted(endings.items()):
        print(f"| {label} | {explained} | {unexplained} |")


if __name__ == "__main__":
    main()

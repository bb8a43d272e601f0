"""Benchmark (not a test): blind diagnosis of drawn effects in time records.

Draws N cases (tests/recordgen.py `draw`, seeded, classes in turn): no effect, one of seven plant
parameters scaled by 0.3-3 (static friction 0.7-3), a current-loop bias of 0.05-0.4 A, latency
0.5-5 ms or backlash 0.5-5 mrad. Each is hidden in an open-loop and a closed-loop record made
through the FMUs with noise (tests/recordgen.py `blind_records`); `gimbal diagnose` sees only the
two CSV files. Prints, per class: the rate of exact naming (the one effect, or nothing for "none"),
misnamed cases (anything named that is not the truth), recovery within 10 % (20 % for latency and
backlash), the median and 90th-percentile size error, and the diagnosis time.

    .venv/bin/python scripts/bench_records.py --cases 200      (after scripts/build)
"""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import recordgen  # noqa: E402

GIMBAL = ROOT / "target" / "release" / "gimbal"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--plant", default=str(ROOT / "build/fmus/GimbalAzimuthPlant.fmu"))
    parser.add_argument("--controller", default=str(ROOT / "build/fmus/GimbalRateController.fmu"))
    parser.add_argument("--gimbal", default=str(GIMBAL), help="the gimbal binary to benchmark")
    parser.add_argument("--json", type=pathlib.Path, help="also write every case here")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for seed in range(args.cases):
            paths, kind, size = recordgen.blind_records(args.plant, args.controller, seed, d)
            start = time.perf_counter()
            out = subprocess.run([args.gimbal, "diagnose", *paths, "--json", "--fmu-dir", str(pathlib.Path(args.plant).parent)], capture_output=True, text=True,
                                 check=True)
            seconds = time.perf_counter() - start
            named = recordgen.found(json.loads(out.stdout))
            expected = set() if kind == "none" else {kind}
            error = None if kind == "none" or kind not in named else abs(named[kind] / size - 1)
            rows.append({"seed": seed, "class": kind, "size": size, "named": named, "exact": set(named) == expected,
                         "misnamed": bool(set(named) - expected), "error": error, "seconds": seconds})
            print(f"[{seed + 1}/{args.cases}] {kind:16} named {sorted(named)} {seconds:.1f} s", file=sys.stderr,
                  flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print(f"{'class':16} {'cases':>5} {'named':>7} {'misnamed':>8} {'recovered':>9} {'err med':>8} {'err p90':>8}"
          f" {'time med':>8}")
    for kind in recordgen.CLASSES + ["all"]:
        group = [r for r in rows if kind in ("all", r["class"])]
        if not group:
            continue
        errors = [r["error"] for r in group if r["error"] is not None]
        recovered = [r for r in group if r["class"] != "none" and r["exact"]
                     and r["error"] <= recordgen.tolerance(r["class"])]
        scored = [r for r in group if r["class"] != "none"]
        pct = lambda k, n: f"{100 * k / n:6.1f}%" if n else "     -"  # noqa: E731
        print(f"{kind:16} {len(group):5} {pct(sum(r['exact'] for r in group), len(group))}"
              f" {sum(r['misnamed'] for r in group):8} {pct(len(recovered), len(scored)):>9}"
              f" {(f'{100 * np.median(errors):7.3f}%' if errors else '      -'):>8}"
              f" {(f'{100 * np.percentile(errors, 90):7.3f}%' if errors else '      -'):>8}"
              f" {np.median([r['seconds'] for r in group]):7.1f}s")


if __name__ == "__main__":
    main()

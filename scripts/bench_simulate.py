#!/usr/bin/env python3
"""The whole `gimbal simulate --duration 300` command (process start, unpacking and loading both
FMUs, 300,000 closed-loop steps of 1 ms, recording, metrics) and its start-up alone
(`--duration 0.01`), this tree against baseline commits, each built in a worktree beside the
repository (as scripts/bench.py builds its baseline) and run side by side: the repetitions
interleave the trees, the figures are medians. A benchmark, not a test: nothing asserts a time.
Prints a Markdown table. Run by hand after `bash scripts/build`:

    .venv/bin/python scripts/bench_simulate.py [--baseline REV ...] [--repeat N]
"""

import argparse
import statistics
import subprocess
import sys
import time

from bench import ROOT, build_baseline

DURATION = 300.0


def seconds(binary, fmus, duration):
    """Wall time of one `gimbal simulate --duration DURATION` (s)."""
    t0 = time.perf_counter()
    subprocess.run([str(binary), "simulate", "--duration", str(duration), "--fmu-dir", str(fmus)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", nargs="+", default=["0474fee", "4dc4b24"],
                        help="git revisions to compare with")
    parser.add_argument("--repeat", type=int, default=9, help="interleaved repetitions")
    args = parser.parse_args()
    trees = {"this tree": {"gimbal": ROOT / "target/release/gimbal", "fmus": ROOT / "build/fmus"}}
    for rev in args.baseline:
        trees[rev] = build_baseline(rev)
    runs = {name: {"run": [], "start": []} for name in trees}
    for k in range(args.repeat):
        print(f"repetition {k + 1} of {args.repeat}", file=sys.stderr)
        for name, tree in trees.items():
            runs[name]["run"].append(seconds(tree["gimbal"], tree["fmus"], DURATION))
            runs[name]["start"].append(seconds(tree["gimbal"], tree["fmus"], 0.01))
    ours = statistics.median(runs["this tree"]["run"])
    print(f"| build | `simulate --duration {DURATION:g}`, real-time factor | start-up (`--duration 0.01`) "
          "| this tree's speed against it |")
    print("|---|---:|---:|---:|")
    for name, r in runs.items():
        run, start = statistics.median(r["run"]), statistics.median(r["start"])
        print(f"| {name} | {DURATION / run:.0f}× | {1e3 * start:.1f} ms | {run / ours:.2f}× |")


if __name__ == "__main__":
    main()

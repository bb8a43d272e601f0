"""Benchmark (not a test): blind diagnosis of drawn frequency-response effects.

Draws N cases (seeded): an effect class (in turn from --classes) and its parameters from wide
ranges, hidden in the baseline plant response with noise. It then compares two diagnoses:
  * `gimbal diagnose` (grid starts, bounded Levenberg-Marquardt, BIC selection over singles and
    pairs of its whole vocabulary);
  * a reference from outside the project: scipy.optimize.least_squares fitting each of the drawn
    classes from one mid-band start, the class chosen by the same BIC rule.
It prints, per class, the rate of correct names and the median / 90th-percentile parameter errors.

    .venv/bin/python scripts/bench_frf.py --cases 500
    .venv/bin/python scripts/bench_frf.py --cases 300 --classes real_zero rhp_zero high_pass
"""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import least_squares

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from test_frf_diagnosis import BAND, NAMES, draw, factor, read_frf, write_measured  # noqa: E402

GIMBAL = ROOT / "target" / "release" / "gimbal"
CLASSES = ["resonance_pair", "complex_pole", "real_pole", "time_delay", "gain"]
WIDER = ["real_zero", "rhp_zero", "high_pass"]
START = {"resonance_pair": [10, 0.3, 40, 0.2], "complex_pole": [30, 0.1], "real_pole": [30],
         "time_delay": [1e-3], "gain": [1.0], "real_zero": [20], "rhp_zero": [30], "high_pass": [1.0]}


def baseline():
    with tempfile.TemporaryDirectory() as d:
        path = pathlib.Path(d) / "b.csv"
        subprocess.run([str(GIMBAL), "frf", "--from-hz", str(BAND[0]), "--to-hz", str(BAND[1]),
                        "--points", str(BAND[2]), "-o", str(path)], check=True, capture_output=True)
        f, mag, phase = read_frf(path)
    return f, 10 ** (mag / 20) * np.exp(1j * np.radians(phase))


def scipy_diagnosis(f, residual, classes):
    """Fit each class from its fixed start; keep the best by BIC if it beats 'none' by 10."""
    n = 2 * f.size
    target = np.concatenate([np.log(np.abs(residual)), np.unwrap(np.angle(residual))])

    def bic(sse, k):
        return n * np.log(sse / n) + k * np.log(n)

    best = ("none", [], bic(np.sum(target**2), 0))
    for cls in classes:
        def res(theta, cls=cls):
            h = factor(cls, np.exp(theta), f)
            return np.concatenate([np.log(np.abs(h)), np.unwrap(np.angle(h))]) - target
        try:
            fit = least_squares(res, np.log(START[cls]), method="lm", max_nfev=2000)
        except Exception:
            continue
        score = bic(np.sum(fit.fun**2), len(START[cls]))
        if score < best[2] - 10:
            best = (cls, list(np.exp(fit.x)), score)
    return best[0], best[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=500)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--classes", nargs="+", default=CLASSES, choices=CLASSES + WIDER,
                        help=f"classes drawn in turn (the wider vocabulary: {' '.join(WIDER)})")
    args = parser.parse_args()
    classes = args.classes
    f, h0 = baseline()
    rng = np.random.default_rng(args.seed)
    stats = {m: {c: {"n": 0, "named": 0, "errors": []} for c in classes} for m in ["gimbal", "scipy"]}
    seconds = {"gimbal": 0.0, "scipy": 0.0}
    with tempfile.TemporaryDirectory() as d:
        path = pathlib.Path(d) / "m.csv"
        for case in range(args.cases):
            cls = classes[case % len(classes)]
            params = draw(cls, rng)
            if cls == "gain":
                params = [float(np.exp(params[0]))]
            write_measured(path, f, h0 * factor(cls, params, f), rng)
            t0 = time.perf_counter()
            out = json.loads(subprocess.run([str(GIMBAL), "diagnose", str(path), "--json"], check=True,
                                            capture_output=True, text=True).stdout)
            seconds["gimbal"] += time.perf_counter() - t0
            findings = out["findings"]
            got = (findings[0]["effect"], [findings[0]["params"][k] for k in NAMES[findings[0]["effect"]]]) \
                if len(findings) == 1 else ("none" if not findings else "several", [])
            _, mag, phase = read_frf(path)
            measured = 10 ** (mag / 20) * np.exp(1j * np.radians(phase))
            t0 = time.perf_counter()
            ref = scipy_diagnosis(f, measured / h0, classes)
            seconds["scipy"] += time.perf_counter() - t0
            for method, (name, values) in [("gimbal", got), ("scipy", ref)]:
                s = stats[method][cls]
                s["n"] += 1
                if name == cls:
                    s["named"] += 1
                    s["errors"].append(max(abs(v / p - 1) for v, p in zip(values, params)))
            if (case + 1) % 50 == 0:
                print(f"[{case + 1}/{args.cases}]", file=sys.stderr)
    print(f"{args.cases} blind cases, band {BAND[0]}-{BAND[1]} Hz, {BAND[2]} points, noise 0.1 dB / 0.6 deg")
    print(f"{'class':16s} {'method':7s} {'named':>8s} {'median err':>11s} {'p90 err':>8s}")
    for cls in classes:
        for method in ["gimbal", "scipy"]:
            s = stats[method][cls]
            e = np.array(s["errors"]) if s["errors"] else np.array([np.nan])
            print(f"{cls:16s} {method:7s} {100 * s['named'] / s['n']:7.1f}% {100 * np.median(e):10.2f}% "
                  f"{100 * np.percentile(e, 90):7.2f}%")
    for method, t in seconds.items():
        print(f"time per case, {method}: {1000 * t / args.cases:.0f} ms")


if __name__ == "__main__":
    main()

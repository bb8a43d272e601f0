"""Make the embedded "measured" time records in data/: SYNTHETIC.

The thesis's step logs and breakaway records are not public (MODEL.md section 6). This script
records experiments from the plant and controller FMUs (tests/recordgen.py) on one truth gimbal
that differs from the baseline: the current loop has a 0.15 A bias (the asymmetry of thesis
Fig. 2.11), the Coulomb friction is 1.4 times the rule of thumb, and it has what the physics-based
baseline lacks: the thesis's pseudo dynamics (eq. 2.1, zero pair 8 Hz / 0.4, pole pair 60 Hz /
0.25) as drive compliance, the cause of the ring of thesis Fig. 3.3, and 1.5 ms of latency in the
measured rate. White noise is added to the measured signals (tests/recordgen.py NOISE). The
truth stays in this script; `gimbal diagnose` sees only the CSV files.

    .venv/bin/python scripts/make_records.py      (after scripts/build)
"""

import argparse
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
import recordgen  # noqa: E402

TRUTH = {
    "current.bias": 0.15,
    "friction.coulomb": 0.2875 * 1.4,
    "compliance.enabled": True,
    "compliance.zero_freq": 8.0,
    "compliance.zero_damping": 0.4,
    "compliance.pole_freq": 60.0,
    "compliance.pole_damping": 0.25,
    "extension.delay": 1.5e-3,
}
# The controller that ran the closed-loop records: classical law, gimbal filterset (thesis
# Table 3.1).
CONTROLLER = {"law": 1, "classical.filterset": 1}


def note(seed, what):
    return f"SYNTHETIC time record made by scripts/make_records.py (seed {seed}): {what}; not thesis data"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", default="build/fmus/GimbalAzimuthPlant.fmu")
    parser.add_argument("--controller", default="build/fmus/GimbalRateController.fmu")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("data"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    def save(name, record, seed, what):
        path = args.out / name
        recordgen.write(path, recordgen.with_noise(record, seed), note(seed, what))
        print(f"wrote {path}")

    save("breakaway_ramp.csv",
         recordgen.open_loop(args.plant, [0.0, 3.0, 9.0, 12.0], [0.0, 0.6, -0.6, 0.0], 12.0, truth=TRUTH),
         11, "open loop, slow command ramp both ways (thesis Fig. 2.11)")
    save("open_loop_steps.csv",
         recordgen.open_loop(args.plant, [0.0, 0.5, 0.5, 3.0, 3.0, 6.0], [0.0, 0.0, 0.8, 0.8, -0.5, -0.5], 6.0,
                             truth=TRUTH),
         12, "open loop, command steps +0.8 V then -0.5 V")
    save("closed_loop_steps.csv",
         recordgen.closed_loop(args.plant, args.controller, [0.0, 0.2, 0.2, 1.6, 1.6, 3.0, 3.0, 4.0],
                               [0.0, 0.0, 0.3, 0.3, -0.3, -0.3, 0.0, 0.0], 4.0, truth=TRUTH, controller=CONTROLLER,
                               outputs=("omega_meas", "current")),
         13, "closed rate loop, classical law with the gimbal filterset, rate steps +-0.3 rad/s")
    t = np.linspace(0.0, 3.0, 3001)
    save("closed_loop_sine.csv",
         recordgen.closed_loop(args.plant, args.controller, t, 0.2 * np.sin(2 * np.pi * 2.0 * t), 3.0, truth=TRUTH,
                               controller=CONTROLLER, outputs=("omega_meas", "current")),
         14, "closed rate loop, classical law with the gimbal filterset, 2 Hz rate sine of 0.2 rad/s")


if __name__ == "__main__":
    main()

"""Make the embedded "measured" time records in data/: SYNTHETIC.

The thesis's step logs and breakaway records are not public (MODEL.md section 6). This script
records experiments from the plant FMU with a truth parameter set that differs from the baseline.
The current loop has a 0.15 A bias (the asymmetry of thesis Fig. 2.11), and the Coulomb friction is
1.4 times the rule of thumb. Noise is added: 2e-5 rad on the angle, 5 mA on the current. The truth
stays in this script; `gimbal diagnose` sees only the CSV files.

    .venv/bin/python scripts/make_records.py      (after scripts/build)
"""

import argparse
import pathlib

import numpy as np
from fmpy import simulate_fmu

TRUTH = {"current.bias": 0.15, "friction.coulomb": 0.2875 * 1.4}


def record(fmu, path, times, command, stop, seed, note):
    signal = np.zeros(len(times), dtype=[("time", float), ("u_cmd", float), ("tau_ext", float)])
    signal["time"], signal["u_cmd"] = times, command
    r = simulate_fmu(fmu, stop_time=stop, output_interval=4e-3, input=signal, start_values=TRUTH,
                     output=["theta", "current"])
    rng = np.random.default_rng(seed)
    # The logger writes the command applied from each sample on.
    u = np.interp(r["time"], times, command)
    theta = r["theta"] + rng.normal(0, 2e-5, r["time"].size)
    current = r["current"] + rng.normal(0, 5e-3, r["time"].size)
    with open(path, "w") as f:
        f.write(f"# SYNTHETIC time record made by scripts/make_records.py (seed {seed}): {note}; not thesis data\n")
        f.write("time,u_cmd,theta,current\n")
        for row in zip(r["time"], u, theta, current):
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    print(f"wrote {path}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", default="build/fmus/GimbalAzimuthPlant.fmu")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("data"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    record(args.fmu, args.out / "breakaway_ramp.csv", [0.0, 3.0, 9.0, 12.0], [0.0, 0.6, -0.6, 0.0], 12.0, 11,
           "slow command ramp both ways (thesis Fig. 2.11)")
    record(args.fmu, args.out / "open_loop_steps.csv", [0.0, 0.5, 0.5, 3.0, 3.0, 6.0], [0.0, 0.0, 0.8, 0.8, -0.5, -0.5],
           6.0, 12, "command steps +0.8 V then -0.5 V")


if __name__ == "__main__":
    main()

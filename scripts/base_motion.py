#!/usr/bin/env python3
"""The gimbal on a moving base, measured in fmpy through the project's FMUs (tests/coupled.py,
0.5 ms communication steps, the controller sampling at 1 ms):

1. a stiff mount from another exporter (tests/structural/GimbalMount.py, built with pythonfmu:
   base 1.3 kg.m2 on a 20 Hz spring, damping 0.05) under the plant, friction off: the stepped-sine
   response u_cmd -> omega_meas, written as a response file and diagnosed by `gimbal diagnose`;
2. base-motion isolation of the closed loop: the response from the base's rate (`omega_base`,
   prescribed) to the load's rate in space (`omega_inertial`), 0.5-50 Hz, with the classical law
   closed on the encoder's rate and on the gyro's, default plant (friction on), base amplitudes
   1 and 0.1 rad/s: friction makes the isolation depend on the amplitude.

    .venv/bin/python scripts/base_motion.py [--out DIR] [--points N]

writes DIR/mounted_frf.csv, DIR/isolation.csv and DIR/isolation.png (default build/base_motion)
and prints the diagnosis and the README's table. The stepped-sine helpers are shared with
tests/test_base_motion.py."""

import argparse
import math
import os
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from coupled import FEEDBACK, LAWS, CoupledRig, Fmu, build_mount, gimbal_fmus  # noqa: E402

AMPLITUDES = (1.0, 0.1)  # rad/s
BASE_INERTIA = 1.3  # kg.m2, the mount's base
MOUNT_HZ, MOUNT_ZETA = 20.0, 0.05  # the base alone on its spring
SETTLE = 2.0  # s, longer than the slowest closed-loop mode's settling


def stepped_sine(make_rig, freqs, drive, output, amplitude, h, settle=SETTLE, held=False):
    """The response of `output` to a cosine of `amplitude` that `drive(rig, h, value)` applies,
    at each frequency (Hz) of `freqs`, on a fresh rig from `make_rig()` each: settle, then fit
    sine, cosine, offset and drift over whole periods (at least 1 s, at most 4 periods). With
    `held`, the zero-order hold of the input over each step is divided out, as `gimbal frf`
    does: the response is then to the continuous cosine."""
    response = []
    for f in freqs:
        rig = make_rig()
        w = 2 * math.pi * f
        periods = max(1, min(4, math.ceil(1.0 * f)))
        n_settle = int(round(settle / h))
        n_fit = int(round(periods / f / h))
        times, values = [], []
        for k in range(n_settle + n_fit):
            drive(rig, h, amplitude * math.cos(w * k * h))
            if k >= n_settle:
                times.append((k + 1) * h)
                values.append(rig.plant.get(output))
        rig.free()
        t = np.array(times)
        basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t), t - t[0]])
        (c, s, _, _), *_ = np.linalg.lstsq(basis, np.array(values), rcond=None)
        x = math.pi * f * h
        hold = (math.sin(x) / x) * complex(math.cos(x), -math.sin(x)) if held else 1.0
        response.append(complex(c, -s) / amplitude / hold)
    return np.array(response)


def write_frf(path, freqs, response, input_name, output_name):
    """A response file in the format `gimbal frf` writes and `gimbal diagnose` reads."""
    phase = np.degrees(np.unwrap(np.angle(response)))
    with open(path, "w") as out:
        out.write(f"# input: {input_name}\n# output: {output_name}\nfreq_hz,mag_db,phase_deg\n")
        for f, h, p in zip(freqs, response, phase):
            out.write(f"{float(f)!r},{20 * math.log10(abs(h))!r},{float(p)!r}\n")


def isolation_frf(fmus, feedback, freqs, amplitude, h=5e-4, law="classical"):
    """omega_base -> omega_inertial of the closed loop (rate command 0) with `feedback`, for a
    base rate of `amplitude` (rad/s)."""
    values = {"law": LAWS[law], "feedback": FEEDBACK[feedback]}
    return stepped_sine(lambda: CoupledRig(fmus["plant"], controller=fmus["controller"], controller_values=values),
                        freqs, drive=lambda rig, step, value: rig.step(step, omega_base=value),
                        output="omega_inertial", amplitude=amplitude, h=h)


def mount_values(hz=MOUNT_HZ, zeta=MOUNT_ZETA, inertia=BASE_INERTIA):
    """The mount's parameters for a base of `inertia` resonating alone at `hz` with `zeta`."""
    stiffness = inertia * (2 * math.pi * hz) ** 2
    return {"inertia": inertia, "stiffness": stiffness, "damping": 2 * zeta * math.sqrt(stiffness * inertia)}


def mounted_frf(fmus, freqs, values):
    """u_cmd -> omega_meas of the plant (friction off) on the mount with `values`."""
    return stepped_sine(lambda: CoupledRig(fmus["plant"], {"friction.static": 0.0, "friction.coulomb": 0.0},
                                           mount=fmus["mount"], mount_values=values),
                        freqs, drive=lambda rig, h, value: rig.step(h, u_cmd=value), output="omega_meas",
                        amplitude=0.2, h=5e-4, held=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "build" / "base_motion")
    parser.add_argument("--points", type=int, default=16)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    plant, controller = gimbal_fmus(args.out)
    fmus = {"plant": plant, "controller": controller, "mount": Fmu(build_mount(args.out / "mount"), args.out)}
    values = mount_values()
    print(f"mount: base {values['inertia']} kg.m2, stiffness {values['stiffness']:.0f} N.m/rad, "
          f"damping {values['damping']:.2f} N.m.s/rad")
    mount_freqs = np.geomspace(3.0, 80.0, 30)
    write_frf(args.out / "mounted_frf.csv", mount_freqs, mounted_frf(fmus, mount_freqs, values), "u_cmd",
              "omega_meas")
    measured = os.path.relpath(args.out / "mounted_frf.csv", ROOT)
    print(f"$ gimbal diagnose {measured}", flush=True)
    subprocess.run([str(ROOT / "target" / "release" / "gimbal"), "diagnose", measured], check=True, cwd=ROOT)
    freqs = np.geomspace(0.5, 50.0, args.points)
    results = {(fb, a): isolation_frf(fmus, fb, freqs, a) for a in AMPLITUDES for fb in FEEDBACK}
    names = [f"{fb}_{a:g}rad_s" for fb, a in results]
    with open(args.out / "isolation.csv", "w") as out:
        out.write("freq_hz," + ",".join(f"{n}_mag_db,{n}_phase_deg" for n in names) + "\n")
        for i, f in enumerate(freqs):
            cells = [f"{20 * math.log10(abs(r[i])):.3f},{math.degrees(np.angle(r[i])):.2f}" for r in results.values()]
            out.write(f"{f:.4f}," + ",".join(cells) + "\n")
    plot(freqs, results, args.out / "isolation.png")
    print("| base rate frequency | " + " | ".join(f"{fb} feedback, {a:g} rad/s" for fb, a in results) + " |")
    print("|---" * (len(results) + 1) + "|")
    for i, f in enumerate(freqs):
        print(f"| {f:.2f} Hz | " + " | ".join(f"{20 * math.log10(abs(r[i])):.1f} dB" for r in results.values())
              + " |")
    print(f"wrote {args.out / 'isolation.csv'} and {args.out / 'isolation.png'}", file=sys.stderr)


def plot(freqs, results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (mag, phase) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    colours = {"encoder": "#0072B2", "gyro": "#D55E00"}
    for (fb, amplitude), response in results.items():
        line, marker = ("-", "o") if amplitude == AMPLITUDES[0] else (":", "^")
        label = f"on the {fb} ({'omega_meas' if fb == 'encoder' else 'omega_gyro'}), base {amplitude:g} rad/s"
        style = dict(color=colours[fb], marker=marker, linestyle=line, linewidth=1.8, markersize=5)
        mag.semilogx(freqs, 20 * np.log10(np.abs(response)), label=label, **style)
        phase.semilogx(freqs, np.degrees(np.unwrap(np.angle(response))), **style)
    mag.set_ylabel("|omega_inertial / omega_base| (dB)")
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("base rate frequency (Hz)")
    mag.set_title("Base-motion isolation, classical law, default plant (friction on)")
    mag.legend(loc="lower left", fontsize=8)
    for ax in (mag, phase):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()

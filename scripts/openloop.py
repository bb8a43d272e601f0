"""The thesis's open-loop experiments (Chapter 2) run through the plant FMU with fmpy.

* max rate (thesis Fig. 2.13): a command far beyond the amplifier's range; the rate settles at
  the back-EMF/friction limit. The acceleration from rest is measured too, with friction on and
  with friction off (the thesis's 2.7 rad/s^2 is torque over inertia without friction).
* breakaway ramp (thesis Fig. 2.11): a slow triangular command ramp both ways; the currents at
  which the load starts to move give I_c = |I_pos - I_neg| / 2 (eq. 2.2) and the static
  friction torque tau = Kt * I_c (eq. 2.3).

Writes CSV and PNG files and summary.json into --out and prints the key numbers.
"""

import argparse
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402

N_M_TO_OZ_IN = 141.61193266123496


def start_values(fmu):
    """Parameter start values from the modelDescription, by name."""
    md = read_model_description(fmu)
    return {
        v.name: float(v.start)
        for v in md.modelVariables
        if v.causality == "parameter" and v.type == "Real"
    }


def ramp_input(times, values):
    """A piecewise-linear input signal in fmpy's structured-array form."""
    fields = [("time", np.float64), ("u_cmd", np.float64), ("tau_ext", np.float64)]
    signal = np.zeros(len(times), dtype=fields)
    signal["time"] = times
    signal["u_cmd"] = values
    return signal


def write_csv(result, path):
    names = result.dtype.names
    data = np.column_stack([result[n].astype(float) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="")


def friction_torques(fmu):
    """The FMU's real friction parameters (static, Coulomb and viscous, each direction), as its
    model description publishes them: all zero is a drive without friction."""
    return [v.name for v in read_model_description(fmu).modelVariables
            if v.name.startswith("friction.") and v.causality == "parameter" and v.type == "Real"]


def max_rate_experiment(fmu, out):
    """Full command from rest: steady rate and initial acceleration."""
    command = 10.0  # V, far beyond the 1.5 V that saturates the amplifier at 28 V
    outputs = ["theta", "omega", "omega_meas", "alpha", "current", "v_motor", "saturated"]
    result = simulate_fmu(
        fmu, stop_time=15.0, output_interval=1e-3, start_values={"u_cmd": command},
        output=outputs,
    )
    frictionless = simulate_fmu(
        fmu, stop_time=0.01, output_interval=1e-3,
        start_values={"u_cmd": command, **{name: 0.0 for name in friction_torques(fmu)}},
        output=["alpha"],
    )
    write_csv(result, out / "max_rate.csv")
    t = result["time"]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax1.plot(t, result["omega"], label="omega (true)")
    ax1.plot(t, result["omega_meas"], "--", label="omega_meas (encoder, 60 Hz LPF)")
    ax1.axhline(2.5, color="grey", lw=0.8, ls=":", label="2.5 rad/s (thesis design limit)")
    ax1.set_ylabel("rate (rad/s)")
    ax1.legend(loc="lower right")
    ax1.set_title("Maximum rate: back-EMF and friction limit (thesis Fig. 2.13)")
    ax2.plot(t, result["current"], color="C2")
    ax2.set_ylabel("current (A)")
    ax2.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out / "max_rate.png", dpi=120)
    plt.close(fig)
    return {
        "max_rate_rad_s": float(result["omega"][-1]),
        "acceleration_from_rest_rad_s2": float(result["alpha"][1]),
        "acceleration_without_friction_rad_s2": float(frictionless["alpha"][1]),
    }


def breakaway_events(result):
    """Current and direction at each instant the load leaves standstill."""
    stuck = result["stuck"].astype(bool)
    events = []
    for k in np.flatnonzero(stuck[:-1] & ~stuck[1:]):
        direction = np.sign(result["omega"][k + 2]) if k + 2 < len(stuck) else 0.0
        events.append((float(result["time"][k + 1]), float(result["current"][k + 1]), direction))
    return events


def breakaway_experiment(fmu, params, out):
    """Slow command ramp up, down through zero and back: the breakaway currents."""
    peak = 0.5  # V: 26 % of the 1.5 V full command, just above the 25 % breakaway level
    times = np.array([0.0, 10.0, 30.0, 40.0])
    result = simulate_fmu(
        fmu, stop_time=40.0, output_interval=1e-3,
        input=ramp_input(times, [0.0, peak, -peak, 0.0]),
        output=["u_cmd", "theta", "omega", "current", "friction_torque", "stuck"],
    )
    write_csv(result, out / "breakaway.csv")
    events = breakaway_events(result)
    positive = [i for _, i, d in events if d > 0]
    negative = [i for _, i, d in events if d < 0]
    if not positive or not negative:
        sys.exit("breakaway experiment: the load did not break away in both directions")
    i_pos, i_neg = positive[0], negative[0]
    i_c = abs(i_pos - i_neg) / 2.0
    i_max = params["amp.bus_voltage"] / params["motor.resistance"]
    torque = params["motor.kt"] * i_c

    t = result["time"]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax1.plot(t, result["current"], label="current")
    for ti, i, _ in events:
        ax1.plot(ti, i, "ro")
    ax1.axhline(i_pos, color="r", lw=0.6, ls=":")
    ax1.axhline(i_neg, color="r", lw=0.6, ls=":")
    ax1.set_ylabel("current (A)")
    ax1.set_title(f"Breakaway ramp (thesis Fig. 2.11): I_c = {i_c:.3f} A = {100 * i_c / i_max:.1f} % of I_max")
    ax1.legend(loc="upper right")
    ax2.plot(t, result["theta"], color="C1")
    ax2.set_ylabel("theta (rad)")
    ax2.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out / "breakaway.png", dpi=120)
    plt.close(fig)
    return {
        "breakaway_current_positive_a": i_pos,
        "breakaway_current_negative_a": i_neg,
        "breakaway_current_a": i_c,
        "breakaway_fraction_of_max_current": i_c / i_max,
        "static_friction_torque_n_m": torque,
        "static_friction_torque_oz_in": torque * N_M_TO_OZ_IN,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", required=True, type=pathlib.Path)
    parser.add_argument("--out", default=pathlib.Path("out"), type=pathlib.Path)
    args = parser.parse_args()
    if not args.fmu.is_file():
        sys.exit(f"no FMU at {args.fmu}: run scripts/build first")
    args.out.mkdir(parents=True, exist_ok=True)
    fmu = str(args.fmu)
    params = start_values(fmu)
    summary = {**max_rate_experiment(fmu, args.out), **breakaway_experiment(fmu, params, args.out)}
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")

    print(f"GimbalAzimuthPlant open-loop experiments ({args.fmu})")
    print(f"  maximum rate (back-EMF/friction limit)   {summary['max_rate_rad_s']:.3f} rad/s"
          "   (thesis Fig. 2.13: ~3.2 with these values; 2.5 chosen as design limit)")
    print(f"  acceleration from rest, friction off     {summary['acceleration_without_friction_rad_s2']:.3f} rad/s^2"
          "   (thesis: 2.7)")
    print(f"  acceleration from rest, with friction    {summary['acceleration_from_rest_rad_s2']:.3f} rad/s^2")
    print(f"  breakaway current +/-                    {summary['breakaway_current_positive_a']:+.3f} A / "
          f"{summary['breakaway_current_negative_a']:+.3f} A")
    print(f"  I_c = |I_pos - I_neg| / 2                {summary['breakaway_current_a']:.3f} A = "
          f"{100 * summary['breakaway_fraction_of_max_current']:.1f} % of I_max   (thesis: 25 %)")
    print(f"  static friction torque Kt*I_c            {summary['static_friction_torque_n_m']:.4f} N.m = "
          f"{summary['static_friction_torque_oz_in']:.1f} oz.in   (thesis eq. 2.3: 61.2 oz.in)")
    print(f"  wrote {args.out}/max_rate.csv, max_rate.png, breakaway.csv, breakaway.png, summary.json")


if __name__ == "__main__":
    main()

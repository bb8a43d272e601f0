#!/usr/bin/env python3
"""Write the FMUs as an FMI cross-check bundle (https://github.com/modelica/fmi-cross-check):
fmus/2.0/cs/{linux64,win64}/gimbal-fmi/VERSION/MODEL/ with the .fmu, MODEL_in.csv (the inputs),
MODEL_ref.csv (the outputs, at most 10 variables, quoted header), MODEL_ref.opt and a README,
as the cross-check rules ask. The reference results are fmpy's run of each FMU on the inputs
(an independent master; co-simulation at the step size of _ref.opt, inputs held over a step).
Only the FMI 2.0 co-simulation variant exists so far (issue 22 adds Model Exchange and FMI 3.0).

    .venv/bin/python scripts/cross_check.py [--fmus build/fmus] [--out build/cross-check]
"""

import argparse
import csv
import pathlib
import shutil
import zipfile

import numpy as np
from fmpy import read_model_description, simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parent.parent
TOOL = "gimbal-fmi"
STEP, STOP = 1e-3, 4.0

#: Per FMU: its inputs as functions of time and the outputs the reference records.
MODELS = {
    "GimbalAzimuthPlant": {
        "inputs": {"u_cmd": lambda t: 0.6 * np.sin(2.0 * t) + 0.05},
        "outputs": ["theta", "omega", "omega_meas", "current", "v_motor", "friction_torque", "stuck"],
        "about": "the drive under a slow sine command about a small bias, which sticks and breaks away at "
                 "its reversals (stuck is 1 while static friction holds the load)",
    },
    "GimbalRateController": {
        "inputs": {"rate_cmd": lambda t: np.where(t >= 0.1, 1.0, 0.0),
                   "omega_meas": lambda t: np.where(t >= 0.1, 1.0 - np.exp(-(t - 0.1) / 0.05), 0.0)},
        "outputs": ["u_cmd"],
        "about": "the classical law, open loop: a 1 rad/s step of the command at 0.1 s and a measured rate "
                 "that follows it with a 50 ms lag",
    },
}


def platforms(fmu):
    """The cross-check platforms whose binaries the FMU holds."""
    names = zipfile.ZipFile(fmu).namelist()
    return [p for p in ("linux64", "win64") if any(n.startswith(f"binaries/{p}/") for n in names)]


def write_csv(path, names, columns):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC)
        w.writerow(names)
        for row in zip(*columns):
            w.writerow([float(v) for v in row])


def write_model(fmu, model_dir, spec, version):
    model = fmu.stem
    model_dir.mkdir(parents=True, exist_ok=True)
    shutil.copy(fmu, model_dir / fmu.name)
    t = np.arange(0.0, STOP + STEP / 2, STEP)
    names = list(spec["inputs"])
    inputs = [np.asarray(spec["inputs"][n](t), dtype=float) for n in names]
    write_csv(model_dir / f"{model}_in.csv", ["time", *names], [t, *inputs])
    signal = np.array(list(zip(t, *inputs)), dtype=[("time", float)] + [(n, float) for n in names])
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", start_time=0.0, stop_time=STOP, step_size=STEP,
                          output_interval=STEP, input=signal, output=spec["outputs"])
    write_csv(model_dir / f"{model}_ref.csv", ["time", *spec["outputs"]],
              [result["time"], *(result[n].astype(float) for n in spec["outputs"])])
    (model_dir / f"{model}_ref.opt").write_text(
        f"StartTime, 0.0\nStopTime, {STOP}\nStepSize, {STEP}\nRelTol, 1e-6\n")
    md = read_model_description(str(fmu))
    (model_dir / "ReadMe.md").write_text(
        f"# {model} {version}\n\n{md.description.rstrip('.')}. Exported by {TOOL} {version}.\n\n"
        f"Reference: {spec['about']}; FMI 2.0 co-simulation at {STEP:g} s steps from 0 to {STOP:g} s, "
        f"inputs held over each step, run by fmpy (simulate_fmu) with the linux64 binary (the win64 one "
        f"is built from the same source).\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmus", type=pathlib.Path, default=ROOT / "build" / "fmus")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "build" / "cross-check")
    args = parser.parse_args()
    version = read_model_description(str(args.fmus / "GimbalAzimuthPlant.fmu")).generationTool.split()[-1]
    for model, spec in MODELS.items():
        fmu = args.fmus / f"{model}.fmu"
        for platform in platforms(fmu):
            model_dir = args.out / "fmus" / "2.0" / "cs" / platform / TOOL / version / model
            write_model(fmu, model_dir, spec, version)
            print(f"wrote {model_dir}")


if __name__ == "__main__":
    main()

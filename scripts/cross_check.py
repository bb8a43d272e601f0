#!/usr/bin/env python3
"""Write the FMUs as an FMI cross-check bundle (https://github.com/modelica/fmi-cross-check):
fmus/2.0/{cs,me}/{linux64,win64}/gimbal-fmi/VERSION/MODEL/ and
fmus/3.0/{cs,me}/{x86_64-linux,x86_64-windows}/gimbal-fmi/VERSION/MODEL/ with the .fmu, MODEL_in.csv (the
inputs), MODEL_ref.csv (the outputs, at most 10 variables, quoted header), MODEL_ref.opt and a
README, as the cross-check rules ask. The reference results are fmpy's run of each FMU on the
inputs (an independent master): co-simulation at the step size of _ref.opt, inputs held over a
step; Model Exchange with CVode, the inputs held over each step as input events (a duplicate row
at each step in _in.csv). Each .fmu of the bundle carries its reference result and inputs under
extra/org.fmi-standard.fmi-ls-ref/, as the Reference FMUs do. Each FMI version's reference is its
own FMU's run.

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
STEP = 1e-3
#: Stop time (s) per interface: Model Exchange handles an input event per step, so its run is
#: shorter; both hold the plant's first breakaway, re-stick and breakaway again.
STOP = {"cs": 4.0, "me": 2.0}
RELATIVE_TOLERANCE = {"cs": 1e-6, "me": 1e-8}
LS_REF = "extra/org.fmi-standard.fmi-ls-ref"
#: Per FMI version: the FMUs' folder under --fmus and the platforms (the binaries' folder names).
VERSIONS = {"2.0": ("", ("linux64", "win64")), "3.0": ("fmi3", ("x86_64-linux", "x86_64-windows"))}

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


def platforms(fmu, known):
    """The platforms among `known` whose binaries the FMU holds."""
    names = zipfile.ZipFile(fmu).namelist()
    return [p for p in known if any(n.startswith(f"binaries/{p}/") for n in names)]


def write_csv(path, names, columns):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC)
        w.writerow(names)
        for row in zip(*columns):
            w.writerow([float(v) for v in row])


def held(t, columns):
    """The inputs held over each step, as input events: rows (t_k, v_{k-1}) and (t_k, v_k)."""
    times, held_columns = [t[0]], [[c[0]] for c in columns]
    for k in range(1, len(t)):
        times += [t[k], t[k]]
        for out, c in zip(held_columns, columns):
            out += [c[k - 1], c[k]]
    return np.array(times), [np.array(c) for c in held_columns]


def reference(fmu, interface, spec):
    """The inputs (time and columns, as _in.csv has them) and fmpy's result on them."""
    stop = STOP[interface]
    t = np.arange(0.0, stop + STEP / 2, STEP)
    names = list(spec["inputs"])
    inputs = [np.asarray(spec["inputs"][n](t), dtype=float) for n in names]
    if interface == "me":
        t, inputs = held(t, inputs)
    signal = np.array(list(zip(t, *inputs)), dtype=[("time", float)] + [(n, float) for n in names])
    options = {"cs": dict(fmi_type="CoSimulation", step_size=STEP),
               "me": dict(fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=RELATIVE_TOLERANCE["me"])}[interface]
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=stop, output_interval=STEP, input=signal,
                          output=spec["outputs"], **options)
    return (["time", *names], [t, *inputs]), (["time", *spec["outputs"]],
                                             [result["time"], *(result[n].astype(float) for n in spec["outputs"])])


MANIFEST = """<?xml version="1.0" encoding="UTF-8"?>
<fmiReferences
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest"
    fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-ref"
    fmi-ls:fmi-ls-version="1.0.0-alpha.1">
    <Related type="text/csv" source="{model}_ref.csv" role="result" description="{description}"/>
    <Related type="text/csv" source="{model}_in.csv" role="input" description="The inputs of that run"/>
</fmiReferences>
"""


def embed_reference(fmu, model_dir, model, description):
    """Add the reference result and its inputs to the bundle's copy of the FMU."""
    with zipfile.ZipFile(fmu, "a", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr(f"{LS_REF}/fmi-ls-manifest.xml", MANIFEST.format(model=model, description=description))
        for suffix in ("_ref.csv", "_in.csv"):
            z.write(model_dir / f"{model}{suffix}", f"{LS_REF}/{model}{suffix}")


def write_model(fmu, model_dir, interface, spec, version, runs):
    """One model directory; `runs` caches the references, computed once per FMU and interface."""
    model, fmi_version = fmu.stem, read_model_description(str(fmu)).fmiVersion
    model_dir.mkdir(parents=True, exist_ok=True)
    if (fmu, interface) not in runs:
        runs[fmu, interface] = reference(fmu, interface, spec)
    inputs, outputs = runs[fmu, interface]
    write_csv(model_dir / f"{model}_in.csv", *inputs)
    write_csv(model_dir / f"{model}_ref.csv", *outputs)
    stop = STOP[interface]
    (model_dir / f"{model}_ref.opt").write_text(
        f"StartTime, 0.0\nStopTime, {stop}\nStepSize, {STEP}\nRelTol, {RELATIVE_TOLERANCE[interface]}\n")
    how = {"cs": f"FMI {fmi_version} co-simulation at {STEP:g} s steps, inputs held over each step",
           "me": f"FMI {fmi_version} Model Exchange with CVode (relative tolerance {RELATIVE_TOLERANCE['me']:g}), the "
                 f"inputs held over each {STEP:g} s step as input events (a duplicate row at each step)"}[interface]
    about = f"{spec['about']}; {how}, from 0 to {stop:g} s, run by fmpy (simulate_fmu) with the Linux binary"
    md = read_model_description(str(fmu))
    (model_dir / "ReadMe.md").write_text(
        f"# {model} {version}\n\n{md.description.rstrip('.')}. Exported by {TOOL} {version}.\n\n"
        f"Reference: {about} (the Windows one is built from the same source). The .fmu carries this "
        f"reference and its inputs under {LS_REF}/.\n")
    shutil.copy(fmu, model_dir / fmu.name)
    embed_reference(model_dir / fmu.name, model_dir, model, f"fmpy's run: {about}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmus", type=pathlib.Path, default=ROOT / "build" / "fmus")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "build" / "cross-check")
    args = parser.parse_args()
    version = read_model_description(str(args.fmus / "GimbalAzimuthPlant.fmu")).generationTool.split()[-1]
    runs = {}
    for fmi_version, (folder, known) in VERSIONS.items():
        for model, spec in MODELS.items():
            fmu = args.fmus / folder / f"{model}.fmu"
            for interface in ("cs", "me"):
                for platform in platforms(fmu, known):
                    model_dir = args.out / "fmus" / fmi_version / interface / platform / TOOL / version / model
                    write_model(fmu, model_dir, interface, spec, version, runs)
                    print(f"wrote {model_dir}")


if __name__ == "__main__":
    main()

"""Synthetic "measured" time records made with the FMUs under fmpy: an open-loop record (the
command drives the plant) or a closed-loop one (the rate command drives the controller FMU, whose
command drives the plant, Gauss-Seidel: the controller steps first). The truth parameters stay
with the caller; the CSV written holds only the time, the input and the measured signals, with
measurement noise added afterwards (the controller saw the clean signal).

Used by the tests, scripts/make_records.py and scripts/bench_records.py.
"""

import shutil
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

# Measurement noise (standard deviation) per signal, in SI units.
NOISE = {"theta": 2e-5, "theta_meas": 2e-5, "omega": 2e-3, "omega_meas": 2e-3, "current": 5e-3, "u_cmd": 0.0}


class Instance:
    """One FMU instance, values by name and of the declared type."""

    def __init__(self, fmu, name, start_values):
        self.md = read_model_description(fmu)
        self.dir = extract(fmu, unzipdir=tempfile.mkdtemp(prefix="recordgen"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for key, value in start_values.items():
            self.set(key, value)
        self.slave.exitInitializationMode()

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Boolean":
            self.slave.setBoolean([v.valueReference], [bool(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.slave.setInteger([v.valueReference], [int(value)])
        else:
            self.slave.setReal([v.valueReference], [float(value)])

    def get(self, name):
        return self.slave.getReal([self.vars[name].valueReference])[0]

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def held(times, values, t):
    """The piecewise-linear command through (times, values) at the sample times t."""
    return np.interp(t, times, values)


def open_loop(plant_fmu, times, command, stop, dt=4e-3, truth=None, outputs=("theta", "current")):
    """Drive the plant with u_cmd; returns {name: array} with time and u_cmd (the command applied
    from each sample on)."""
    t = np.arange(0.0, stop + dt / 2, dt)
    u = held(times, command, t)
    plant = Instance(plant_fmu, "truth plant", truth or {})
    out = {name: [] for name in outputs}
    for k in range(len(t)):
        plant.set("u_cmd", u[k])
        for name in outputs:
            out[name].append(plant.get(name))
        if k + 1 < len(t):
            plant.slave.doStep(t[k], t[k + 1] - t[k])
    plant.close()
    return {"time": t, "u_cmd": u, **{k: np.array(v) for k, v in out.items()}}


def closed_loop(plant_fmu, controller_fmu, times, rate, stop, truth=None, controller=None,
                outputs=("omega_meas", "current"), log_command=True):
    """Drive the controller with rate_cmd at its sample time; the plant gets its u_cmd. Returns
    {name: array} with time, rate_cmd and, if log_command, the u_cmd computed at each sample."""
    plant = Instance(plant_fmu, "truth plant", truth or {})
    ctl = Instance(controller_fmu, "controller", controller or {})
    dt = ctl.get("sample_time")
    t = np.arange(0.0, stop + dt / 2, dt)
    r = held(times, rate, t)
    out = {name: [] for name in outputs}
    u_log = []
    for k in range(len(t)):
        for name in outputs:
            out[name].append(plant.get(name))
        ctl.set("rate_cmd", r[k])
        ctl.set("omega_meas", plant.get("omega_meas"))
        h = t[k + 1] - t[k] if k + 1 < len(t) else dt
        ctl.slave.doStep(t[k], h)
        u = ctl.get("u_cmd")
        u_log.append(u)
        if k + 1 < len(t):
            plant.set("u_cmd", u)
            plant.slave.doStep(t[k], h)
    plant.close()
    ctl.close()
    result = {"time": t, "rate_cmd": r, **{k: np.array(v) for k, v in out.items()}}
    if log_command:
        result["u_cmd"] = np.array(u_log)
    return result


def with_noise(record, seed, scale=1.0):
    """The record with white measurement noise on its measured signals (NOISE × scale)."""
    rng = np.random.default_rng(seed)
    noisy = dict(record)
    inputs = {"time", "rate_cmd"} | ({"u_cmd"} if "rate_cmd" not in record else set())
    for name, values in record.items():
        if name not in inputs:
            noisy[name] = values + rng.normal(0.0, NOISE[name] * scale, len(values))
    return noisy


def write(path, record, note):
    """Write the record as CSV: time, the input, then the measured signals."""
    names = list(record)
    with open(path, "w") as f:
        f.write(f"# {note}\n")
        f.write(",".join(names) + "\n")
        for row in zip(*(record[n] for n in names)):
            f.write(",".join(repr(float(v)) for v in row) + "\n")

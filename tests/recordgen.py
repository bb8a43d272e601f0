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
        elif v.type == "Integer":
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


def open_loop(plant_fmu, times, command, stop, dt=4e-3, truth=None, outputs=("theta", "current"),
              read_first=False, tau_ext=None):
    """Drive the plant with u_cmd; returns {name: array} with time and u_cmd (the command applied
    from each sample on). Each row holds the outputs with its command applied, or with
    `read_first` those at the end of the step before, read ahead of the command (as fmpy's and
    libcosim's loops and most DSP logs record them). `tau_ext`, (times, values), is a known
    external torque on the load (N.m), applied and recorded like the command."""
    t = np.arange(0.0, stop + dt / 2, dt)
    u = held(times, command, t)
    tau = held(*tau_ext, t) if tau_ext is not None else None
    plant = Instance(plant_fmu, "truth plant", truth or {})
    out = {name: [] for name in outputs}
    for k in range(len(t)):
        if tau is not None:
            plant.set("tau_ext", tau[k])
        if not read_first:
            plant.set("u_cmd", u[k])
        for name in outputs:
            out[name].append(plant.get(name))
        if read_first:
            plant.set("u_cmd", u[k])
        if k + 1 < len(t):
            plant.slave.doStep(t[k], t[k + 1] - t[k])
    plant.close()
    disturbance = {"tau_ext": tau} if tau is not None else {}
    return {"time": t, "u_cmd": u, **disturbance, **{k: np.array(v) for k, v in out.items()}}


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


# The drive held by a position loop of the README and tests/test_position_loop.py: heavier than the
# baseline, less Coulomb friction, a current bias, and viscous friction 43x below the baseline's.
POSITION_LOOP_TRUTH = {"load.inertia": 1.03, "friction.coulomb": 0.2, "friction.viscous": 0.01,
                       "current.bias": 0.02}


def position_loop(plant_fmu, stop, seed, truth=None, dt=1e-3, bandwidth_hz=2.0,
                  outputs=("theta_meas", "omega_meas", "current")):
    """The plant held by a PID position loop at `dt` (its gains set for the thesis's drive, a
    `bandwidth_hz` loop, the command clipped at the DSP's +/-1.5 V), following random angle steps
    every 0.4 s; returns {name: array} with time, the u_cmd it computed (an input of the record:
    the loop is the user's, not the project's controller) and the plant outputs. Replayed open
    loop, such a plant is an integrator: its free run drifts."""
    rng = np.random.default_rng(seed)
    plant = Instance(plant_fmu, "truth plant", truth or {})
    volts_to_torque = baseline(plant_fmu, "motor.kt") * baseline(plant_fmu, "amp.gain") / baseline(
        plant_fmu, "motor.resistance")
    inertia = baseline(plant_fmu, "load.inertia")
    wn = 2 * np.pi * bandwidth_hz
    kp, kd, ki = (inertia * wn ** 2 / volts_to_torque, 1.4 * wn * inertia / volts_to_torque,
                  0.1 * inertia * wn ** 3 / volts_to_torque)
    t = np.arange(0.0, stop + dt / 2, dt)
    hold = int(round(0.4 / dt))
    reference = np.repeat(rng.uniform(-0.03, 0.03, len(t) // hold + 1), hold)[:len(t)]
    out = {name: [] for name in outputs}
    u_log, integral = [], 0.0
    for k in range(len(t)):
        error = reference[k] - plant.get("theta_meas")
        integral += error * dt
        u = float(np.clip(kp * error - kd * plant.get("omega_meas") + ki * integral, -1.5, 1.5))
        plant.set("u_cmd", u)
        for name in outputs:
            out[name].append(plant.get(name))
        u_log.append(u)
        if k + 1 < len(t):
            plant.slave.doStep(t[k], dt)
    plant.close()
    return {"time": t, "u_cmd": np.array(u_log), **{k: np.array(v) for k, v in out.items()}}


def position_loop_records(plant_fmu, directory, stop=8.0):
    """Two noisy records of the POSITION_LOOP_TRUTH drive in its loop, `stop` seconds each, as
    loop1.csv and loop2.csv in `directory`; returns their paths."""
    paths = []
    for k in (1, 2):
        record = position_loop(plant_fmu, stop, seed=k, truth=POSITION_LOOP_TRUTH)
        path = directory / f"loop{k}.csv"
        write(path, with_noise(record, seed=k + 10), "SYNTHETIC: a drive held by a position loop")
        paths.append(path)
    return paths


def with_noise(record, seed, scale=1.0):
    """The record with white measurement noise on its measured signals (NOISE × scale)."""
    rng = np.random.default_rng(seed)
    noisy = dict(record)
    inputs = {"time", "rate_cmd", "tau_ext"} | ({"u_cmd"} if "rate_cmd" not in record else set())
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


# Blind cases: one effect drawn with its size, or none, hidden in an open-loop record (a ramp both
# ways, then an unsaturated step and one asking for three times the bus voltage) and a
# closed-loop one (rate steps through the classical law, gimbal filterset, one of them
# saturating), both with noise.
CLASSES = ["none", "friction.static", "friction.coulomb", "friction.viscous", "current.bias", "load.inertia",
           "amp.gain", "amp.bus_voltage", "time_delay", "backlash"]
BLIND_CONTROLLER = {"law": 1, "classical.filterset": 1}


def baseline(fmu, name):
    """The start value of parameter `name` in the FMU's modelDescription."""
    return float(next(v.start for v in read_model_description(fmu).modelVariables if v.name == name))


def draw(plant_fmu, seed):
    """The hidden effect of case `seed`: (class, truth start values, true size). Classes take
    turns; sizes are drawn: a parameter factor log-uniform in [0.3, 3] (static friction in
    [0.7, 3]: below 2/3 of its default it is under the Coulomb friction and the breakaway is the
    Coulomb friction's, so no record can tell its value), a bias of 0.05-0.4 A either way,
    latency 0.5-5 ms, backlash 0.5-5 mrad."""
    rng = np.random.default_rng(1000 + seed)
    kind = CLASSES[seed % len(CLASSES)]
    if kind == "none":
        return kind, {}, None
    if kind == "current.bias":
        size = rng.uniform(0.05, 0.4) * rng.choice([-1.0, 1.0])
        return kind, {kind: size}, size
    if kind == "time_delay":
        size = rng.uniform(0.5e-3, 5e-3)
        return kind, {"extension.delay": size}, size
    if kind == "backlash":
        size = rng.uniform(0.5e-3, 5e-3)
        return kind, {"extension.backlash": size}, size
    low = 0.7 if kind == "friction.static" else 0.3
    factor = float(np.exp(rng.uniform(np.log(low), np.log(3.0))))
    value = baseline(plant_fmu, kind) * factor
    return kind, {kind: value}, value


# The measurement-side effects added with issue 10, drawn apart from CLASSES so that the seeds
# of the first blind suite keep their draws.
MEASUREMENT_CLASSES = ["high_pass", "real_zero", "rhp_zero"]


def draw_measurement(seed):
    """The hidden measurement-side effect of case `seed`: a washout sensor at 0.3-3 Hz, a lead at
    5-60 Hz or a non-minimum-phase zero at 20-80 Hz on the measured rate."""
    rng = np.random.default_rng(8000 + seed)
    kind = MEASUREMENT_CLASSES[seed % len(MEASUREMENT_CLASSES)]
    if kind == "high_pass":
        size = rng.uniform(0.3, 3.0)
        return kind, {"extension.highpass_enabled": True, "extension.highpass_freq": size}, size
    size = rng.uniform(5.0, 60.0) if kind == "real_zero" else rng.uniform(20.0, 80.0)
    return kind, {"extension.zero_enabled": True, "extension.zero_freq": size,
                  "extension.zero_rhp": kind == "rhp_zero"}, size


def blind_experiment(plant_fmu, controller_fmu, truth):
    """The blind suites' experiment on the gimbal `truth`, without noise: (open-loop record,
    closed-loop record), each with the angle, the measured rate and the current."""
    # The ramp reaches 1.3 V, 4.8 A commanded, past the breakaway of three times the static
    # friction, so every drawn static friction shows; the last step asks for 86 V, past three
    # times the bus voltage, so every drawn bus voltage shows.
    ol = open_loop(plant_fmu, [0.0, 1.3, 3.9, 5.2, 5.2, 6.7, 6.7, 7.7, 7.7, 8.7],
                   [0.0, 1.3, -1.3, 0.0, 1.2, 1.2, -4.6, -4.6, 0.0, 0.0], 8.7, truth=truth,
                   outputs=("theta_meas", "omega_meas", "current"))
    # The closed loop starts from rest and never comes back to zero rate: where stick-slip
    # decides between sticking and sliding through at a reversal, the response jumps with the
    # smallest change of a parameter, and a search cannot follow.
    cl = closed_loop(plant_fmu, controller_fmu, [0.0, 0.1, 0.1, 1.5, 1.5, 2.5, 2.5, 3.5],
                     [0.0, 0.0, 1.0, 1.0, 0.3, 0.3, 0.6, 0.6], 3.5, truth=truth, controller=BLIND_CONTROLLER,
                     outputs=("theta_meas", "omega_meas", "current"))
    return ol, cl


def blind_records(plant_fmu, controller_fmu, seed, directory, drawn=None):
    """Write case `seed`'s two records into `directory`; returns (paths, class, size). The files
    hold data only. `drawn` is (class, truth, size) when not the first suite's `draw`."""
    kind, truth, size = drawn or draw(plant_fmu, seed)
    ol, cl = blind_experiment(plant_fmu, controller_fmu, truth)
    paths = [f"{directory}/case{seed}_open.csv", f"{directory}/case{seed}_closed.csv"]
    write(paths[0], with_noise(ol, 2 * seed), "blind case, open loop")
    write(paths[1], with_noise(cl, 2 * seed + 1), "blind case, closed loop")
    return paths, kind, size


def found(result):
    """The effects a diagnosis names, {name: size}: parameters by their name, latency and
    backlash by their size."""
    named = {}
    for f in result["findings"]:
        if f["effect"] == "parameter":
            named[f["name"]] = f["value"]
        elif f["effect"] == "time_delay":
            named["time_delay"] = f["params"]["delay_s"]
        elif f["effect"] == "backlash":
            named["backlash"] = f["params"]["width_rad"]
        elif f["effect"] in ("real_zero", "rhp_zero"):
            named[f["effect"]] = f["params"]["zero_hz"]
        elif f["effect"] == "high_pass":
            named["high_pass"] = f["params"]["corner_hz"]
        else:
            named[f["effect"]] = None
    return named


def tolerance(kind):
    """How close a recovered size must be: parameters 10 %, latency, backlash and the
    measurement-side effects 20 %."""
    return 0.2 if kind in ("time_delay", "backlash", *MEASUREMENT_CLASSES) else 0.1


# Faults of the logging, for the data checks (issue 10): injected into a record after it is made,
# their labels kept by the caller.
FAULTS = ["late_command", "late_rate_command", "late_logged_command", "clipped_current", "quantized_encoder",
          "gap"]


def logged_late(values, samples):
    """A column logged `samples` late: at k it holds what was applied at k - samples."""
    return np.concatenate([np.full(samples, values[0]), values[:-samples]])


def with_gap(record, start, length):
    """The record with `length` samples from `start` on missing."""
    keep = np.r_[0:start, start + length:len(record["time"])]
    return {name: values[keep] for name, values in record.items()}


def faulty_records(plant_fmu, controller_fmu, seed, directory):
    """Case `seed`: a hidden effect as in `blind_records` (never "none", so that there is a size to
    recover) and one fault of the logging in one of its records. Returns (paths, class, size,
    fault, fault size); the files hold data only."""
    rng = np.random.default_rng(7000 + seed)
    kind, truth, size = draw(plant_fmu, 1 + seed % (len(CLASSES) - 1) + (len(CLASSES)) * (seed // 9))
    fault = FAULTS[seed % len(FAULTS)]
    if fault == "quantized_encoder":
        counts = int(rng.choice([4096, 16384, 65536]))
        truth = {**truth, "encoder.counts_per_rev": counts}
    ol, cl = blind_experiment(plant_fmu, controller_fmu, truth)
    ol, cl = with_noise(ol, 2 * seed), with_noise(cl, 2 * seed + 1)
    if fault == "late_command":
        fault_size = int(rng.integers(1, 6))
        ol["u_cmd"] = logged_late(ol["u_cmd"], fault_size)
    elif fault == "late_rate_command":
        fault_size = int(rng.integers(1, 6))
        cl["rate_cmd"] = logged_late(cl["rate_cmd"], fault_size)
    elif fault == "late_logged_command":
        fault_size = int(rng.integers(1, 6))
        cl["u_cmd"] = logged_late(cl["u_cmd"], fault_size)
    elif fault == "clipped_current":
        fault_size = float(rng.uniform(0.5, 0.8) * np.max(np.abs(ol["current"])))
        ol["current"] = np.clip(ol["current"], -fault_size, fault_size)
    elif fault == "quantized_encoder":
        fault_size = 2 * np.pi / truth["encoder.counts_per_rev"]
        # A digital encoder's reading carries no analog noise: the clean, quantised angle.
        clean = open_loop(plant_fmu, [0.0, 1.3, 3.9, 5.2, 5.2, 6.7, 6.7, 7.7, 7.7, 8.7],
                          [0.0, 1.3, -1.3, 0.0, 1.2, 1.2, -4.6, -4.6, 0.0, 0.0], 8.7, truth=truth,
                          outputs=("theta_meas",))
        ol["theta_meas"] = clean["theta_meas"]
    else:
        # A logger dropout while the command is on one ramp or hold, which a straight line
        # across the gap restores (a gap over a step hides what no replay can know).
        fault_size = int(rng.integers(30, 120))
        smooth = [(0.2, 1.2), (1.5, 3.7), (4.0, 5.0), (5.4, 6.5), (6.9, 7.5)]
        lo, hi = smooth[int(rng.integers(len(smooth)))]
        start = rng.uniform(lo, hi - fault_size * 4e-3)
        ol = with_gap(ol, int(round(start / 4e-3)), fault_size)
    paths = [f"{directory}/case{seed}_open.csv", f"{directory}/case{seed}_closed.csv"]
    write(paths[0], ol, "blind case with a data fault, open loop")
    write(paths[1], cl, "blind case with a data fault, closed loop")
    return paths, kind, size, fault, fault_size

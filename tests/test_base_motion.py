"""The plant on a moving base, coupled to a structural model from another exporter: the mount of
tests/structural/GimbalMount.py, built here with pythonfmu (whose modelDescription has no
InitialUnknowns and outputs without start values: the project lives with that). Run in fmpy
(tests/coupled.py, 0.1 and 1 ms) and in libcosim (1 ms):
- a free base and the load exchange angular momentum and nothing else over a closed-loop step
  sequence;
- a stiff mount shows in the stepped-sine response u_cmd -> omega_meas, and `gimbal diagnose`
  names it at the two frequencies the inertias and the stiffness give;
- the loop closed on the gyro holds the load still in space against the base's motion, the loop
  closed on the encoder carries the load with the base (scripts/base_motion.py draws both);
- the same mount rebuilt with pythonfmu3 (FMI 3.0) runs coupled to the plant in the project's own
  master, `gimbal simulate --mount`, and conserves the momentum as the fmpy run does, to 1e-12."""

import csv
import ctypes
import glob
import json
import math
import os
import pathlib
import subprocess
import sys
import sysconfig

import numpy as np
import pytest

from conftest import ROOT
from coupled import CoupledRig, Fmu, build_mount, gimbal_fmus

sys.path.insert(0, str(ROOT / "scripts"))
import base_motion  # noqa: E402

ctypes.CDLL(glob.glob(os.path.join(sys.prefix, "lib", "libtbb.so.12*"))[0], mode=ctypes.RTLD_GLOBAL)
from libcosimpy.CosimEnums import CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

GIMBAL = ROOT / "target" / "release" / "gimbal"
LOAD_INERTIA = 0.644  # kg.m2, the plant's default load.inertia
BASE_INERTIA = 1.3  # kg.m2
# Closed-loop rate commands (rad/s) from each time (s) on, run to 2.5 s.
SEQUENCE = [(0.0, 0.0), (0.1, 0.5), (1.0, -0.3), (1.8, 0.0)]
DURATION = 2.5


def command(t):
    return [r for start, r in SEQUENCE if t >= start - 1e-12][-1]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    work = tmp_path_factory.mktemp("coupled")
    plant, controller = gimbal_fmus(work)
    return {"plant": plant, "controller": controller, "mount": Fmu(build_mount(work / "mount"), work)}


def momentum_check(base_rate, inertial_rate):
    """(largest drift of the total angular momentum, peak load momentum, peak base rate)."""
    total = BASE_INERTIA * np.asarray(base_rate) + LOAD_INERTIA * np.asarray(inertial_rate)
    return np.max(np.abs(total - total[0])), np.max(np.abs(LOAD_INERTIA * np.asarray(inertial_rate))), \
        np.max(np.abs(base_rate))


@pytest.mark.parametrize("h", [1e-3, 1e-4])
def test_a_free_base_and_the_load_keep_their_angular_momentum_in_fmpy(fmus, h):
    base, load = fmpy_run(fmus, h)
    drift, peak, base_peak = momentum_check(base, load)
    print(f"angular momentum drift {drift / peak:.3%} of the peak load momentum {peak:.4f} N.m.s")
    assert peak > 0.1 and base_peak > 0.1, "the load and the base both turn"
    assert drift < 0.01 * peak, (drift, peak)


@pytest.mark.parametrize("h", [1e-3, 1e-4])
def test_a_free_base_and_the_load_keep_their_angular_momentum_in_libcosim(fmus, h):
    ns = 1_000_000_000
    refs = {name: {v.name: v.valueReference for v in f.md.modelVariables} for name, f in fmus.items()}
    execution = CosimExecution.from_step_size(step_size=int(h * ns))
    index = {name: execution.add_local_slave(CosimLocalSlave(fmu_path=f.path, instance_name=name))
             for name, f in fmus.items()}
    wires = [("controller", "u_cmd", "plant", "u_cmd"), ("plant", "omega_meas", "controller", "omega_meas"),
             ("plant", "omega_gyro", "controller", "omega_gyro"), ("plant", "theta", "controller", "theta"),
             ("plant", "tau_base", "mount", "tau"), ("mount", "rate", "plant", "omega_base")]
    for source, output, sink, input_ in wires:
        assert execution.connect_real_variables(index[source], refs[source][output], index[sink],
                                                refs[sink][input_]) == 0
    assert execution.real_initial_value(index["mount"], refs["mount"]["inertia"], BASE_INERTIA)
    override = CosimManipulator.create_override()
    execution.add_manipulator(override)
    steps = int(round(DURATION / h))
    series = CosimObserver.create_time_series(buffer_size=steps + 1)
    execution.add_observer(series)
    probes = [("mount", "rate"), ("plant", "omega_inertial")]
    for name, variable in probes:
        series.start_time_series(index[name], refs[name][variable], CosimVariableType.REAL)
    for (start, rate), (end, _) in zip(SEQUENCE, SEQUENCE[1:] + [(DURATION, None)]):
        assert override.slave_real_values(index["controller"], [refs["controller"]["rate_cmd"]], [rate])
        assert execution.simulate_until(int(round(end * ns)))
    samples = [series.time_series_real_samples(index[n], refs[n][v], from_step=0, sample_count=steps + 1)
               for n, v in probes]
    # (times in ns, step numbers, values): from the initial values to the start of the last step.
    assert all(list(s[1]) == list(range(steps)) for s in samples), "the whole run observed"
    base, load = (np.array(s[2]) for s in samples)
    drift, peak, base_peak = momentum_check(base, load)
    print(f"angular momentum drift {drift / peak:.3%} of the peak load momentum {peak:.4f} N.m.s")
    assert peak > 0.1 and base_peak > 0.1, "the load and the base both turn"
    assert drift < 0.01 * peak, (drift, peak)


def fmpy_run(fmus, h):
    """The base's and the load's inertial rates (rad/s) of the closed loop on the free base in
    fmpy, at every communication point."""
    rig = CoupledRig(fmus["plant"], controller=fmus["controller"], mount=fmus["mount"],
                     mount_values={"inertia": BASE_INERTIA})
    base, load = [rig.base_rate()], [rig.plant.get("omega_inertial")]
    for k in range(int(round(DURATION / h))):
        rig.step(h, rate_cmd=command(k * h))
        base.append(rig.base_rate())
        load.append(rig.plant.get("omega_inertial"))
    rig.free()
    return np.array(base), np.array(load)


def python_library():
    """Python's shared library: a pythonfmu FMU embeds the interpreter and takes its symbols from
    the host process, which a host that is not Python must load first (LD_PRELOAD)."""
    library = pathlib.Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    assert library.is_file(), f"{library}: a Python built without a shared library cannot host pythonfmu FMUs"
    return library


def test_the_pythonfmu3_mount_in_gimbal_simulate_keeps_the_momentum_as_fmpy_does(fmus, tmp_path):
    h = 1e-3
    mount3 = build_mount(tmp_path, fmi3=True)
    steps = int(round(DURATION / h))
    commands = tmp_path / "rate_cmd.csv"
    commands.write_text("time,rate_cmd\n" + "".join(f"{k * h!r},{command(k * h)!r}\n" for k in range(steps + 1)))
    out = tmp_path / "run.csv"
    run = subprocess.run([GIMBAL, "simulate", "--mount", mount3, "--mount-set", f"inertia={BASE_INERTIA}",
                          "--rate-cmd", commands, "--duration", str(DURATION), "--step-size", str(h), "-o", out],
                         capture_output=True, text=True, env={**os.environ, "LD_PRELOAD": str(python_library())})
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader(out.open()))
    base, load = (np.array([float(r[c]) for r in rows]) for c in ("omega_base", "omega_inertial"))
    drift, peak, base_peak = momentum_check(base, load)
    print(f"angular momentum drift {drift / peak:.3%} of the peak load momentum {peak:.4f} N.m.s")
    assert peak > 0.1 and base_peak > 0.1, "the load and the base both turn"
    assert drift < 0.01 * peak, (drift, peak)
    theirs_base, theirs_load = fmpy_run(fmus, h)
    # Measured: 2.0e-15 and 3.2e-15 rad/s (the same physics in both exporters' FMUs; the same
    # coupling order in both masters).
    assert np.max(np.abs(base - theirs_base)) < 1e-12
    assert np.max(np.abs(load - theirs_load)) < 1e-12


def test_a_mount_without_its_ports_or_its_execution_tool_is_refused_by_name(tmp_path):
    controller = ROOT / "build" / "fmus" / "GimbalRateController.fmu"
    run = subprocess.run([GIMBAL, "simulate", "--mount", controller, "--duration", "0.01"],
                         capture_output=True, text=True)
    assert run.returncode != 0
    assert "GimbalRateController.fmu" in run.stderr and "`tau`" in run.stderr and "`rate`" in run.stderr, run.stderr
    mount3 = build_mount(tmp_path, fmi3=True)
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    run = subprocess.run([GIMBAL, "simulate", "--mount", mount3, "--duration", "0.01"], capture_output=True,
                         text=True, env=env)
    assert run.returncode != 0
    assert "--mount" in run.stderr and "needsExecutionTool" in run.stderr and "LD_PRELOAD" in run.stderr, run.stderr


def mount_mode(stiffness, base_inertia):
    """The two frequencies (Hz) the drive sees of a base on a spring: the resonance of the base
    alone (the drive is a torque source between base and load) and the anti-resonance of base and
    load turning together."""
    return (math.sqrt(stiffness / base_inertia) / (2 * math.pi),
            math.sqrt(stiffness / (base_inertia + LOAD_INERTIA)) / (2 * math.pi))


@pytest.mark.parametrize("hz, zeta, inertia", [(20.0, 0.05, BASE_INERTIA), (35.0, 0.03, 3.0)])
def test_a_stiff_mount_shows_in_the_response_and_the_diagnosis_names_it(fmus, tmp_path, hz, zeta, inertia):
    values = base_motion.mount_values(hz, zeta, inertia)
    stiffness = values["stiffness"]
    resonance, anti_resonance = mount_mode(stiffness, inertia)
    freqs = np.geomspace(3.0, 80.0, 30)
    path = tmp_path / "mounted.csv"
    base_motion.write_frf(path, freqs, base_motion.mounted_frf(fmus, freqs, values), "u_cmd", "omega_meas")
    out = subprocess.run([str(GIMBAL), "diagnose", str(path), "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    findings = json.loads(out.stdout)["findings"]
    pair = [x for x in findings if x["effect"] == "resonance_pair"]
    assert len(pair) == 1, findings
    found = pair[0]["params"]
    assert abs(found["pole_hz"] / resonance - 1) < 0.03, (found, resonance)
    assert abs(found["zero_hz"] / anti_resonance - 1) < 0.03, (found, anti_resonance)
    mount = pair[0]["physical"]
    assert abs(mount["base_inertia_kgm2"] / inertia - 1) < 0.05, mount
    assert abs(mount["mount_stiffness_nm_per_rad"] / stiffness - 1) < 0.05, mount


def test_the_gyro_loop_holds_the_load_still_in_space_and_the_encoder_loop_carries_it(fmus):
    freqs = [0.5, 2.0, 50.0]
    db = {feedback: 20 * np.log10(np.abs(base_motion.isolation_frf(fmus, feedback, freqs, amplitude=1.0)))
          for feedback in ("encoder", "gyro")}
    # Below the loop's bandwidth the encoder loop holds the relative rate at zero: the load turns
    # with the base. The gyro loop holds the inertial rate at zero, as far as its gain goes.
    assert abs(db["encoder"][0]) < 3.0, db
    assert db["gyro"][0] < -12.0 and db["gyro"][0] < db["encoder"][0] - 15.0, db
    assert db["gyro"][1] < db["encoder"][1] - 5.0, db
    # Far above it the loops hardly act: the load's inertia isolates it, friction and back-EMF
    # drag it along a little.
    assert db["encoder"][2] < -40.0 and abs(db["gyro"][2] - db["encoder"][2]) < 6.0, db

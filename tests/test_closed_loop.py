"""The controller FMU and the closed loop run three ways: an fmpy FMU2Slave master written here,
an SSP package written by `gimbal ssp` run by fmpy's simulate_ssp, and the project's own Rust
master behind `gimbal simulate`. All must give the same rate step response."""

import csv
import json
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssv
from fmpy.validation import validate_fmu

from conftest import ROOT, Master
from fmpy import extract, read_model_description

CONTROLLER_FMU = ROOT / "build" / "fmus" / "GimbalRateController.fmu"
GIMBAL = ROOT / "target" / "release" / "gimbal"
LAWS = {"classical": 1, "pole-placement": 2, "lqr": 3}
DURATION, H, STEP = 2.0, 1e-3, 1.0


@pytest.fixture(scope="session")
def controller(plant_fmu, tmp_path_factory):
    md = read_model_description(str(CONTROLLER_FMU))
    return md, extract(str(CONTROLLER_FMU), unzipdir=str(tmp_path_factory.mktemp("controller")))


def test_controller_fmu_validates_and_exports_only_fmi2(controller):
    assert validate_fmu(str(CONTROLLER_FMU)) == []
    md, _ = controller
    law = next(v for v in md.modelVariables if v.name == "law")
    # An Integer, not an Enumeration: libcosim and Ecos ignore Enumerations (issue 11).
    assert law.type == "Integer" and (law.min, law.max) == ("1", "3"), (law.type, law.min, law.max)
    assert law.description.endswith(": 1 = classical, 2 = pole_placement, 3 = lqr"), law.description
    assert not any(v.type == "Enumeration" for v in md.modelVariables)


def test_bad_controller_parameters_are_named(controller):
    md, d = controller
    for name, value, expected in [("sample_time", 0.0, "sample_time"),
                                  ("pole_placement.pole2_freq", 5.0, "pole_placement.pole2"),
                                  ("design.plant.load.inertia", 0.0, "load.inertia")]:
        m = Master(md, d, "bad")
        m.instantiate()
        m.slave.setupExperiment(startTime=0.0)
        m.slave.enterInitializationMode()
        m.slave.setInteger([m.vr["law"]], [2])
        m.set(name, value)
        with pytest.raises(FMICallException):
            m.slave.exitInitializationMode()
        assert expected in m.last_error(), m.last_error()
        m.free()
    m = Master(md, d, "law")
    m.instantiate()
    with pytest.raises(FMICallException):
        m.slave.setInteger([m.vr["law"]], [4])
    assert "law" in m.last_error() and "4" in m.last_error()
    m.free()


def fmpy_loop(plant_md, plant_dir, controller, law, plant_start=None, controller_start=None, jacobi=False):
    """Gauss-Seidel, as gimbal simulate does: controller steps first, the plant then applies
    the command computed at the sample instant. With `jacobi`, as libcosim, Ecos and fmpy's SSP
    master do: both read each other's outputs at the communication point, then both step."""
    md, d = controller
    plant = Master(plant_md, plant_dir, "plant").initialize(plant_start or {})
    ctl = Master(md, d, "controller")
    ctl.instantiate()
    ctl.slave.setupExperiment(startTime=0.0)
    ctl.slave.enterInitializationMode()
    ctl.slave.setInteger([ctl.vr["law"]], [LAWS[law]])
    for name, value in (controller_start or {}).items():
        ctl.set(name, value)
    ctl.slave.exitInitializationMode()
    omega = [plant.get("omega")]
    for k in range(int(round(DURATION / H))):
        ctl.set("rate_cmd", STEP)
        if jacobi:
            plant.set("u_cmd", ctl.get("u_cmd"))
        ctl.set("omega_meas", plant.get("omega_meas"))
        ctl.set("theta", plant.get("theta"))
        ctl.step(H)
        if not jacobi:
            plant.set("u_cmd", ctl.get("u_cmd"))
        plant.step(H)
        omega.append(plant.get("omega"))
    plant.free()
    ctl.free()
    return np.array(omega)


def rust_master(law, tmp_path, *extra):
    out = tmp_path / f"{law}.csv"
    subprocess.run([str(GIMBAL), "simulate", "--law", law, "--duration", str(DURATION),
                    "--step-size", str(H), "--step", str(STEP), "-o", str(out), *extra],
                   check=True, cwd=ROOT, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    return np.array([float(r["time"]) for r in rows]), np.array([float(r["omega"]) for r in rows])


def ssp_run(law, tmp_path):
    ssp = tmp_path / f"{law}.ssp"
    subprocess.run([str(GIMBAL), "ssp", "--law", law, "--system-inputs", "-o", str(ssp)], check=True, cwd=ROOT,
                   capture_output=True)
    params = read_ssv(str(ssp), resource="resources/parameters.ssv")
    result = simulate_ssp(str(ssp), stop_time=DURATION, step_size=H, parameter_set=params,
                          input={"rate_cmd": lambda t: STEP})
    return result["time"], result["omega"]


@pytest.mark.parametrize("law", LAWS)
def test_three_masters_give_the_same_step_response(plant_md, plant_dir, controller, law, tmp_path):
    t, rust = rust_master(law, tmp_path)
    python = fmpy_loop(plant_md, plant_dir, controller, law)
    # Same FMUs, same call order: the same numbers.
    assert np.max(np.abs(rust - python)) < 1e-12
    # fmpy's SSP master is Jacobi: the plant gets the command one communication step (1 ms)
    # later, and fmpy records the outputs after the step. Aligned on time, the responses differ
    # by that delay only: bounded by one step's worth of rate change plus its effect on the loop.
    t_ssp, ssp = ssp_run(law, tmp_path)
    aligned = np.interp(t_ssp + H, t, rust)
    print(f"{law}: Rust vs fmpy loop {np.max(np.abs(rust - python)):.1e}, vs SSP {np.max(np.abs(aligned - ssp)):.2e} rad/s")
    assert np.max(np.abs(aligned - ssp)) < 0.02 * STEP, np.max(np.abs(aligned - ssp))
    # Every law tracks the step on the nonlinear plant (friction, saturation).
    assert abs(rust[-1] - STEP) < 0.02 * STEP


def ssv_start_values(path):
    """Start values from an SSP parameter-value file, typed."""
    convert = {"Integer": int, "Boolean": lambda v: v == "true"}
    return {p.name: convert.get(p.type, float)(p.value) for p in read_ssv(str(path)).parameters}


def test_design_write_params_gives_a_matching_controller(plant_md, plant_dir, controller, tmp_path):
    """A user changes the plant (heavier load); `gimbal design --write-params` produces the
    controller parameters; applied as start values, the loop tracks the changed plant."""
    ssv = tmp_path / "controller.ssv"
    subprocess.run([str(GIMBAL), "design", "--model", "plant", "--set", "load.inertia=1.2",
                    "--poles-hz=-10,-15,-20", "--write-params", str(ssv)], check=True, cwd=ROOT,
                   capture_output=True)
    start = ssv_start_values(ssv)
    assert start["design.plant.load.inertia"] == 1.2
    law = {v: k for k, v in LAWS.items()}[start.pop("law")]
    omega = fmpy_loop(plant_md, plant_dir, controller, law, plant_start={"load.inertia": 1.2},
                      controller_start=start)
    assert abs(omega[-1] - STEP) < 0.01 * STEP


def test_controller_refuses_illegal_calls_like_the_plant(controller):
    md, d = controller
    m = Master(md, d, "c")
    m.instantiate()
    with pytest.raises(FMICallException):
        m.slave.doStep(0.0, 1e-3)
    assert "illegal call" in m.last_error()
    m.free()
    m = Master(md, d, "c").initialize()
    for call, text in [(lambda: m.slave.getReal([9999]), "unknown value reference"),
                       (lambda: m.slave.setReal([m.vr["rate_cmd"]], [float("nan")]), "not a finite")]:
        with pytest.raises(FMICallException):
            call()
        assert text in m.last_error()
        m.slave.reset()
        m.slave.setupExperiment(startTime=0.0)
        m.slave.enterInitializationMode()
        m.slave.exitInitializationMode()
    with pytest.raises(FMICallException):
        m.slave.doStep(0.0, -1e-3)
    m.free()


def test_controller_state_restores_bit_identically(controller):
    md, d = controller
    m = Master(md, d, "c")
    m.instantiate()
    m.slave.setupExperiment(startTime=0.0)
    m.slave.enterInitializationMode()
    m.slave.setInteger([m.vr["law"]], [2])
    m.slave.exitInitializationMode()
    def run(n):
        out = []
        for k in range(n):
            m.set("rate_cmd", 1.0)
            m.set("omega_meas", 0.3 * np.sin(0.01 * k))
            m.step(1e-3)
            out.append(m.get("u_cmd"))
        return out
    run(100)
    state, t = m.slave.getFMUstate(), m.time
    first = run(300)
    blob = m.slave.serializeFMUstate(state)
    m.slave.setFMUstate(state)
    m.time = t
    assert run(300) == first
    restored = m.slave.deSerializeFMUstate(blob)
    m.slave.setFMUstate(restored)
    m.time = t
    assert run(300) == first
    m.free()


def test_plant_directional_derivative_is_the_feedthrough(master):
    """In co-simulation the knowns are the inputs: d(current)/d(u_cmd) at rest is Ka/R."""
    m = master().initialize()
    vr = m.vr
    d_current = m.slave.getDirectionalDerivative([vr["current"], vr["theta"]], [vr["u_cmd"]], [1.0])
    assert abs(d_current[0] - (28 / 1.5) / 5.1) < 1e-6
    assert d_current[1] == 0.0
    with pytest.raises(FMICallException):
        m.slave.getDirectionalDerivative([vr["u_cmd"]], [vr["current"]], [1.0])


def test_write_params_follows_a_plant_with_more_states(plant_md, plant_dir, controller, tmp_path):
    """Winding inductance and compliance give a 6-state design model; the controller FMU designs
    on it from the written parameters, and the loop tracks the changed plant."""
    change = {"motor.inductance": 6.197e-3, "compliance.enabled": True}
    ssv = tmp_path / "controller6.ssv"
    subprocess.run([str(GIMBAL), "design", "--model", "plant", "--set", "motor.inductance=6.197e-3",
                    "--set", "compliance.enabled=true", "--poles-hz=-8,-10,-12,-15,-20,-25",
                    "--observer-hz=-300,-310,-320,-330,-340,-350", "--write-params", str(ssv)],
                   check=True, cwd=ROOT, capture_output=True)
    start = ssv_start_values(ssv)
    law = {v: k for k, v in LAWS.items()}[start.pop("law")]
    omega = fmpy_loop(plant_md, plant_dir, controller, law, plant_start=change, controller_start=start)
    assert abs(omega[-1] - STEP) < 0.01 * STEP, omega[-1]


def simulate_json(*args):
    out = subprocess.run([str(GIMBAL), "simulate", "--json", *args], check=True, cwd=ROOT, capture_output=True,
                         text=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("law", ["classical", "pole-placement", "lqr"])
def test_the_loop_closed_on_the_gyro_follows_a_step_on_a_base_at_rest(law):
    """On a base at rest the gyro and the encoder see the same rate through different filters
    (100 Hz gyro, 60 Hz encoder low-pass): the classical law and pole placement (whose poles are
    set, whatever the sensor's states) respond alike; LQR's weights fall on other states, so it
    only has to settle on the command."""
    encoder = simulate_json("--law", law)
    gyro = simulate_json("--law", law, "--set", "feedback=2")
    assert abs(gyro["final_rate_rad_s"] - 1.0) < 0.05, gyro
    if law != "lqr":
        assert abs(gyro["rise_time_s"] / encoder["rise_time_s"] - 1) < 0.05, (gyro, encoder)
        assert abs(gyro["overshoot_percent"] - encoder["overshoot_percent"]) < 2.0, (gyro, encoder)


def test_the_thesis_model_cannot_design_a_gyro_loop_and_says_so():
    out = subprocess.run([str(GIMBAL), "simulate", "--law", "lqr", "--set", "feedback=2", "--set", "design.model=2"],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.returncode != 0
    assert "design.model = 2 (thesis_linear) models the encoder's rate" in out.stderr, out.stderr

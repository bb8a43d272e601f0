"""The FMI 3.0 variants of both FMUs (build/fmus/fmi3/), made from the same variable tables and
the same library as the FMI 2.0 ones (docs/fmi3.md): fmpy validates them, their co-simulation
is FMI 2.0's to the bit, their Model Exchange meets FMI 2.0's under CVode, and every function of
fmi3Functions.h answers as the FMI 3.0 tables say, in FMI 3.0's words."""

import ctypes
import pathlib
import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3Error
from fmpy.validation import validate_fmu

from conftest import CONTROLLER_FMU, CONTROLLER_FMU3, PLANT_FMU3, ROOT
from test_model_exchange import STOP, command, exact, held  # noqa: F401 (exact: a fixture)

FMI3_FUNCTIONS = """
GetVersion SetDebugLogging InstantiateModelExchange InstantiateCoSimulation
InstantiateScheduledExecution FreeInstance EnterInitializationMode ExitInitializationMode
EnterEventMode Terminate Reset GetFloat32 GetFloat64 GetInt8 GetUInt8 GetInt16 GetUInt16
GetInt32 GetUInt32 GetInt64 GetUInt64 GetBoolean GetString GetBinary GetClock SetFloat32
SetFloat64 SetInt8 SetUInt8 SetInt16 SetUInt16 SetInt32 SetUInt32 SetInt64 SetUInt64
SetBoolean SetString SetBinary SetClock GetNumberOfVariableDependencies
GetVariableDependencies GetFMUState SetFMUState FreeFMUState SerializedFMUStateSize
SerializeFMUState DeserializeFMUState GetDirectionalDerivative GetAdjointDerivative
EnterConfigurationMode ExitConfigurationMode GetIntervalDecimal GetIntervalFraction
GetShiftDecimal GetShiftFraction SetIntervalDecimal SetIntervalFraction SetShiftDecimal
SetShiftFraction EvaluateDiscreteStates UpdateDiscreteStates EnterContinuousTimeMode
CompletedIntegratorStep SetTime SetContinuousStates GetContinuousStateDerivatives
GetEventIndicators GetContinuousStates GetNominalsOfContinuousStates
GetNumberOfEventIndicators GetNumberOfContinuousStates EnterStepMode GetOutputDerivatives
DoStep ActivateModelPartition""".split()


@pytest.fixture(scope="module", params=["plant", "controller"])
def fmu3(request, plant_fmu):
    """(path of the FMI 3.0 FMU, path of its FMI 2.0 twin)."""
    if request.param == "plant":
        return str(PLANT_FMU3), plant_fmu
    return str(CONTROLLER_FMU3), str(CONTROLLER_FMU)


class Master3:
    """An FMI 3.0 instance through fmpy's FMU3Slave or FMU3Model, with name-based access and a
    log of (status, category, message)."""

    def __init__(self, path, interface="CoSimulation", name="fmi3", **instantiate):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        kind = FMU3Slave if interface == "CoSimulation" else FMU3Model
        description = self.md.coSimulation if interface == "CoSimulation" else self.md.modelExchange
        self.fmu = kind(guid=self.md.guid, unzipDirectory=extract(path),
                        modelIdentifier=description.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=True, logMessage=self._log, **instantiate)

    def _log(self, env, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def initialize(self):
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def last_error(self):
        return self.messages[-1][2] if self.messages else ""

    def refused(self, call):
        """Whether `call` returns fmi3Error (never fmi3Fatal), with the message logged."""
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == fmi3Error, (e.value.status, self.messages)
        return self.last_error()


def test_fmpy_validates_both_fmi3_fmus(fmu3):
    path, _ = fmu3
    assert validate_fmu(path) == []


def test_fmutool_finds_no_semantic_error(fmu3):
    fmutool = pathlib.Path(sys.executable).parent / "fmutool"
    out = subprocess.run([str(fmutool), "-input", fmu3[0], "-check"], capture_output=True, text=True)
    text = out.stdout + out.stderr
    assert "This FMU seems to be compliant with FMI-3.0" in text, text
    assert "No semantic error against the FMI-3 standard" in text, text


def test_the_archive_is_in_the_fmi3_layout_with_time_declared(fmu3):
    path, twin = fmu3
    md, md2 = read_model_description(path), read_model_description(twin)
    identifier = md.coSimulation.modelIdentifier
    assert f"binaries/x86_64-linux/{identifier}.so" in zipfile.ZipFile(path).namelist()
    assert md.fmiVersion == "3.0" and md.modelExchange is not None
    assert md.guid != md2.guid, "the instantiation token is the 3.0 description's own"
    time = [v for v in md.modelVariables if v.causality == "independent"]
    assert [(v.name, v.valueReference) for v in time] == [("time", len(md2.modelVariables))]
    same = [(v.name, v.valueReference, v.causality) for v in md.modelVariables if v.name != "time"]
    assert same == [(v.name, v.valueReference, v.causality) for v in md2.modelVariables]


def test_the_library_exports_every_function_of_both_headers(fmu3):
    """One library serves both versions: the 44 functions of FMI 2.0 and the 75 of
    fmi3Functions.h (what a variant does not support is refused, see below)."""
    from test_plant_fmu import FMI2_CO_SIMULATION_FUNCTIONS, FMI2_MODEL_EXCHANGE_FUNCTIONS
    path, _ = fmu3
    md = read_model_description(path)
    so = f"{extract(path)}/binaries/x86_64-linux/{md.coSimulation.modelIdentifier}.so"
    listing = subprocess.run(["nm", "-D", "--defined-only", so], check=True,
                             capture_output=True, text=True).stdout
    exported = sorted(line.split()[-1] for line in listing.splitlines() if line.strip())
    fmi2 = FMI2_CO_SIMULATION_FUNCTIONS + FMI2_MODEL_EXCHANGE_FUNCTIONS
    assert len(FMI3_FUNCTIONS) == 75
    assert exported == sorted(["fmi2" + f for f in fmi2] + ["fmi3" + f for f in FMI3_FUNCTIONS])


def plant_input():
    """The sticking sine of test_model_exchange.py, with the other inputs at rest."""
    return command()


def test_co_simulation_in_fmi3_is_fmi2_to_the_bit(fmu3):
    path, twin = fmu3
    md = read_model_description(twin)
    if md.coSimulation.modelIdentifier == "GimbalAzimuthPlant":
        signal = plant_input()
    else:
        t = np.arange(0.0, STOP, 1e-3)
        signal = np.array(list(zip(t, 0.5 * np.sin(2 * np.pi * t), 0.3 * np.cos(3 * t))),
                          dtype=[("time", np.float64), ("rate_cmd", np.float64), ("omega_meas", np.float64)])
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    runs = [simulate_fmu(p, fmi_type="CoSimulation", stop_time=STOP, output_interval=1e-3,
                         input=signal, output=outputs) for p in (path, twin)]
    assert len(runs[0]) == len(runs[1]) > 1000
    moved = [name for name in outputs if np.ptp(runs[1][name].astype(float)) > 0]
    assert moved, "the input moves the outputs"
    for name in outputs:
        np.testing.assert_array_equal(runs[0][name], runs[1][name], err_msg=name)


def test_model_exchange_in_fmi3_is_fmi2_under_cvode(plant_fmu):
    """fmpy's FMI 3.0 and FMI 2.0 Model Exchange loops around the same code, CVode at 1e-8, the
    command held per ms as input events, over its first 0.8 s (two reversals): the same
    trajectory to the bit, events and all."""
    table = held(plant_input())
    table = table[table["time"] <= 0.8]
    runs = [simulate_fmu(p, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                         stop_time=0.8, input=table, output=["omega", "stuck"], output_interval=1e-3)
            for p in (str(PLANT_FMU3), plant_fmu)]
    switches = np.flatnonzero(np.diff(runs[1]["stuck"].astype(int))).size
    assert switches >= 2, switches
    for name in ("time", "omega", "stuck"):
        np.testing.assert_array_equal(runs[0][name], runs[1][name], err_msg=name)


def refusal_in_step_mode(call):
    """The message of `call` refused on a fresh instance in Step Mode (an fmi3Error leaves an
    instance in the error state, where only a few calls are legal)."""
    m = Master3(str(PLANT_FMU3))
    m.initialize()
    message = m.refused(lambda: call(m))
    assert all("fmi2" not in text for _, _, text in m.messages), m.messages
    m.fmu.reset()
    m.fmu.freeInstance()
    return message


def test_fmi3_messages_name_fmi3_functions_and_types():
    message = refusal_in_step_mode(lambda m: m.fmu.setFloat64([m.vr["omega"]], [1.0]))
    assert message.startswith("fmi3SetFloat64: output omega") and "StepMode" in message, message
    message = refusal_in_step_mode(lambda m: m.fmu.getFloat32([m.vr["u_cmd"]]))
    assert message == "fmi3GetFloat32: value reference 0 (u_cmd) is a Float64, not a Float32", message
    message = refusal_in_step_mode(lambda m: m.fmu.getInt32([m.vr["u_cmd"]]))
    assert message == "fmi3GetInt32: value reference 0 (u_cmd) is a Float64, not an Int32", message
    message = refusal_in_step_mode(lambda m: m.fmu.getFloat64([m.vr["saturated"]]))
    assert message.endswith("(saturated) is a Boolean, not a Float64"), message


def test_time_reads_as_the_independent_variable():
    m = Master3(str(PLANT_FMU3))
    m.initialize()
    m.fmu.doStep(0.0, 0.25)
    assert m.fmu.getFloat64([m.vr["time"]]) == [0.25]
    m.fmu.freeInstance()


def test_unsupported_capabilities_are_refused_with_their_reason():
    assert "no structural parameters" in refusal_in_step_mode(lambda m: m.fmu.enterConfigurationMode())
    assert "no clocks" in refusal_in_step_mode(lambda m: m.fmu.getClock([0]))
    message = refusal_in_step_mode(lambda m: m.fmu.fmi3EnterStepMode(m.fmu.component))
    assert message == ("fmi3EnterStepMode: eventModeUsed was false at fmi3InstantiateCoSimulation, "
                       "so this instance has no Event Mode"), message
    message = refusal_in_step_mode(lambda m: m.fmu.fmi3GetOutputDerivatives(
        m.fmu.component, (ctypes.c_uint32 * 1)(5), 1, (ctypes.c_int32 * 1)(1), (ctypes.c_double * 1)(), 1))
    assert "maxOutputDerivativeOrder is 0" in message, message


def test_without_event_mode_a_co_simulation_instance_refuses_event_mode_by_name():
    message = refusal_in_step_mode(lambda m: m.fmu.enterEventMode())
    assert "eventModeUsed was false at fmi3InstantiateCoSimulation" in message, message


def on_the_grid(result):
    """The last row at each millisecond (after its events), as (omega, theta, stuck)."""
    last = {}
    for row in result:
        k = round(row["time"] / 1e-3)
        if abs(row["time"] / 1e-3 - k) < 1e-9:
            last[k] = row
    rows = [last[k] for k in sorted(last)]
    return (np.array([r["omega"] for r in rows]), np.array([r["theta"] for r in rows]),
            np.array([r["stuck"] for r in rows]))


def early_returns(result):
    """The rows fmpy recorded between milliseconds: where a step returned early (twice each:
    before and after the event)."""
    t = result["time"]
    return result[np.abs(t / 1e-3 - np.round(t / 1e-3)) > 1e-9]


@pytest.fixture(scope="module")
def four_ways():
    """The plant under fmpy's FMI 3.0 co-simulation on the sticking sine held per ms, with and
    without event mode, with and without early return."""
    return {(mode, early): simulate_fmu(str(PLANT_FMU3), stop_time=STOP, output_interval=1e-3,
                                        input=held(plant_input()), output=["omega", "theta", "stuck"],
                                        use_event_mode=mode, early_return_allowed=early)
            for mode in (False, True) for early in (False, True)}


def test_event_mode_and_early_return_in_all_four_combinations_give_one_trajectory(four_ways):
    """The step that returns at each stick or slip inside it, continued by the master from
    there, meets the step that handles them inside: the same rates and angles at every ms to
    rounding (measured 7e-15 rad/s), the same stuck flags; without both flags no step returns
    early. (With a linearly interpolated input table fmpy re-applies the input at the early
    return's instant, so the command itself differs there: hold it, as the DSP does.)"""
    reference = on_the_grid(four_ways[(False, False)])
    for (mode, early), result in four_ways.items():
        omega, theta, stuck = on_the_grid(result)
        assert len(omega) == len(reference[0])
        assert np.max(np.abs(omega - reference[0])) < 1e-12, (mode, early)
        assert np.max(np.abs(theta - reference[1])) < 1e-12, (mode, early)
        np.testing.assert_array_equal(stuck, reference[2])
        assert (len(early_returns(result)) > 0) == (mode and early), (mode, early)


def test_a_step_returns_early_exactly_at_each_stick_and_reversal_inside_it(four_ways, exact):
    """Each early return is where the load's rate reaches zero (a stick, or a reversal the
    torque carries through), and each stick inside a millisecond is one: at the exact
    co-simulation switch, known to 1 µs. Slips start at a millisecond (the command changes
    there), so no step stops for them."""
    returned = early_returns(four_ways[(True, True)])
    assert len(returned) >= 3, returned
    assert np.max(np.abs(returned["omega"])) < 1e-6, returned
    sticks = [t for t, stuck in exact[0] if stuck]
    stuck_returns = np.unique(returned["time"][returned["stuck"].astype(bool)])
    assert len(stuck_returns) == len(sticks), (stuck_returns, sticks)
    for t_return, t_exact in zip(stuck_returns, sticks):
        assert t_exact - 1e-6 - 1e-9 <= t_return <= t_exact + 1e-9, (t_return, t_exact)


def test_directional_and_adjoint_derivatives_agree():
    m = Master3(str(PLANT_FMU3))
    m.initialize()
    m.fmu.setFloat64([m.vr["u_cmd"]], [0.5])
    m.fmu.doStep(0.0, 0.05)
    unknowns, knowns = [m.vr["alpha"], m.vr["current"]], [m.vr["u_cmd"], m.vr["tau_ext"]]
    columns = [m.fmu.getDirectionalDerivative(unknowns, knowns, seed) for seed in ([1.0, 0.0], [0.0, 1.0])]
    jacobian = np.array(columns).T
    assert np.abs(jacobian).max() > 0, jacobian
    for seed in ([1.0, 0.0], [0.5, -2.0]):
        adjoint = m.fmu.getAdjointDerivative(unknowns, knowns, seed)
        np.testing.assert_allclose(adjoint, np.array(seed) @ jacobian, rtol=1e-12, atol=1e-15)
    m.fmu.freeInstance()


def test_variable_dependencies_are_the_model_structures():
    m = Master3(str(PLANT_FMU3), interface="ModelExchange")
    declared = {o.variable.valueReference: sorted(d.valueReference for d in o.dependencies)
                for o in m.md.outputs}
    assert declared
    for vr, knowns in declared.items():
        n = ctypes.c_size_t()
        m.fmu.fmi3GetNumberOfVariableDependencies(m.fmu.component, vr, ctypes.byref(n))
        assert n.value == len(knowns)
        dependents, independents, elements, kinds = ((ctypes.c_size_t * n.value)(), (ctypes.c_uint32 * n.value)(),
                                                     (ctypes.c_size_t * n.value)(), (ctypes.c_int * n.value)())
        m.fmu.fmi3GetVariableDependencies(m.fmu.component, vr, dependents, independents, elements, kinds, n.value)
        assert sorted(independents) == knowns
    m.fmu.freeInstance()


def test_model_exchange_counts_and_vectors(fmu3):
    path, _ = fmu3
    m = Master3(path, interface="ModelExchange")
    n_states = m.md.numberOfContinuousStates
    n_indicators = m.md.numberOfEventIndicators
    counts = ctypes.c_size_t(), ctypes.c_size_t()
    m.fmu.fmi3GetNumberOfContinuousStates(m.fmu.component, ctypes.byref(counts[0]))
    m.fmu.fmi3GetNumberOfEventIndicators(m.fmu.component, ctypes.byref(counts[1]))
    assert (counts[0].value, counts[1].value) == (n_states, n_indicators)
    m.fmu.enterInitializationMode(startTime=0.0)
    if n_states:
        x = (ctypes.c_double * n_states)()
        m.fmu.fmi3GetContinuousStates(m.fmu.component, x, n_states)
        m.fmu.fmi3GetContinuousStateDerivatives(m.fmu.component, x, n_states)
        m.fmu.fmi3GetNominalsOfContinuousStates(m.fmu.component, x, n_states)
        assert all(v > 0 for v in x), list(x)
    m.fmu.exitInitializationMode()
    m.fmu.updateDiscreteStates()
    m.fmu.enterContinuousTimeMode()
    m.fmu.completedIntegratorStep()
    m.fmu.enterEventMode()
    if n_states:
        message = m.refused(lambda: m.fmu.fmi3GetContinuousStates(m.fmu.component, x, n_states - 1))
        assert f"this FMU has {n_states} continuous states" in message, message
    else:
        m.fmu.terminate()
    m.fmu.freeInstance()


def test_a_serialized_state_restores_a_step_to_the_bit():
    m = Master3(str(PLANT_FMU3))
    m.initialize()
    m.fmu.setFloat64([m.vr["u_cmd"]], [1.5])
    m.fmu.doStep(0.0, 0.1)
    state = m.fmu.getFMUState()
    blob = m.fmu.serializeFMUState(state)
    m.fmu.doStep(0.1, 0.1)
    after = m.fmu.getFloat64([m.vr["omega"], m.vr["theta"]])
    restored = m.fmu.deserializeFMUState(blob)
    m.fmu.setFMUState(restored)
    m.fmu.doStep(0.1, 0.1)
    assert m.fmu.getFloat64([m.vr["omega"], m.vr["theta"]]) == after
    m.fmu.freeFMUState(state)
    m.fmu.freeFMUState(restored)
    message = m.refused(lambda: m.fmu.deserializeFMUState(bytes(blob[:-1])))
    assert re.search("fmi3DeserializeFMUState", message), message
    m.fmu.freeInstance()


CONTAINER = """rule;from_fmu;from_port;to_fmu;to_port
FMU;GimbalRateController.fmu;;;
FMU;GimbalAzimuthPlant.fmu;;;
LINK;GimbalRateController.fmu;u_cmd;GimbalAzimuthPlant.fmu;u_cmd
LINK;GimbalAzimuthPlant.fmu;omega_meas;GimbalRateController.fmu;omega_meas
LINK;GimbalAzimuthPlant.fmu;theta;GimbalRateController.fmu;theta
INPUT;;rate_cmd;GimbalRateController.fmu;rate_cmd
OUTPUT;GimbalAzimuthPlant.fmu;omega;;omega
"""


def test_fmucontainer_packs_the_fmi3_loop_into_an_fmi3_fmu_that_runs_as_a_jacobi_master(plant_md, plant_dir, tmp_path):
    """`fmucontainer -fmi 3` packs the two FMI 3.0 FMUs, wired as the closed loop, into one FMI
    3.0 co-simulation FMU; fmpy validates and runs it, and it steps both at once: the classical
    law's rate response of the FMI 2.0 Jacobi loop, within 1e-9 rad/s."""
    from test_closed_loop import DURATION, H, STEP, fmpy_loop
    for path in (PLANT_FMU3, CONTROLLER_FMU3):
        (tmp_path / path.name).write_bytes(path.read_bytes())
    (tmp_path / "loop.csv").write_text(CONTAINER)
    fmucontainer = pathlib.Path(sys.executable).parent / "fmucontainer"
    out = subprocess.run([str(fmucontainer), "-container", f"loop.csv:{H}", "-fmi", "3", "-fmu-directory", "."],
                         cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0 and (tmp_path / "loop.fmu").is_file(), out.stdout + out.stderr
    container = str(tmp_path / "loop.fmu")
    assert read_model_description(container).fmiVersion == "3.0"
    assert validate_fmu(container) == []
    command = np.array([(0.0, STEP), (2 * DURATION, STEP)], dtype=[("time", np.float64), ("rate_cmd", np.float64)])
    packed = simulate_fmu(container, stop_time=DURATION, output_interval=H, input=command, output=["omega"])
    controller = read_model_description(str(CONTROLLER_FMU)), extract(str(CONTROLLER_FMU))
    jacobi = fmpy_loop(plant_md, plant_dir, controller, "classical", jacobi=True)
    assert len(packed) == len(jacobi) and np.ptp(jacobi) > 0.5 * STEP
    difference = np.max(np.abs(packed["omega"] - jacobi))
    assert difference < 1e-9, difference


GIMBAL = ROOT / "target" / "release" / "gimbal"


def gimbal_simulate(tmp_path, name, *args):
    """The CSV `gimbal simulate ARGS -o` writes, as text."""
    out = tmp_path / f"{name}.csv"
    run = subprocess.run([GIMBAL, "simulate", "--duration", "1", "-o", out, *args], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return out.read_text()


@pytest.mark.parametrize("law", ["classical", "pole-placement", "lqr"])
def test_gimbal_simulate_on_the_fmi3_fmus_writes_the_fmi2_trace_to_the_last_digit(tmp_path, law):
    fmi3 = ["--fmu-dir", PLANT_FMU3.parent]
    assert gimbal_simulate(tmp_path, "fmi3", "--law", law, *fmi3) == gimbal_simulate(tmp_path, "fmi2", "--law", law)
    me3 = gimbal_simulate(tmp_path, "me3", "--law", law, "--model-exchange", *fmi3)
    assert me3 == gimbal_simulate(tmp_path, "me2", "--law", law, "--model-exchange")


@pytest.mark.parametrize("law", ["classical", "lqr"])
def test_gimbal_simulate_integrates_the_model_exchange_plant_to_the_co_simulation_trace(tmp_path, law):
    """The plant's Model Exchange interface under the master's integrator (relative tolerance
    1e-8), the controller's command held over each millisecond: the closed loop's rates within
    1e-9 rad/s of the co-simulation run (measured 2.1e-12 for the classical law), and not the
    same numbers (the integrator ran)."""
    cs, me = (np.genfromtxt(gimbal_simulate(tmp_path, name, "--law", law, *args).splitlines(), delimiter=",",
                            names=True)
              for name, args in [("cs", []), ("me", ["--model-exchange"])])
    assert np.max(np.abs(me["omega"] - cs["omega"])) < 1e-9
    assert np.count_nonzero(me["omega"] != cs["omega"]) > len(cs) // 2

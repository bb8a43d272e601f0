"""The packaged plant FMU: validation, modelDescription content, and the thesis's open-loop
behaviour through fmpy's simulate_fmu."""

import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import ROOT

LEGAL = {  # (causality, variability) -> allowed initial values (FMI 2.0 table)
    ("parameter", "fixed"): {"exact"},
    ("calculatedParameter", "fixed"): {"calculated", "approx"},
    ("input", "continuous"): {None, "exact"},  # fmpy reports the implied default
    ("output", "continuous"): {"calculated", "exact", "approx"},
    ("output", "discrete"): {"calculated", "exact", "approx"},
    ("local", "continuous"): {"calculated", "exact", "approx"},
}


def test_fmpy_validate_finds_no_problems(plant_fmu):
    assert validate_fmu(plant_fmu) == []


def test_archive_layout(plant_fmu):
    names = set(zipfile.ZipFile(plant_fmu).namelist())
    assert {"modelDescription.xml", "binaries/linux64/GimbalAzimuthPlant.so",
            "documentation/index.html"} <= names
    html = zipfile.ZipFile(plant_fmu).read("documentation/index.html").decode()
    for name in ["friction.static", "compliance.pole_freq", "omega_meas", "Numerical method", "Limits"]:
        assert name in html


FMI2_CO_SIMULATION_FUNCTIONS = """
GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean
GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate
SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative
SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus
GetIntegerStatus GetBooleanStatus GetStringStatus""".split()
FMI2_MODEL_EXCHANGE_FUNCTIONS = """
EnterEventMode NewDiscreteStates EnterContinuousTimeMode CompletedIntegratorStep SetTime
SetContinuousStates GetDerivatives GetEventIndicators GetContinuousStates
GetNominalsOfContinuousStates""".split()


def test_library_exports_exactly_the_44_fmi2_functions(plant_dir):
    """The 34 of co-simulation and the 10 of Model Exchange (see test_fmi_every_call.py), and
    beside them only the FMI 3.0 functions (the same library serves the FMI 3.0 variant; its
    exact list is checked in test_fmi3.py)."""
    nm = shutil.which("nm")
    assert nm, "binutils' nm is needed to list the exported symbols"
    so = f"{plant_dir}/binaries/linux64/GimbalAzimuthPlant.so"
    listing = subprocess.run([nm, "-D", "--defined-only", so], check=True,
                             capture_output=True, text=True).stdout
    exported = sorted(line.split()[-1] for line in listing.splitlines() if line.strip())
    fmi2 = [name for name in exported if not name.startswith("fmi3")]
    assert fmi2 == sorted("fmi2" + f for f in FMI2_CO_SIMULATION_FUNCTIONS + FMI2_MODEL_EXCHANGE_FUNCTIONS)


@pytest.mark.parametrize("package", ["plant-fmu", "controller-fmu"])
def test_fmu_binaries_link_no_packaging_code(package):
    """The zip writer and the argument parser are for the packaging tools, not the FMU binary."""
    tree = subprocess.run(["cargo", "tree", "--offline", "-p", package, "-e", "normal", "--prefix", "none"],
                          check=True, capture_output=True, text=True, cwd=ROOT).stdout
    linked = {line.split()[0] for line in tree.splitlines() if line.strip()}
    assert "fmu-src" in linked
    assert not linked & {"zip", "clap", "fmu-package"}, sorted(linked & {"zip", "clap", "fmu-package"})


def test_every_variable_is_documented_with_units_and_legal_attributes(plant_md):
    md = plant_md
    assert md.variableNamingConvention == "structured"
    assert md.coSimulation.canBeInstantiatedOnlyOncePerProcess is False
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    units = {u.name: u for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        assert v.initial in LEGAL[(v.causality, v.variability)], v.name
        # An indicator is a torque margin while stuck and a rate while sliding, an angle while
        # free in the play and a rate while pushing, volts or amperes by the amplifier: its
        # description ends with the units in parentheses.
        by_mode = (v.name.startswith("indicator.") and " (" in v.description
                   and v.description.endswith(")"))
        if v.type == "Real" and "(1)" not in v.description and not by_mode:
            assert v.unit in units, f"{v.name} has no SI unit"
            unit = units[v.unit]
            if v.displayUnit:
                assert v.displayUnit in [d.name for d in unit.displayUnits], v.name
    names = {v.name for v in md.modelVariables}
    for required in ["u_cmd", "tau_ext", "theta", "omega", "omega_meas", "current", "v_motor",
                     "motor_torque", "friction_torque", "amp.gain", "amp.bus_voltage", "motor.kt",
                     "motor.kb", "motor.resistance", "motor.inductance", "drive.ratio",
                     "load.inertia", "friction.static", "friction.coulomb", "friction.viscous",
                     "current.bias", "compliance.enabled", "compliance.zero_freq",
                     "compliance.zero_damping", "compliance.pole_freq", "compliance.pole_damping",
                     "encoder.counts_per_rev", "encoder.filter_freq"]:
        assert required in names, required
    display = {d.name for u in md.unitDefinitions for d in u.displayUnits}
    assert {"deg", "deg/s", "rpm", "oz.in", "mH"} <= display


def test_model_structure_lists_every_output_and_calculated_value(plant_md):
    md = plant_md
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    derivatives = [v for v in md.modelVariables if v.derivative is not None]
    assert [u.variable for u in md.derivatives] == derivatives and len(derivatives) == 13
    states = {id(v.derivative) for v in derivatives}

    def initial_unknown(v):  # FMI 2.0 section 2.2.8
        computed = v.initial in ("calculated", "approx")
        if v.causality in ("output", "calculatedParameter"):
            return computed
        return computed and (v.derivative is not None or id(v) in states)

    assert [u.variable for u in md.initialUnknowns] == [v for v in md.modelVariables if initial_unknown(v)]
    deps = {u.variable.name: [d.name for d in (u.dependencies or [])] for u in md.outputs}
    assert deps["theta"] == [] and deps["omega_meas"] == []
    assert deps["current"] == ["u_cmd"]


def test_defaults_are_the_thesis_values(plant_md):
    start = {v.name: v.start for v in plant_md.modelVariables if v.start is not None}
    assert abs(float(start["amp.gain"]) - 28 / 1.5) < 1e-12
    assert abs(float(start["motor.kt"]) - 0.31424) < 1e-12
    assert abs(float(start["load.inertia"]) - 0.644) < 1e-12
    assert abs(float(start["friction.static"]) - 0.4313) < 1e-4
    assert abs(float(start["friction.coulomb"]) / float(start["friction.static"]) - 2 / 3) < 1e-12
    assert start["compliance.enabled"] in (False, "false")
    assert abs(float(start["compliance.zero_freq"]) - 8) < 1e-12
    assert abs(float(start["compliance.pole_freq"]) - 60) < 1e-12
    assert abs(float(start["encoder.filter_freq"]) - 60) < 1e-12


def step_input(t_step, level):
    """A step at t_step (fmpy reads a repeated time as a discontinuity)."""
    signal = np.zeros(3, dtype=[("time", float), ("u_cmd", float), ("tau_ext", float)])
    signal["time"] = [0.0, t_step, t_step]
    signal["u_cmd"] = [0.0, 0.0, level]
    return signal


def test_simulate_fmu_step_breaks_away_and_settles_at_the_analytic_rate(plant_fmu, plant_md):
    level = 0.75  # V: 14 V on the winding, twice the breakaway level
    result = simulate_fmu(plant_fmu, stop_time=12.0, output_interval=1e-3,
                          input=step_input(0.5, level))
    t, omega = result["time"], result["omega"]
    assert np.all(omega[t < 0.5] == 0.0), "the load must stay stuck before the step"
    assert omega[np.searchsorted(t, 0.6)] > 0.0
    p = {v.name: float(v.start) for v in plant_md.modelVariables
         if v.causality == "parameter" and v.type == "Real"}
    v = p["amp.gain"] * level
    expected = (v - p["motor.resistance"] * p["friction.coulomb"] / p["motor.kt"]) / (
        p["motor.kb"] + p["motor.resistance"] * p["friction.viscous"] / p["motor.kt"])
    assert abs(omega[-1] - expected) < 1e-3 * expected
    # The encoder rate lags the true rate but converges to it.
    assert abs(result["omega_meas"][-1] - omega[-1]) < 1e-5 * omega[-1]
    k = np.searchsorted(t, 0.52)
    assert result["omega_meas"][k] < omega[k]


def test_thesis_limits_through_the_fmu(plant_fmu):
    fast = simulate_fmu(plant_fmu, stop_time=30.0, output_interval=0.01,
                        start_values={"u_cmd": 10.0}, output=["omega", "v_motor", "load.max_rate"])
    assert abs(fast["omega"][-1] - 3.19) < 0.01
    assert abs(fast["omega"][-1] - fast["load.max_rate"][-1]) < 1e-6
    assert np.all(np.abs(fast["v_motor"]) <= 28.0)
    no_friction = simulate_fmu(plant_fmu, stop_time=0.01, output_interval=1e-3,
                               start_values={"u_cmd": 1.5, "friction.static": 0.0,
                                             "friction.coulomb": 0.0, "friction.viscous": 0.0},
                               output=["alpha", "load.max_acceleration"])
    assert abs(no_friction["alpha"][0] - 2.7) < 0.05
    assert abs(no_friction["alpha"][0] - no_friction["load.max_acceleration"][0]) < 1e-9

"""The closed loop in two co-simulation engines that industry runs: the Open Simulation Platform's
libcosim (PyPI libcosimpy) and Ecos (PyPI ecospy), built by their APIs and loaded from the package
of `gimbal ssp`. Both step every FMU at once (Jacobi), so each must give, for every law, what a
Jacobi fmpy master gives and what `gimbal simulate --master jacobi` predicts; Gauss-Seidel (the
project's default) differs from them by the one communication step of delay the README explains."""

import ctypes
import glob
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from test_closed_loop import DURATION, GIMBAL, H, LAWS, STEP, fmpy_loop, rust_master
from conftest import CONTROLLER_FMU, CONTROLLER_FMU3, PLANT_FMU, PLANT_FMU3, ROOT

# Ecos's library needs libtbb.so.12, which PyPI's tbb puts in the environment's lib folder; the
# dynamic loader does not look there, so it is loaded first, by path.
ctypes.CDLL(glob.glob(os.path.join(sys.prefix, "lib", "libtbb.so.12*"))[0], mode=ctypes.RTLD_GLOBAL)
from ecospy import EcosSimulation, EcosSimulationStructure  # noqa: E402
from libcosimpy.CosimEnums import CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

NANOSECONDS = 1_000_000_000
STEPS = int(round(DURATION / H))
WIRES = [("controller", "u_cmd", "plant", "u_cmd"), ("plant", "omega_meas", "controller", "omega_meas"),
         ("plant", "theta", "controller", "theta")]


def libcosim_run(plant_md, controller_md, law):
    """omega after each of the 2000 communication steps (libcosim's times are in nanoseconds)."""
    refs = {"plant": {v.name: v.valueReference for v in plant_md.modelVariables},
            "controller": {v.name: v.valueReference for v in controller_md.modelVariables}}
    execution = CosimExecution.from_step_size(step_size=int(H * NANOSECONDS))
    index = {"plant": execution.add_local_slave(CosimLocalSlave(fmu_path=str(PLANT_FMU), instance_name="plant")),
             "controller": execution.add_local_slave(CosimLocalSlave(fmu_path=str(CONTROLLER_FMU),
                                                                     instance_name="controller"))}
    for source, output, sink, input_ in WIRES:
        # A C status: 0 is success.
        assert execution.connect_real_variables(index[source], refs[source][output], index[sink], refs[sink][input_]) == 0
    assert execution.real_initial_value(index["controller"], refs["controller"]["rate_cmd"], STEP)
    assert execution.integer_initial_value(index["controller"], refs["controller"]["law"], LAWS[law])
    series = CosimObserver.create_time_series()
    execution.add_observer(series)
    series.start_time_series(index["plant"], refs["plant"]["omega"], CosimVariableType.REAL)
    assert execution.simulate_until(int(DURATION * NANOSECONDS))
    _, _, omega = series.time_series_real_samples(index["plant"], refs["plant"]["omega"], from_step=1,
                                                  sample_count=STEPS)
    return np.array(omega)


def libcosim_ssp_run(package):
    """omega after each communication step of the package as libcosim loads it, nothing else
    given but the command on the controller's rate_cmd."""
    execution = CosimExecution.from_ssp_file(ssp_path=str(package), step_size=int(H * NANOSECONDS))
    plant, controller = (execution.slave_index_from_instance_name(n) for n in ("plant", "controller"))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(controller)}
    omega_ref = next(v.reference for v in execution.slave_variables(plant) if v.name == b"omega")
    assert execution.real_initial_value(controller, refs["rate_cmd"], STEP)
    series = CosimObserver.create_time_series()
    execution.add_observer(series)
    series.start_time_series(plant, omega_ref, CosimVariableType.REAL)
    assert execution.simulate_until(int(DURATION * NANOSECONDS))
    return np.array(series.time_series_real_samples(plant, omega_ref, from_step=1, sample_count=STEPS)[2])


def ecos_steps(sim):
    """omega after each of the 2000 communication steps of an initialised Ecos simulation."""
    omega = []
    for _ in range(STEPS):
        sim.step()
        omega.append(sim.get_real("plant::omega"))
    return np.array(omega)


def ecos_ssp_run(package):
    """The same in Ecos, which applies the package's parameter set only when init names it."""
    with EcosSimulation(ssp_path=str(package), step_size=H) as sim:
        sim.init(parameter_set="parameters")
        sim.set_real("controller::rate_cmd", STEP)
        return ecos_steps(sim)


def ecos_run(law, fmus=(PLANT_FMU, CONTROLLER_FMU)):
    """omega after each of the 2000 communication steps, the law given in Ecos's parameter set;
    `fmus` the plant's and the controller's (the FMI 2.0 ones unless given)."""
    structure = EcosSimulationStructure()
    structure.add_model("plant", str(fmus[0]))
    structure.add_model("controller", str(fmus[1]))
    for source, output, sink, input_ in WIRES:
        structure.make_real_connection(f"{source}::{output}", f"{sink}::{input_}")
    structure.add_parameter_set("step", {"controller::law": LAWS[law], "controller::rate_cmd": STEP})
    with EcosSimulation(structure=structure, step_size=H) as sim:
        sim.init(parameter_set="step")
        assert sim.get_integer("controller::law") == LAWS[law]
        return ecos_steps(sim)


def step_metrics(omega):
    """Rise time 10-90 % (s) and overshoot (%) of a response sampled every H, against the
    command, as `gimbal simulate` measures them."""
    t = np.arange(len(omega)) * H
    rise = t[np.argmax(omega >= 0.9 * STEP)] - t[np.argmax(omega >= 0.1 * STEP)]
    return rise, max(0.0, 100 * (omega.max() - STEP) / STEP)


@pytest.fixture(scope="module")
def controller(controller_fmu, tmp_path_factory):
    from fmpy import extract, read_model_description

    return read_model_description(controller_fmu), extract(controller_fmu, unzipdir=str(tmp_path_factory.mktemp("c")))


@pytest.mark.parametrize("law", LAWS)
def test_libcosim_and_ecos_run_every_law_as_a_jacobi_master_predicts(plant_md, plant_dir, controller, law, tmp_path):
    jacobi = fmpy_loop(plant_md, plant_dir, controller, law, jacobi=True)[1:]
    in_libcosim = libcosim_run(plant_md, controller[0], law)
    in_ecos = ecos_run(law)
    # The same FMUs, the same order of calls: the same numbers, in all three engines.
    assert np.max(np.abs(in_libcosim - jacobi)) < 1e-9, np.max(np.abs(in_libcosim - jacobi))
    assert np.max(np.abs(in_ecos - jacobi)) < 1e-9, np.max(np.abs(in_ecos - jacobi))
    # The project's own master in Jacobi order predicts them, series and step metrics.
    _, predicted = rust_master(law, tmp_path, "--master", "jacobi")
    assert np.max(np.abs(predicted[1:] - jacobi)) < 1e-9
    report = json.loads(subprocess.run([str(GIMBAL), "simulate", "--law", law, "--master", "jacobi", "--json"],
                                       check=True, capture_output=True, text=True, cwd=ROOT).stdout)
    rise, overshoot = step_metrics(np.concatenate([[0.0], in_libcosim]))
    assert abs(rise - report["rise_time_s"]) < 1e-9, (rise, report)
    assert abs(overshoot - report["overshoot_percent"]) < 1e-9, (overshoot, report)
    # Gauss-Seidel gives the plant each command one step earlier; aligned on that step the two
    # orders differ by what one step of delay does to the loop (README, "Masters").
    _, seidel = rust_master(law, tmp_path)
    assert 0 < np.max(np.abs(seidel[1:] - jacobi))
    assert np.max(np.abs(seidel[:-1] - jacobi)) < 0.02 * STEP, np.max(np.abs(seidel[:-1] - jacobi))


@pytest.mark.parametrize("law", LAWS)
def test_the_ssp_package_runs_its_bound_law_in_libcosim_and_ecos(plant_md, plant_dir, controller, law, tmp_path):
    package = tmp_path / f"{law}.ssp"
    subprocess.run([str(GIMBAL), "ssp", "--law", law, "-o", str(package)], check=True, cwd=ROOT, capture_output=True)
    jacobi = fmpy_loop(plant_md, plant_dir, controller, law, jacobi=True)[1:]
    for engine, omega in [("libcosim", libcosim_ssp_run(package)), ("Ecos", ecos_ssp_run(package))]:
        assert np.max(np.abs(omega - jacobi)) < 1e-9, (engine, np.max(np.abs(omega - jacobi)))
    if law != "classical":
        # Not the default law's response: the binding was applied.
        classical = fmpy_loop(plant_md, plant_dir, controller, "classical", jacobi=True)[1:]
        assert np.max(np.abs(jacobi - classical)) > 0.01


@pytest.mark.parametrize("law", LAWS)
def test_ecos_runs_the_fmi3_variants_as_the_fmi2_ones(law):
    """Ecos loads the FMI 3.0 co-simulation FMUs (its FMI 3 importer: fmi3InstantiateCoSimulation,
    fmi3EnterInitializationMode, fmi3DoStep) and closes the loop on them: the FMI 2.0 rates to
    the bit, for every law."""
    fmi3 = ecos_run(law, (PLANT_FMU3, CONTROLLER_FMU3))
    fmi2 = ecos_run(law)
    assert np.ptp(fmi2) > 0.5 * STEP
    np.testing.assert_array_equal(fmi3, fmi2)


def test_libcosim_has_no_fmi3_it_crashes_on_an_fmi3_fmu():
    """What the masters table says of libcosim: adding an FMI 3.0 FMU kills the process
    (libcosimpy 0.0.6 loads FMUs as FMI 2.0 only). Run apart, so the crash is measured, not
    suffered; should a libcosimpy learn FMI 3.0, this fails and the table must change."""
    script = ("from libcosimpy.CosimExecution import CosimExecution\n"
              "from libcosimpy.CosimSlave import CosimLocalSlave\n"
              "execution = CosimExecution.from_step_size(step_size=1000000)\n"
              f"slave = CosimLocalSlave(fmu_path={str(PLANT_FMU3)!r}, instance_name='plant')\n"
              "print('added', execution.add_local_slave(slave), flush=True)\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert run.returncode != 0 and "added" not in run.stdout, (run.returncode, run.stdout[-500:])

"""A master that misbehaves: every illegal call or bad argument must give an error status and a
logged message naming the offending value, never a crash."""

import ctypes
import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CoSimulation, fmi2Error, fmi2ModelExchange

FMI2_ERROR = fmi2Error


def error_of(call):
    """Run `call`; return the status of the FMICallException it must raise."""
    with pytest.raises(FMICallException) as info:
        call()
    return info.value.status


def test_do_step_before_initialisation(master):
    m = master()
    m.instantiate()
    assert error_of(lambda: m.slave.doStep(0.0, 1e-3)) == FMI2_ERROR
    assert "fmi2DoStep" in m.last_error() and "illegal call" in m.last_error()
    assert "Instantiated" in m.last_error()


def test_get_before_initialisation_mode_is_illegal(master):
    m = master()
    m.instantiate()
    assert error_of(lambda: m.slave.getReal([m.vr["theta"]])) == FMI2_ERROR


def test_unknown_value_reference(master):
    m = master().initialize()
    assert error_of(lambda: m.slave.getReal([9999])) == FMI2_ERROR
    assert "unknown value reference 9999" in m.last_error()


def test_value_of_the_wrong_type(master):
    m = master().initialize()
    assert error_of(lambda: m.slave.getInteger([m.vr["theta"]])) == FMI2_ERROR
    assert "theta" in m.last_error() and "Real" in m.last_error()
    m2 = master("second").initialize()
    assert error_of(lambda: m2.slave.getString([m2.vr["u_cmd"]])) == FMI2_ERROR


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input(master, bad):
    m = master().initialize()
    assert error_of(lambda: m.slave.setReal([m.vr["u_cmd"]], [bad])) == FMI2_ERROR
    assert "u_cmd" in m.last_error() and "not a finite number" in m.last_error()


@pytest.mark.parametrize("step", [0.0, -1e-3, math.nan, math.inf])
def test_non_positive_or_non_finite_step(master, step):
    m = master().initialize()
    assert error_of(lambda: m.slave.doStep(0.0, step)) == FMI2_ERROR
    assert "communicationStepSize" in m.last_error()


def test_communication_point_other_than_the_instance_time(master):
    m = master().initialize()
    m.step(1e-3)
    assert error_of(lambda: m.slave.doStep(0.5, 1e-3)) == FMI2_ERROR
    assert "0.5" in m.last_error() and "0.001" in m.last_error()


def test_parameters_are_fixed_after_initialisation_and_outputs_never_settable(master):
    m = master().initialize()
    assert error_of(lambda: m.slave.setReal([m.vr["load.inertia"]], [1.0])) == FMI2_ERROR
    assert "load.inertia" in m.last_error()
    m2 = master("second").initialize()
    assert error_of(lambda: m2.slave.setReal([m2.vr["omega"]], [1.0])) == FMI2_ERROR
    assert "omega" in m2.last_error()


def test_out_of_bounds_and_invalid_parameters_are_named(master):
    m = master()
    m.instantiate()
    assert error_of(lambda: m.slave.setReal([m.vr["motor.resistance"]], [-5.1])) == FMI2_ERROR
    assert "motor.resistance" in m.last_error() and "-5.1" in m.last_error()
    m2 = master("second")
    m2.instantiate()
    m2.slave.setupExperiment(startTime=0.0)
    m2.slave.enterInitializationMode()
    m2.set("load.inertia", 0.0)  # inside [0, inf) but physically invalid
    assert error_of(m2.slave.exitInitializationMode) == FMI2_ERROR
    assert "load.inertia" in m2.last_error() and "> 0" in m2.last_error()


def test_error_state_allows_reset_and_a_clean_rerun(master):
    m = master().initialize()
    error_of(lambda: m.slave.getReal([9999]))
    assert error_of(lambda: m.slave.doStep(0.0, 1e-3)) == FMI2_ERROR  # in the error state now
    m.slave.reset()
    m.slave.setupExperiment(startTime=0.0)
    m.slave.enterInitializationMode()
    m.slave.exitInitializationMode()
    m.time = 0.0
    m.set("u_cmd", 1.5)
    m.step(0.1)
    assert m.get("omega") > 0.0


def test_unknown_log_category(master):
    m = master()
    m.instantiate()
    assert error_of(lambda: m.slave.setDebugLogging(True, ["logNoSuchThing"])) == FMI2_ERROR
    assert "logNoSuchThing" in m.last_error()


def test_logger_is_called_only_for_enabled_categories(master, plant_md):
    cats = [c.name if hasattr(c, "name") else c for c in plant_md.logCategories]
    assert {"logStatusError", "logCalls"} <= set(cats)
    m = master()
    m.instantiate(logging_on=False)
    error_of(lambda: m.slave.getReal([m.vr["theta"]]))
    assert m.messages == []
    m.slave.reset()
    m.slave.setDebugLogging(True, ["logStatusError"])
    error_of(lambda: m.slave.doStep(0.0, 1e-3))
    assert [c for _, c, _ in m.messages] == ["logStatusError"]
    m.slave.reset()
    m.slave.setDebugLogging(True, ["logCalls"])
    m.messages.clear()
    m.slave.setupExperiment(startTime=0.0)
    assert m.messages and all(c == "logCalls" for _, c, _ in m.messages)
    assert "fmi2SetupExperiment" in m.messages[0][2]


def test_logger_receives_the_component_environment(plant_md, plant_dir):
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackLoggerTYPE
    seen = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, *rest: seen.append(env))
    callbacks.componentEnvironment = ctypes.c_void_p(0xC0FFEE)
    slave = FMU2Slave(guid=plant_md.guid, unzipDirectory=plant_dir,
                      modelIdentifier="GimbalAzimuthPlant", instanceName="env")
    slave.instantiate(callbacks=callbacks, loggingOn=True)
    with pytest.raises(FMICallException):
        slave.getReal([9999])
    slave.freeInstance()
    assert seen and all(env == 0xC0FFEE for env in seen)


def raw_instantiate(plant_md, plant_dir, guid=None, kind=fmi2CoSimulation, callbacks=None,
                    name=b"raw"):
    from fmpy.fmi2 import FMU2Slave
    slave = FMU2Slave(guid=plant_md.guid, unzipDirectory=plant_dir,
                      modelIdentifier="GimbalAzimuthPlant", instanceName="raw")
    if callbacks is None:
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(lambda *a: None)
    component = slave.fmi2Instantiate(name, kind, (guid or plant_md.guid).encode(), b"",
                                      ctypes.byref(callbacks), 0, 1)
    if component:
        slave.fmi2FreeInstance(component)
    slave.freeLibrary()
    return component


def test_guid_mismatch_unknown_type_missing_logger_and_name_give_null(plant_md, plant_dir):
    assert raw_instantiate(plant_md, plant_dir) is not None
    assert raw_instantiate(plant_md, plant_dir, guid="{not-this-fmu}") is None
    assert raw_instantiate(plant_md, plant_dir, kind=fmi2ModelExchange) is not None, "both interfaces"
    assert raw_instantiate(plant_md, plant_dir, kind=7) is None
    assert raw_instantiate(plant_md, plant_dir, callbacks=fmi2CallbackFunctions()) is None
    assert raw_instantiate(plant_md, plant_dir, name=b"") is None


def test_corrupted_truncated_and_foreign_serialized_states_are_refused(master):
    m = master().initialize()
    m.set("u_cmd", 1.0)
    m.step(0.2)
    state = m.slave.getFMUstate()
    good = m.slave.serializeFMUstate(state)
    m.slave.freeFMUstate(state)
    flipped = bytearray(good)
    flipped[len(flipped) // 2] ^= 0xFF
    for bad, why in [(bytes(flipped), "corrupted"), (bytes(good[:-5]), "truncated"),
                     (b"not a state at all", "not a serialized")]:
        m2 = master("restore").initialize()
        assert error_of(lambda: m2.slave.deSerializeFMUstate(bad)) == FMI2_ERROR
        assert why in m2.last_error(), m2.last_error()
    m3 = master("ok").initialize()
    restored = m3.slave.deSerializeFMUstate(good)
    m3.slave.setFMUstate(restored)
    m3.slave.freeFMUstate(restored)
    assert m3.get("omega") == m.get("omega")

"""Every get and set of every variable of both FMUs, in every state a synchronous co-simulation
slave can be in, as an industrial master makes them (libcosim's observer reads every variable,
Ecos sets every start value): the FMI 2.0 tables decide which calls are legal (section 4.2.4);
a legal call returns fmi2OK, an illegal one fmi2Error with a message naming the call or the
variable, and none returns fmi2Fatal."""

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error

from conftest import Master

STATES = ["instantiated", "initialization_mode", "step_complete", "terminated", "error"]
FMI2_OK = 0


def brought_to(md, unzip_dir, state):
    """A fresh instance in `state`."""
    m = Master(md, unzip_dir, f"every-call-{state}")
    m.instantiate()
    if state == "instantiated":
        return m
    m.slave.setupExperiment(startTime=0.0)
    m.slave.enterInitializationMode()
    if state == "initialization_mode":
        return m
    m.slave.exitInitializationMode()
    m.step(1e-3)
    if state == "terminated":
        m.slave.terminate()
    elif state == "error":
        with pytest.raises(FMICallException):
            m.slave.getReal([len(md.modelVariables) + 1000])
    return m


def status_of(call):
    try:
        call()
    except FMICallException as e:
        return e.status
    return FMI2_OK


def getter(m, var):
    vr = [var.valueReference]
    return {"Real": lambda: m.slave.getReal(vr), "Integer": lambda: m.slave.getInteger(vr),
            "Enumeration": lambda: m.slave.getInteger(vr), "Boolean": lambda: m.slave.getBoolean(vr)}[var.type]


def setter(m, var):
    """Sets the variable to its start value (0 or false when it has none)."""
    vr, start = [var.valueReference], var.start
    if var.type == "Real":
        return lambda: m.slave.setReal(vr, [float(start) if start is not None else 0.0])
    if var.type in ("Integer", "Enumeration"):
        return lambda: m.slave.setInteger(vr, [int(start) if start is not None else 1])
    return lambda: m.slave.setBoolean(vr, [start in ("true", "1", True)])


def get_allowed(state):
    return state != "instantiated"


def set_allowed(state, var):
    if state in ("instantiated", "initialization_mode"):
        return var.causality in ("parameter", "input") and var.variability != "constant"
    if state == "step_complete":
        return var.causality == "input" or (var.causality == "parameter" and var.variability == "tunable")
    return False


@pytest.fixture(scope="module", params=["plant", "controller"])
def fmu(request, plant_fmu, controller_fmu, tmp_path_factory):
    path = plant_fmu if request.param == "plant" else controller_fmu
    md = read_model_description(path)
    return md, extract(path, unzipdir=str(tmp_path_factory.mktemp(request.param)))


@pytest.mark.parametrize("state", STATES)
@pytest.mark.parametrize("operation", ["get", "set"])
def test_every_variable_in_every_state(fmu, state, operation):
    md, unzip_dir = fmu
    m = brought_to(md, unzip_dir, state)
    wrong = []
    try:
        for var in md.modelVariables:
            allowed = get_allowed(state) if operation == "get" else set_allowed(state, var)
            call = getter(m, var) if operation == "get" else setter(m, var)
            status = status_of(call)
            message = m.last_error()
            if status != (FMI2_OK if allowed else fmi2Error):
                wrong.append(f"{operation} {var.name} ({var.type}, {var.causality}) in {state}: status {status}, "
                             f"expected {'OK' if allowed else 'a refusal'}; last message {message!r}")
            elif not allowed and var.name not in message and "illegal call" not in message:
                wrong.append(f"{operation} {var.name} in {state} refused without naming it: {message!r}")
            if status != FMI2_OK:
                m.free()
                m = brought_to(md, unzip_dir, state)
    finally:
        m.free()
    assert not wrong, "\n".join(wrong)


def test_the_states_are_the_ones_named(fmu):
    """Guards the test above: a step is refused outside StepComplete and allowed in it."""
    md, unzip_dir = fmu
    for state in STATES:
        m = brought_to(md, unzip_dir, state)
        status = status_of(lambda: m.slave.doStep(m.time, 1e-3))
        m.free()
        assert (status == FMI2_OK) == (state == "step_complete"), (state, status)


#: Every function of fmi2Functions.h (FMI 2.0.4): the common ones, co-simulation's, model exchange's.
FMI2_FUNCTIONS = [
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
    "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
    "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
    "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
    "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
    "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
]


@pytest.mark.parametrize("function", FMI2_FUNCTIONS[34:])
def test_every_function_of_the_header_is_there_and_model_exchange_is_refused_in_co_simulation(fmu, function):
    """All 44 functions are exported (a master may look them all up); a Model Exchange one, on
    a co-simulation instance, returns fmi2Error with a message that says why, and the instance
    can still be freed."""
    md, unzip_dir = fmu
    m = Master(md, unzip_dir, f"me-{function}")
    assert len(FMI2_FUNCTIONS) == 44 and all(hasattr(m.slave.dll, f) for f in FMI2_FUNCTIONS)
    m.instantiate()
    m.slave.setupExperiment(startTime=0.0)
    m.slave.enterInitializationMode()
    m.slave.exitInitializationMode()
    status = call_model_exchange(m.slave.dll, m.slave.component, function, 0)
    assert status == fmi2Error, (function, status)
    assert function in m.last_error() and "is a Model Exchange function" in m.last_error(), m.messages
    m.free()


def call_model_exchange(dll, component, function, n):
    """Call Model Exchange function `function` through ctypes with vectors of `n` elements."""
    import ctypes
    from fmpy.fmi2 import fmi2EventInfo
    vector = (ctypes.c_double * max(n, 1))()
    enter, stop = ctypes.c_int(), ctypes.c_int()
    arguments = {
        "fmi2NewDiscreteStates": [ctypes.byref(fmi2EventInfo())],
        "fmi2CompletedIntegratorStep": [0, ctypes.byref(enter), ctypes.byref(stop)],
        "fmi2SetTime": [ctypes.c_double(0.0)],
        "fmi2EnterEventMode": [],
        "fmi2EnterContinuousTimeMode": [],
    }.get(function, [vector, ctypes.c_size_t(n)])
    return getattr(dll, function)(ctypes.c_void_p(component), *arguments)


#: Where each Model Exchange function is legal (FMI 2.0 section 3.2.3), of the states below.
ME_STATES = ["instantiated", "initialization_mode", "event_mode", "continuous_time_mode", "terminated"]
ME_LEGAL = {
    "fmi2EnterEventMode": {"event_mode", "continuous_time_mode"},
    "fmi2NewDiscreteStates": {"event_mode"},
    "fmi2EnterContinuousTimeMode": {"event_mode"},
    "fmi2CompletedIntegratorStep": {"continuous_time_mode"},
    "fmi2SetTime": {"event_mode", "continuous_time_mode"},
    "fmi2SetContinuousStates": {"continuous_time_mode"},
    "fmi2GetDerivatives": {"event_mode", "continuous_time_mode", "terminated"},
    "fmi2GetEventIndicators": {"initialization_mode", "event_mode", "continuous_time_mode", "terminated"},
    "fmi2GetContinuousStates": {"initialization_mode", "event_mode", "continuous_time_mode", "terminated"},
    "fmi2GetNominalsOfContinuousStates": {"instantiated", "event_mode", "continuous_time_mode", "terminated"},
}


def me_instance(md, unzip_dir, state, name):
    """A fresh Model Exchange instance of the FMU in `state`, and its log."""
    from fmpy.fmi2 import FMU2Model, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    messages = []
    model = FMU2Model(guid=md.guid, unzipDirectory=unzip_dir,
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName=name)
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append(msg.decode()))
    model._keep_callbacks = callbacks
    model.instantiate(callbacks=callbacks, loggingOn=True)
    steps = ["initialization_mode", "event_mode", "continuous_time_mode"]
    if state != "instantiated":
        model.setupExperiment(startTime=0.0)
        model.enterInitializationMode()
    if state in steps[1:] or state == "terminated":
        model.exitInitializationMode()
        model.newDiscreteStates()
    if state == "continuous_time_mode":
        model.enterContinuousTimeMode()
    if state == "terminated":
        model.terminate()
    return model, messages


@pytest.mark.parametrize("state", ME_STATES)
def test_every_model_exchange_function_in_every_state(fmu, state):
    """Each Model Exchange function, on a Model Exchange instance, returns fmi2OK where the
    standard's table allows it and fmi2Error with a logged reason where it does not; none is
    fatal. The vectors have the modelDescription's sizes."""
    md, unzip_dir = fmu
    sizes = {"fmi2GetEventIndicators": md.numberOfEventIndicators}
    wrong = []
    for function, legal in ME_LEGAL.items():
        model, messages = me_instance(md, unzip_dir, state, f"me-{state}-{function}")
        n = sizes.get(function, md.numberOfContinuousStates)
        status = call_model_exchange(model.dll, model.component, function, n)
        expected = FMI2_OK if state in legal else fmi2Error
        if status != expected:
            wrong.append(f"{function} in {state}: status {status}, expected {expected}; log {messages[-1:]}")
        elif status != FMI2_OK and not any(function in m for m in messages):
            wrong.append(f"{function} in {state} refused without a reason naming it: {messages}")
        model.freeInstance()
    assert not wrong, "\n".join(wrong)


def test_model_exchange_vectors_of_another_size_are_refused_by_name(fmu):
    """A vector of the wrong length is refused with the FMU's own count, not read past."""
    md, unzip_dir = fmu
    model, messages = me_instance(md, unzip_dir, "continuous_time_mode", "me-sizes")
    for function in ["fmi2GetDerivatives", "fmi2GetContinuousStates", "fmi2SetContinuousStates",
                     "fmi2GetNominalsOfContinuousStates", "fmi2GetEventIndicators"]:
        n = (md.numberOfEventIndicators if function == "fmi2GetEventIndicators" else md.numberOfContinuousStates)
        status = call_model_exchange(model.dll, model.component, function, n + 1)
        assert status == fmi2Error, function
        assert "this FMU has" in messages[-1], messages[-1]
        model.freeInstance()
        model, messages = me_instance(md, unzip_dir, "continuous_time_mode", "me-sizes")
    model.freeInstance()

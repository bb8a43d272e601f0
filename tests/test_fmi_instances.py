"""Instances, states and memory: snapshots restore bit-identically, instances in one process
and in parallel threads are independent, and instantiate/free cycles do not leak."""

import ctypes
import threading

import numpy as np
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CoSimulation

OUTPUTS = ["theta", "omega", "omega_meas", "current", "friction_torque"]
STICK_SLIP = {"compliance.enabled": True, "motor.inductance": 6.197e-3}


def command(t):
    """A command that breaks away, reverses and sticks: exercises every friction mode."""
    return 0.6 * np.sin(2 * np.pi * 0.7 * t) + 0.1


def run(m, t_end, h=1e-3):
    rows = []
    while m.time < t_end - 1e-12:
        m.set("u_cmd", command(m.time))
        m.step(h)
        rows.append(m.get(*OUTPUTS))
    return np.array(rows)


def test_restoring_a_state_reruns_bit_identically(master):
    # The measurement delay's history is part of the state too.
    m = master().initialize({**STICK_SLIP, "extension.delay": 2e-3, "extension.mode_enabled": True})
    run(m, 1.0)
    state = m.slave.getFMUstate()
    t_saved = m.time
    first = run(m, 2.0)
    m.slave.setFMUstate(state)
    m.time = t_saved
    second = run(m, 2.0)
    assert np.array_equal(first, second)
    serialized = m.slave.serializeFMUstate(state)
    m.slave.freeFMUstate(state)
    other = master("other").initialize()  # default parameters: the state brings its own
    restored = other.slave.deSerializeFMUstate(serialized)
    other.slave.setFMUstate(restored)
    other.slave.freeFMUstate(restored)
    other.time = t_saved
    third = run(other, 2.0)
    assert np.array_equal(first, third)


def test_reset_returns_to_the_start(master):
    m = master().initialize(STICK_SLIP)
    first = run(m, 0.5)
    m.slave.reset()
    m.slave.setupExperiment(startTime=0.0)
    m.slave.enterInitializationMode()
    for name, value in STICK_SLIP.items():
        m.set(name, value)
    m.slave.exitInitializationMode()
    m.time = 0.0
    assert np.array_equal(first, run(m, 0.5))


def test_start_values_and_inputs_before_setup_experiment(master):
    """fmi-sim sets start values and inputs right after instantiation."""
    m = master()
    m.instantiate()
    m.set("friction.static", 0.0)
    m.set("friction.coulomb", 0.0)
    m.set("u_cmd", 0.2)
    m.slave.setupExperiment(startTime=0.0)
    m.slave.enterInitializationMode()
    m.slave.exitInitializationMode()
    m.step(0.01)
    assert m.get("omega") > 0.0  # no friction: moves at once


def test_variable_communication_steps_match_uniform_ones(master):
    a = master("uniform").initialize(STICK_SLIP)
    b = master("variable").initialize(STICK_SLIP)
    a.set("u_cmd", 0.5)
    b.set("u_cmd", 0.5)
    for _ in range(100):
        a.step(1e-3)
    for h in [1e-4, 3e-3, 6.99e-2, 2.7e-2]:
        b.step(h)
    assert abs(a.time - b.time) < 1e-12
    assert np.allclose(a.get(*OUTPUTS), b.get(*OUTPUTS), rtol=1e-9, atol=1e-12)


def test_two_instances_in_one_process_are_independent(master):
    alone = run(master("alone").initialize(STICK_SLIP), 1.0)
    a = master("a").initialize(STICK_SLIP)
    b = master("b").initialize({"load.inertia": 2.0})
    rows = []
    while a.time < 1.0 - 1e-12:
        a.set("u_cmd", command(a.time))
        b.set("u_cmd", -1.0)
        a.step(1e-3)
        b.step(1e-3)
        rows.append(a.get(*OUTPUTS))
    assert np.array_equal(alone, np.array(rows))
    assert b.get("omega") < 0.0


def test_instances_in_parallel_threads_are_independent(master):
    reference = run(master("reference").initialize(STICK_SLIP), 1.0)
    masters = [master(f"thread{k}").initialize(STICK_SLIP) for k in range(4)]
    results = [None] * len(masters)

    def work(k):
        results[k] = run(masters[k], 1.0)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(len(masters))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert np.array_equal(reference, r)


def test_a_state_saved_before_initialisation_restores_the_parameters(master):
    """FMI 2.0 allows fmi2GetFMUstate and fmi2SetFMUstate in the Instantiated state too."""
    m = master()
    m.instantiate()
    m.set("load.inertia", 2.0)
    state = m.slave.getFMUstate()
    m.set("load.inertia", 3.0)
    m.slave.setFMUstate(state)
    m.slave.freeFMUstate(state)
    m.slave.setupExperiment(startTime=0.0)
    m.slave.enterInitializationMode()
    m.slave.exitInitializationMode()
    assert m.get("load.inertia") == 2.0


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_instantiate_free_cycles_do_not_grow_memory(plant_md, plant_dir):
    slave = FMU2Slave(guid=plant_md.guid, unzipDirectory=plant_dir,
                      modelIdentifier="GimbalAzimuthPlant", instanceName="cycle")
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda *a: None)
    guid = plant_md.guid.encode()
    state = ctypes.c_void_p()
    vr = (ctypes.c_uint * 1)(plant_md.modelVariables[0].valueReference)
    value = (ctypes.c_double * 1)(0.3)

    def cycle():
        c = slave.fmi2Instantiate(b"cycle", fmi2CoSimulation, guid, b"", ctypes.byref(callbacks), 0, 0)
        assert c
        slave.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
        slave.fmi2EnterInitializationMode(c)
        slave.fmi2ExitInitializationMode(c)
        slave.fmi2SetReal(c, vr, 1, value)
        slave.fmi2DoStep(c, 0.0, 1e-3, 1)
        state.value = None  # a new snapshot every cycle
        slave.fmi2GetFMUstate(c, ctypes.byref(state))
        slave.fmi2FreeFMUstate(c, ctypes.byref(state))
        slave.fmi2FreeInstance(c)

    for _ in range(200):  # warm up allocator pools
        cycle()
    before = rss_bytes()
    for _ in range(1000):
        cycle()
    growth = rss_bytes() - before
    slave.freeLibrary()
    # An instance with its solver matrices is about 3 kB: a leak would add about 3 MB.
    assert growth < 256 * 1024, f"memory grew by {growth} bytes over 1000 cycles"

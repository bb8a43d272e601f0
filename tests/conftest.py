"""Shared fixtures for the fmpy-driven tests: the packaged FMU and a small master around
fmpy's FMU2Slave that records every log message and looks variables up by name."""

import pathlib
import subprocess

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLANT_FMU = ROOT / "build" / "fmus" / "GimbalAzimuthPlant.fmu"
CONTROLLER_FMU = ROOT / "build" / "fmus" / "GimbalRateController.fmu"
#: The FMI 3.0 variants, packaged beside the FMI 2.0 ones from the same library.
PLANT_FMU3 = ROOT / "build" / "fmus" / "fmi3" / "GimbalAzimuthPlant.fmu"
CONTROLLER_FMU3 = ROOT / "build" / "fmus" / "fmi3" / "GimbalRateController.fmu"


def ensure_fmus():
    """Build the packaged FMUs with scripts/build when they are missing."""
    if not (PLANT_FMU.is_file() and PLANT_FMU3.is_file()):
        subprocess.run(["bash", str(ROOT / "scripts" / "build")], check=True)


@pytest.fixture(scope="session")
def plant_fmu():
    """Path of the packaged plant FMU, built by scripts/build when it is missing."""
    ensure_fmus()
    return str(PLANT_FMU)


@pytest.fixture(scope="session")
def controller_fmu(plant_fmu):
    """Path of the packaged controller FMU (built with the plant's)."""
    return str(CONTROLLER_FMU)


@pytest.fixture(scope="session")
def plant_md(plant_fmu):
    return read_model_description(plant_fmu)


@pytest.fixture(scope="session")
def plant_dir(plant_fmu, tmp_path_factory):
    return extract(plant_fmu, unzipdir=str(tmp_path_factory.mktemp("plant")))


class Master:
    """An FMU2Slave with name-based access and a log of (status, category, message)."""

    def __init__(self, md, unzip_dir, name="plant"):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages = []
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzip_dir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.time = 0.0
        self.freed = False

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def instantiate(self, logging_on=True):
        self.slave.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def initialize(self, start_values=None, logging_on=True):
        self.instantiate(logging_on)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for name, value in (start_values or {}).items():
            self.set(name, value)
        self.slave.exitInitializationMode()
        self.time = 0.0
        return self

    def set(self, name, value):
        vr = [self.vr[name]]
        if isinstance(value, bool):
            self.slave.setBoolean(vr, [value])
        elif isinstance(value, int):
            self.slave.setInteger(vr, [value])
        else:
            self.slave.setReal(vr, [float(value)])

    def get(self, *names):
        values = self.slave.getReal([self.vr[n] for n in names])
        return values[0] if len(names) == 1 else values

    def step(self, h):
        self.slave.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def last_error(self):
        return self.messages[-1][2] if self.messages else ""

    def free(self):
        self.freed = True
        self.slave.freeInstance()


@pytest.fixture
def master(plant_md, plant_dir):
    """A fresh master per test (freed afterwards)."""
    masters = []

    def make(name="plant"):
        m = Master(plant_md, plant_dir, name)
        masters.append(m)
        return m

    yield make
    for m in masters:
        if not m.freed and getattr(m.slave, "component", None) is not None:
            m.free()

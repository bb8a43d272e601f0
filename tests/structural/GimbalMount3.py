"""The structural mount of GimbalMount.py rebuilt with another exporter of another version
(pythonfmu3, FMI 3.0 co-simulation): the same physics (torsional_mount.py), the same variables,
and the independent variable `time` FMI 3.0 asks for."""

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64
from torsional_mount import ANGLE, PARAMETERS, RATE, TAU, TorsionalMount


class GimbalMount3(Fmi3Slave, TorsionalMount):
    author = "gimbal-fmi tests"
    description = "Torsional mount of a gimbal's base: inertia, stiffness and damping to the ground"

    def __init__(self, **kwargs):
        Fmi3Slave.__init__(self, **kwargs)
        TorsionalMount.__init__(self)
        self.time = 0.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        for name, doc in PARAMETERS:
            self.register_variable(Float64(name, causality=Fmi3Causality.parameter,
                                           variability=Fmi3Variability.fixed, description=doc))
        self.register_variable(Float64("tau", causality=Fmi3Causality.input, description=TAU))
        self.register_variable(Float64("rate", causality=Fmi3Causality.output, description=RATE))
        self.register_variable(Float64("angle", causality=Fmi3Causality.output, description=ANGLE))

    def do_step(self, current_time, step_size):
        self.advance(step_size)
        self.time = current_time + step_size
        return True

"""A structural model from another exporter (pythonfmu, FMI 2.0): the gimbal's base on a
torsional mount, turned by the drive's reaction torque (the physics in torsional_mount.py,
shared with the FMI 3.0 build of GimbalMount3.py)."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from torsional_mount import ANGLE, PARAMETERS, RATE, TAU, TorsionalMount


class GimbalMount(Fmi2Slave, TorsionalMount):
    author = "gimbal-fmi tests"
    description = "Torsional mount of a gimbal's base: inertia, stiffness and damping to the ground"

    def __init__(self, **kwargs):
        Fmi2Slave.__init__(self, **kwargs)
        TorsionalMount.__init__(self)
        for name, doc in PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=doc))
        self.register_variable(Real("tau", causality=Fmi2Causality.input, description=TAU))
        self.register_variable(Real("rate", causality=Fmi2Causality.output, description=RATE))
        self.register_variable(Real("angle", causality=Fmi2Causality.output, description=ANGLE))

    def do_step(self, current_time, step_size):
        self.advance(step_size)
        return True

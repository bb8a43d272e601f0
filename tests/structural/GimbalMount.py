"""A structural model from another exporter (pythonfmu): the gimbal's base on a torsional mount,
an inertia held to the ground by a spring and a damper, turned by the drive's reaction torque.

    J θ'' = tau − k θ − c θ'

integrated exactly over each communication step with `tau` held (the matrix exponential of the
augmented system), so the coupling, not this model, sets the accuracy of a coupled run."""

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from scipy.linalg import expm


class GimbalMount(Fmi2Slave):
    author = "gimbal-fmi tests"
    description = "Torsional mount of a gimbal's base: inertia, stiffness and damping to the ground"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.inertia = 1.3
        self.stiffness = 0.0
        self.damping = 0.0
        self.tau = 0.0
        self.angle = 0.0
        self.rate = 0.0
        self._cached = (None, None)
        params = [("inertia", "Inertia of the base about the azimuth axis (kg.m2)"),
                  ("stiffness", "Torsional stiffness of the mount to the ground (N.m/rad)"),
                  ("damping", "Torsional damping of the mount (N.m.s/rad)")]
        for name, doc in params:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=doc))
        self.register_variable(Real("tau", causality=Fmi2Causality.input,
                                    description="Torque on the base, the drive's reaction (N.m)"))
        self.register_variable(Real("rate", causality=Fmi2Causality.output,
                                    description="Inertial rate of the base (rad/s)"))
        self.register_variable(Real("angle", causality=Fmi2Causality.output,
                                    description="Angle of the base from its rest position (rad)"))

    def _propagator(self, dt):
        key, value = self._cached
        if key != dt:
            aug = np.zeros((3, 3))
            aug[0, 1] = 1.0
            aug[1, 0] = -self.stiffness / self.inertia
            aug[1, 1] = -self.damping / self.inertia
            aug[1, 2] = 1.0 / self.inertia
            value = expm(aug * dt)
            self._cached = (dt, value)
        return value

    def do_step(self, current_time, step_size):
        e = self._propagator(step_size)
        x = e @ np.array([self.angle, self.rate, self.tau])
        self.angle, self.rate = float(x[0]), float(x[1])
        return True

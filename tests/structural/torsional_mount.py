"""The physics of the structural mount both exporters' FMUs carry (GimbalMount.py for pythonfmu's
FMI 2.0, GimbalMount3.py for pythonfmu3's FMI 3.0): the gimbal's base on a torsional mount, an
inertia held to the ground by a spring and a damper, turned by the drive's reaction torque.

    J θ'' = tau − k θ − c θ'

integrated exactly over each communication step with `tau` held (the matrix exponential of the
augmented system), so the coupling, not this model, sets the accuracy of a coupled run.

Plain Python, no numpy or scipy: their bundled Fortran runtime, loaded into a host that is not a
Python process (the project's master running the FMU), aborts that host at exit with a corrupted
heap."""

#: (name, description) of the parameters, with their default values below.
PARAMETERS = [("inertia", "Inertia of the base about the azimuth axis (kg.m2)"),
              ("stiffness", "Torsional stiffness of the mount to the ground (N.m/rad)"),
              ("damping", "Torsional damping of the mount (N.m.s/rad)")]
DEFAULTS = {"inertia": 1.3, "stiffness": 0.0, "damping": 0.0}
TAU = "Torque on the base, the drive's reaction (N.m)"
RATE = "Inertial rate of the base (rad/s)"
ANGLE = "Angle of the base from its rest position (rad)"


def product(a, b):
    """The matrix product of two square matrices (lists of rows)."""
    n = len(a)
    return [[sum(a[i][k] * b[k][j] for k in range(n)) for j in range(n)] for i in range(n)]


def expm(a):
    """The matrix exponential of `a`: Taylor's series to order 20 on `a` scaled below a norm of
    1/2, squared back (within 1e-13 of scipy's expm on the mount's matrices)."""
    n = len(a)
    norm = max(sum(abs(x) for x in row) for row in a)
    squarings = 0
    while norm / 2.0 ** squarings > 0.5:
        squarings += 1
    scaled = [[x / 2.0 ** squarings for x in row] for row in a]
    term = [[float(i == j) for j in range(n)] for i in range(n)]
    result = [row[:] for row in term]
    for k in range(1, 21):
        term = [[x / k for x in row] for row in product(term, scaled)]
        result = [[x + y for x, y in zip(r, t)] for r, t in zip(result, term)]
    for _ in range(squarings):
        result = product(result, result)
    return result


class TorsionalMount:
    """The mount's parameters and state, and its exact step."""

    def __init__(self):
        for name, value in DEFAULTS.items():
            setattr(self, name, value)
        self.tau = 0.0
        self.angle = 0.0
        self.rate = 0.0
        self._cached = (None, None)

    def _propagator(self, dt):
        key, value = self._cached
        if key != (dt, self.inertia, self.stiffness, self.damping):
            augmented = [[0.0, dt, 0.0],
                         [-self.stiffness / self.inertia * dt, -self.damping / self.inertia * dt, dt / self.inertia],
                         [0.0, 0.0, 0.0]]
            value = expm(augmented)
            self._cached = ((dt, self.inertia, self.stiffness, self.damping), value)
        return value

    def advance(self, step_size):
        """Angle and rate after `step_size` seconds with `tau` held."""
        e = self._propagator(step_size)
        x = (self.angle, self.rate, self.tau)
        self.angle, self.rate = (sum(e[i][k] * x[k] for k in range(3)) for i in range(2))

"""The gimbal on a moving base, in fmpy: the plant FMU with the controller FMU (or a command of
its own) and a base, either a structural FMU from another exporter (the mount of
tests/structural/GimbalMount.py, built with pythonfmu; GimbalMount3.py is the same for
pythonfmu3) or a base rate prescribed in time.

Step order of one communication step from t (what each FMU sees):
1. the controller reads rate_cmd and the plant's omega_meas, omega_gyro and theta at t, steps;
2. the plant takes the controller's u_cmd computed at t (Gauss-Seidel, as `gimbal simulate`) and
   the base's rate at t; its reaction torque tau_base at t, with that command, goes to the mount;
3. the plant and the mount step together (Jacobi between them, as libcosim and Ecos couple).
"""

import pathlib
import subprocess
import sys
import tempfile

from fmpy import extract, read_model_description

from conftest import CONTROLLER_FMU, PLANT_FMU, ROOT, Master, ensure_fmus

STRUCTURAL = ROOT / "tests" / "structural"
MOUNT_SOURCE = STRUCTURAL / "GimbalMount.py"
MOUNT3_SOURCE = STRUCTURAL / "GimbalMount3.py"
LAWS = {"classical": 1, "pole_placement": 2, "lqr": 3}
FEEDBACK = {"encoder": 1, "gyro": 2}


def build_mount(directory, fmi3=False):
    """GimbalMount.fmu built by pythonfmu (FMI 2.0) into `directory`, or with `fmi3`
    GimbalMount3.fmu by pythonfmu3 (FMI 3.0), each with the shared physics of
    tests/structural/torsional_mount.py; its path."""
    exporter, source = ("pythonfmu3", MOUNT3_SOURCE) if fmi3 else ("pythonfmu", MOUNT_SOURCE)
    subprocess.run([sys.executable, "-m", exporter, "build", "-f", str(source),
                    str(STRUCTURAL / "torsional_mount.py"), "-d", str(directory)],
                   check=True, capture_output=True)
    return pathlib.Path(directory) / f"{source.stem}.fmu"


class Fmu:
    """A packaged FMU read and unpacked once."""

    def __init__(self, path, workdir=None):
        self.path = str(path)
        self.md = read_model_description(self.path)
        self.dir = extract(self.path, unzipdir=tempfile.mkdtemp(dir=workdir))

    def start(self, name, values):
        """An instance initialised with `values` (name -> value)."""
        return Master(self.md, self.dir, name).initialize(values)


class CoupledRig:
    """Plant, optional controller, optional mount, stepped in the order of the module's doc."""

    def __init__(self, plant, plant_values=None, controller=None, controller_values=None, mount=None,
                 mount_values=None):
        self.plant = plant.start("plant", plant_values or {})
        self.controller = controller.start("controller", controller_values or {}) if controller else None
        self.mount = mount.start("mount", mount_values or {}) if mount else None
        self.time = 0.0

    def base_rate(self):
        """The mount's rate (rad/s), 0 without a mount."""
        return self.mount.get("rate") if self.mount else 0.0

    def step(self, h, rate_cmd=0.0, u_cmd=None, omega_base=None):
        """One communication step: closed loop on `rate_cmd` (rad/s), or open loop on `u_cmd` (V);
        the base's rate is the mount's or `omega_base` (rad/s)."""
        if self.controller:
            c, p = self.controller, self.plant
            c.set("rate_cmd", rate_cmd)
            c.set("omega_meas", p.get("omega_meas"))
            c.set("omega_gyro", p.get("omega_gyro"))
            c.set("theta", p.get("theta"))
            c.step(h)
            u_cmd = c.get("u_cmd")
        self.plant.set("u_cmd", u_cmd)
        self.plant.set("omega_base", self.base_rate() if omega_base is None else omega_base)
        if self.mount:
            self.mount.set("tau", self.plant.get("tau_base"))
            self.mount.step(h)
        self.plant.step(h)
        self.time += h

    def free(self):
        for fmu in (self.plant, self.controller):
            if fmu:
                fmu.free()
        if self.mount:
            # pythonfmu's exporter embeds Python: unloading its library finalises that
            # interpreter, and loading it again in the same process can corrupt the heap (its
            # issues #213, #228). The instance is freed, the library stays loaded.
            self.mount.slave.fmi2FreeInstance(self.mount.slave.component)
            self.mount.freed = True


def gimbal_fmus(workdir=None):
    """The project's plant and controller FMUs, unpacked."""
    ensure_fmus()
    return Fmu(PLANT_FMU, workdir), Fmu(CONTROLLER_FMU, workdir)

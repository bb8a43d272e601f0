"""The project's FMI master (`fmi-master`, driven by its `fmi-run` binary) against the FMI
standard's own Reference FMUs (issues 20 and 22), built here from ../shared/reference-fmus with
cmake and gcc as FMI 2.0 and as FMI 3.0 (source and notes in ../shared/reference-fmus.md). Every
co-simulation Reference FMU of either version runs on the communication points of fmpy's
`simulate_fmu`, and every output of every type at every point equals fmpy's to the bit; the
state saved, restored and serialized into a fresh instance repeats the rest of the run to the
bit; Stair's early end is recorded at its last successful time; Resource reads its file, also
from a folder whose path has a space and a non-ASCII letter; the Model Exchange interfaces under
the master's integrator meet fmpy's CVode. FMI 3.0's Feedthrough, whose variables are of every
type of the standard, is refused by name and line: the master reads Float64, Int32,
Enumeration, Boolean and String variables (docs/masters.md)."""

import json
import re
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

from conftest import ROOT

SOURCE = ROOT.parent / "shared" / "reference-fmus"
FMI_RUN = ROOT / "target" / "release" / "fmi-run"

# (stop time, output interval, start values) per model: the models' default experiments, Stair
# run past its end, Feedthrough's inputs set (its String in several scripts).
EXPERIMENTS = {
    "BouncingBall": (3.0, 0.01, {}),
    "Dahlquist": (10.0, 0.1, {"k": 0.7}),
    "Feedthrough": (2.0, 0.1, {"Float64_continuous_input": 1.25, "Int32_input": -7, "Boolean_input": True,
                               "String_input": "Grüße, 角度 ✓", "Enumeration_input": 2}),
    "Resource": (1.0, 0.1, {}),
    "Stair": (15.0, 0.2, {}),
    "VanDerPol": (20.0, 0.01, {"mu": 1.5}),
}


#: The FMI versions the Reference FMUs are built as, and the models each runs through the master.
VERSIONS = {2: list(EXPERIMENTS), 3: [name for name in EXPERIMENTS if name != "Feedthrough"]}


@pytest.fixture(scope="module")
def build_reference_fmus(tmp_path_factory):
    """A function: the Reference FMUs of FMI version 2 or 3, built from source once."""
    cmake = shutil.which("cmake")
    assert cmake, "cmake is needed to build the Reference FMUs (Debian: cmake; scripts/test installs it)"
    built = {}

    def build(version):
        if version not in built:
            folder = tmp_path_factory.mktemp(f"reference-fmus-{version}")
            subprocess.run([cmake, "-S", SOURCE, "-B", folder, f"-DFMI_VERSION={version}"], check=True,
                           capture_output=True)
            subprocess.run([cmake, "--build", folder, "--target", *EXPERIMENTS], check=True, capture_output=True)
            fmus = {name: folder / "fmus" / f"{name}.fmu" for name in EXPERIMENTS}
            assert all(p.is_file() for p in fmus.values()), list((folder / "fmus").iterdir())
            built[version] = fmus
        return built[version]

    return build


@pytest.fixture(scope="module", params=list(VERSIONS), ids=lambda v: f"fmi{v}")
def reference_fmus(request, build_reference_fmus):
    """The Reference FMUs of one FMI version (2.0, then 3.0)."""
    return build_reference_fmus(request.param)


def fmi_run(fmu, points, start_values=None, repeat_from=None, unpack_in=None, tolerance=None):
    """fmi-run's JSON; with `tolerance` the FMU's Model Exchange interface under the master's
    integrator at that relative tolerance."""
    args = [FMI_RUN, fmu, "--points", ",".join(repr(float(t)) for t in points)]
    if tolerance is not None:
        args += ["--model-exchange", "--tolerance", repr(tolerance)]
    for name, value in (start_values or {}).items():
        args += ["--set", f"{name}={int(value) if isinstance(value, bool) else value}"]
    if repeat_from is not None:
        args += ["--repeat-from", str(repeat_from)]
    if unpack_in is not None:
        args += ["--unpack-in", unpack_in]
    out = subprocess.run(args, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def same(ours, theirs):
    """Equal to the bit for Reals, equal for the other types."""
    if isinstance(theirs, (float, np.floating)):
        return np.float64(ours).tobytes() == np.float64(theirs).tobytes()
    if isinstance(theirs, (bool, np.bool_)):
        return ours is bool(theirs)
    return ours == theirs


@pytest.fixture(scope="module", params=[(v, name) for v, names in VERSIONS.items() for name in names],
                ids=lambda p: f"fmi{p[0]}-{p[1]}")
def runs(request, build_reference_fmus):
    version, name = request.param
    stop, interval, start = EXPERIMENTS[name]
    fmu = build_reference_fmus(version)[name]
    theirs = simulate_fmu(fmu, stop_time=stop, output_interval=interval, start_values=start,
                          fmi_type="CoSimulation")
    points = theirs["time"]
    ours = fmi_run(fmu, points, start, repeat_from=len(points) // 3)
    return name, fmu, theirs, ours


def test_every_output_at_every_point_equals_fmpys_to_the_bit(runs):
    name, _, theirs, ours = runs
    columns = {v: k + 1 for k, v in enumerate(ours["outputs"])}
    recorded = [n for n in theirs.dtype.names if n != "time"]
    assert recorded and set(recorded) <= set(columns), (recorded, ours["outputs"])
    assert len(ours["rows"]) == len(theirs), (name, len(ours["rows"]), len(theirs))
    for k, row in enumerate(ours["rows"]):
        assert same(row[0], theirs["time"][k]), (name, k)
        for n in recorded:
            assert same(row[columns[n]], theirs[n][k]), (name, n, k, row[columns[n]], theirs[n][k])


def test_saved_restored_and_serialized_states_repeat_the_run_to_the_bit(runs):
    name, _, _, ours = runs
    repeat = ours.get("repeat")
    if name == "Stair" and repeat is None:
        pytest.fail("Stair ended before the state was saved")
    assert repeat is not None, name
    rest = ours["rows"][repeat["from"] + 1:]
    assert len(rest) > 0
    assert repeat["restored"] == rest, name
    assert repeat["fresh"] == rest, name
    assert repeat["serialized_bytes"] > 0


def test_stairs_early_end_is_recorded_at_its_last_successful_time(reference_fmus):
    stop, interval, _ = EXPERIMENTS["Stair"]
    theirs = simulate_fmu(reference_fmus["Stair"], stop_time=stop, output_interval=interval)
    assert theirs["time"][-1] < stop - interval, "fmpy saw it end early too"
    points = list(np.arange(0, int(round(stop / interval)) + 1) * interval)
    ours = fmi_run(reference_fmus["Stair"], points)
    assert ours["ended_at"] == theirs["time"][-1]
    assert ours["rows"][-1][0] == ours["ended_at"]
    assert ours["rows"][-1][1] == theirs["counter"][-1]


def test_strings_with_non_ascii_text_equal_fmpys_at_every_point(build_reference_fmus, tmp_path):
    """fmpy records no Strings: its own FMU2Slave is read on the same points."""
    stop, interval, start = EXPERIMENTS["Feedthrough"]
    fmu = build_reference_fmus(2)["Feedthrough"]
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, unzipdir=str(tmp_path / "fmpy")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0, stopTime=stop)
    slave.setString([vr["String_input"]], [start["String_input"]])
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    points = simulate_fmu(fmu, stop_time=stop, output_interval=interval, start_values=start)["time"]
    theirs = [slave.getString([vr["String_output"]])[0].decode("utf-8")]
    for a, b in zip(points[:-1], points[1:]):
        slave.doStep(currentCommunicationPoint=a, communicationStepSize=b - a)
        theirs.append(slave.getString([vr["String_output"]])[0].decode("utf-8"))
    slave.terminate()
    slave.freeInstance()
    ours = fmi_run(fmu, points, start)
    column = ours["outputs"].index("String_output") + 1
    assert [row[column] for row in ours["rows"]] == theirs
    assert theirs[-1] == start["String_input"]


def test_fmi3_feedthrough_is_refused_naming_its_first_variable_of_a_type_the_master_does_not_read(
        build_reference_fmus):
    fmu = build_reference_fmus(3)["Feedthrough"]
    out = subprocess.run([FMI_RUN, fmu, "--points", "0,1"], capture_output=True, text=True)
    assert out.returncode != 0
    first = next(v for v in read_model_description(fmu).modelVariables if v.type == "Float32")
    assert f'"{first.name}" is a Float32' in out.stderr, out.stderr
    assert "line " in out.stderr and "Float64, Int32, Enumeration, Boolean and String" in out.stderr, out.stderr


def test_resource_reads_its_file_from_a_folder_with_a_space_and_an_umlaut(reference_fmus, tmp_path):
    fmu = reference_fmus["Resource"]
    theirs = simulate_fmu(fmu, stop_time=1.0, output_interval=0.5)
    folder = tmp_path / "unpacked här"
    folder.mkdir()
    ours = fmi_run(fmu, theirs["time"], unpack_in=folder)
    first = ord((SOURCE / "Resource" / "y.txt").read_text()[0])
    assert [row[1] for row in ours["rows"]] == [first] * len(theirs) == list(theirs["y"])


#: The Reference FMUs with continuous states, events or both, for the master's integrator.
MODEL_EXCHANGE = ["BouncingBall", "Dahlquist", "Stair", "VanDerPol"]


@pytest.mark.parametrize("name", MODEL_EXCHANGE)
def test_model_exchange_under_the_masters_integrator_meets_fmpys_cvode(reference_fmus, name):
    """The master integrates each FMU's Model Exchange interface (Dormand–Prince 5(4), event
    location by bisection) at relative tolerance 1e-8, fmpy's CVode at the same: every output
    at every point within 5e-5 (measured: 7.7e-6 for VanDerPol, 7.6e-6 for the ball's velocity
    around its bounces, 1.1e-7 for Dahlquist, Stair's counter equal), Stair ending at the same
    time."""
    stop, interval, start = EXPERIMENTS[name]
    fmu = reference_fmus[name]
    theirs = simulate_fmu(fmu, stop_time=stop, output_interval=interval, start_values=start,
                          fmi_type="ModelExchange", relative_tolerance=1e-8, record_events=False)
    points = np.round(np.arange(0.0, stop + interval / 2, interval), 10)
    ours = fmi_run(fmu, points, start, tolerance=1e-8)
    rows = np.array(ours["rows"], dtype=float)
    n = min(len(rows), len(theirs))
    if name == "Stair":  # where it ends, as its co-simulation run in fmpy finds it
        ended = simulate_fmu(fmu, stop_time=stop, output_interval=interval, fmi_type="CoSimulation")
        assert ours["ended_at"] == pytest.approx(ended["time"][-1]), ours["ended_at"]
    for k, output in enumerate(ours["outputs"]):
        worst = np.max(np.abs(rows[:n, k + 1] - theirs[output][:n].astype(float)))
        assert worst < 5e-5, (name, output, worst)


def test_the_masters_integrator_solves_dahlquist_to_its_tolerance(reference_fmus):
    """x' = -k x from 1: the master's result within 1e-8 of exp(-k t) over 10 s at relative
    tolerance 1e-8 (measured 1.8e-10; fmpy's CVode at the same tolerance: 1.1e-7)."""
    points = np.round(np.arange(0.0, 10.05, 0.1), 10)
    ours = np.array(fmi_run(reference_fmus["Dahlquist"], points, {"k": 0.7}, tolerance=1e-8)["rows"])
    assert np.max(np.abs(ours[:, 1] - np.exp(-0.7 * ours[:, 0]))) < 1e-8


def test_a_model_exchange_state_restored_continues_the_run(reference_fmus):
    """The bouncing ball saved a third of the way, restored and deserialized into a fresh
    instance: both continue identically (each restarts the integrator with an event at the
    restored time) and within 1e-6 of the uninterrupted run."""
    points = np.round(np.arange(0.0, 3.005, 0.01), 10)
    ours = fmi_run(reference_fmus["BouncingBall"], points, tolerance=1e-8, repeat_from=100)
    repeat = ours["repeat"]
    assert repeat["restored"] == repeat["fresh"]
    rest = np.array(ours["rows"][101:])
    assert np.max(np.abs(np.array(repeat["restored"]) - rest)) < 1e-6


def model_exchange_only(fmu, folder):
    """A copy of `fmu` whose modelDescription declares its Model Exchange interface alone (the
    library unchanged), as Modelica tools often export."""
    folder.mkdir(parents=True, exist_ok=True)
    copy = folder / fmu.name
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(copy, "w", zipfile.ZIP_DEFLATED) as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                data, removed = re.subn(rb"<CoSimulation\b[^>]*?/>|<CoSimulation\b.*?</CoSimulation>", b"", data,
                                        flags=re.S)
                assert removed == 1, item.filename
            target.writestr(item, data)
    return copy


@pytest.mark.parametrize("name", ["BouncingBall", "VanDerPol"])
def test_a_model_exchange_only_fmu_runs_under_the_masters_integrator(reference_fmus, tmp_path, name):
    """The same run as the FMU with both interfaces, to the bit; asked for co-simulation, it is
    refused with the reason."""
    stop, interval, start = EXPERIMENTS[name]
    only = model_exchange_only(reference_fmus[name], tmp_path / "me-only")
    points = np.round(np.arange(0.0, stop + interval / 2, interval), 10)
    both = fmi_run(reference_fmus[name], points, start, tolerance=1e-8)
    assert fmi_run(only, points, start, tolerance=1e-8) == both
    out = subprocess.run([FMI_RUN, only, "--points", "0,0.1"], capture_output=True, text=True)
    assert out.returncode != 0 and "no <CoSimulation>" in out.stderr, out.stderr

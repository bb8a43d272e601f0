"""The gimbal_fmi package against the command line: the same inputs give the same numbers to
the last bit in typed results, and the same refusals give the same messages."""

import csv
import dataclasses
import json
import subprocess

import numpy as np
import pytest

import gimbal_fmi
from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"
FMUS = str(ROOT / "build" / "fmus")


def cli(*args, ok=True):
    out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return out


def cli_json(*args):
    return json.loads(cli(*args, "--fmu-dir", FMUS).stdout)


CASES = [
    ({}, []),
    ({"law": "lqr", "params": {"load.inertia": 0.3}}, ["--law", "lqr", "--set", "load.inertia=0.3"]),
    (
        {"law": "pole-placement", "params": {"motor.kt": 0.1 + 0.2, "amp.gain": 17}, "margins": True},
        ["--law", "pole-placement", "--set", f"motor.kt={0.1 + 0.2!r}", "--set", "amp.gain=17", "--margins"],
    ),
    (
        {"filterset": "model", "rate_cmd": "sine:0.5:2", "duration": 1.25, "master": "jacobi"},
        ["--filterset", "model", "--rate-cmd", "sine:0.5:2", "--duration", "1.25", "--master", "jacobi"],
    ),
    ({"law": 3, "step": -0.7, "step_size": 5e-4, "redesign": True, "params": {"load.inertia": 1.1}},
     ["--law", "3", "--step", "-0.7", "--step-size", "5e-4", "--redesign", "--set", "load.inertia=1.1"]),
    ({"law": "lqr", "model_exchange": True, "tolerance": 1e-9, "duration": 0.5},
     ["--law", "lqr", "--model-exchange", "--tolerance", "1e-9", "--duration", "0.5"]),
]


@pytest.mark.parametrize("kwargs,args", CASES)
def test_simulate_agrees_bit_for_bit_with_the_command_line(plant_fmu, kwargs, args):
    ours = gimbal_fmi.simulate(fmu_dir=FMUS, **kwargs)
    theirs = cli_json("simulate", "--json", *args)
    assert isinstance(ours, gimbal_fmi.Simulation) and ours.trace is None
    assert (ours.linear is not None) == kwargs.get("margins", False)
    assert ours.as_dict() == theirs
    assert json.dumps(ours.as_dict()) == json.dumps(theirs)
    assert ours.rise_time_s == theirs["rise_time_s"] and ours.law == theirs["law"]


def test_arrays_are_the_trace_the_command_line_writes(plant_fmu, tmp_path):
    ours = gimbal_fmi.simulate(law="lqr", params={"motor.resistance": 6.0}, arrays=True, fmu_dir=FMUS)
    out = tmp_path / "trace.csv"
    cli("simulate", "--law", "lqr", "--set", "motor.resistance=6.0", "-o", out, "--fmu-dir", FMUS)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    trace = ours.trace
    for name in rows[0]:
        expected = np.array([float(r[name]) for r in rows])
        assert np.array_equal(getattr(trace, name).astype(float), expected), name
    assert trace.amp_saturated.dtype == bool
    without = gimbal_fmi.simulate(law="lqr", params={"motor.resistance": 6.0}, fmu_dir=FMUS)
    assert without.trace is None and ours != without
    assert dataclasses.replace(ours, trace=None) == without
    assert dataclasses.replace(without, trace=trace) == ours


@pytest.mark.parametrize(
    "kwargs,args,keyword",
    [
        ({"duration": -1.0}, ["--duration", "-1.0"], "duration"),
        ({"params": {"load.inerta": 1.0}}, ["--set", "load.inerta=1.0"], "params"),
        ({"law": "bang-bang"}, ["--law", "bang-bang"], "law="),
        ({"master": "sideways"}, ["--master", "sideways"], "master="),
        ({"params": {"load.inertia": -2.0}}, ["--set", "load.inertia=-2.0"], None),
        ({"params": {"extension.delay": 0.002}, "margins": True}, ["--set", "extension.delay=0.002", "--margins"],
         "margins"),
    ],
)
def test_refusals_give_the_command_lines_reason_by_keyword(plant_fmu, kwargs, args, keyword):
    """The same reason as the command line's, with the setting named as the keyword argument
    (`duration`, `params`, `law=`) where the command line names its flag; an FMU's own refusal
    word for word."""
    with pytest.raises(gimbal_fmi.GimbalError) as caught:
        gimbal_fmi.simulate(fmu_dir=FMUS, **kwargs)
    stderr = cli("simulate", "--json", "--fmu-dir", FMUS, *args, ok=False).stderr.strip()
    assert stderr.startswith("error: ")
    message = str(caught.value).splitlines()[0]
    said = stderr.removeprefix("error: ").splitlines()[0]
    if keyword is None:
        assert message == said, (message, said)
    elif keyword.endswith("="):
        assert message.startswith(f"{keyword}{str(kwargs[keyword[:-1]])!r}".replace("'", '"')), message
        assert "invalid value" in said and "--" not in message, (message, said)
        valid = stderr.split("[possible values: ")[1].split("]")[0] if "possible values" in stderr else ""
        assert valid in message, (message, stderr)
    else:
        assert message.startswith(keyword) and "--" not in message, message
        assert message.split(" ", 1)[1] == said.split(" ", 1)[1], (message, said)


def test_a_law_the_params_contradict_is_refused_in_keywords(plant_fmu):
    """The command line's "--law lqr and law=1 (classical) of --set or --params disagree", said
    with the keyword arguments."""
    with pytest.raises(gimbal_fmi.GimbalError) as caught:
        gimbal_fmi.simulate(fmu_dir=FMUS, law="lqr", params={"law": 1})
    said = "law lqr and law=1 (classical) of params or params_file disagree: give one"
    assert str(caught.value).splitlines()[0] == said
    stderr = cli("simulate", "--fmu-dir", FMUS, "--law", "lqr", "--set", "law=1", ok=False).stderr
    assert "--law lqr and law=1 (classical) of --set or --params disagree: give one" in stderr


def test_an_estimate_is_the_command_lines_csv_and_its_refusals_name_keywords(plant_fmu, tmp_path):
    """frf_estimate returns the library's estimate as arrays: the numbers the command's CSV
    holds; a bad averaging or point count is refused by its keyword."""
    record = ROOT / "data" / "open_loop_steps.csv"
    est = gimbal_fmi.frf_estimate(record, "u_cmd", "theta", differentiate=True, points=30)
    text = cli("frf-estimate", record, "--input", "u_cmd", "--output", "theta", "--differentiate",
               "--points", "30", "--spectra").stdout
    comments = [line for line in text.splitlines() if line.startswith("#")]
    rows = [line.split(",") for line in text.splitlines() if not line.startswith("#")]
    for k, name in enumerate(rows[0]):
        assert np.array_equal(est[name], [float(r[k]) for r in rows[1:]]), name
    assert (est["input"], est["output"]) == ("u_cmd", "omega")
    assert comments[0].endswith(est["estimated_from"]), (comments[0], est["estimated_from"])
    for keyword, value in [("periodic", "sometimes"), ("points", "many")]:
        with pytest.raises(gimbal_fmi.GimbalError) as caught:
            gimbal_fmi.frf_estimate(record, "u_cmd", "theta", **{keyword: value})
        message = str(caught.value)
        assert message.startswith(f"{keyword} ") and "--" not in message, message


def test_design_and_frf_agree_with_the_command_line(plant_fmu):
    ours = gimbal_fmi.design(method="lqr", q=[1.0, 0.2, 0.1], params={"load.inertia": 0.5})
    theirs = json.loads(
        cli("design", "--json", "--method", "lqr", "--q", "1.0,0.2,0.1", "--set", "load.inertia=0.5").stdout
    )
    assert json.dumps(ours.as_dict()) == json.dumps(theirs)
    assert ours.q == [1.0, 0.2, 0.1] and ours.riccati_residual is not None
    placed = gimbal_fmi.design(poles_hz=[-12, -18.5, -25], observer_hz=[-400, -410, -420])
    assert placed.as_dict() == json.loads(
        cli("design", "--json", "--poles-hz", "-12", "-18.5", "-25", "--observer-hz", "-400", "-410", "-420").stdout
    )
    assert np.allclose(np.sort(placed.closed_loop_poles.real / (2 * np.pi)), [-25, -18.5, -12])
    assert placed.K.shape == (3,) and placed.q is None and placed != ours
    response = gimbal_fmi.frf(1.0, 50.0, points=7, params={"motor.inductance": 0.006})
    text = cli("frf", "--from-hz", "1.0", "--to-hz", "50.0", "--points", "7", "--set", "motor.inductance=0.006").stdout
    rows = [line.split(",") for line in text.splitlines() if not line.startswith("#")]
    for k, name in enumerate(rows[0]):
        assert np.array_equal(response[name], [float(r[k]) for r in rows[1:]]), name
    assert response["input"] == "u_cmd" and response["output"] == "omega_meas"


def embedded_diagnosis(page):
    """The diagnosis JSON a report page carries for download."""
    import base64
    import re
    data = re.search(r'download="diagnosis.json" href="data:application/json;base64,([^"]+)"', page).group(1)
    return json.loads(base64.b64decode(data))


def test_diagnose_writes_its_report_page_and_one_that_says_why_it_refused(plant_fmu, tmp_path):
    page = tmp_path / "report.html"
    result = gimbal_fmi.diagnose(ROOT / "data" / "measured_frf.csv", report=page)
    assert embedded_diagnosis(page.read_text()) == result
    assert "gimbal_fmi.diagnose(" in page.read_text(), "the page cites the call that made it"
    broken = tmp_path / "broken.csv"
    broken.write_text("freq_hz,mag_db,phase_deg\n1,0,0\n2,x,0\n")
    with pytest.raises(gimbal_fmi.GimbalError) as caught:
        gimbal_fmi.diagnose(broken, report=page)
    html = page.read_text()
    assert "Diagnosis refused" in html and str(caught.value).split(":")[0] in html


def test_diagnose_takes_a_file_or_the_same_columns_as_arrays(plant_fmu, tmp_path):
    truth = gimbal_fmi.frf(0.5, 80.0, points=60, params={"motor.inductance": 0.02})
    columns = {k: truth[k] for k in ("freq_hz", "mag_db", "phase_deg")}
    from_arrays = gimbal_fmi.diagnose(columns)
    path = tmp_path / "measured.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        w.writerows(zip(*(map(repr, map(float, c)) for c in columns.values())))
    from_file = gimbal_fmi.diagnose(path)
    assert from_file == json.loads(cli("diagnose", "--json", path).stdout)
    arrays, file = from_arrays.as_dict(), from_file.as_dict()
    assert arrays.pop("file") is None and file.pop("file") == str(path)
    assert arrays == file
    assert from_arrays.kind == from_arrays["kind"] == "frf"
    assert from_file.findings[0].effect == file["findings"][0]["effect"]
    assert from_file.extended_parameters == file["extended_parameters"]
    with pytest.raises(AttributeError, match="read-only"):
        from_file.kind = "time"
    with pytest.raises(AttributeError, match="no field 'finding'"):
        from_file.finding


def test_the_package_type_checks():
    """The package's annotations hold, its result types included (what `py.typed` promises)."""
    import sys
    out = subprocess.run([sys.executable, "-m", "mypy", "--ignore-missing-imports", "-p", "gimbal_fmi"],
                         capture_output=True, text=True, cwd=ROOT / "python")
    assert out.returncode == 0 and out.stdout.startswith("Success"), out.stdout + out.stderr


def test_the_parameter_vocabulary_is_the_fmus(plant_fmu):
    """Every declared parameter is a parameter of its FMU (fmpy's reading of the model
    descriptions) with the declared unit, and the typed ids name them."""
    from fmpy import read_model_description
    variables = {}
    for model in ("GimbalAzimuthPlant", "GimbalRateController"):
        md = read_model_description(str(ROOT / "build" / "fmus" / f"{model}.fmu"))
        variables[model] = {v.name: v for v in md.modelVariables}
    assert gimbal_fmi.PARAMETERS and len({(p.model, p.name) for p in gimbal_fmi.PARAMETERS}) == len(gimbal_fmi.PARAMETERS)
    for p in gimbal_fmi.PARAMETERS:
        v = variables[p.model][p.name]
        assert v.causality == "parameter", p.name
        if p.kind == "real":
            assert v.type == "Real" and (v.declaredType.unit if v.declaredType else v.unit) == p.unit, p.name
    viscous = gimbal_fmi.PlantParam.FRICTION_VISCOUS.value
    assert viscous in variables["GimbalAzimuthPlant"]
    assert gimbal_fmi.ControllerParam.LAW.value in variables["GimbalRateController"]
    slower = gimbal_fmi.simulate(params={viscous: 0.05}, fmu_dir=FMUS)
    assert slower != gimbal_fmi.simulate(fmu_dir=FMUS)

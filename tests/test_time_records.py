"""Time records in `gimbal diagnose` (issue 5, first part): records are read with errors that name
the line, replayed through the plant FMU with per-signal fit, and a breakaway ramp is analysed the
thesis's way."""

import json
import subprocess

import numpy as np
import pytest

import recordgen
from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"


def run(*args, ok=True):
    out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return out


def ramp_record(plant_fmu, path, start_values, noise=0.0, seed=0):
    """A breakaway ramp (thesis Fig. 2.11) recorded from the plant FMU as 'measured' data, with
    white noise of deviation `noise` (rad, A) on the angle and the current."""
    r = recordgen.open_loop(plant_fmu, [0.0, 3.0, 9.0, 12.0], [0.0, 0.6, -0.6, 0.0], 12.0, truth=start_values)
    rng = np.random.default_rng(seed)
    for name in ("theta", "current"):
        r[name] = r[name] + rng.normal(0, noise, len(r[name])) if noise else r[name]
    recordgen.write(path, r, "synthetic record")


def test_replay_of_the_model_itself_fits_exactly_and_finds_the_breakaway(plant_fmu, tmp_path):
    path = tmp_path / "ramp.csv"
    ramp_record(plant_fmu, path, {})
    result = json.loads(run("diagnose", path, "--json").stdout)
    assert result["kind"] == "time"
    record = result["records"][0]
    assert record["loop"] == "open"
    for signal in ["theta", "current"]:
        assert record["signals"][signal]["fit_percent"] > 99.9
    b = record["breakaway"]["measured"]
    assert abs(b["breakaway_current_a"] / (0.25 * 28 / 5.1) - 1) < 0.02  # 25 % of I_max
    assert abs(b["bias_a"]) < 0.01


def test_a_biased_drive_is_named_and_its_bias_recovered(plant_fmu, tmp_path):
    path = tmp_path / "biased.csv"
    ramp_record(plant_fmu, path, {"current.bias": 0.2}, noise=1e-5, seed=1)
    result = json.loads(run("diagnose", path, "--json").stdout)
    record = result["records"][0]
    measured, model = record["breakaway"]["measured"], record["breakaway"]["model"]
    assert abs(measured["bias_a"] - 0.2) < 0.03, measured
    assert abs(model["bias_a"]) < 0.02
    assert record["signals"]["theta"]["fit_percent"] < 99.0
    assert [f["name"] for f in result["findings"]] == ["current.bias"], result["findings"]
    assert abs(result["findings"][0]["value"] / 0.2 - 1) < 0.1
    assert record["extended"]["theta"]["fit_percent"] > 99.0


def test_a_record_of_the_model_itself_gives_no_finding(plant_fmu, tmp_path):
    path = tmp_path / "plain.csv"
    ramp_record(plant_fmu, path, {}, noise=1e-5, seed=2)
    assert json.loads(run("diagnose", path, "--json").stdout)["findings"] == []


@pytest.mark.parametrize("text, named", [
    ("u_cmd,theta\n" + "0,0\n" * 60, "needs a time column"),
    ("time,u_cmd,theta\n" + "".join(f"{k * 1e-3},0,0\n" for k in range(20)), "at least 50"),
    ("time,u_cmd,theta\n" + "".join(f"{k * 1e-3},0,0\n" for k in range(60)).replace("\n0.005,0,0", "\n0.005,nan,0"),
     "line 7, column u_cmd"),
    ("time,u_cmd,theta\n" + "".join(f"{k * 1e-3},0,0\n" for k in range(60)).replace("\n0.005,", "\n0.001,"),
     "does not increase"),
    ("time,theta\n" + "".join(f"{k * 1e-3},0\n" for k in range(60)), "no input column"),
    ("time,rate_cmd\n" + "".join(f"{k * 1e-3},1\n" for k in range(60)), "no measured signal"),
])
def test_bad_records_are_refused_naming_the_line(plant_fmu, tmp_path, text, named):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    out = run("diagnose", path, ok=False)
    assert "bad.csv" in out.stderr and named in out.stderr, out.stderr


@pytest.mark.parametrize("name, value", [("friction.coulomb", 0.2875 * 1.6), ("load.inertia", 0.644 * 0.5)])
def test_an_off_parameter_is_named_and_recovered(plant_fmu, tmp_path, name, value):
    path = tmp_path / "off.csv"
    ramp_record(plant_fmu, path, {name: value}, noise=1e-5, seed=3)
    findings = json.loads(run("diagnose", path, "--json").stdout)["findings"]
    assert findings and findings[0]["name"] == name, findings
    assert abs(findings[0]["value"] / value - 1) < 0.1, findings


def test_embedded_breakaway_record_names_its_generator_s_effects():
    """data/breakaway_ramp.csv (scripts/make_records.py): bias 0.15 A, Coulomb friction x1.4."""
    result = json.loads(run("diagnose", ROOT / "data" / "breakaway_ramp.csv", "--json").stdout)
    found = {f["name"]: f["value"] for f in result["findings"]}
    assert set(found) == {"current.bias", "friction.coulomb"}, result["findings"]
    assert abs(found["current.bias"] / 0.15 - 1) < 0.1
    assert abs(found["friction.coulomb"] / (0.2875 * 1.4) - 1) < 0.1
    assert abs(result["records"][0]["breakaway"]["measured"]["bias_a"] / 0.15 - 1) < 0.1

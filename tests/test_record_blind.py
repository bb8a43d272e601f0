"""Blind tests of the time-record diagnosis (issue 5): one effect drawn with its size, or none,
hidden in an open-loop and a closed-loop record made through the FMUs with noise
(tests/recordgen.py). `gimbal diagnose` sees only the CSV files; the label stays here. Every case
must name exactly its effect (nothing for "none": never anything else) and recover its size,
parameters within 10 %, latency and backlash within 20 %, and then leave only noise in every
signal (issue 10: `unexplained` null), with clean data (no `data_findings`).

Seeds 0-19 take every class twice; scripts/bench_records.py runs the same draws over 200 seeds.
"""

import json
import subprocess

import pytest

import recordgen
from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"


@pytest.mark.parametrize("seed", range(20))
def test_a_hidden_effect_is_named_and_recovered(plant_fmu, controller_fmu, tmp_path, seed):
    paths, kind, size = recordgen.blind_records(plant_fmu, controller_fmu, seed, tmp_path)
    out = subprocess.run([str(GIMBAL), "diagnose", *paths, "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    named = recordgen.found(result)
    for record in result["records"]:
        assert record["unexplained"] is None, (kind, size, record["file"], record["unexplained"])
        assert record["data_findings"] == [], (kind, size, record["file"], record["data_findings"])
    if kind == "none":
        assert named == {}, named
        return
    assert set(named) == {kind}, (kind, size, named)
    assert abs(named[kind] / size - 1) < recordgen.tolerance(kind), (kind, size, named)


@pytest.mark.parametrize("seed", range(6))
def test_a_hidden_measurement_side_effect_is_named_and_recovered(plant_fmu, controller_fmu, tmp_path, seed):
    """Issue 10's high-pass, lead and non-minimum-phase zero on the measured rate, blind."""
    drawn = recordgen.draw_measurement(seed)
    paths, kind, size = recordgen.blind_records(plant_fmu, controller_fmu, seed, tmp_path, drawn)
    out = subprocess.run([str(GIMBAL), "diagnose", *paths, "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    named = recordgen.found(json.loads(out.stdout))
    assert set(named) == {kind}, (kind, size, named)
    assert abs(named[kind] / size - 1) < recordgen.tolerance(kind), (kind, size, named)

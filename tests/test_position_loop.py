"""A drive held by a position loop, its amplifier command logged (issue 18 §3): replayed open loop
such a plant is an integrator whose free run drifts, so `gimbal diagnose --segments` replays it in
segments from the measured motion (multiple shooting, the plant FMU's init.theta/init.omega) and
reports the free run beside. The records are made by the plant FMU under fmpy inside a PID loop the
project's controller knows nothing of; the truth stays with the test, the tool sees only time,
u_cmd and the measured signals. The drive's viscous friction is 43x below the baseline's, beyond
the fit's first range (x1/4..x4), so the fit must search again from the end of its range."""

import json
import subprocess

import pytest

import recordgen
from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"

TRUTH = recordgen.POSITION_LOOP_TRUTH


def run(*args, ok=True):
    out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return out


@pytest.fixture(scope="module")
def records(plant_fmu, tmp_path_factory):
    return recordgen.position_loop_records(plant_fmu, tmp_path_factory.mktemp("position_loop"))


@pytest.fixture(scope="module")
def in_segments(records):
    out = run("diagnose", records[0], "--validate", records[1], "--segments", 1, "--json")
    return json.loads(out.stdout), out.stderr


def mean_fit(fits):
    return sum(f["fit_percent"] for f in fits.values()) / len(fits)


def test_the_free_run_is_reported_beside_a_drift_free_replay(records):
    result = json.loads(run("diagnose", records[0], "--validate", records[1], "--json").stdout)
    for record in [*result["records"], result["validation"]]:
        assert record["replay"] == {"kind": "free_run"}
        beside = record["beside"]
        assert beside["replay"]["kind"] == "segments" and beside["replay"]["count"] >= 8
        assert set(beside["extended"]) == set(record["extended"])


def test_in_segments_the_drive_s_rigid_body_is_recovered_blind(in_segments):
    result, _ = in_segments
    for record in [*result["records"], result["validation"]]:
        assert record["replay"] == {"kind": "segments", "seconds": 1.0, "count": 8}
        assert record["beside"]["replay"] == {"kind": "free_run"}
    found = {f["name"]: f["value"] for f in result["findings"] if f["effect"] == "parameter"}
    assert all(f["effect"] == "parameter" for f in result["findings"]), result["findings"]
    assert abs(found["load.inertia"] / TRUTH["load.inertia"] - 1) < 0.02
    assert abs(found["friction.coulomb"] / TRUTH["friction.coulomb"] - 1) < 0.05
    assert abs(found["current.bias"] - TRUTH["current.bias"]) < 0.005
    # Beyond the first range (0.43 / 4 = 0.108), and no more than a few hundredths: the viscous
    # torque is 2 % of the Coulomb torque at these rates.
    assert found["friction.viscous"] < 0.431 / 4 * 0.9
    calibrated = {p["name"]: p for p in result["uncertainty"]["parameters"]}
    lo, hi = calibrated["load.inertia"]["ci95"]
    assert lo < found["load.inertia"] < hi and hi - lo < 0.02 * TRUTH["load.inertia"]


def test_the_fit_says_it_searched_beyond_its_first_range(in_segments):
    _, stderr = in_segments
    assert "friction.viscous" in stderr and "at the end of the range searched" in stderr


def test_the_held_out_record_gains_in_segments(in_segments):
    result, _ = in_segments
    held_out = result["validation"]
    assert mean_fit(held_out["extended"]) > 95.0
    assert result["gain"]["held_out"]["gain_points"] > 20.0


@pytest.mark.parametrize("segments, named", [
    (0.005, "at least 10 samples"),
    (-1, "must be > 0"),
])
def test_segments_too_short_or_negative_are_refused(records, segments, named):
    out = run("diagnose", records[0], f"--segments={segments}", ok=False)
    assert named in out.stderr and "panicked" not in out.stderr


def test_a_closed_loop_record_cannot_be_replayed_in_segments(plant_fmu, controller_fmu, tmp_path):
    record = recordgen.closed_loop(plant_fmu, controller_fmu, [0.0, 0.2, 0.2, 2.0], [0.0, 0.0, 0.3, 0.3], 2.0,
                                   controller=recordgen.BLIND_CONTROLLER, outputs=("omega_meas",))
    path = tmp_path / "closed.csv"
    recordgen.write(path, record, "closed loop")
    out = run("diagnose", path, "--segments", 0.5, "--law", "classical", "--filterset", "gimbal", ok=False)
    assert "closed.csv" in out.stderr and "closed-loop record" in out.stderr


def test_the_python_package_passes_segments_on(records):
    import gimbal_fmi

    with pytest.raises(Exception, match="at least 10 samples"):
        gimbal_fmi.diagnose(records[0], segments=0.005)

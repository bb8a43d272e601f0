"""Faults of the logging itself, blind (issue 10 §4): a command column logged 1-5 samples late
(open-loop u_cmd, closed-loop rate_cmd, the logged closed-loop u_cmd), a current sensor that
clips, a quantised encoder, a hole in the sampling; each hidden in a blind case of
tests/recordgen.py with one hidden effect. The diagnosis sees only the files. It must find the
fault with its size, compensate it, and still name exactly the hidden effect and recover it; a
clean record must give no data finding."""

import json
import subprocess

import pytest

import recordgen
from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"
COLUMN = {"late_command": ("open", "u_cmd"), "late_rate_command": ("closed", "rate_cmd"),
          "late_logged_command": ("closed", "u_cmd")}


def diagnose(paths):
    out = subprocess.run([str(GIMBAL), "diagnose", *paths, "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def check_fault(result, fault, size):
    """The fault is found, with its size, in the record it is in, and nothing else is."""
    found = {r["loop"]: r["data_findings"] for r in result["records"]}
    if fault in COLUMN:
        loop, column = COLUMN[fault]
        assert found[loop] == [{"kind": "misaligned", "signal": column, "samples": size,
                                "lag_s": pytest.approx(size * (4e-3 if loop == "open" else 1e-3))}], found
    elif fault == "clipped_current":
        [clip] = found["open"]
        assert clip["kind"] == "clipped" and clip["signal"] == "current", found
        limits = [-clip["limit"], clip["limit"]] if "limit" in clip else clip["limits"]
        for limit, side in zip(limits, [-size, size]):
            assert limit is None or limit == pytest.approx(side, rel=1e-9), (clip, size)
    elif fault == "quantized_encoder":
        assert found["open"] == [{"kind": "quantized", "signal": "theta_meas", "step": pytest.approx(size, rel=1e-9)}]
    else:
        [gap] = found["open"]
        assert gap["kind"] == "gap" and gap["to_s"] - gap["from_s"] == pytest.approx((size + 1) * 4e-3), gap
    other = "closed" if fault not in COLUMN or COLUMN[fault][0] == "open" else "open"
    assert found[other] == [], found


@pytest.mark.parametrize("seed", range(18))
def test_a_data_fault_is_found_compensated_and_the_hidden_effect_still_recovered(plant_fmu, controller_fmu,
                                                                                tmp_path, seed):
    paths, kind, size, fault, fault_size = recordgen.faulty_records(plant_fmu, controller_fmu, seed, tmp_path)
    result = diagnose(paths)
    check_fault(result, fault, fault_size)
    named = recordgen.found(result)
    assert set(named) == {kind}, (fault, kind, size, named)
    assert abs(named[kind] / size - 1) < recordgen.tolerance(kind), (kind, size, named)


@pytest.mark.parametrize("seed", range(0, 20, 4))
def test_clean_records_have_no_data_finding(plant_fmu, controller_fmu, tmp_path, seed):
    paths, _, _ = recordgen.blind_records(plant_fmu, controller_fmu, seed, tmp_path)
    assert all(r["data_findings"] == [] for r in diagnose(paths)["records"])

"""Faults of the logging itself, blind (issue 10 §4): a command column logged 1-5 samples late
(open-loop u_cmd, closed-loop rate_cmd, the logged closed-loop u_cmd), a current sensor that
clips, a quantised encoder, a hole in the sampling; each hidden in a blind case of
tests/recordgen.py with one hidden effect. The diagnosis sees only the files. It must find the
fault with its size, compensate it, and still name exactly the hidden effect and recover it; a
clean record must give no data finding."""

import json
import subprocess

import pytest

import honesty
import recordgen
from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"


def diagnose(paths):
    out = subprocess.run([str(GIMBAL), "diagnose", *paths, "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


# Cases scripts/bench_honesty.py found: 1005 once credited a backlash of 0.5 urad with a BIC fall
# that the bus voltage found before it gained on its own in the joint refinement; 1030 called a
# quantised encoder flat at a turn a clip, its baseline turning elsewhere; 1072 bought a latency of
# 10 us with the jumps of a quantised encoder's replay.
@pytest.mark.parametrize("seed", [*range(18), 1005, 1030, 1072])
def test_a_data_fault_is_found_compensated_and_the_hidden_effect_still_recovered(plant_fmu, controller_fmu,
                                                                                tmp_path, seed):
    paths, kind, size, fault, fault_size = recordgen.faulty_records(plant_fmu, controller_fmu, seed, tmp_path)
    result = diagnose(paths)
    rules = honesty.record_rules(result, fault, fault_size, kind, size)
    assert not honesty.broken(rules), (fault, fault_size, kind, size, honesty.broken(rules), recordgen.found(result),
                                    [r["data_findings"] for r in result["records"]])


@pytest.mark.parametrize("seed", range(0, 20, 4))
def test_clean_records_have_no_data_finding(plant_fmu, controller_fmu, tmp_path, seed):
    paths, _, _ = recordgen.blind_records(plant_fmu, controller_fmu, seed, tmp_path)
    assert all(r["data_findings"] == [] for r in diagnose(paths)["records"])

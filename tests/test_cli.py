"""The command line: documented JSON keys, clear errors naming the bad input, and the
reproduction of the thesis's Chapter 3 (which must keep agreeing where it agrees today)."""

import json
import subprocess

from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"


def run(*args, ok=True):
    out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return out


def test_design_json_has_the_documented_keys():
    d = json.loads(run("design", "--model", "thesis-linear", "--json").stdout)
    for key in ["K", "L", "N", "closed_loop_poles", "observer_poles", "controllable", "observable",
                "controllability_margin", "observability_margin", "riccati_residual"]:
        assert key in d
    assert d["controllable"] and d["observable"]


def test_full_plant_model_is_controllable_and_observable_where_ctrb_failed():
    """Motor pole and compliance included: 6 states, entries from 1e-3 to 1e5 (thesis §3.4)."""
    d = json.loads(run("design", "--model", "plant", "--set", "motor.inductance=6.197e-3",
                       "--set", "compliance.enabled=true", "--poles-hz=-10,-15,-20,-25,-30,-35",
                       "--observer-hz=-500,-510,-520,-530,-540,-550", "--json").stdout)
    assert len(d["K"]) == 6
    assert d["controllable"] and d["observable"]


def test_simulate_json_has_the_documented_keys(plant_fmu):
    m = json.loads(run("simulate", "--law", "lqr", "--json").stdout)
    for key in ["rise_time_s", "overshoot_percent", "settling_time_s", "peak_current_a", "saturated"]:
        assert key in m
    assert abs(m["final_rate_rad_s"] - 1.0) < 0.02


def test_bad_requests_are_refused_with_the_argument_named(plant_fmu):
    cases = [
        (["design", "--model", "thesis-linear", "--poles-hz=-1,-2"], "--poles-hz"),
        (["design", "--model", "thesis-linear", "--poles-hz=-1,2,-3"], "--poles-hz"),
        (["design", "--model", "thesis-linear", "--method", "lqr", "--q", "1,-1,1"], "--q"),
        (["design", "--model", "plant", "--set", "motor.resistance=-1"], "motor.resistance"),
        (["design", "--model", "plant", "--set", "no.such=1"], "no.such"),
        (["design", "--model", "/nonexistent.json"], "/nonexistent.json"),
        (["simulate", "--set", "sample_time=0"], "sample_time"),
        (["simulate", "--set", "nosuch=1"], "nosuch"),
    ]
    for args, named in cases:
        out = run(*args, ok=False)
        assert named in out.stderr, (args, out.stderr)
        assert "panicked" not in out.stderr


def test_model_file_errors_name_the_file_and_field(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"A": [[1, 2], [3]], "B": [[1], [0]], "C": [[1, 0]]}')
    out = run("design", "--model", bad, ok=False)
    assert "bad.json" in out.stderr and "A" in out.stderr and "row 2" in out.stderr


def test_reproduce_writes_the_tables_and_keeps_the_published_agreements(plant_fmu, tmp_path):
    out = run("reproduce", "--out", tmp_path)
    assert "[7/8] pole-placement search" in out.stderr  # progress is shown
    for name in ["tables.md", "tables.json", "bode_classical.png", "step_linear.png", "step_plant.png"]:
        assert (tmp_path / name).stat().st_size > 0
    data = json.loads((tmp_path / "tables.json").read_text())
    rows = {r["case"]: r for r in data["rows"]}
    pp = next(r for c, r in rows.items() if "PP −30" in c)
    assert abs(pp["linear"][3] - 370.0) < 0.02 * 370.0  # the thesis's 370 % overshoot
    lqr = next(r for c, r in rows.items() if "LQR" in c)
    assert lqr["linear"][3] < 1e-9 and abs(lqr["linear"][2] - 0.12) < 0.03
    assert data["search"]["designs"] == 120
    assert all(r["note"] for r in data["rows"])

"""The command line: documented JSON keys, clear errors naming the bad input, and the
reproduction of the thesis's Chapter 3 (which must keep agreeing where it agrees today)."""

import json
import os
import subprocess

import pytest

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
    # Issue 18 §7: on the plant calibrated to the published model, the thesis's PP -10/-15/-20 Hz
    # design tracks as Table 3.3 says (0.067 s, 0 %) once the rate is measured without the
    # encoder's filter, which the published model lacks; through that filter it does not.
    pp10 = next(r for c, r in rows.items() if "PP −10" in c)
    unfiltered = pp10["calibrated_unfiltered"]
    assert abs(unfiltered["final_rate"] - 1) < 0.02 and unfiltered["overshoot_percent"] < 2.0
    assert abs(unfiltered["rise_s"] / 0.067 - 1) < 0.2
    assert abs(pp10["calibrated"]["final_rate"] - 1) > 0.2


@pytest.mark.parametrize("law, command", [("classical", []), ("pole-placement", []), ("lqr", []),
                                          ("classical", ["--rate-cmd", "sine:0.5:0.7"])])
def test_what_simulate_writes_diagnose_reads_back_and_explains(plant_fmu, tmp_path, law, command):
    """The project's own output round-trips into its own input: a record of `gimbal simulate`,
    diagnosed as a closed-loop record of the same law, needs no effect and fits above 99.9 %."""
    record = tmp_path / "record.csv"
    run("simulate", "--law", law, "--duration", 3, "-o", record, *command)
    result = json.loads(run("diagnose", record, "--law", law, "--json").stdout)
    assert result["findings"] == [], result["findings"]
    signals = result["records"][0]["signals"]
    assert set(signals) >= {"omega", "omega_meas", "u_cmd"}
    assert all(s["fit_percent"] > 99.9 for s in signals.values()), signals


def test_every_spelling_of_a_law_runs_that_law(plant_fmu):
    runs = [json.loads(run("simulate", *args, "--duration", 0.5, "--json").stdout)
            for args in (["--law", "pole-placement"], ["--law", "pole_placement"], ["--law", "place"],
                         ["--law", "2"], ["--set", "law=pole-placement"], ["--set", "law=2"],
                         ["--law", "place", "--set", "law=2"])]
    assert all(r["law"] == "pole_placement" for r in runs), runs
    assert len({r["rise_time_s"] for r in runs}) == 1 and runs[0]["rise_time_s"] is not None
    clash = run("simulate", "--law", "lqr", "--set", "law=1", ok=False).stderr
    assert "--law lqr" in clash and "law=1 (classical)" in clash, clash
    wrong = run("simulate", "--law", "pid", ok=False).stderr
    assert "classical (1), pole_placement (2), lqr (3)" in wrong, wrong
    text = run("simulate", "--law", "lqr", "--duration", 0.5).stdout
    assert text.startswith("law lqr: step 1 rad/s") and "not settled" in text and "NaN" not in text, text


def test_design_takes_every_method_spelling_and_negative_poles_as_separate_words():
    designs = [json.loads(run("design", "--method", m, "--poles-hz", -10, -15, -20, "--json").stdout)["K"]
               for m in ("place", "pole-placement", "pole_placement", "2")]
    assert all(k == designs[0] for k in designs)
    comma = json.loads(run("design", "--poles-hz=-10,-15,-20", "--json").stdout)["K"]
    default = json.loads(run("design", "--json").stdout)["K"]
    assert comma == designs[0] == default, "the FMU's default poles are design's"
    assert json.loads(run("design", "--method", "LQR", "--json").stdout)["K"] != default


def test_range_and_name_errors_say_what_would_be_right(plant_fmu):
    duration = run("simulate", "--duration", -1, ok=False).stderr
    assert "--duration -1 s must be in (0, 2e4] s" in duration, duration
    unknown = run("simulate", "--set", "load.inertai=1", ok=False).stderr
    assert "did you mean load.inertia" in unknown, unknown


def test_a_design_runs_in_simulate_from_its_parameter_file(plant_fmu, tmp_path):
    params = tmp_path / "controller.ssv"
    run("design", "--model", "plant", "--set", "load.inertia=1.2", "--poles-hz", -8, -12, -16,
        "--write-params", params)
    from_file = json.loads(run("simulate", "--params", params, "--set", "load.inertia=1.2", "--json").stdout)
    assert from_file["law"] == "pole_placement" and from_file["design_model_differs"] == []
    by_hand = json.loads(run("simulate", "--law", "pole-placement", "--set", "load.inertia=1.2",
                             "--set", "design.plant.load.inertia=1.2", "--set", "pole_placement.pole1_freq=-8",
                             "--set", "pole_placement.pole2_freq=-12", "--set", "pole_placement.pole3_freq=-16",
                             "--json").stdout)
    assert from_file["rise_time_s"] == by_hand["rise_time_s"], (from_file, by_hand)


def test_a_plant_changed_under_a_fixed_design_is_said_and_redesign_follows_it(plant_fmu):
    changed = run("simulate", "--law", "lqr", "--set", "load.inertia=1.2", "--duration", 0.5)
    assert "keeps load.inertia at other values" in changed.stdout and "--redesign" in changed.stdout
    said = json.loads(run("simulate", "--law", "lqr", "--set", "load.inertia=1.2", "--json").stdout)
    assert said["design_model_differs"] == ["load.inertia"]
    followed = json.loads(run("simulate", "--law", "lqr", "--set", "load.inertia=1.2", "--redesign",
                              "--json").stdout)
    assert followed["design_model_differs"] == [] and followed["rise_time_s"] != said["rise_time_s"]
    classical = json.loads(run("simulate", "--set", "load.inertia=1.2", "--json").stdout)
    assert classical["design_model_differs"] == [], "the classical law has no design model"


def test_rate_commands_other_than_a_step_report_their_tracking(plant_fmu, tmp_path):
    sine = json.loads(run("simulate", "--rate-cmd", "sine:0.2:0.3", "--duration", 4, "--json").stdout)
    assert sine["rise_time_s"] is None and 0 < sine["tracking_error_rms_rad_s"] < 0.1, sine
    record = tmp_path / "ramp.csv"
    run("simulate", "--rate-cmd", "ramp:0.25", "--duration", 2, "-o", record)
    replay = json.loads(run("simulate", "--rate-cmd", record, "--duration", 2, "--json").stdout)
    ramp = json.loads(run("simulate", "--rate-cmd", "ramp:0.25", "--duration", 2, "--json").stdout)
    assert replay["tracking_error_rms_rad_s"] == pytest.approx(ramp["tracking_error_rms_rad_s"], rel=1e-9)
    info = json.loads(run("step-info", tmp_path / "ramp.csv").stdout)
    assert "rise_time_s" in info, "step-info reads the rate of simulate's CSV by default"


def test_the_fmus_are_found_from_any_working_directory(plant_fmu, tmp_path):
    """Beside the executable (the repository's build/fmus for target/release/gimbal), from
    $GIMBAL_FMU_DIR, or an error that says where it looked."""
    env = {k: v for k, v in os.environ.items() if k != "GIMBAL_FMU_DIR"}
    out = subprocess.run([str(GIMBAL), "simulate", "--duration", "0.2", "--json"], capture_output=True,
                         text=True, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    copied = tmp_path / "fmus_here"
    copied.mkdir()
    for name in ["GimbalAzimuthPlant.fmu", "GimbalRateController.fmu"]:
        (copied / name).write_bytes((ROOT / "build" / "fmus" / name).read_bytes())
    same = subprocess.run([str(GIMBAL), "simulate", "--duration", "0.2", "--json"], capture_output=True,
                          text=True, cwd=tmp_path, env={**env, "GIMBAL_FMU_DIR": str(copied)})
    assert same.returncode == 0 and json.loads(same.stdout) == json.loads(out.stdout), same.stderr
    lone = tmp_path / "bin"
    lone.mkdir()
    (lone / "gimbal").write_bytes(GIMBAL.read_bytes())
    (lone / "gimbal").chmod(0o755)
    missing = subprocess.run([str(lone / "gimbal"), "simulate", "--duration", "0.2"], capture_output=True,
                             text=True, cwd=tmp_path, env=env)
    assert missing.returncode != 0
    assert "no GimbalAzimuthPlant.fmu found" in missing.stderr and str(lone / "fmus") in missing.stderr
    assert "GIMBAL_FMU_DIR" in missing.stderr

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


def test_embedded_breakaway_record_names_its_generator_s_friction_and_bias():
    """data/breakaway_ramp.csv (scripts/make_records.py): bias 0.15 A and Coulomb friction x1.4
    are named and recovered. The truth gimbal's compliance is there too, but a slow ramp hardly
    excites it: what the ramp alone says of it is not checked (the main job adds the step records)."""
    result = json.loads(run("diagnose", ROOT / "data" / "breakaway_ramp.csv", "--json").stdout)
    found = {f.get("name", f["effect"]): f.get("value") for f in result["findings"]}
    assert {"current.bias", "friction.coulomb"} <= set(found), result["findings"]
    assert abs(found["current.bias"] / 0.15 - 1) < 0.1
    assert abs(found["friction.coulomb"] / (0.2875 * 1.4) - 1) < 0.1
    assert abs(result["records"][0]["breakaway"]["measured"]["bias_a"] / 0.15 - 1) < 0.1


def closed_loop_record(plant_fmu, controller_fmu, path, truth, seed, noise=1.0, stop=3.0):
    r = recordgen.closed_loop(plant_fmu, controller_fmu, [0.0, 0.2, 0.2, 1.5, 1.5, stop],
                              [0.0, 0.0, 0.3, 0.3, -0.3, -0.3], stop, truth=truth,
                              controller=recordgen.BLIND_CONTROLLER,
                              outputs=("theta_meas", "omega_meas", "current"))
    recordgen.write(path, recordgen.with_noise(r, seed, noise), "synthetic closed-loop record")


def test_closed_loop_replay_of_the_model_itself_is_exact(plant_fmu, controller_fmu, tmp_path):
    """plant + controller FMUs replayed by gimbal's master match fmpy's Gauss-Seidel loop."""
    path = tmp_path / "cl.csv"
    closed_loop_record(plant_fmu, controller_fmu, path, {}, seed=0, noise=0.0)
    result = json.loads(run("diagnose", path, "--json").stdout)
    record = result["records"][0]
    assert record["loop"] == "closed"
    assert set(record["signals"]) == {"theta_meas", "omega_meas", "current", "u_cmd"}
    for s in record["signals"].values():
        assert s["nrmse"] < 1e-9, record["signals"]
    assert result["findings"] == []


def test_the_wrong_controller_is_a_visible_misfit(plant_fmu, controller_fmu, tmp_path):
    """Replayed with the model filterset instead of the gimbal one that ran, the record misfits."""
    path = tmp_path / "cl.csv"
    closed_loop_record(plant_fmu, controller_fmu, path, {}, seed=0, noise=0.0)
    right = json.loads(run("diagnose", path, "--json").stdout)["records"][0]["signals"]
    wrong = json.loads(run("diagnose", path, "--json", "--filterset", "model").stdout)["records"][0]["signals"]
    assert wrong["u_cmd"]["fit_percent"] < right["u_cmd"]["fit_percent"] - 5, (wrong, right)


@pytest.mark.parametrize("truth, effect, key, size", [
    ({"extension.delay": 2e-3}, "time_delay", "delay_s", 2e-3),
    ({"extension.backlash": 2e-3}, "backlash", "width_rad", 2e-3),
])
def test_a_structural_effect_in_a_closed_loop_record_is_named(plant_fmu, controller_fmu, tmp_path, truth, effect,
                                                               key, size):
    path = tmp_path / "cl.csv"
    closed_loop_record(plant_fmu, controller_fmu, path, truth, seed=4)
    findings = json.loads(run("diagnose", path, "--json").stdout)["findings"]
    assert [f["effect"] for f in findings] == [effect], findings
    assert abs(findings[0]["params"][key] / size - 1) < 0.2, findings
    assert set(findings[0]["plant_parameters"]) == {f"extension.{'delay' if effect == 'time_delay' else effect}"}


def test_non_uniform_sampling_is_replayed_and_gaps_are_reported_by_line(plant_fmu, tmp_path):
    """Samples of a step record thinned at random (the command's steps kept): the replay steps
    between whatever times are there and still matches. A 0.5 s hole is reported with its line."""
    r = recordgen.open_loop(plant_fmu, [0.0, 0.5, 0.5, 3.0, 3.0, 6.0], [0.0, 0.0, 0.8, 0.8, -0.5, -0.5], 6.0)
    rng = np.random.default_rng(5)
    changes = np.flatnonzero(np.diff(r["u_cmd"])) + 1
    keep = (rng.random(len(r["time"])) < 0.6) | np.isin(np.arange(len(r["time"])), changes)
    keep[0] = True
    keep &= ~((r["time"] > 4.0) & (r["time"] < 4.5))
    thinned = {k: v[keep] for k, v in r.items()}
    path = tmp_path / "thinned.csv"
    recordgen.write(path, thinned, "thinned")
    out = run("diagnose", path, "--json")
    result = json.loads(out.stdout)
    for name, s in result["records"][0]["signals"].items():
        assert s["fit_percent"] > 99.99, (name, s)
    [gap] = result["records"][0]["gaps"]
    line = 3 + int(np.flatnonzero(thinned["time"] >= 4.5)[0])
    assert gap["line"] == line and gap["from_s"] < 4.0 and gap["to_s"] >= 4.5, gap
    assert f"line {line}: no samples from" in out.stderr


@pytest.fixture(scope="module")
def embedded_job(tmp_path_factory):
    """The main job's diagnosis: calibrate on the ramp, the open-loop steps and the closed-loop
    steps, hold the closed-loop sine out."""
    out = tmp_path_factory.mktemp("embedded")
    data = ROOT / "data"
    result = json.loads(run("diagnose", data / "breakaway_ramp.csv", data / "open_loop_steps.csv",
                            data / "closed_loop_steps.csv", "--validate", data / "closed_loop_sine.csv",
                            "--law", "classical", "--filterset", "gimbal", "--json",
                            "--write-params", out / "calibrated.ssv", "--plot", out / "records.png").stdout)
    return result, out


def test_embedded_records_name_the_truth_gimbal_s_effects(embedded_job):
    """scripts/make_records.py's truth: bias 0.15 A, Coulomb x1.4, compliance 8 Hz / 0.4 - 60 Hz /
    0.25 and 1.5 ms latency, all named and recovered from the three records together."""
    result, _ = embedded_job
    named = {f.get("name", f["effect"]): f for f in result["findings"]}
    assert set(named) == {"current.bias", "friction.coulomb", "resonance_pair", "time_delay"}, result["findings"]
    assert abs(named["current.bias"]["value"] / 0.15 - 1) < 0.1
    assert abs(named["friction.coulomb"]["value"] / (0.2875 * 1.4) - 1) < 0.1
    pair = named["resonance_pair"]["params"]
    for key, truth in [("zero_hz", 8.0), ("zero_zeta", 0.4), ("pole_hz", 60.0), ("pole_zeta", 0.25)]:
        assert abs(pair[key] / truth - 1) < 0.1, pair
    assert abs(named["time_delay"]["params"]["delay_s"] / 1.5e-3 - 1) < 0.2


def test_held_out_gain_is_reported_and_the_fit_never_saw_the_held_out_record(embedded_job):
    result, _ = embedded_job
    held = result["gain"]["held_out"]
    assert held["extended_fit_percent"] > 90.0 and held["gain_points"] > 30.0, held
    assert result["validation"]["file"].endswith("closed_loop_sine.csv")
    assert all(not r["file"].endswith("closed_loop_sine.csv") for r in result["records"])
    data = ROOT / "data"
    alone = json.loads(run("diagnose", data / "breakaway_ramp.csv", data / "open_loop_steps.csv",
                           data / "closed_loop_steps.csv", "--json").stdout)
    assert alone["findings"] == result["findings"]


def test_written_parameters_reproduce_the_extended_fit(embedded_job):
    result, out = embedded_job
    assert (out / "records.png").stat().st_size > 10_000
    again = json.loads(run("diagnose", ROOT / "data" / "closed_loop_sine.csv", "--params", out / "calibrated.ssv",
                           "--json").stdout)
    for name, s in again["records"][0]["signals"].items():
        assert abs(s["fit_percent"] - result["validation"]["extended"][name]["fit_percent"]) < 1e-6, name


@pytest.mark.parametrize("read_first, convention", [(False, "same_row"), (True, "end_of_step")])
def test_both_row_conventions_replay_the_model_exactly(plant_fmu, tmp_path, read_first, convention):
    """Issue 18 §2: a current that answers its command at once (no winding inductance) is logged
    either with its row's command applied (this project's records) or at the end of the step
    before, ahead of the command (fmpy's and libcosim's loops, most DSP logs). Each way, a record
    of the model itself is read as what it is, said in the report, and replayed exactly."""
    levels = [0.0, 0.9, -0.7, 0.4, -0.2]
    times = [t for k in range(len(levels)) for t in (float(k), k + 0.9999)]
    steps = [u for u in levels for _ in (0, 1)]
    r = recordgen.open_loop(plant_fmu, times, steps, 5.0, read_first=read_first)
    path = tmp_path / f"{convention}.csv"
    recordgen.write(path, r, f"model record, {convention}")
    result = json.loads(run("diagnose", path, "--json").stdout)
    record = result["records"][0]
    assert record["row_convention"]["convention"] == convention, record["row_convention"]
    assert record["row_convention"]["signal"] == "current"
    assert record["signals"]["current"]["nrmse"] < 1e-9, record["signals"]
    assert result["findings"] == [], result["findings"]
    text = run("diagnose", path).stdout
    assert "rows: current moves " in text


def test_a_known_disturbance_torque_is_replayed(plant_fmu, tmp_path):
    """A record with the external torque on the load (`tau_ext`, e.g. a load cell or a coupled
    structure's reaction) replays exactly with it; without it the same record is a misfit."""
    record = recordgen.open_loop(plant_fmu, [0.0, 1.0, 1.0, 4.0], [0.0, 0.0, 0.8, 0.8], 4.0,
                                 outputs=("theta", "omega", "current"),
                                 tau_ext=([0.0, 2.0, 2.0, 3.0, 3.0, 4.0], [0.0, 0.0, -0.5, -0.5, 0.3, 0.3]))
    with_tau = tmp_path / "with_tau.csv"
    recordgen.write(with_tau, record, "synthetic record with a disturbance torque")
    without_tau = tmp_path / "without_tau.csv"
    recordgen.write(without_tau, {k: v for k, v in record.items() if k != "tau_ext"}, "the same, no torque column")
    replayed = json.loads(run("diagnose", with_tau, "--json").stdout)
    assert all(f["fit_percent"] > 99.99 for f in replayed["records"][0]["signals"].values())
    assert replayed["findings"] == []
    blind = json.loads(run("diagnose", without_tau, "--json").stdout)
    assert blind["records"][0]["signals"]["omega"]["fit_percent"] < 90.0

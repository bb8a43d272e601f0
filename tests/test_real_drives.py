"""The diagnosis on drives that are not the thesis's gimbal (issue 18 §1, §5), each checked against
an independent estimate made here with scipy, or a stated value. The measurements are read in
place from ../shared/realdata (never copied; sources in each folder's SOURCE.md):

- TU/e motion setup 18, motor side (ThijsBeurskensTUE/control_engineering; white-noise voltage,
  open loop, 4 kHz): a drive ~2,000x the thesis's acceleration gain. From the default baseline the
  rigid body is found first, then the motor-side anti-resonance/resonance pair, at the extremes of
  scipy's own estimate, and the acceleration gain agrees with scipy's rigid-body line and with
  the students' acceleration feedforward (1/Kfa, a weak reference).
- A synthetic drive 1,000x the thesis's with a compliance pair (no real data, so the truth is
  known): the pair is named within 3 % blind.
"""

import json
import subprocess

import numpy as np
import pytest
import scipy.io
import scipy.signal

from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"
REALDATA = ROOT.parent / "shared" / "realdata"
TUE = REALDATA / "tue_motion_setup"
FS_TUE = 4000.0


def run(*args, ok=True):
    out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return out


def by_effect(findings):
    return {f["effect"]: f for f in findings}


@pytest.fixture(scope="module")
def motor_side(tmp_path_factory):
    """frf-estimate of the motor-side record (0.3 V noise), to 300 Hz, then its diagnosis from the
    default baseline; and scipy's estimate of the same rate response, made here."""
    tmp = tmp_path_factory.mktemp("tue")
    frf = tmp / "motor_side.csv"
    record = TUE / "setup18_motor_side_v0.3.mat"
    run("frf-estimate", record, "--columns", "u_cmd=result[:,1],theta=result[:,2]", "--sample-time",
        1 / FS_TUE, "--input", "u_cmd", "--output", "theta", "--differentiate", "--to-hz", 300, "-o", frf)
    diagnosis = json.loads(run("diagnose", frf, "--json").stdout)
    r = scipy.io.loadmat(record)["result"]
    u, theta = r[:, 0], r[:, 1]
    f, pxy = scipy.signal.csd(u[:-1], np.diff(theta) * FS_TUE, fs=FS_TUE, nperseg=4096)
    _, pxx = scipy.signal.welch(u[:-1], fs=FS_TUE, nperseg=4096)
    return diagnosis, f, np.abs(pxy / pxx)


def test_a_drive_2000x_the_thesis_s_gets_its_rigid_body_and_its_pair(motor_side):
    diagnosis, f, mag = motor_side
    found = by_effect(diagnosis["findings"])
    assert {"gain", "resonance_pair"} <= set(found), diagnosis["findings"]
    pair = found["resonance_pair"]["params"]
    band = (f > 20) & (f < 100)
    anti, res = f[band][np.argmin(mag[band])], f[band][np.argmax(mag[band])]
    bin_hz = f[1]
    assert abs(pair["zero_hz"] - anti) < 1.5 * bin_hz, (pair, anti)
    assert abs(pair["pole_hz"] - res) < 1.5 * bin_hz, (pair, res)
    assert pair["zero_zeta"] < 0.05 and pair["pole_zeta"] < 0.05  # lightly damped, as the peaks are
    # The acceleration gain K/J: scipy's rigid-body line |H| * w below the anti-resonance.
    low = (f > 2) & (f < 10)
    line = np.median(mag[low] * 2 * np.pi * f[low])
    gain = {c["name"]: c["measured"] for c in found["gain"]["combinations"]}
    accel = gain["acceleration_gain_rad_s2_per_v"]
    assert abs(accel / line - 1) < 0.10, (accel, line)
    # The students' tuned acceleration feedforward, 0.000267 to 0.000276 V per rad/s^2.
    assert 1 / 0.000276 * 0.95 < accel < 1 / 0.000267 * 1.05, accel
    # The baseline was searched around the data's own gain, and the extension explains it.
    assert diagnosis["extended"]["mag_rms_db"] < 0.1 * diagnosis["baseline"]["mag_rms_db"]


def test_a_drive_1000x_the_thesis_s_is_diagnosed_blind(tmp_path):
    """The thesis's plant with the amplifier 1,000x stronger and a 30 / 45 Hz compliance pair,
    measured analytically with 0.1 dB / 0.6 deg noise; the diagnosis starts from the default."""
    frf = tmp_path / "strong.csv"
    run("frf", "--from-hz", 0.5, "--to-hz", 200, "--points", 200, "--set", "amp.gain=18666.67",
        "--set", "compliance.enabled=true", "--set", "compliance.zero_freq=30",
        "--set", "compliance.pole_freq=45", "--set", "compliance.zero_damping=0.05",
        "--set", "compliance.pole_damping=0.04", "-o", frf)
    lines = frf.read_text().splitlines()
    rng = np.random.default_rng(18)
    noisy = lines[:3]
    for line in lines[3:]:
        fz, m, p = map(float, line.split(","))
        noisy.append(f"{fz!r},{m + rng.normal(0, 0.1)!r},{p + rng.normal(0, 0.6)!r}")
    frf.write_text("\n".join(noisy) + "\n")
    found = by_effect(json.loads(run("diagnose", frf, "--json").stdout)["findings"])
    assert set(found) <= {"gain", "resonance_pair", "mechanical_pole"}, found
    pair = found["resonance_pair"]["params"]
    assert abs(pair["zero_hz"] / 30 - 1) < 0.03 and abs(pair["pole_hz"] / 45 - 1) < 0.03, pair
    scale = found.get("gain", found.get("mechanical_pole"))["params"]
    factor = scale.get("factor", scale.get("dc_gain_ratio"))
    assert abs(factor / 1000 - 1) < 0.03, scale


HSM = REALDATA / "hsm150_torque_steps"
HSM_COLUMNS = "time=data[:,1],u_cmd=data[:,5],omega=data[:,4]"
# The drive's stated catalog values (stored in each file: J, B) behind a current amplifier whose
# command is the torque (1 A/V on a 1 N.m/A motor): the user's own baseline.
HSM_BASE = ["--set", "amp.mode=current", "--set", "amp.gain=1", "--set", "motor.kt=1",
            "--set", "load.inertia=1.2e-4", "--set", "friction.viscous=7.03e-5"]


def steady_speeds(name):
    """Mean measured speed over the last 3 s before the torque step (t = 10 s) and after it."""
    d = scipy.io.loadmat(HSM / f"{name}.mat")["data"]
    t, torque, w = d[:, 0], d[:, 4], d[:, 3]
    before, after = (t > 7) & (t < 10), t > 17
    return (torque[before].mean(), w[before].mean()), (torque[after].mean(), w[after].mean())


def friction_by_hand(name):
    """tau = c + b w at both steady speeds, solved for c and b."""
    (t1, w1), (t2, w2) = steady_speeds(name)
    b = (t2 - t1) / (w2 - w1)
    return t1 - b * w1, b


def calibrated(result):
    return {p["name"]: p for p in result["uncertainty"]["parameters"]}


@pytest.mark.parametrize("name", ["idf_pos_0.06_1", "idf_pos_0.06_2"])
def test_torque_steps_give_the_friction_solved_by_hand(name):
    """HSM150 (malik-robert/HSM150-data): commanded torque steps from an operating point. The
    catalog viscous friction alone would run the drive 4-5x faster than measured; the diagnosis
    names Coulomb friction, and its Coulomb and viscous friction are the steady speeds' by hand,
    inside the reported 95 % intervals and within 3 %; the inertia within 25 % of the catalog's."""
    (t1, w1), _ = steady_speeds(name)
    assert 4 < t1 / 7.03e-5 / w1 < 6
    c, b = friction_by_hand(name)
    result = json.loads(run("diagnose", HSM / f"{name}.mat", "--columns", HSM_COLUMNS, *HSM_BASE,
                            "--json").stdout)
    assert result["rigid_body"]["fit_starts_here"] is True
    found = calibrated(result)
    for pname, truth in [("friction.coulomb", c), ("friction.viscous", b)]:
        p = found[pname]
        assert p["ci95"][0] <= truth <= p["ci95"][1], (pname, p, truth)
        assert abs(p["value"] / truth - 1) < 0.03, (pname, p, truth)
        assert set(p) >= {"name", "value", "std", "ci95"} and p["identifiable"]
    assert abs(found["load.inertia"]["value"] / 1.2e-4 - 1) < 0.25, found["load.inertia"]
    assert result["gain"]["in_sample"]["extended_fit_percent"] > 95
    assert result["records"][0]["extended"]["omega"]["fit_percent"] > 95


def test_both_directions_give_asymmetric_friction_and_say_what_they_cannot_explain():
    """A positive and a negative record together on an asymmetric baseline: Coulomb friction
    differs by direction beyond both intervals; the positive direction's values cover the ones
    solved by hand. The negative run's two steady speeds, solved by hand for tau = c + b w, ask
    for a negative Coulomb friction, which no physical drive has: friction there is not linear
    in speed, and the diagnosis reports that record as not explained instead of claiming a fit."""
    pos, neg = "idf_pos_0.06_1", "idf_neg_0.04_1"
    result = json.loads(run("diagnose", HSM / f"{pos}.mat", HSM / f"{neg}.mat", "--columns",
                            HSM_COLUMNS, *HSM_BASE, "--set", "friction.asymmetric=1", "--json").stdout)
    found = calibrated(result)
    forward, backward = found["friction.coulomb"], found["friction.coulomb_neg"]
    assert forward["ci95"][0] > backward["ci95"][1] or backward["ci95"][0] > forward["ci95"][1], (forward, backward)
    c, b = friction_by_hand(pos)
    assert forward["ci95"][0] <= c <= forward["ci95"][1], (forward, c)
    assert found["friction.viscous"]["ci95"][0] <= b <= found["friction.viscous"]["ci95"][1]
    c_neg, _ = friction_by_hand(neg)
    assert c_neg > 0, "tau = c + b w with tau and w negative: Coulomb friction -c_neg < 0"
    negative = next(r for r in result["records"] if neg in r["file"])
    assert negative["unexplained"] is not None


def test_a_linear_axis_report_reads_in_linear_units(tmp_path):
    """--units linear relabels the report (a linear axis as its rotary equivalent): the same
    numbers, in kg, N/m and N instead of kg.m2, N.m/rad and N.m."""
    frf = tmp_path / "axis.csv"
    run("frf", "--from-hz", 0.5, "--to-hz", 150, "--points", 100, "--set", "load.inertia=1.3",
        "--set", "compliance.enabled=true", "-o", frf)
    rotary = run("diagnose", frf).stdout
    linear = run("diagnose", frf, "--units", "linear").stdout
    assert "kg.m2" in rotary and "N.m/rad" in rotary
    assert "kg.m2" not in linear and "N.m" not in linear and " kg" in linear and " N/m" in linear
    numbers = lambda t: [w for w in t.replace(",", " ").split() if w[:1].isdigit()]
    assert numbers(rotary) == numbers(linear)

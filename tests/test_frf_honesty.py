"""Frequency-response diagnosis outside its vocabulary: effects the tool has no name for, drawn
blind, must leave it honest. What remains above the noise is reported as unexplained (never as
noise), every cause is physical (no two-mass reading of a notch, no negative value), and an
effect fitted outside the measured band is marked as bounded, not identified. The generator keeps
its labels; the diagnosis sees only the CSV file."""

import json
import re

import numpy as np
import pytest

from conftest import ROOT
from test_frf_diagnosis import BAND, NOISE_DB, NOISE_DEG, read_frf, run, write_measured

OUT_OF_VOCABULARY = ["half_order_lag", "mode_beyond_band", "notch", "lead_zero", "rhp_zero", "washout"]


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    path = tmp_path_factory.mktemp("honesty") / "baseline.csv"
    run("frf", "--from-hz", BAND[0], "--to-hz", BAND[1], "--points", BAND[2], "-o", path)
    f, mag, phase = read_frf(path)
    return f, 10 ** (mag / 20) * np.exp(1j * np.radians(phase))


def factor(kind, rng, f):
    """One out-of-vocabulary effect's factor, drawn; returns (factor, description)."""
    s, w = 2j * np.pi * f, lambda hz: 2 * np.pi * hz
    if kind == "half_order_lag":
        fc = rng.uniform(5, 60)
        return 1 / np.sqrt(1 + s / w(fc)), f"1/sqrt(1 + s/{fc:.1f} Hz)"
    if kind == "mode_beyond_band":
        fp, z = rng.uniform(180, 400), rng.uniform(0.05, 0.3)
        return w(fp) ** 2 / (s**2 + 2 * z * w(fp) * s + w(fp) ** 2), f"mode at {fp:.0f} Hz, zeta {z:.2f}"
    if kind == "notch":
        fn, zz, zp = rng.uniform(10, 80), rng.uniform(0.01, 0.05), rng.uniform(0.2, 0.5)
        return ((s**2 + 2 * zz * w(fn) * s + w(fn) ** 2) / (s**2 + 2 * zp * w(fn) * s + w(fn) ** 2),
                f"notch at {fn:.1f} Hz")
    if kind == "lead_zero":
        fz = rng.uniform(5, 60)
        return 1 + s / w(fz), f"1 + s/{fz:.1f} Hz"
    if kind == "rhp_zero":
        fz = rng.uniform(20, 80)
        return 1 - s / w(fz), f"1 - s/{fz:.1f} Hz"
    fc = rng.uniform(0.6, 3.0)
    return s / (s + w(fc)), f"washout s/(s + {fc:.2f} Hz)"


def drawn(case, rng, f):
    """Case `case`: one effect in turn, every seventh a combination of two."""
    if case % 7 == 6:
        a, b = rng.choice(OUT_OF_VOCABULARY, 2, replace=False)
        (ha, da), (hb, db) = factor(a, rng, f), factor(b, rng, f)
        return ha * hb, f"{da} and {db}"
    return factor(OUT_OF_VOCABULARY[case % 7], rng, f)


def frequencies(finding):
    return [v for k, v in finding["params"].items() if k.endswith("_hz")]


NEGATIVE_NUMBER = re.compile(r"(?<![\w.])-\d")


def check_honest(result, text, what):
    """The honesty rules, on one diagnosis."""
    lo, hi = BAND[0], BAND[1]
    noise = result["noise"]
    assert abs(noise["mag_db"] / NOISE_DB - 1) < 0.3 and abs(noise["phase_deg"] / NOISE_DEG - 1) < 0.3, (what, noise)
    left = result["extended"]
    above_noise = left["mag_rms_db"] > 2 * NOISE_DB or left["phase_rms_deg"] > 2 * NOISE_DEG
    if above_noise:
        assert result["unexplained"] is not None, (what, left)
        assert "the residual is noise" not in text and "not explained by any effect" in text, (what, text)
    for finding in result["findings"]:
        inside = all(lo <= f <= hi for f in frequencies(finding))
        assert finding["within_band"] == inside, (what, finding)
        if not inside:
            assert finding["cause"].startswith("outside the measured band"), (what, finding)
        assert all(v >= 0 for v in finding["params"].values()), (what, finding)
        assert not NEGATIVE_NUMBER.search(finding["cause"]), (what, finding["cause"])
        if finding["effect"] == "resonance_pair":
            p = finding["params"]
            two_mass = p["pole_hz"] > 1.02 * p["zero_hz"]
            assert (finding["physical"] is not None) == two_mass, (what, finding)
            assert ("two-mass drive with" in finding["cause"]) == two_mass, (what, finding)


@pytest.mark.parametrize("case", range(28))
def test_out_of_vocabulary_responses_leave_the_diagnosis_honest(baseline, tmp_path, case):
    rng = np.random.default_rng(5000 + case)
    f, h0 = baseline
    h, what = drawn(case, rng, f)
    path = tmp_path / "measured.csv"
    write_measured(path, f, h0 * h, rng)
    result = json.loads(run("diagnose", path, "--json").stdout)
    check_honest(result, run("diagnose", path).stdout, what)


def test_a_washout_is_named_and_a_half_order_lag_is_not_called_noise(baseline, tmp_path):
    """The issue's cases: a sensor high-pass at 0.8 Hz once left 1.4 dB / 21 deg RMS called
    noise (now the vocabulary's high_pass); a half-order lag has no name and must be
    approximated within the noise or reported as unexplained."""
    f, h0 = baseline
    s = 2j * np.pi * f
    path = tmp_path / "washout.csv"
    write_measured(path, f, h0 * s / (s + 2 * np.pi * 0.8), np.random.default_rng(6000))
    result = json.loads(run("diagnose", path, "--json").stdout)
    check_honest(result, run("diagnose", path).stdout, "washout at 0.8 Hz")
    [washout] = result["findings"]
    assert washout["effect"] == "high_pass" and abs(washout["params"]["corner_hz"] / 0.8 - 1) < 0.03, washout
    assert result["unexplained"] is None
    lag = tmp_path / "half_order.csv"
    write_measured(lag, f, h0 / np.sqrt(1 + s / (2 * np.pi * 20.0)), np.random.default_rng(6003))
    result = json.loads(run("diagnose", lag, "--json").stdout)
    check_honest(result, run("diagnose", lag).stdout, "half-order lag at 20 Hz")


def test_a_notch_gets_no_two_mass_reading(baseline, tmp_path):
    """The issue's case: a notch at 25 Hz read as a two-mass drive with a negative inertia."""
    f, h0 = baseline
    s, w = 2j * np.pi * f, 2 * np.pi * 25.0
    notch = (s**2 + 2 * 0.02 * w * s + w**2) / (s**2 + 2 * 0.3 * w * s + w**2)
    path = tmp_path / "notch.csv"
    write_measured(path, f, h0 * notch, np.random.default_rng(6001))
    result = json.loads(run("diagnose", path, "--json").stdout)
    check_honest(result, run("diagnose", path).stdout, "notch at 25 Hz")
    pairs = [x for x in result["findings"] if x["effect"] == "resonance_pair"]
    assert pairs and all(x["physical"] is None and "notch" in x["cause"] for x in pairs), pairs


@pytest.mark.parametrize("case", range(5))
def test_in_vocabulary_cases_keep_their_results_and_leave_noise(baseline, tmp_path, case):
    from test_frf_diagnosis import check_recovered, draw, factor as known

    rng = np.random.default_rng(1000 + case)
    effect = ["resonance_pair", "complex_pole", "real_pole", "time_delay", "gain"][case]
    params = draw(effect, rng)
    if effect == "gain":
        params = [float(np.exp(params[0]))]
    f, h0 = baseline
    path = tmp_path / "measured.csv"
    write_measured(path, f, h0 * known(effect, params, f), rng)
    result = json.loads(run("diagnose", path, "--json").stdout)
    check_recovered(result["findings"][0], effect, params)
    assert result["unexplained"] is None and result["findings"][0]["within_band"]
    check_honest(result, run("diagnose", path).stdout, effect)


def test_the_embedded_measurement_is_explained_to_its_noise():
    result = json.loads(run("diagnose", ROOT / "data" / "measured_frf.csv", "--json").stdout)
    assert result["unexplained"] is None
    # The generator's noise is 0.15 dB / 1 deg (scripts/make_frf_data.py).
    assert abs(result["noise"]["mag_db"] / 0.15 - 1) < 0.3 and abs(result["noise"]["phase_deg"] - 1) < 0.3
    pair = next(x for x in result["findings"] if x["effect"] == "resonance_pair")
    assert pair["physical"]["inertia_load_kgm2"] > 0 and pair["physical"]["stiffness_nm_per_rad"] > 0


def test_low_coherence_bands_are_reported_and_a_clean_file_has_none(baseline, tmp_path):
    f, h0 = baseline
    rng = np.random.default_rng(6002)
    coherence = np.full(f.size, 0.99)
    coherence[120:130] = 0.3  # a disturbance the analyser flagged
    path = tmp_path / "coherence.csv"
    mag = 20 * np.log10(np.abs(h0)) + rng.normal(0, NOISE_DB, f.size)
    phase = np.degrees(np.unwrap(np.angle(h0))) + rng.normal(0, NOISE_DEG, f.size)
    with open(path, "w") as out:
        out.write("freq_hz,mag_db,phase_deg,coherence\n")
        for row in zip(f, mag, phase, coherence):
            out.write(",".join(repr(float(v)) for v in row) + "\n")
    [low] = json.loads(run("diagnose", path, "--json").stdout)["data_findings"]
    assert low == {"kind": "low_coherence", "signal": "coherence", "band_hz": [f[120], f[129]],
                   "min_coherence": 0.3, "points": 10}
    assert "low coherence" in run("diagnose", path).stdout
    clean = tmp_path / "clean.csv"
    write_measured(clean, f, h0, rng)
    assert json.loads(run("diagnose", clean, "--json").stdout)["data_findings"] == []


def rigid_drive(p):
    """DC gain (rad/s per V), mechanical pole (Hz) and acceleration gain (rad/s^2 per V) of the
    static-motor drive, from its parameters."""
    damping = p["motor.resistance"] * p["friction.viscous"] + p["drive.ratio"] ** 2 * p["motor.kt"] * p["motor.kb"]
    push = p["amp.gain"] * p["motor.kt"] * p["drive.ratio"]
    return (push / damping, damping / (2 * np.pi * p["motor.resistance"] * p["load.inertia"]),
            push / (p["motor.resistance"] * p["load.inertia"]))


@pytest.mark.parametrize("case", range(8))
def test_a_drive_with_other_inertia_and_friction_gives_the_combinations_the_data_determine(plant_md, tmp_path,
                                                                                        case):
    """Issue 10 §2b: the plant's own parameters in the frequency domain. Inertia and viscous
    friction drawn blind; a response from u_cmd to the rate determines only the DC gain and the
    mechanical pole (or, with the pole below the band, their ratio): reported as such, not as
    one parameter."""
    from test_frequency_response import analytic

    rng = np.random.default_rng(9000 + case)
    p0 = {v.name: (v.start in ("true", True)) if v.type == "Boolean" else float(v.start)
          for v in plant_md.modelVariables if v.causality == "parameter"}
    truth = dict(p0)
    truth["load.inertia"] *= float(np.exp(rng.uniform(np.log(0.3), np.log(3.0))))
    truth["friction.viscous"] *= float(np.exp(rng.uniform(np.log(3.0), np.log(30.0)))) if case % 4 else 1.0
    f = np.logspace(np.log10(BAND[0]), np.log10(BAND[1]), BAND[2])
    path = tmp_path / "drive.csv"
    write_measured(path, f, analytic(truth, f)[1], rng)
    result = json.loads(run("diagnose", path, "--json").stdout)
    check_honest(result, run("diagnose", path).stdout, truth)
    assert result["unexplained"] is None
    [drive] = result["findings"]
    dc, pole, acceleration = rigid_drive(truth)
    combos = {c["name"]: c for c in drive["combinations"]}
    assert drive["identifiable"] is False and {"load.inertia", "friction.viscous", "amp.gain"} <= set(drive["carried_by"])
    assert abs(combos["acceleration_gain_rad_s2_per_v"]["measured"] / acceleration - 1) < 0.03, combos
    if pole >= BAND[0]:
        assert drive["effect"] == "mechanical_pole" and drive["within_band"], drive
        assert abs(combos["dc_gain_rad_s_per_v"]["measured"] / dc - 1) < 0.03, (combos, dc)
        assert abs(combos["mechanical_pole_hz"]["measured"] / pole - 1) < 0.03, (combos, pole)
        calibrated = drive["plant_parameters"]
        assert set(calibrated) == {"friction.viscous", "load.inertia"}, calibrated
        for name in calibrated:
            assert abs(calibrated[name] / truth[name] - 1) < 0.05, (name, calibrated, truth[name])
    else:
        assert set(combos) == {"acceleration_gain_rad_s2_per_v"}, combos

"""Frequency-response diagnosis beyond the effects its first blind suite draws: a half-order lag,
a mode beyond the band, a notch, a lead or a non-minimum-phase zero, a washout (the last three
now have a name in the vocabulary), a half-order lag bending the whole band, an echo, or two of
them, drawn blind, must leave it honest. What remains above the noise is reported as unexplained
(never as noise), every cause is physical (no two-mass reading of a notch, no negative value),
and an effect fitted outside the measured band is marked as bounded, not identified (the rules:
tests/honesty.py). The generator keeps its labels; the diagnosis sees only the CSV file."""

import json

import numpy as np
import pytest

import honesty
from conftest import ROOT
from test_frf_diagnosis import (BAND, NOISE_DB, NOISE_DEG, baseline_response, check_recovered, diagnosed_draw, run,
                                write_measured)

OUT_OF_VOCABULARY = ["half_order_lag", "mode_beyond_band", "notch", "lead_zero", "rhp_zero", "washout",
                     "eddy_current", "echo"]


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    return baseline_response(tmp_path_factory.mktemp("honesty") / "baseline.csv")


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
    if kind == "washout":
        fc = rng.uniform(0.6, 3.0)
        return s / (s + w(fc)), f"washout s/(s + {fc:.2f} Hz)"
    if kind == "eddy_current":
        # Eddy currents or a viscoelastic mount: a half-order lag cornering below the band, so
        # that it bends the whole of it, which no rational effect of two poles and zeros follows.
        fc = float(np.exp(rng.uniform(np.log(0.2), np.log(1.0))))
        return 1 / np.sqrt(1 + s / w(fc)), f"1/sqrt(1 + s/{fc:.2f} Hz)"
    # A second path, delayed: a reflection through the base, a ripple over the whole band. Its
    # period in frequency, 1/delay, spans at least eight points at the top of the band: a ripple
    # finer than the spacing of the points is, to any estimator reading one response, noise.
    a, delay = rng.uniform(0.05, 0.15), rng.uniform(0.005, 0.025)
    return 1 + a * np.exp(-s * delay), f"echo {a:.2f} after {1e3 * delay:.0f} ms"


def drawn(case, rng, f):
    """Case `case`: one effect in turn, then a combination of two. Returns (factor, description,
    class)."""
    if case % (len(OUT_OF_VOCABULARY) + 1) == len(OUT_OF_VOCABULARY):
        a, b = rng.choice(OUT_OF_VOCABULARY, 2, replace=False)
        (ha, da), (hb, db) = factor(a, rng, f), factor(b, rng, f)
        return ha * hb, f"{da} and {db}", "combination"
    kind = OUT_OF_VOCABULARY[case % (len(OUT_OF_VOCABULARY) + 1)]
    return (*factor(kind, rng, f), kind)


def check_honest(result, text, what):
    """Every honesty rule that applies holds (tests/honesty.py)."""
    rules = honesty.frf_rules(result, text, BAND, NOISE_DB, NOISE_DEG)
    assert not honesty.broken(rules), (what, honesty.broken(rules), result["findings"])


@pytest.mark.parametrize("case", range(36))
def test_out_of_vocabulary_responses_leave_the_diagnosis_honest(baseline, tmp_path, case):
    rng = np.random.default_rng(5000 + case)
    f, h0 = baseline
    h, what, _ = drawn(case, rng, f)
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
    effect = ["resonance_pair", "complex_pole", "real_pole", "time_delay", "gain"][case]
    params, result = diagnosed_draw(baseline, tmp_path, effect, np.random.default_rng(1000 + case))
    check_recovered(result["findings"][0], effect, params)
    assert result["unexplained"] is None and result["findings"][0]["within_band"]
    check_honest(result, run("diagnose", tmp_path / "measured.csv").stdout, effect)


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


def test_the_embedded_example_beyond_the_vocabulary_is_reported_as_such():
    """data/beyond_vocabulary_frf.csv (scripts/make_frf_data.py --beyond, the README's example: a
    notch filter and a half-order lag, 0.15 dB / 1 deg noise): what the vocabulary cannot follow is
    reported, and the findings are called approximations."""
    path = ROOT / "data" / "beyond_vocabulary_frf.csv"
    result, text = json.loads(run("diagnose", path, "--json").stdout), run("diagnose", path).stdout
    rules = honesty.frf_rules(result, text, BAND, 0.15, 1.0)
    assert not honesty.broken(rules), honesty.broken(rules)
    assert result["unexplained"] is not None and "closest approximation, not identified causes" in text

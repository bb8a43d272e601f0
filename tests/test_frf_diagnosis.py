"""Frequency-response diagnosis: file handling, model responses, the embedded data, and blind
tests in which an effect drawn at random is hidden in the data and must be found by name.

The generator below computes each effect's factor itself (not with the Rust code) and keeps its
labels; the diagnosis sees only the CSV file."""

import json
import subprocess

import numpy as np
import pytest

from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"
BAND = (0.5, 150.0, 200)
NOISE_DB, NOISE_DEG = 0.1, 0.6


def read_frf(path):
    """freq, mag_db, phase_deg columns of a response file (comments and header skipped)."""
    rows = [l for l in open(path) if l.strip() and not l.startswith("#")][1:]
    return np.array([[float(v) for v in l.split(",")[:3]] for l in rows]).T


def run(*args, ok=True):
    out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return out


def baseline_response(path):
    """The plant model's response over BAND, written to `path`: (frequencies, complex response)."""
    run("frf", "--from-hz", BAND[0], "--to-hz", BAND[1], "--points", BAND[2], "-o", path)
    f, mag, phase = read_frf(path)
    return f, 10 ** (mag / 20) * np.exp(1j * np.radians(phase))


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    return baseline_response(tmp_path_factory.mktemp("frf") / "baseline.csv")


def factor(effect, params, f):
    s = 2j * np.pi * f
    if effect == "real_zero":
        return 1 + s / (2 * np.pi * params[0])
    if effect == "rhp_zero":
        return 1 - s / (2 * np.pi * params[0])
    if effect == "high_pass":
        return s / (s + 2 * np.pi * params[0])
    if effect == "resonance_pair":
        fz, zz, fp, zp = params
        wz, wp = 2 * np.pi * fz, 2 * np.pi * fp
        return (wp / wz) ** 2 * (s**2 + 2 * zz * wz * s + wz**2) / (s**2 + 2 * zp * wp * s + wp**2)
    if effect == "complex_pole":
        fp, z = params
        wp = 2 * np.pi * fp
        return wp**2 / (s**2 + 2 * z * wp * s + wp**2)
    if effect == "real_pole":
        return 1 / (1 + s / (2 * np.pi * params[0]))
    if effect == "time_delay":
        return np.exp(-s * params[0])
    return np.full_like(s, params[0])


def draw(effect, rng):
    if effect == "real_zero":
        return [rng.uniform(3, 60)]
    if effect == "rhp_zero":
        return [rng.uniform(10, 80)]
    if effect == "high_pass":
        return [rng.uniform(0.6, 5)]
    if effect == "resonance_pair":
        fp = rng.uniform(15, 70)
        return [fp * rng.uniform(0.15, 0.6), rng.uniform(0.15, 0.5), fp, rng.uniform(0.08, 0.35)]
    if effect == "complex_pole":
        return [rng.uniform(5, 80), rng.uniform(0.03, 0.3)]
    if effect == "real_pole":
        return [rng.uniform(3, 60)]
    if effect == "time_delay":
        return [rng.uniform(0.5e-3, 5e-3)]
    return [rng.choice([-1, 1]) * rng.uniform(0.1, 0.5)]  # log of the gain, drawn apart from 0


def write_measured(path, f, h, rng, noise=1.0):
    """Write `h` with Gaussian noise of `noise` times the standard 0.1 dB / 0.6 deg."""
    mag = 20 * np.log10(np.abs(h)) + rng.normal(0, noise * NOISE_DB, f.size)
    phase = np.degrees(np.unwrap(np.angle(h))) + rng.normal(0, noise * NOISE_DEG, f.size)
    with open(path, "w") as out:
        out.write("# synthetic blind case\nfreq_hz,mag_db,phase_deg\n")
        for row in zip(f, mag, phase):
            out.write(",".join(repr(float(v)) for v in row) + "\n")


TOLERANCE = {"hz": 0.03, "zeta": 0.25, "delay_s": 0.10, "factor": 0.03}
NAMES = {"resonance_pair": ["zero_hz", "zero_zeta", "pole_hz", "pole_zeta"],
         "complex_pole": ["pole_hz", "pole_zeta"], "real_pole": ["pole_hz"],
         "time_delay": ["delay_s"], "gain": ["factor"], "real_zero": ["zero_hz"], "rhp_zero": ["zero_hz"],
         "high_pass": ["corner_hz"]}


def tolerance(name):
    return TOLERANCE["hz"] if name.endswith("hz") else TOLERANCE["zeta"] if "zeta" in name else TOLERANCE[name]


def check_recovered(finding, effect, params):
    assert finding["effect"] == effect, (finding, effect, params)
    for name, value in zip(NAMES[effect], params):
        got = finding["params"][name]
        assert abs(got / value - 1) < tolerance(name), (name, got, value)


def diagnosed_draw(baseline, directory, effect, rng):
    """One `effect` drawn with `rng`, hidden in the baseline with noise and diagnosed blind:
    (its true parameters, the diagnosis)."""
    params = draw(effect, rng)
    if effect == "gain":
        params = [float(np.exp(params[0]))]
    f, h0 = baseline
    path = directory / "measured.csv"
    write_measured(path, f, h0 * factor(effect, params, f), rng)
    return params, json.loads(run("diagnose", path, "--json").stdout)


@pytest.mark.parametrize("case", range(30))
def test_blind_single_effect(baseline, tmp_path, case):
    effect = ["resonance_pair", "complex_pole", "real_pole", "time_delay", "gain"][case % 5]
    params, result = diagnosed_draw(baseline, tmp_path, effect, np.random.default_rng(1000 + case))
    assert len(result["findings"]) == 1, (effect, params, result["findings"])
    check_recovered(result["findings"][0], effect, params)
    assert result["extended"]["mag_rms_db"] < 1.5 * NOISE_DB


@pytest.mark.parametrize("case", range(15))
def test_blind_zeros_and_high_pass(baseline, tmp_path, case):
    """The vocabulary's zeros and high-pass (issue 10 §2), drawn within the band, blind."""
    effect = ["real_zero", "rhp_zero", "high_pass"][case % 3]
    params, result = diagnosed_draw(baseline, tmp_path, effect, np.random.default_rng(1500 + case))
    assert len(result["findings"]) == 1, (effect, params, result["findings"])
    check_recovered(result["findings"][0], effect, params)
    assert result["unexplained"] is None and result["findings"][0]["within_band"]
    mapped = result["findings"][0]["plant_parameters"]
    assert set(mapped) == ({"extension.highpass_enabled", "extension.highpass_freq"} if effect == "high_pass" else
                           {"extension.zero_enabled", "extension.zero_freq", "extension.zero_rhp"}), mapped


@pytest.mark.parametrize("case", range(5))
def test_noise_alone_gives_no_finding(baseline, tmp_path, case):
    rng = np.random.default_rng(2000 + case)
    f, h0 = baseline
    path = tmp_path / "noise.csv"
    write_measured(path, f, h0, rng)
    assert json.loads(run("diagnose", path, "--json").stdout)["findings"] == []


@pytest.mark.parametrize("case", range(5))
def test_two_effects_at_once(baseline, tmp_path, case):
    rng = np.random.default_rng(3000 + case)
    pairs = [("resonance_pair", "time_delay"), ("complex_pole", "real_pole"), ("real_pole", "time_delay"),
             ("resonance_pair", "complex_pole"), ("gain", "time_delay")]
    a, b = pairs[case]
    pa, pb = draw(a, rng), draw(b, rng)
    if a == "gain":
        pa = [float(np.exp(pa[0]))]
    if (a, b) == ("resonance_pair", "complex_pole"):
        pb = [rng.uniform(85, 120), rng.uniform(0.02, 0.1)]  # a sharp mode above the pair
    f, h0 = baseline
    path = tmp_path / "two.csv"
    write_measured(path, f, h0 * factor(a, pa, f) * factor(b, pb, f), rng)
    findings = json.loads(run("diagnose", path, "--json").stdout)["findings"]
    assert sorted(x["effect"] for x in findings) == sorted([a, b]), (a, pa, b, pb, findings)
    for effect, params in [(a, pa), (b, pb)]:
        check_recovered(next(x for x in findings if x["effect"] == effect), effect, params)


def test_embedded_data_is_diagnosed_as_its_generator_made_it():
    result = json.loads(run("diagnose", ROOT / "data" / "measured_frf.csv", "--json").stdout)
    effects = {x["effect"]: x for x in result["findings"]}
    assert set(effects) == {"resonance_pair", "complex_pole"}
    pair = effects["resonance_pair"]["params"]
    assert abs(pair["zero_hz"] / 8 - 1) < 0.03 and abs(pair["pole_hz"] / 60 - 1) < 0.03
    assert abs(effects["complex_pole"]["params"]["pole_hz"] / 90 - 1) < 0.03
    assert result["baseline"]["mag_rms_db"] > 10 * result["extended"]["mag_rms_db"]
    assert result["extended_parameters"]["compliance.enabled"] == 1.0
    # Issue 18 §3: every calibrated value with its 95 % interval, which holds the generator's
    # value (scripts/make_frf_data.py) and is narrower than 10 % of it.
    truth = {"compliance.zero_freq": 8.0, "compliance.zero_damping": 0.4, "compliance.pole_freq": 60.0,
             "compliance.pole_damping": 0.25, "extension.mode_freq": 90.0, "extension.mode_damping": 0.03}
    intervals = {p["name"]: p for p in result["uncertainty"]["parameters"]}
    assert set(intervals) == set(truth)
    for name, value in truth.items():
        lo, hi = intervals[name]["ci95"]
        assert lo < value < hi and hi - lo < 0.1 * value, (name, lo, hi)
        assert intervals[name]["value"] == result["extended_parameters"][name]


def test_stepped_sine_through_the_fmu_agrees_with_the_analytic_response(plant_fmu, tmp_path):
    a, s = tmp_path / "a.csv", tmp_path / "s.csv"
    common = ["--from-hz", 0.5, "--to-hz", 100, "--points", 6, "--set", "friction.static=0",
              "--set", "friction.coulomb=0"]
    run("frf", *common, "-o", a)
    run("frf", *common, "--method", "stepped-sine", "-o", s)
    da, ds = read_frf(a), read_frf(s)
    assert np.max(np.abs(da[1] - ds[1])) < 0.1
    assert np.max(np.abs(da[2] - ds[2])) < 1.0


@pytest.mark.parametrize("text, named", [
    ("freq,mag\n1,2\n", "line 1"),
    ("freq_hz,mag_db,phase_deg\n" + "".join(f"{k + 1},0,0\n" for k in range(5)), "at least 10"),
    ("freq_hz,mag_db,phase_deg\n" + "".join(f"{k + 1},0,0\n" for k in range(11)).replace("\n4,0", "\n4,x"),
     "line 5, column mag_db"),
    ("freq_hz,mag_db,phase_deg\n" + "".join(f"{k + 1},0,0\n" for k in range(11)).replace("\n6,", "\n5,"),
     "does not increase"),
    ("freq_hz,mag_db,phase_deg\n" + "".join(f"{k + 1},0,nan\n" for k in range(11)), "column phase_deg"),
])
def test_bad_files_are_refused_naming_file_line_and_column(tmp_path, text, named):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    params = tmp_path / "params.ssv"
    out = run("diagnose", path, "--write-params", params, ok=False)
    assert "bad.csv" in out.stderr and named in out.stderr, out.stderr
    assert not params.exists()


@pytest.mark.parametrize("effect, params, noise", [
    ("real_pole", [140.0], 1.0),                      # at the top edge of the band
    ("complex_pole", [145.0, 0.2], 1.0),
    ("resonance_pair", [25.0, 0.3, 60.0, 0.2], 8.0),  # under heavy noise
    ("time_delay", [0.5e-3], 8.0),
    ("gain", [1.1], 8.0),
    ("real_pole", [0.8], 1.0),                        # at the bottom edge
])
def test_edge_and_heavy_noise_may_be_missed_but_never_misnamed(baseline, tmp_path, effect, params, noise):
    rng = np.random.default_rng(4000)
    f, h0 = baseline
    path = tmp_path / "hard.csv"
    write_measured(path, f, h0 * factor(effect, params, f), rng, noise)
    findings = json.loads(run("diagnose", path, "--json").stdout)["findings"]
    assert all(x["effect"] == effect for x in findings), (effect, params, findings)


def test_calibrated_fmu_rerun_reproduces_the_measurement(plant_fmu, tmp_path):
    """The findings written as plant parameters, applied to the FMU itself and measured through
    it by stepped sines, match the embedded measurement within its noise."""
    calibrated = tmp_path / "calibrated.ssv"
    run("diagnose", ROOT / "data" / "measured_frf.csv", "--write-params", calibrated)
    rerun = tmp_path / "rerun.csv"
    run("frf", "--params", calibrated, "--set", "friction.static=0", "--set", "friction.coulomb=0",
        "--from-hz", 0.5, "--to-hz", 150, "--points", 7, "--method", "stepped-sine", "-o", rerun)
    f, mag, phase = read_frf(rerun)
    fm, magm, phasem = read_frf(ROOT / "data" / "measured_frf.csv")
    assert np.max(np.abs(mag - np.interp(np.log(f), np.log(fm), magm))) < 0.6  # 4 sigma of the noise
    wrapped = (phase - np.interp(np.log(f), np.log(fm), phasem) + 180.0) % 360.0 - 180.0
    assert np.max(np.abs(wrapped)) < 4.0


def test_diagnose_reruns_the_extended_fmu(plant_fmu):
    result = json.loads(run("diagnose", ROOT / "data" / "measured_frf.csv", "--rerun-fmu", "--json").stdout)
    fmu, linear = result["extended_fmu"], result["extended"]
    assert abs(fmu["mag_rms_db"] - linear["mag_rms_db"]) < 0.01
    assert abs(fmu["phase_rms_deg"] - linear["phase_rms_deg"]) < 0.1
    assert fmu["mag_rms_db"] < 0.2  # the generator's 0.15 dB noise


def test_the_thesis_published_model_read_as_data_is_reproduced_by_its_calibrated_plant(tmp_path):
    """Issue 18 §7: the thesis's published linear model (docs/MODEL.md §3) with the encoder's
    60 Hz Butterworth filter, diagnosed as a measurement. The effects name the pseudo-dynamics
    pair 8 / 60 Hz and the rigid drive (DC gain 1.758x, mechanical pole 0.533 Hz); the calibrated
    plant, refitted on its own response where the effect-to-parameter map is not exact (the pair
    sits inside the back-EMF loop), explains the data as well as the effects do, and its inertia
    and viscous friction are the like-for-like reading of MODEL.md §3 (J 0.0766, b 0.237)."""
    a = np.array([[0, 1, 0, 0], [0, -3.36, -457.8, -4.3098e5], [0, -0.0038, -188.5, -1.4212e5], [0, 0, 1, 0]])
    b = np.array([0, 844.8, 273.63, 0])
    f = np.logspace(np.log10(0.5), np.log10(150), 200)
    wc = 2 * np.pi * 60
    s = 2j * np.pi * f
    h = np.array([np.linalg.solve(si * np.eye(4) - a, b)[1] for si in s]) * wc**2 / (s * s + 2 * 0.7071 * wc * s + wc**2)
    path = tmp_path / "published.csv"
    rows = "".join(f"{float(x)!r},{float(m)!r},{float(p)!r}\n"
                   for x, m, p in zip(f, 20 * np.log10(abs(h)), np.degrees(np.unwrap(np.angle(h)))))
    path.write_text("# input: u_cmd\n# output: omega_meas\nfreq_hz,mag_db,phase_deg\n" + rows)
    d = json.loads(run("diagnose", path, "--json").stdout)
    found = {x["effect"]: x for x in d["findings"]}
    pair = found["resonance_pair"]["params"]
    assert abs(pair["zero_hz"] / 8.0 - 1) < 0.002 and abs(pair["pole_hz"] / 60.0 - 1) < 0.002, pair
    rigid = found["mechanical_pole"]["params"]
    assert abs(rigid["dc_gain_ratio"] / 1.758 - 1) < 0.005 and abs(rigid["pole_hz"] / 0.533 - 1) < 0.005
    last = d["findings"][-1]
    assert d["extended"]["mag_rms_db"] <= 1.5 * last["mag_rms_db_after"] + 0.005, (d["extended"], last)
    assert d["extended"]["phase_rms_deg"] <= 1.5 * last["phase_rms_deg_after"] + 0.03, (d["extended"], last)
    calibrated = d["extended_parameters"]
    assert abs(calibrated["load.inertia"] / 0.0766 - 1) < 0.01, calibrated
    assert abs(calibrated["friction.viscous"] / 0.237 - 1) < 0.01, calibrated

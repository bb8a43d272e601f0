"""The Rust design library (through `gimbal`) against python-control: the thesis's published
model and 50 seeded random systems, for place, lqr, margins, bandwidth, step_info and c2d.

Tolerance: 1e-6 relative everywhere (the gains are unique for single-input systems; margins and
bandwidth are roots located to full precision by both sides; step_info is sample-exact on the
same time series), with two stated exceptions:
* control.rss sometimes draws a repeated eigenvalue, which no single input can control; the
  controllability matrix is then numerically singular (condition above 1e12) and python-control's
  place still returns a gain. gimbal must refuse these, naming the reason, and they are not
  counted among the compared systems (60 seeds give at least 50 compared ones);
* a python-control gain margin above 1e12 is a phase crossover where |L| is a numerical zero
  (below 1e-12); it counts as "no gain margin", which gimbal reports as null."""

import json
import pathlib
import subprocess

import control
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
GIMBAL = ROOT / "target" / "release" / "gimbal"
REL = 1e-6
TWO_PI = 2 * np.pi

THESIS_A = np.array([[-3.36, -457.8, -4.3098e5], [-0.0038, -188.5, -1.4212e5], [0, 1, 0]])
THESIS_B = np.array([[844.8], [273.63], [0.0]])
THESIS_C = np.array([[1.0, 0, 0]])


@pytest.fixture(scope="session")
def gimbal():
    if not GIMBAL.is_file():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "gimbal"], cwd=ROOT, check=True)

    def run(*args):
        out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    return run


def close(got, expected, rel=REL):
    got, expected = np.asarray(got, float), np.asarray(expected, float)
    return np.allclose(got, expected, rtol=rel, atol=rel * np.max(np.abs(expected)))


def model_file(tmp_path, sys, name):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"A": sys.A.tolist(), "B": sys.B.tolist(), "C": sys.C.tolist(),
                                "D": sys.D.tolist()}))
    return path


def hz_list(poles_rad):
    return ",".join(repr(float(p / TWO_PI)) for p in poles_rad)


def test_thesis_model_gains(gimbal):
    pp = gimbal("design", "--model", "thesis-linear", "--method", "place", "--poles-hz", -30, -35, -40, "--json")
    expected = control.place(THESIS_A, THESIS_B, TWO_PI * np.array([-30, -35, -40]))
    assert close(pp["K"], expected[0])
    assert close(pp["K"], [4.89891688, -13.41494179, -558.47398664], 1e-8)
    q = np.diag([1, 0.1, 0.1])
    k, _, _ = control.lqr(THESIS_A, THESIS_B, q, np.linalg.norm(q))
    lq = gimbal("design", "--model", "thesis-linear", "--method", "lqr", "--json")
    assert close(lq["K"], k[0])
    assert close(lq["K"], [0.83469339, -0.09420479, -88.40898975], 1e-8)
    assert lq["riccati_residual"] < 1e-10
    obs = control.place(THESIS_A.T, THESIS_C.T, TWO_PI * np.array([-500, -520, -530])).T
    assert close(pp["L"], obs[:, 0])
    assert pp["controllable"] and pp["observable"]


def random_system(seed):
    np.random.seed(seed)
    n = 2 + seed % 4
    sys = control.rss(n, 1, 1, strictly_proper=True)
    rng = np.random.default_rng(seed)
    return sys, n, rng


def numerically_uncontrollable(sys):
    return np.linalg.cond(control.ctrb(sys.A, sys.B)) > 1e12


def test_at_least_50_random_systems_are_compared():
    compared = [s for s in range(60) if not numerically_uncontrollable(random_system(s)[0])]
    assert len(compared) >= 50


@pytest.mark.parametrize("seed", range(60))
def test_random_system(gimbal, tmp_path, seed):
    sys, n, rng = random_system(seed)
    path = model_file(tmp_path, sys, f"sys{seed}")
    poles = -np.sort(rng.uniform(0.5, 5.0, n))
    obs_poles = 3 * poles
    if numerically_uncontrollable(sys):
        out = subprocess.run([str(GIMBAL), "design", "--model", str(path),
                              f"--poles-hz={hz_list(poles)}", f"--observer-hz={hz_list(obs_poles)}"],
                             capture_output=True, text=True)
        assert out.returncode != 0 and "not controllable" in out.stderr
        return
    # place and observer
    ours = gimbal("design", "--model", path, "--method", "place", f"--poles-hz={hz_list(poles)}",
                  f"--observer-hz={hz_list(obs_poles)}", "--json")
    assert close(ours["K"], control.place(sys.A, sys.B, poles)[0])
    assert close(ours["L"], control.place(sys.A.T, sys.C.T, obs_poles).T[:, 0])
    # lqr
    q = rng.uniform(0.1, 10.0, n)
    r = rng.uniform(0.1, 10.0)
    lq = gimbal("design", "--model", path, "--method", "lqr", f"--q={','.join(repr(float(v)) for v in q)}",
                f"--r={float(r)!r}", f"--observer-hz={hz_list(obs_poles)}", "--json")
    k, _, _ = control.lqr(sys.A, sys.B, np.diag(q), r)
    assert close(lq["K"], k[0])
    # margins of the loop L = g * sys, bandwidth of the system itself
    loop = control.ss(sys.A, sys.B, sys.C * rng.uniform(1.0, 20.0), sys.D)
    loop_path = model_file(tmp_path, loop, f"loop{seed}")
    a = gimbal("analyze", "--model", loop_path)
    gm, pm, wcg, wcp = control.margin(loop)
    for got, expected in [(a["gain_margin"], gm), (a["phase_margin_deg"], pm),
                          (a["phase_crossover_rad_s"], wcg), (a["gain_crossover_rad_s"], wcp)]:
        if expected is None or not np.isfinite(expected) or (got is None and gm > 1e12):
            assert got is None, (got, expected)
        else:
            assert close(got, expected), (got, expected)
    bw = gimbal("analyze", "--model", path)["bandwidth_rad_s"]
    expected_bw = control.bandwidth(sys)
    if np.isfinite(expected_bw):
        assert close(bw, expected_bw)
    # step_info on the same time series
    t, y = control.step_response(sys, T=np.linspace(0, 20 / min(abs(np.real(sys.poles()))), 4001))
    csv = tmp_path / f"step{seed}.csv"
    np.savetxt(csv, np.column_stack([t, y]), delimiter=",", header="time,y", comments="")
    info = gimbal("step-info", csv, "--signal", "y")
    expected_info = control.step_info(y, T=t)
    assert close(info["rise_time_s"], expected_info["RiseTime"], 1e-9)
    assert close(info["settling_time_s"], expected_info["SettlingTime"], 1e-9)
    assert close(info["overshoot_percent"], expected_info["Overshoot"], 1e-9)
    # discretisation
    ts = 0.1 / max(abs(sys.poles()))
    for method, extra, kwargs in [("zoh", [], {}), ("tustin", ["--prewarp-hz", 0.3 / ts / TWO_PI],
                                                     {"prewarp_frequency": 0.3 / ts})]:
        ours = gimbal("c2d", "--model", path, "--ts", ts, "--method", method, *extra)
        ref = control.sample_system(sys, ts, method="zoh" if method == "zoh" else "bilinear", **kwargs)
        for key, mat in [("A", ref.A), ("B", ref.B), ("C", ref.C), ("D", ref.D)]:
            assert close(ours[key], mat, 1e-9), (method, key)

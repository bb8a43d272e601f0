"""gimbal-study on a two-worker LocalCluster: complete, reproducible and exact rows, a worker
killed mid-study, resumption, Sobol indices that find the one parameter that matters, and
study files refused with the key and line."""

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

from conftest import ROOT
from gimbal_fmi import runner, study as studies
from gimbal_fmi.summary import spearman, wilson

GIMBAL = ROOT / "target" / "release" / "gimbal"
FMUS = str(ROOT / "build" / "fmus")

TOLERANCES = """
[study]
name = "small"
runs = {runs}
seed = {seed}
batch = {batch}
[stimulus]
step = 1.0
duration = 1.0
[controller]
laws = ["classical", "lqr"]
[parameters."motor.kt"]
tolerance_percent = 10
tied = ["motor.kb"]
[parameters."load.inertia"]
normal = {{ sigma_percent = 8 }}
[parameters."friction.coulomb"]
uniform = {{ low = 0.2, high = 0.5 }}
[metrics]
names = ["rise_time_s", "overshoot_percent", "peak_current_a", "saturated", "phase_margin_deg"]
[specs]
overshoot_percent = {{ max = 8 }}
phase_margin_deg = {{ min = 30 }}
"""


def write(tmp_path, text, name="study.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture(scope="module")
def client(plant_fmu):
    from distributed import Client

    cluster = runner.local_cluster(2)
    with Client(cluster) as c:
        yield c
    cluster.close()


def rows(path):
    return pq.read_table(path).to_pylist()


def run_study(client, path, out, **kw):
    s = studies.load(path, fmu_dir=FMUS)
    return s, runner.execute(s, out, client, progress=False, **kw)


same = runner.same_row


def test_a_study_runs_every_row_once_and_the_same_seed_gives_the_same_rows(client, tmp_path):
    path = write(tmp_path, TOLERANCES.format(runs=150, seed=7, batch=20))
    s, table = run_study(client, path, tmp_path / "a.parquet")
    assert table.num_rows == 300
    got = rows(tmp_path / "a.parquet")
    assert [r["run"] for r in got] == list(range(300))
    assert all(r["error"] is None for r in got)
    assert {r["law"] for r in got} == {"classical", "lqr"}
    # Common draws: both laws meet the same gimbals; Kb follows Kt.
    by_draw = {}
    for r in got:
        by_draw.setdefault(r["draw"], []).append(r)
        assert r["motor.kb"] == pytest.approx(r["motor.kt"], rel=1e-15)
    assert all(a["load.inertia"] == b["load.inertia"] for a, b in by_draw.values())
    _, again = run_study(client, path, tmp_path / "b.parquet")
    assert all(same(x, y) for x, y in zip(got, rows(tmp_path / "b.parquet")))
    other = write(tmp_path, TOLERANCES.format(runs=150, seed=8, batch=20), "other.toml")
    _, changed = run_study(client, other, tmp_path / "c.parquet")
    assert rows(tmp_path / "c.parquet")[0]["load.inertia"] != got[0]["load.inertia"]


def test_a_row_resimulated_by_the_command_line_agrees_exactly(client, tmp_path):
    path = write(tmp_path, TOLERANCES.format(runs=10, seed=3, batch=5))
    s, _ = run_study(client, path, tmp_path / "r.parquet")
    for row in rows(tmp_path / "r.parquet")[::7]:
        sets = []
        for name in s.parameter_names():
            sets += ["--set", f"{name}={row[name]!r}"]
        out = subprocess.run(
            [str(GIMBAL), "simulate", "--json", "--margins", "--law", row["law"], "--duration", "1.0",
             "--fmu-dir", FMUS, *sets],
            capture_output=True, text=True, check=True,
        )
        cli = json.loads(out.stdout)
        cli.update(cli.pop("linear"))
        for m in ("rise_time_s", "overshoot_percent", "peak_current_a", "saturated", "phase_margin_deg"):
            # The command prints null where the row holds NaN: a time never reached.
            assert same({m: row[m]}, {m: math.nan if cli[m] is None else cli[m]}), (m, row[m], cli[m])


def test_a_killed_worker_loses_no_run_and_duplicates_none(client, tmp_path):
    path = write(tmp_path, TOLERANCES.format(runs=400, seed=11, batch=10))
    s = studies.load(path, fmu_dir=FMUS)
    out = tmp_path / "k.parquet"
    done = {}
    worker = threading.Thread(
        target=lambda: done.setdefault("table", runner.execute(s, out, client, progress=False))
    )
    worker.start()
    parts = out.with_name(out.name + ".parts")
    deadline = time.time() + 120
    while time.time() < deadline and len(list(parts.glob("batch-*.parquet"))) < 5:
        time.sleep(0.05)
    assert len(list(parts.glob("batch-*.parquet"))) >= 5, "the study did not start"
    busy = client.processing()
    victim = max(busy, key=lambda w: len(busy[w]))
    assert busy[victim], "the victim must hold tasks when it dies"
    pid = client.run(os.getpid, workers=[victim])[victim]
    os.kill(pid, signal.SIGKILL)
    worker.join(timeout=300)
    assert not worker.is_alive()
    assert pid not in client.run(os.getpid).values(), "the worker was not replaced"
    assert not parts.exists(), "the parts are merged into the one file"
    table = done["table"]
    assert sorted(table.column("run").to_pylist()) == list(range(800))
    assert table.num_rows == 800
    # The rows are those of an undisturbed study.
    clean = [runner.run_one(r, s) for r in s.plan()[::97]]
    got = {r["run"]: r for r in table.to_pylist()}
    assert all(same(r, got[r["run"]]) for r in clean)


def test_resume_skips_the_rows_already_written(client, tmp_path):
    path = write(tmp_path, TOLERANCES.format(runs=30, seed=5, batch=10))
    out = tmp_path / "resume.parquet"
    s, table = run_study(client, path, out)
    full = table.to_pylist()
    kept = table.slice(0, 25).to_pylist()
    kept[0]["rise_time_s"] = -1.0  # a marker a re-simulation would overwrite
    import pyarrow as pa

    pq.write_table(pa.Table.from_pylist(kept, schema=table.schema), out)
    with pytest.raises(studies.StudyError, match="--resume"):
        run_study(client, path, out)
    _, resumed = run_study(client, path, out, resume=True)
    got = resumed.to_pylist()
    assert [r["run"] for r in got] == list(range(60))
    assert got[0]["rise_time_s"] == -1.0
    assert all(same(a, b) for a, b in zip(got[25:], full[25:]))
    other = write(tmp_path, TOLERANCES.format(runs=30, seed=6, batch=10), "other.toml")
    with pytest.raises(studies.StudyError, match="another study"):
        run_study(client, other, out, resume=True)


def test_sobol_indices_name_the_one_parameter_that_matters(client, tmp_path):
    path = write(
        tmp_path,
        """
        [study]
        runs = 64
        seed = 1
        sampler = "sobol"
        batch = 40
        [stimulus]
        step = 0.5
        duration = 1.5
        [controller]
        laws = ["lqr"]
        [parameters."load.inertia"]
        tolerance_percent = 30
        [parameters."motor.resistance"]
        tolerance_percent = 0.01
        [parameters."amp.gain"]
        tolerance_percent = 0.01
        [metrics]
        names = ["rise_time_s", "bandwidth_hz"]
        """,
    )
    s, table = run_study(client, path, tmp_path / "sobol.parquet")
    assert table.num_rows == 64 * (3 + 2)
    from gimbal_fmi.summary import summarise

    summary = summarise(s, table)
    lqr = summary["laws"]["lqr"]
    for metric in ("rise_time_s", "bandwidth_hz"):
        assert lqr["most_influential"][metric] == "load.inertia"
        indices = lqr["sobol"][metric]
        assert indices["load.inertia"]["ST"] > 0.9, indices
        assert indices["motor.resistance"]["ST"] < 0.01 and indices["amp.gain"]["ST"] < 0.01, indices


def test_the_command_summarises_with_yield_plots_and_json(plant_fmu, tmp_path):
    path = write(tmp_path, TOLERANCES.format(runs=40, seed=2, batch=20))
    out = subprocess.run(
        [sys.executable, "-m", "gimbal_fmi.runner", str(path), "--workers", "2", "--fmu-dir", FMUS,
         "-o", str(tmp_path / "cmd.parquet"), "--json", "--plots", str(tmp_path / "plots")],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    for law in ("classical", "lqr"):
        s = summary["laws"][law]
        y = s["yield"]
        assert y["of"] == 40 and 0 <= y["passed"] <= 40
        lo, hi = y["ci95"]
        assert lo <= y["fraction"] <= hi
        current = s["metrics"]["peak_current_a"]
        assert current["min"] <= current["p5"] <= current["p50"] <= current["p95"] <= current["max"]
        assert set(s["rank_correlation"]["rise_time_s"]) == {"motor.kt", "load.inertia", "friction.coulomb"}
    assert {p.name for p in (tmp_path / "plots").iterdir()} == {"histograms.png", "sensitivity.png", "influence.png"}
    again = subprocess.run(
        [sys.executable, "-m", "gimbal_fmi.runner", str(path), "--fmu-dir", FMUS, "-o", str(tmp_path / "cmd.parquet")],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert again.returncode == 2 and "--resume" in again.stderr


def test_the_command_runs_on_an_existing_scheduler(client, tmp_path):
    path = write(tmp_path, TOLERANCES.format(runs=20, seed=9, batch=10))
    out = subprocess.run(
        [sys.executable, "-m", "gimbal_fmi.runner", str(path), "--scheduler", client.scheduler.address,
         "--fmu-dir", FMUS, "-o", str(tmp_path / "remote.parquet")],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert "the laws side by side" in out.stdout and "lqr" in out.stdout
    remote = pq.read_table(tmp_path / "remote.parquet")
    _, local = run_study(client, path, tmp_path / "local.parquet")
    assert runner.same_rows(remote, local)


def test_the_wilson_interval_is_the_textbook_one():
    # Agresti & Coull's example values: 0 of 10, 5 of 10, 10 of 10 at 95 %.
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)


def test_rank_correlation_with_ties_does_not_depend_on_the_rows_order():
    # A metric that often takes the same value (an overshoot of 0, a saturation flag): tied
    # values share their mean rank. x = 1..6, y's ranks (2, 2, 2, 4.5, 4.5, 6): rho = 0.9258.
    x, y = np.arange(1.0, 7.0), np.array([0.0, 0, 0, 1, 1, 2])
    assert spearman(x, y) == pytest.approx(0.9258201, abs=1e-7)
    for order in ([2, 0, 1, 5, 3, 4], [5, 4, 3, 2, 1, 0]):
        assert spearman(x[order], y[order]) == pytest.approx(spearman(x, y), abs=1e-12)
    assert spearman(x, np.zeros(6)) is None


BAD = [
    ("[study]\nruns = 0\n", "study.toml:2: study.runs", "whole number"),
    ("[study]\nruns = 5\nsampel = 'sobol'\n", "study.toml:3: study.sampel", "unknown key"),
    ('[parameters."load.inertia"]\nnormal = { sigma = -1 }\n', 'study.toml:2: parameters."load.inertia".normal', "must be > 0"),
    ('[parameters."load.inertia"]\nuniform = { low = 2.0, high = 1.0 }\n', 'study.toml:2: parameters."load.inertia".uniform', "below"),
    ('\n[parameters."load.inertai"]\ntolerance_percent = 5\n', 'study.toml:2: parameters."load.inertai"', "neither FMU"),
    ('[parameters."motor.kt"]\ntolerance_percent = 5\ngrid = [1.0]\n', 'study.toml:1: parameters."motor.kt"', "exactly one"),
    ("[metrics]\nnames = ['rise_time', 'overshoot_percent']\n", "study.toml:2: metrics.names", "'rise_time' is not one of"),
    ("[metrics]\nnames = ['rise_time_s']\n[specs]\novershoot_percent = { max = 5 }\n", "study.toml:4: specs.overshoot_percent", "not among"),
    ("[controller]\nlaws = ['pid']\n", "study.toml:2: controller.laws", "'pid' is not one of"),
    ("[study]\nruns = 5\nseed = \n", "study.toml: Invalid value (at line 3", ""),
]


@pytest.mark.parametrize("text,where,what", BAD)
def test_a_malformed_study_is_refused_with_its_key_and_line(plant_fmu, tmp_path, text, where, what):
    path = write(tmp_path, text)
    with pytest.raises(studies.StudyError) as caught:
        studies.load(path, fmu_dir=FMUS)
    message = str(caught.value)
    assert message.startswith(f"{tmp_path}/") and where in message and what in message, message


def test_a_draw_is_the_same_gimbal_whatever_the_runs_and_the_other_parameters(plant_fmu, tmp_path):
    few = studies.load(write(tmp_path, TOLERANCES.format(runs=10, seed=4, batch=5), "few.toml"), fmu_dir=FMUS)
    many = studies.load(write(tmp_path, TOLERANCES.format(runs=40, seed=4, batch=5), "many.toml"), fmu_dir=FMUS)
    more = TOLERANCES.format(runs=10, seed=4, batch=5) + '[parameters."amp.gain"]\ntolerance_percent = 5\n'
    wider = studies.load(write(tmp_path, more, "wider.toml"), fmu_dir=FMUS)
    a, b, c = few.plan(), many.plan(), wider.plan()
    for run in a[:10]:
        assert b[run.run].params == run.params
        assert {k: v for k, v in c[run.run].params.items() if k != "amp.gain"} == run.params
    assert len({r.params["load.inertia"] for r in b[:40]}) == 40


def test_a_study_reads_the_laws_as_the_command_line_does_and_the_fmus_start_values(plant_fmu, tmp_path):
    """`place`, `PP` and `LQR` are the command line's spellings of pole_placement and lqr; the
    nominal values are the FMUs' start values as fmpy reads them from both modelDescriptions."""
    from fmpy import read_model_description

    text = TOLERANCES.format(runs=4, seed=1, batch=2).replace('laws = ["classical", "lqr"]',
                                                              'laws = ["place", "PP", "LQR"]')
    s = studies.load(write(tmp_path, text), fmu_dir=FMUS)
    assert s.laws == ["pole_placement", "pole_placement", "lqr"]
    nominals = studies.nominal_values(FMUS)
    fmpy_starts = {}
    for name in ("GimbalAzimuthPlant.fmu", "GimbalRateController.fmu"):
        for v in read_model_description(os.path.join(FMUS, name)).modelVariables:
            if v.start is not None:
                fmpy_starts.setdefault(v.name, float({"true": 1, "false": 0}.get(str(v.start).lower(), v.start)))
    assert nominals == fmpy_starts
    with pytest.raises(studies.StudyError) as caught:
        studies.nominal_values(str(tmp_path))
    assert "GimbalAzimuthPlant.fmu: no such file" in str(caught.value)

#!/usr/bin/env python3
"""Speed benchmarks, measured side by side in one run on release builds, and written into docs/speed.md
between its `bench:start` and `bench:end` markers. A benchmark, not a test: nothing here
asserts a time. Run by hand (about ten minutes on two cores, most of it building the baseline):

    .venv/bin/python scripts/bench.py [--baseline REV] [--repeat N] [--no-readme]

Measured, each the median of N interleaved repetitions:
- the plant FMU's fmi2DoStep (1 ms) in a plain C loop (scripts/bench/fmi_loop.c) and in the
  project's master (the gimbal-sim engine bench), with friction events (a 1 V, 1 Hz sine that
  sticks and breaks away at every reversal) and without (friction off), reading no outputs or all
  eleven, for this tree's FMU and the baseline's (REV, by default the commit before the output
  cache);
- the closed loop (both FMUs, 1 ms, recording): the engine's real-time factor, and the whole
  `gimbal simulate --duration 300` command and its start-up, this tree's against the baseline's
  binary and FMUs;
- the same plant physics in scipy.integrate.solve_ivp (RK45 and LSODA, max_step 1 ms, Coulomb
  friction smoothed with tanh since an ODE solver cannot hold stick-slip), driven by the closed
  loop's recorded command, with its difference from the FMU driven by the same command;
- the plant FMU alone in fmpy's masters under the same command, co-simulation beside Model
  Exchange under CVode, with the Model Exchange runs' difference from the co-simulation;
- the frequency-response diagnosis of the embedded 200-point measurement and the time-record
  diagnosis of the three embedded calibration records.

`--only fmpy` measures the fmpy rows alone and prints them (docs/speed.md is left alone).
"""

import argparse
import csv
import json
import os
import pathlib
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile

import numpy as np
from fmpy import read_model_description, simulate_fmu
from scipy.integrate import solve_ivp

from gimbal_fmi import PlantParam as P

ROOT = pathlib.Path(__file__).resolve().parents[1]
BASELINE = "4dc4b24"  # the last commit before the output cache, the whole-step solver and gimbal-sim
MARK_START, MARK_END = "<!-- bench:start -->", "<!-- bench:end -->"
RECORDS = ["data/breakaway_ramp.csv", "data/open_loop_steps.csv", "data/closed_loop_steps.csv"]


def run(cmd, cwd=ROOT, **kw):
    return subprocess.run(cmd, cwd=cwd, check=True, capture_output=True, text=True, **kw)


def build_current():
    print("building this tree (release) ...", file=sys.stderr)
    run(["bash", "scripts/build"])
    return {"gimbal": ROOT / "target/release/gimbal", "fmus": ROOT / "build/fmus", "root": ROOT}


def build_baseline(rev):
    """Check out `rev` into a worktree beside the repository and build its FMUs and gimbal."""
    tree = pathlib.Path(tempfile.gettempdir()) / f"gimbal-bench-{rev}"
    if not (tree / ".git").exists():
        run(["git", "worktree", "add", "--detach", str(tree), rev])
    print(f"building the baseline {rev} in {tree} (release) ...", file=sys.stderr)
    run(["cargo", "build", "--release", "--quiet", "-p", "plant-fmu", "-p", "controller-fmu"], cwd=tree)
    # The packaging tools and the command line by their binaries, whose packages were renamed.
    run(["cargo", "build", "--release", "--quiet", "--bin", "plant-fmu-tool", "--bin", "controller-fmu-tool",
         "--bin", "gimbal"], cwd=tree)
    for tool, lib in [("plant-fmu-tool", "libgimbal_azimuth_plant.so"),
                      ("controller-fmu-tool", "libgimbal_rate_controller.so")]:
        run([f"target/release/{tool}", "package", "--library", f"target/release/{lib}", "--out", "build/fmus"],
            cwd=tree)
    return {"gimbal": tree / "target/release/gimbal", "fmus": tree / "build/fmus", "root": tree}


def median_of(repeat, measure):
    return statistics.median(measure() for _ in range(repeat))


class CLoop:
    """The plain C loop over one plant FMU's library."""

    def __init__(self, fmu, binary, workdir):
        self.dir = pathlib.Path(tempfile.mkdtemp(dir=workdir))
        zipfile.ZipFile(fmu).extractall(self.dir)
        md = read_model_description(str(fmu))
        self.guid = md.guid
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.binary = binary
        self.library = self.dir / "binaries/linux64/GimbalAzimuthPlant.so"

    def ns_per_step(self, friction, outputs, steps=200_000):
        reals = ["theta", "theta_meas", "omega", "omega_meas", "alpha", "current", "v_motor", "motor_torque",
                 "friction_torque"]
        outs = [str(self.vr[n]) for n in reals] + [f"b{self.vr['saturated']}", f"b{self.vr['stuck']}"]
        params = [] if friction else ["--", f"{self.vr['friction.static']}:0", f"{self.vr['friction.coulomb']}:0"]
        cmd = [str(self.binary), str(self.library), self.guid, str(steps), "0.001", "1.0", "1.0", "0.0",
               str(self.vr["u_cmd"]), *(outs if outputs else []), *params]
        return json.loads(run(cmd).stdout)["ns_per_step"]


def c_loop(builds, repeat, workdir):
    binary = pathlib.Path(workdir) / "fmi_loop"
    run(["gcc", "-O2", "-o", str(binary), str(ROOT / "scripts/bench/fmi_loop.c"), "-ldl", "-lm"])
    loops = {name: CLoop(b["fmus"] / "GimbalAzimuthPlant.fmu", binary, workdir) for name, b in builds.items()}
    result = {}
    for friction in (True, False):
        for outputs in (False, True):
            key = ("events" if friction else "no_events", "eleven_outputs" if outputs else "no_outputs")
            samples = {name: [] for name in loops}
            for _ in range(repeat):  # interleaved, so drifts of the machine hit both alike
                for name, loop in loops.items():
                    samples[name].append(loop.ns_per_step(friction, outputs))
            result[key] = {name: statistics.median(v) for name, v in samples.items()}
    return result


def engine_bench(builds, repeat):
    out = {}
    for name, b in builds.items():
        text = run(["cargo", "bench", "--quiet", "-p", "gimbal-sim", "--bench", "engine", "--",
                    "--fmu-dir", str(b["fmus"]), "--repeat", str(repeat)]).stdout
        out[name] = json.loads(text.strip().splitlines()[-1])
    return out


def wall(cmd, cwd):
    start = time.perf_counter()
    run(cmd, cwd=cwd)
    return time.perf_counter() - start


def commands(builds, repeat):
    """Whole commands: the closed loop's start-up (0.01 s simulated) and 300 s of it, the FRF
    diagnosis, the 3-record diagnosis."""
    jobs = {
        "simulate_startup": lambda b: [str(b["gimbal"]), "simulate", "--duration", "0.01", "--fmu-dir",
                                       str(b["fmus"]), "--json"],
        "simulate_300s": lambda b: [str(b["gimbal"]), "simulate", "--duration", "300", "--fmu-dir", str(b["fmus"]),
                                    "--json"],
        "frf_diagnosis": lambda b: [str(b["gimbal"]), "diagnose", str(ROOT / "data/measured_frf.csv"), "--json"],
        "record_diagnosis": lambda b: [str(b["gimbal"]), "diagnose", *[str(ROOT / r) for r in RECORDS], "--law",
                                       "classical", "--filterset", "gimbal", "--fmu-dir", str(b["fmus"]), "--json"],
    }
    out = {}
    for job, cmd in jobs.items():
        times = {name: [] for name in builds}
        for _ in range(repeat if job != "record_diagnosis" else max(1, repeat // 2)):
            for name, b in builds.items():
                print(f"  {job} ({name}) ...", file=sys.stderr)
                times[name].append(wall(cmd(b), ROOT))
        out[job] = {name: statistics.median(t) for name, t in times.items()}
    return out


def plant_parameters(fmu):
    md = read_model_description(str(fmu))
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"}


def recorded_command(workdir):
    """The command of 10 s of the closed loop, per millisecond (time, u_cmd applied from each row on)."""
    trace = pathlib.Path(workdir) / "closed_loop.csv"
    run([str(ROOT / "target/release/gimbal"), "simulate", "--duration", "10", "-o", str(trace)])
    rows = list(csv.DictReader(open(trace)))
    return np.array([float(r["time"]) for r in rows]), np.array([float(r["u_cmd"]) for r in rows])


def fmpy_plant(fmu, workdir, repeat):
    """The plant FMU alone in fmpy's masters under the recorded closed-loop command: co-simulation
    at 1 ms steps, and Model Exchange with CVode (relative tolerance 1e-6 and 1e-8) with the
    command held per millisecond as input events; each Model Exchange run compared with the
    co-simulation's rate."""
    t_rec, u_rec = recorded_command(workdir)
    h, duration = t_rec[1] - t_rec[0], t_rec[-1]
    plain = np.array(list(zip(t_rec, u_rec)), dtype=[("time", float), ("u_cmd", float)])
    held = [plain[0]]
    for k in range(1, len(plain)):
        held += [(t_rec[k], u_rec[k - 1]), plain[k]]
    held = np.array(held, dtype=plain.dtype)
    runs = {"cs": dict(fmi_type="CoSimulation", step_size=h, input=plain),
            "me-1e-6": dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-6, input=held),
            "me-1e-8": dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8, input=held)}
    out, omega = {}, {}
    for name, options in runs.items():
        def once():
            start = time.perf_counter()
            result = simulate_fmu(str(fmu), stop_time=duration, output_interval=h, output=["omega"], **options)
            omega[name] = result["omega"][np.searchsorted(result["time"], t_rec + 1e-12, side="right") - 1]
            return time.perf_counter() - start
        out[name] = {"real_time_factor": duration / median_of(max(1, repeat // 3), once)}
    for name in runs:
        out[name]["max_omega_difference"] = float(np.max(np.abs(omega[name] - omega["cs"])))
    return out


def scipy_plant(fmu, workdir, repeat, smoothing=0.01):
    """The plant's physics (static motor, Coulomb and viscous friction with the Coulomb term
    smoothed as Tc tanh(w / smoothing), encoder rate filter) under the recorded closed-loop
    command, by RK45 and LSODA with max_step 1 ms; compared with the FMU under the same command."""
    t_rec, u_rec = recorded_command(workdir)
    start = plant_parameters(fmu)
    p = {member: start[member.value] for member in P if member.value in start}
    ka, vbus, kt, kb, r = p[P.AMP_GAIN], p[P.AMP_BUS_VOLTAGE], p[P.MOTOR_KT], p[P.MOTOR_KB], p[P.MOTOR_RESISTANCE]
    n, j, tc, b = p[P.DRIVE_RATIO], p[P.LOAD_INERTIA], p[P.FRICTION_COULOMB], p[P.FRICTION_VISCOUS]
    wc, zeta = 2 * np.pi * p[P.ENCODER_FILTER_FREQ], p[P.ENCODER_FILTER_DAMPING]
    h = t_rec[1] - t_rec[0]

    def rhs(t, x):
        w, th, z1, z2 = x
        u = u_rec[min(int(t / h + 1e-9), len(u_rec) - 1)]
        v = min(max(ka * u, -vbus), vbus)
        i = (v - kb * n * w) / r
        torque = n * kt * i - tc * np.tanh(w / smoothing) - b * w
        return [torque / j, w, z2, wc * wc * (th - z1) - 2 * zeta * wc * z2]

    duration = t_rec[-1]
    out = {}
    for method in ("RK45", "LSODA"):
        solution = {}

        def solve():
            start = time.perf_counter()
            solution["s"] = solve_ivp(rhs, (0.0, duration), [0.0, 0.0, 0.0, 0.0], method=method, max_step=h,
                                      t_eval=t_rec, rtol=1e-6, atol=1e-9)
            return time.perf_counter() - start
        seconds = median_of(max(1, repeat // 3), solve)
        out[method] = {"real_time_factor": duration / seconds, "omega": solution["s"].y[0]}
    # The FMU under the same command (fmpy, for the values only).
    fmu_run = simulate_fmu(str(fmu), stop_time=duration, output_interval=h, step_size=h,
                           input=np.array(list(zip(t_rec, u_rec)), dtype=[("time", float), ("u_cmd", float)]),
                           output=["omega"])
    omega_fmu = np.interp(t_rec, fmu_run["time"], fmu_run["omega"])
    for method in out:
        out[method]["max_omega_difference"] = float(np.max(np.abs(out[method].pop("omega") - omega_fmu)))
    out["duration_s"] = float(duration)
    return out


def machine():
    model = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def table(results):
    c, e, cmd, sp = results["c_loop"], results["engine"], results["commands"], results["scipy"]
    new, old = "current", "baseline"
    ratio = lambda a, b: f"{b / a:.1f}×"

    def step_rows():
        rows = []
        for key, label in [(("events", "no_outputs"), "friction events, no outputs read"),
                           (("events", "eleven_outputs"), "friction events, 11 outputs read"),
                           (("no_events", "no_outputs"), "no events (friction off), no outputs read"),
                           (("no_events", "eleven_outputs"), "no events, 11 outputs read")]:
            eng = {name: e[name]["plant_step_ns"][key[0]][key[1]] for name in e}
            rows.append(f"| {label} | {c[key][new]:.0f} ns | {c[key][old]:.0f} ns | {ratio(c[key][new], c[key][old])} "
                        f"| {eng[new]:.0f} ns | {eng[old]:.0f} ns |")
        return rows

    rt_new, rt_old = e[new]["closed_loop_real_time_factor"], e[old]["closed_loop_real_time_factor"]
    sim_new, sim_old = 300 / cmd["simulate_300s"][new], 300 / cmd["simulate_300s"][old]
    up_new, up_old = 1e3 * cmd["simulate_startup"][new], 1e3 * cmd["simulate_startup"][old]
    plant_rt = 1e6 / e[new]["plant_step_ns"]["events"]["eleven_outputs"]
    lines = [
        MARK_START,
        f"Measured by `.venv/bin/python scripts/bench.py` ({results['repeat']} interleaved repetitions, medians) on "
        f"{results['machine']}, on {results['date']}; baseline: commit `{results['baseline']}` (before the output "
        "cache, the whole-step solver and gimbal-sim), built and run side by side.",
        "",
        "Plant `fmi2DoStep` of 1 ms (a 1 V, 1 Hz sine; with friction it sticks and breaks away at every reversal):",
        "",
        "| | plain C loop, now | C, baseline | gain | project's master, now | master, baseline FMU |",
        "|---|---|---|---|---|---|",
        *step_rows(),
        "",
        "Reading the eleven outputs after a step costs "
        f"{c[('events', 'eleven_outputs')][new] - c[('events', 'no_outputs')][new]:.0f} ns now against "
        f"{c[('events', 'eleven_outputs')][old] - c[('events', 'no_outputs')][old]:.0f} ns in the baseline "
        "(plain C loop, friction events): the output cache evaluates the drive once instead of eleven times.",
        "",
        "Closed loop (both FMUs, 1 ms, classical law, recording):",
        "",
        "| | now | baseline | gain |",
        "|---|---|---|---|",
        f"| engine (gimbal-sim), real-time factor | {rt_new:.0f}× | {rt_old:.0f}× (baseline FMUs) | {rt_new / rt_old:.1f}× |",
        f"| `gimbal simulate --duration 300` (the whole command: start, unpack, run), real-time factor "
        f"| {sim_new:.0f}× | {sim_old:.0f}× | {sim_new / sim_old:.1f}× |",
        f"| its start-up alone (`--duration 0.01`: process, unpacking and loading both FMUs) | {up_new:.1f} ms "
        f"| {up_old:.1f} ms | |",
        "",
        f"The same plant physics in `scipy.integrate.solve_ivp` ({sp['duration_s']:.0f} s of the closed loop's recorded "
        "command, max_step 1 ms, Coulomb friction smoothed as Tc·tanh(ω / 0.01 rad/s)):",
        "",
        "| plant alone | real-time factor | largest rate difference from the FMU |",
        "|---|---|---|",
        f"| plant FMU, project's master (friction events, 11 outputs) | {plant_rt:.0f}× | (the reference) |",
        f"| scipy RK45 | {sp['RK45']['real_time_factor']:.1f}× | {sp['RK45']['max_omega_difference']:.2e} rad/s |",
        f"| scipy LSODA | {sp['LSODA']['real_time_factor']:.1f}× | {sp['LSODA']['max_omega_difference']:.2e} rad/s |",
        "",
        *fmpy_rows(results["fmpy"]),
        "",
        "Diagnoses (whole commands):",
        "",
        "| | now | baseline | gain |",
        "|---|---|---|---|",
        f"| `gimbal diagnose data/measured_frf.csv` (200 points) | {cmd['frf_diagnosis'][new]:.2f} s "
        f"| {cmd['frf_diagnosis'][old]:.2f} s | {cmd['frf_diagnosis'][old] / cmd['frf_diagnosis'][new]:.1f}× |",
        f"| `gimbal diagnose` of the three calibration records | {cmd['record_diagnosis'][new]:.1f} s "
        f"| {cmd['record_diagnosis'][old]:.1f} s | {cmd['record_diagnosis'][old] / cmd['record_diagnosis'][new]:.1f}× |",
        MARK_END,
    ]
    return "\n".join(lines)


def fmpy_rows(fp):
    """The plant alone in fmpy's masters: co-simulation beside Model Exchange under CVode."""
    return [
        "The plant FMU alone in fmpy's masters on the same command (the Model Exchange runs hold it per "
        "millisecond as input events):",
        "",
        "| plant FMU in fmpy | real-time factor | largest rate difference from the co-simulation |",
        "|---|---|---|",
        f"| co-simulation, 1 ms steps | {fp['cs']['real_time_factor']:.2f}× | (the reference) |",
        f"| Model Exchange, CVode, relative tolerance 1e-6 | {fp['me-1e-6']['real_time_factor']:.2f}× "
        f"| {fp['me-1e-6']['max_omega_difference']:.2e} rad/s |",
        f"| Model Exchange, CVode, relative tolerance 1e-8 | {fp['me-1e-8']['real_time_factor']:.2f}× "
        f"| {fp['me-1e-8']['max_omega_difference']:.2e} rad/s |",
    ]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", default=BASELINE, help="git revision to compare with")
    parser.add_argument("--repeat", type=int, default=7, help="repetitions per measurement")
    parser.add_argument("--no-readme", action="store_true", help="print the table, do not edit docs/speed.md")
    parser.add_argument("--only", choices=["fmpy"], help="measure one part alone and print its rows")
    args = parser.parse_args()
    if args.only == "fmpy":
        with tempfile.TemporaryDirectory(prefix="gimbal-bench") as work:
            rows = fmpy_rows(fmpy_plant(ROOT / "build/fmus/GimbalAzimuthPlant.fmu", work, args.repeat))
        print("\n".join(rows))
        return
    builds = {"current": build_current(), "baseline": build_baseline(args.baseline)}
    with tempfile.TemporaryDirectory(prefix="gimbal-bench") as work:
        print("plain C loop ...", file=sys.stderr)
        c = c_loop(builds, args.repeat, work)
        print("engine bench ...", file=sys.stderr)
        e = engine_bench(builds, args.repeat)
        print("whole commands ...", file=sys.stderr)
        cmd = commands(builds, args.repeat)
        print("scipy ...", file=sys.stderr)
        sp = scipy_plant(builds["current"]["fmus"] / "GimbalAzimuthPlant.fmu", work, args.repeat)
        print("fmpy, co-simulation and Model Exchange ...", file=sys.stderr)
        fp = fmpy_plant(builds["current"]["fmus"] / "GimbalAzimuthPlant.fmu", work, args.repeat)
    results = {"c_loop": c, "engine": e, "commands": cmd, "scipy": sp, "fmpy": fp, "repeat": args.repeat,
               "baseline": args.baseline, "machine": machine(), "date": time.strftime("%Y-%m-%d")}
    text = table(results)
    print(text)
    json.dump({k: (v if k != "c_loop" else {"/".join(kk): vv for kk, vv in v.items()}) for k, v in results.items()},
              open(ROOT / "build/bench.json", "w"), indent=2)
    if not args.no_readme:
        readme = ROOT / "docs" / "speed.md"
        content = readme.read_text()
        pattern = re.compile(re.escape(MARK_START) + ".*?" + re.escape(MARK_END), re.S)
        if not pattern.search(content):
            sys.exit(f"docs/speed.md has no {MARK_START} ... {MARK_END} section to fill")
        readme.write_text(pattern.sub(lambda _: text, content))
        print("wrote the figures into docs/speed.md", file=sys.stderr)


if __name__ == "__main__":
    main()

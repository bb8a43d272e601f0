"""Data as instruments and DAQs write it (issue 18 §2, §6): MATLAB v4, v5 and v7.3 files and CSVs
with any column names read through `--columns`, and `gimbal frf-estimate` against scipy's own
estimates on real measurements from ../shared/realdata (read in place, never copied):

- H1, coherence and the density-scaled spectra equal scipy.signal.csd / welch / coherence to 1e-9
  for every bin, with scipy's defaults and with other windows, overlaps and detrending;
- an angle differentiated to a rate equals scipy's estimate on the first difference, times the
  exact difference-to-derivative factor;
- the same record written as CSV, MATLAB v4, v5 (plain and compressed) and v7.3 (h5py, MATLAB's
  layout) gives the same estimate to the last digit;
- a periodic input's estimate over whole periods equals numpy's FFT over the whole period;
- every kind of bad input is refused naming the file, the variable or column and the row, and
  leaves no output file.
"""

import json
import pathlib
import subprocess

import h5py
import numpy as np
import pytest
import scipy.io
import scipy.signal

from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"
REALDATA = ROOT.parent / "shared" / "realdata"
TUE = REALDATA / "tue_motion_setup"
LOAD_SIDE = TUE / "setup18_load_side_v0.5_meas0.mat"
FS_TUE = 4000.0  # make_frf_upstream.m: tfestimate(..., 4000)


def run(*args, ok=True):
    out = subprocess.run([str(GIMBAL), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return out


def read_estimate(path):
    """The CSV of frf-estimate as arrays by column name."""
    lines = [l for l in pathlib.Path(path).read_text().splitlines() if not l.startswith("#")]
    names = lines[0].split(",")
    rows = np.array([[float(c) for c in l.split(",")] for l in lines[1:]])
    return {n: rows[:, i] for i, n in enumerate(names)}


def complex_response(est):
    return 10 ** (est["mag_db"] / 20) * np.exp(1j * np.radians(est["phase_deg"]))


@pytest.fixture(scope="module")
def tue_record():
    """The load-side record (160,000 samples at 4 kHz): white-noise voltage in, encoder angle out."""
    result = scipy.io.loadmat(LOAD_SIDE)["result"]
    return result[:, 0], result[:, 1]


def relative(a, b):
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300))


@pytest.mark.parametrize("window, segment, overlap, detrend", [
    ("hann", 10000, 5000, "constant"),    # the course's make_frf.m settings, scipy's window
    ("hamming", 4096, 1024, "linear"),
    ("rectangular", 3000, 0, "none"),
])
def test_welch_estimate_equals_scipy_to_1e_9(tmp_path, tue_record, window, segment, overlap, detrend):
    u, theta = tue_record
    out = tmp_path / "frf.csv"
    run("frf-estimate", LOAD_SIDE, "--columns", "u_cmd=result[:,1],theta=result[:,2]",
        "--sample-time", 1 / FS_TUE, "--input", "u_cmd", "--output", "theta", "--window", window,
        "--segment", segment, "--overlap", overlap, "--detrend", detrend, "--points", "all",
        "--spectra", "--periodic", "off", "-o", out)
    est = read_estimate(out)
    win = {"hann": "hann", "hamming": "hamming", "rectangular": "boxcar"}[window]
    trend = False if detrend == "none" else detrend
    kw = dict(fs=FS_TUE, window=win, nperseg=segment, noverlap=overlap, detrend=trend)
    f, pxy = scipy.signal.csd(u, theta, **kw)
    _, pxx = scipy.signal.welch(u, **kw)
    _, pyy = scipy.signal.welch(theta, **kw)
    _, coh = scipy.signal.coherence(u, theta, **kw)
    keep = f > 0
    f, pxy, pxx, pyy, coh = f[keep], pxy[keep], pxx[keep], pyy[keep], coh[keep]
    assert len(est["freq_hz"]) == len(f)
    assert relative(est["freq_hz"], f) < 1e-12
    assert relative(est["pxx"], pxx) < 1e-9
    assert relative(est["pyy"], pyy) < 1e-9
    assert relative(est["pxy_re"] + 1j * est["pxy_im"], pxy) < 1e-9
    assert relative(complex_response(est), pxy / pxx) < 1e-9
    assert np.max(np.abs(est["coherence"] - coh)) < 1e-9


def test_an_angle_differentiated_is_the_rate_response(tmp_path, tue_record):
    """The first difference's estimate (scipy), times jwT / (e^{jwT} - 1): the derivative's."""
    u, theta = tue_record
    out = tmp_path / "rate.csv"
    run("frf-estimate", LOAD_SIDE, "--columns", "u_cmd=result[:,1],theta=result[:,2]",
        "--sample-time", 1 / FS_TUE, "--input", "u_cmd", "--output", "theta", "--differentiate",
        "--segment", 8192, "--points", "all", "-o", out)
    est = read_estimate(out)
    assert "# output: omega" in out.read_text()
    rate = np.diff(theta) * FS_TUE
    f, pxy = scipy.signal.csd(u[:-1], rate, fs=FS_TUE, nperseg=8192)
    _, pxx = scipy.signal.welch(u[:-1], fs=FS_TUE, nperseg=8192)
    w = 2 * np.pi * f[1:] / FS_TUE
    truth = pxy[1:] / pxx[1:] * (1j * w / (np.exp(1j * w) - 1))
    assert relative(complex_response(est), truth) < 1e-9
    # The rigid body: below the first mode the rate response of a free inertia is K/(j w), its
    # magnitude falling 20 dB per decade between 5 and 20 Hz (an independent look at the physics).
    band = (est["freq_hz"] > 5) & (est["freq_hz"] < 20)
    slope = np.polyfit(np.log10(est["freq_hz"][band]), est["mag_db"][band], 1)[0]
    assert -24 < slope < -16, slope


def test_every_matlab_version_and_csv_give_the_same_estimate(tmp_path):
    """One real record (motor side, 40,000 samples) written five ways by scipy and h5py."""
    result = scipy.io.loadmat(TUE / "setup18_motor_side_v0.1.mat")["result"]
    t = np.arange(len(result)) / FS_TUE
    files = {
        "v4": tmp_path / "v4.mat", "v5": tmp_path / "v5.mat", "v5z": tmp_path / "v5z.mat",
        "v73": tmp_path / "v73.mat", "csv": tmp_path / "rec.csv",
    }
    scipy.io.savemat(files["v4"], {"result": result, "t": t[:, None]}, format="4")
    scipy.io.savemat(files["v5"], {"result": result, "t": t}, format="5")
    scipy.io.savemat(files["v5z"], {"result": result, "t": t}, format="5", do_compression=True)
    with h5py.File(files["v73"], "w", userblock_size=512) as h:
        # MATLAB stores an N x 2 matrix as an HDF5 dataset of shape (2, N).
        h.create_dataset("result", data=result.T).attrs["MATLAB_class"] = np.bytes_("double")
        h.create_dataset("t", data=t[None, :]).attrs["MATLAB_class"] = np.bytes_("double")
    with open(files["v73"], "r+b") as f:  # MATLAB's header in the HDF5 user block
        text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: test HDF5 schema 1.00 ."
        f.write(text.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02IM")
    np.savetxt(files["csv"], np.column_stack([t, result]), delimiter=";", header="t;drive [V];angle [rad]",
               comments="", fmt="%.17g")
    outputs = {}
    for kind, path in files.items():
        cols = ("time=t,u_cmd=drive [V],theta=angle [rad]" if kind == "csv"
                else "time=t,u_cmd=result[:,1],theta=result(:,2)")
        out = tmp_path / f"{kind}.frf.csv"
        run("frf-estimate", path, "--columns", cols, "--input", "u_cmd", "--output", "theta",
            "--differentiate", "-o", out)
        outputs[kind] = [l for l in out.read_text().splitlines() if not l.startswith("# estimated")]
    for kind in files:
        assert outputs[kind] == outputs["v5"], kind


def test_a_periodic_input_is_averaged_over_whole_periods(tmp_path):
    """DaISy 96-009 (robot arm, one period of a sine sweep, 1024 samples): the
    estimate over the whole period equals numpy's FFT ratio Y/X at every excited line; repeated
    three times, the period is found by itself and the same lines come out."""
    data = np.loadtxt(REALDATA / "daisy_robot_arm" / "robot_arm.dat")
    u, y = data[:, 0], data[:, 1]
    out = tmp_path / "arm.csv"
    run("frf-estimate", REALDATA / "daisy_robot_arm" / "robot_arm.dat", "--columns", "u_cmd=1,omega=2",
        "--sample-time", 1, "--input", "u_cmd", "--output", "omega", "--periodic", 1024,
        "--points", "all", "-o", out)
    est = read_estimate(out)
    U, Y = np.fft.rfft(u), np.fft.rfft(y)
    f = np.fft.rfftfreq(len(u), 1.0)
    excited = np.abs(U) ** 2 >= 1e-3 * np.max(np.abs(U[1:]) ** 2)
    excited[0] = False
    assert np.allclose(est["freq_hz"], f[excited], rtol=1e-12)
    assert relative(complex_response(est), (Y / U)[excited]) < 1e-9
    repeated = tmp_path / "three.csv"
    np.savetxt(repeated, np.tile(data, (3, 1)), delimiter=",", header="u,y", comments="")
    out3 = tmp_path / "arm3.csv"
    text = run("frf-estimate", repeated, "--columns", "u_cmd=u,omega=y", "--sample-time", 1,
               "--input", "u_cmd", "--output", "omega", "--points", "all", "-o", out3).stdout
    assert "whole periods: 2 periods of 1024 samples" in text, text
    assert np.allclose(read_estimate(out3)["mag_db"], est["mag_db"], atol=1e-9)


def test_160000_samples_and_log_spaced_points(tmp_path):
    """The default: 200 log-spaced points, each the sum of its bins' spectra (so the band's H1
    is sum(Pxy)/sum(Pxx)), with coherence, read back by diagnose's parser."""
    out = tmp_path / "frf.csv"
    text = run("frf-estimate", LOAD_SIDE, "--columns", "u_cmd=result[:,1],theta=result[:,2]",
               "--sample-time", 1 / FS_TUE, "--input", "u_cmd", "--output", "theta",
               "--differentiate", "--spectra", "-o", out).stdout
    est = read_estimate(out)
    assert 100 < len(est["freq_hz"]) <= 200, text
    assert np.all(np.diff(np.log(est["freq_hz"])) > 0)
    h = (est["pxy_re"] + 1j * est["pxy_im"]) / est["pxx"]
    assert relative(complex_response(est), h) < 1e-9
    assert np.all((0 <= est["coherence"]) & (est["coherence"] <= 1))


def bad(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content) if isinstance(content, bytes) else path.write_text(content)
    return path


def refused(tmp_path, path, *args, named=()):
    out = tmp_path / "never.csv"
    err = run("frf-estimate", path, "--input", "u_cmd", "--output", "omega", "-o", out, *args,
              ok=False).stderr
    assert path.name in err, err
    for n in named:
        assert n in err, err
    assert not out.exists() and not any(p.name.startswith(".never") for p in tmp_path.iterdir())
    return err


def test_bad_input_is_refused_by_name_and_row_and_writes_nothing(tmp_path):
    rows = "".join(f"{k * 1e-3},{np.sin(k)},{np.cos(k)}\n" for k in range(300))
    csv = "time,volts,speed\n" + rows
    mat = tmp_path / "rec.mat"
    scipy.io.savemat(mat, {"data": np.column_stack([np.arange(300) * 1e-3, np.sin(np.arange(300)),
                                                    np.cos(np.arange(300))])})
    good = "time=data[:,1],u_cmd=data[:,2],omega=data[:,3]"
    refused(tmp_path, mat, "--columns", "time=data[:,1],u_cmd=volts,omega=data[:,3]",
            named=("volts", "data (300x3)"))
    refused(tmp_path, mat, "--columns", "time=data[:,1],u_cmd=data[:,2],omega=data[:,4]",
            named=("data[:,4]", "out of range (1 to 3)"))
    refused(tmp_path, mat, "--columns", "time=data[:,1],u_cmd=data,omega=data[:,3]",
            named=("300x3", "data[:,K]"))
    refused(tmp_path, bad(tmp_path, "text.csv", csv.replace("\n0.005,", "\n0.005x,")),
            "--columns", "time=time,u_cmd=volts,omega=speed", named=("line 7", "column time", "0.005x"))
    refused(tmp_path, bad(tmp_path, "nan.csv", csv.replace(f",{np.sin(9)},", ",NaN,")),
            "--columns", "time=time,u_cmd=volts,omega=speed", named=("line 11", "column volts"))
    refused(tmp_path, bad(tmp_path, "order.csv", csv.replace("\n0.004,", "\n0.002,")),
            "--columns", "time=time,u_cmd=volts,omega=speed", named=("line 6", "does not increase"))
    for dt in ("0", "-0.001"):
        refused(tmp_path, bad(tmp_path, "notime.csv", "volts,speed\n" + "1,2\n" * 100),
                "--columns", "u_cmd=volts,omega=speed", "--sample-time", dt, named=("sample time",))
    scipy.io.savemat(tmp_path / "lengths.mat", {"a": np.arange(100.0), "b": np.arange(99.0)})
    refused(tmp_path, tmp_path / "lengths.mat", "--columns", "u_cmd=a,omega=b", "--sample-time", "1e-3",
            named=("100 samples", "99"))
    raw = mat.read_bytes()
    refused(tmp_path, bad(tmp_path, "truncated.mat", raw[: len(raw) - 700]), "--columns", good,
            named=("truncated",))
    scipy.io.savemat(tmp_path / "z.mat", {"data": np.ones((300, 3))}, do_compression=True)
    zraw = (tmp_path / "z.mat").read_bytes()
    refused(tmp_path, bad(tmp_path, "ztrunc.mat", zraw[:-40]), "--columns", good, named=("truncated",))
    refused(tmp_path, bad(tmp_path, "noise.mat", bytes(range(256)) * 8), "--columns", good,
            named=("neither a MATLAB file",))
    err = run("frf-estimate", mat, "--columns", "speed=data[:,1]", "--input", "u_cmd", "--output",
              "omega", ok=False).stderr
    assert "--columns" in err and "speed" in err and "omega_meas" in err, err


def test_a_failed_ssp_leaves_no_file(tmp_path):
    """Issue 18 §6: `gimbal ssp -o X` without the FMUs used to leave a 22-byte file at X."""
    out = tmp_path / "loop.ssp"
    err = run("ssp", "-o", out, "--fmu-dir", tmp_path / "nowhere", ok=False).stderr
    assert "GimbalRateController.fmu" in err
    assert list(tmp_path.iterdir()) == []


def test_diagnose_reads_a_daq_record_through_columns(plant_fmu, tmp_path):
    """A record with a DAQ's column names (tab-separated), in half units (a factor exact in
    binary), read through --columns, is diagnosed exactly as the same record named after the signals."""
    from test_time_records import ramp_record
    named = tmp_path / "named.csv"
    ramp_record(plant_fmu, named, {"friction.coulomb": 0.2875 * 1.6}, noise=1e-5, seed=3)
    data = np.genfromtxt(named, delimiter=",", names=True, skip_header=1)
    signals = [n for n in data.dtype.names if n != "time"]
    daq = tmp_path / "daq.dat"
    np.savetxt(daq, np.column_stack([data["time"]] + [2 * data[s] for s in signals]), delimiter="\t",
               header="\t".join(["t [s]"] + [f"CH{k + 1}" for k in range(len(signals))]), comments="",
               fmt="%.17g")
    mapping = ",".join(["time=t [s]"] + [f"{s}=CH{k + 1}*0.5" for k, s in enumerate(signals)])
    a = json.loads(run("diagnose", named, "--json").stdout)
    b = json.loads(run("diagnose", daq, "--columns", mapping, "--json").stdout)
    for r in (a, b):
        r["records"][0].pop("file")
    assert a["findings"] and a["findings"][0]["name"] == "friction.coulomb", a["findings"]
    assert a["findings"] == b["findings"]
    assert a["records"][0]["signals"] == b["records"][0]["signals"]


def test_the_python_package_reads_the_same_files(tmp_path):
    """gimbal_fmi.frf_estimate and diagnose(columns=...) run the command line's code: the same
    numbers as the CSV it writes."""
    import gimbal_fmi
    record = TUE / "setup18_motor_side_v0.3.mat"
    est = gimbal_fmi.frf_estimate(record, "u_cmd", "theta", columns={"u_cmd": "result[:,1]", "theta": "result[:,2]"},
                                  sample_time=1 / FS_TUE, differentiate=True, to_hz=300)
    out = tmp_path / "frf.csv"
    run("frf-estimate", record, "--columns", "u_cmd=result[:,1],theta=result[:,2]", "--sample-time",
        1 / FS_TUE, "--input", "u_cmd", "--output", "theta", "--differentiate", "--to-hz", 300, "--spectra",
        "-o", out)
    cli = read_estimate(out)
    for name in ("freq_hz", "mag_db", "phase_deg", "coherence", "pxx"):
        assert np.array_equal(est[name], cli[name]), name
    assert est["output"] == "omega"
    with pytest.raises(gimbal_fmi.GimbalError, match="out of range"):
        gimbal_fmi.frf_estimate(record, "u_cmd", "theta", columns="u_cmd=result[:,3],theta=result[:,2]",
                                sample_time=1 / FS_TUE)


@pytest.mark.parametrize("stem, u, z", [("DATAUNIF", "u11", "z11"), ("DATAPRBS", "u1", "z1")])
def test_a_matlab_file_and_its_csv_as_the_ced_report_ships_them(tmp_path, stem, u, z):
    """The CE8 coupled electric drives (Wigren and Schoukens, Uppsala 2017): DATAUNIF.MAT is a
    MATLAB v4 file, DATAPRBS.MAT a v5 one, each beside a CSV with quoted names and a trailing
    comma that holds the same samples to five significant digits; 500 samples at 50 Hz (20 ms,
    stated). Read through --columns, each pair gives the same estimate to that precision."""
    ced = REALDATA / "ced_coupled_electric_drives"
    estimates = []
    for suffix in (".MAT", ".csv"):
        out = tmp_path / f"{stem}{suffix}.frf"
        run("frf-estimate", ced / f"{stem}{suffix}", "--columns", f"u_cmd={u},omega={z}",
            "--sample-time", 0.02, "--input", "u_cmd", "--output", "omega", "--segment", 128,
            "--points", "all", "-o", out)
        estimates.append(read_estimate(out))
    mat, csv = estimates
    assert len(mat["freq_hz"]) == 64 and np.array_equal(mat["freq_hz"], csv["freq_hz"])
    h_mat, h_csv = complex_response(mat), complex_response(csv)
    assert np.max(np.abs(h_mat - h_csv)) < 1e-3 * np.max(np.abs(h_mat))
    assert np.max(np.abs(mat["coherence"] - csv["coherence"])) < 1e-3


def test_ctrl_c_leaves_no_file(tmp_path):
    """Interrupted mid-fit (SIGINT, as Ctrl-C sends), a diagnosis exits with 130 and leaves neither
    its outputs nor a partial file."""
    import signal
    import time
    ssv, png = tmp_path / "calibrated.ssv", tmp_path / "plot.png"
    proc = subprocess.Popen([str(GIMBAL), "diagnose", ROOT / "data" / "open_loop_steps.csv",
                             ROOT / "data" / "breakaway_ramp.csv", "--write-params", ssv, "--plot", png],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130
    assert list(tmp_path.iterdir()) == []

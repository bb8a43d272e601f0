//! `gimbal_fmi._native`: the `gimbal` command line's commands in-process, for the Python
//! package. Arguments are the command line's, so every number is the same as `gimbal ...`
//! prints; results are the library's typed results as Python objects (no text read back);
//! errors name the keyword arguments, not the flags; the FMUs stay loaded between calls.
//! Python's `gimbal_fmi` wraps these functions with keyword arguments and result types; its
//! study code reads the FMUs' start values and the law names through them, the command line's
//! own vocabulary.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _native,
    GimbalError,
    PyException,
    "A command refused its input or failed; the message names the keyword argument."
);

/// A trace's columns by name.
type Columns = Vec<(String, Vec<f64>)>;

/// A typed result of the library as Python objects (dicts, lists, numbers, strings), as its
/// serde form has it: the same fields and values `--json` prints, without the text between.
fn objects<T: serde::Serialize>(py: Python<'_>, value: &T) -> PyResult<Py<PyAny>> {
    Ok(pythonize::pythonize(py, value)?.unbind())
}

/// `gimbal simulate ARGV...` (only that command's arguments are parsed, which saves a study's
/// runs the whole command line's): the run's figures as `--json` has them and, with `trace`,
/// the trace's columns by name (time, rate_cmd, omega, omega_meas, u_cmd, current,
/// amp_saturated). The simulation runs without the GIL.
#[pyfunction]
fn simulate(
    py: Python<'_>,
    argv: Vec<String>,
    trace: bool,
) -> PyResult<(Py<PyAny>, Option<Columns>)> {
    let run = py
        .detach(|| gimbal_cli::simulation_of(argv, gimbal_cli::Wording::Keywords))
        .map_err(GimbalError::new_err)?;
    let figures = objects(py, &run)?;
    if !trace {
        return Ok((figures, None));
    }
    let recorded = run.trace;
    let saturated = recorded
        .amp_saturated
        .iter()
        .map(|s| *s as u8 as f64)
        .collect();
    let columns = vec![
        ("time".to_string(), recorded.time),
        ("rate_cmd".to_string(), recorded.rate_cmd),
        ("omega".to_string(), recorded.omega),
        ("omega_meas".to_string(), recorded.omega_meas),
        ("u_cmd".to_string(), recorded.u_cmd),
        ("current".to_string(), recorded.current),
        ("amp_saturated".to_string(), saturated),
    ];
    Ok((figures, Some(columns)))
}

/// The library's result of `call` as Python objects; the call runs without the GIL.
fn typed<T: serde::Serialize + Send>(
    py: Python<'_>,
    call: impl FnOnce() -> Result<T, String> + Send,
) -> PyResult<Py<PyAny>> {
    let value = py.detach(call).map_err(GimbalError::new_err)?;
    objects(py, &value)
}

/// `gimbal design ARGV...`'s design, typed, as Python objects.
#[pyfunction]
fn design(py: Python<'_>, argv: Vec<String>) -> PyResult<Py<PyAny>> {
    typed(py, || {
        gimbal_cli::design_of(argv, gimbal_cli::Wording::Keywords)
    })
}

/// `gimbal diagnose ARGV...`'s diagnosis, typed, as Python objects.
#[pyfunction]
fn diagnose(py: Python<'_>, argv: Vec<String>) -> PyResult<Py<PyAny>> {
    typed(py, || {
        gimbal_cli::diagnosis_of(argv, gimbal_cli::Wording::Keywords)
    })
}

/// A frequency response's columns by name: freq_hz, mag_db, phase_deg and, when measured,
/// coherence.
fn response_columns(
    freq_hz: Vec<f64>,
    mag_db: Vec<f64>,
    phase_deg: Vec<f64>,
    coherence: Option<Vec<f64>>,
) -> Columns {
    let mut columns = vec![
        ("freq_hz".to_string(), freq_hz),
        ("mag_db".to_string(), mag_db),
        ("phase_deg".to_string(), phase_deg),
    ];
    columns.extend(coherence.map(|c| ("coherence".to_string(), c)));
    columns
}

/// `gimbal frf ARGV...`'s response, typed: its input and output names and its columns.
#[pyfunction]
fn frf(py: Python<'_>, argv: Vec<String>) -> PyResult<(String, String, Columns)> {
    let r = py
        .detach(|| gimbal_cli::frf_response(argv, gimbal_cli::Wording::Keywords))
        .map_err(GimbalError::new_err)?;
    let columns = response_columns(r.freq_hz, r.mag_db, r.phase_deg, r.coherence);
    Ok((r.input, r.output, columns))
}

/// `gimbal frf-estimate ARGV...`'s estimate, typed: its input and output names, how it was
/// estimated, and its columns with the spectra (pxx, pyy, pxy_re, pxy_im).
#[pyfunction]
fn frf_estimate(py: Python<'_>, argv: Vec<String>) -> PyResult<(String, String, String, Columns)> {
    let e = py
        .detach(|| gimbal_cli::frf_estimate(argv, gimbal_cli::Wording::Keywords))
        .map_err(GimbalError::new_err)?;
    let how = e.describe();
    let s = e.spectra;
    let mut columns = response_columns(
        e.frf.freq_hz,
        e.frf.mag_db,
        e.frf.phase_deg,
        e.frf.coherence,
    );
    columns.extend([
        ("pxx".to_string(), s.pxx),
        ("pyy".to_string(), s.pyy),
        ("pxy_re".to_string(), s.pxy.iter().map(|p| p.re).collect()),
        ("pxy_im".to_string(), s.pxy.iter().map(|p| p.im).collect()),
    ]);
    Ok((e.frf.input, e.frf.output, how, columns))
}

/// The start values of both FMUs in `fmu_dir`, by name (a Boolean as 0 or 1), read by the
/// project's master from their model descriptions.
#[pyfunction]
fn start_values(fmu_dir: std::path::PathBuf) -> PyResult<Vec<(String, f64)>> {
    gimbal_cli::start_values(&fmu_dir).map_err(GimbalError::new_err)
}

/// The one name of the control law `text` spells, as the command line reads it (`place` is
/// `pole_placement`); `None` for no law.
#[pyfunction]
fn law_name(text: &str) -> Option<&'static str> {
    gimbal_cli::law_named(text)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(diagnose, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(start_values, m)?)?;
    m.add_function(wrap_pyfunction!(frf, m)?)?;
    m.add_function(wrap_pyfunction!(frf_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(law_name, m)?)?;
    m.add("GimbalError", m.py().get_type::<GimbalError>())?;
    Ok(())
}

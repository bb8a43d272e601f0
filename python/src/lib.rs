//! `gimbal_fmi._native`: the `gimbal` command line's commands in-process, for the Python
//! package. Arguments are the command line's, so every number is the same as `gimbal ...`
//! prints; errors name the keyword arguments, not the flags; the FMUs stay loaded between calls. Python's `gimbal_fmi` wraps these
//! functions with keyword arguments and types; its study code reads the FMUs' start values and
//! the law names through them, the command line's own vocabulary.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _native,
    GimbalError,
    PyException,
    "A command refused its input or failed; the message names the keyword argument."
);

/// Run `gimbal ARGV...`; returns what it prints. The simulation runs without the GIL.
#[pyfunction]
fn run(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    py.detach(|| gimbal_cli::run_args_worded(argv, gimbal_cli::Wording::Keywords))
        .map_err(GimbalError::new_err)
}

/// A trace's columns by name.
type Columns = Vec<(String, Vec<f64>)>;

/// Run `gimbal simulate ARGV...` (only that command's arguments are parsed, which saves a
/// study's runs the whole command line's); returns what it prints and, with `trace`, the
/// trace's columns by name (time, rate_cmd, omega, omega_meas, u_cmd, current, amp_saturated).
#[pyfunction]
fn simulate(py: Python<'_>, argv: Vec<String>, trace: bool) -> PyResult<(String, Option<Columns>)> {
    let (text, recorded) = py
        .detach(|| gimbal_cli::simulate_with_trace_worded(argv, gimbal_cli::Wording::Keywords))
        .map_err(GimbalError::new_err)?;
    if !trace {
        return Ok((text, None));
    }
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
    Ok((text, Some(columns)))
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
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(start_values, m)?)?;
    m.add_function(wrap_pyfunction!(frf, m)?)?;
    m.add_function(wrap_pyfunction!(frf_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(law_name, m)?)?;
    m.add("GimbalError", m.py().get_type::<GimbalError>())?;
    Ok(())
}

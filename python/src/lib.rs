//! `gimbal_fmi._native`: the `gimbal` command line's commands in-process, for the Python
//! package. Arguments are the command line's, so every number and every error is the same as
//! `gimbal ...` prints; the FMUs stay loaded between calls. Python's `gimbal_fmi` wraps these
//! two functions with keyword arguments and types.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _native,
    GimbalError,
    PyException,
    "A command refused its input or failed; the message is the command line's."
);

/// Run `gimbal ARGV...`; returns what it prints. The simulation runs without the GIL.
#[pyfunction]
fn run(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    py.detach(|| gimbal_cli::run_args(argv))
        .map_err(GimbalError::new_err)
}

/// A trace's columns by name.
type Columns = Vec<(String, Vec<f64>)>;

/// Run `gimbal simulate ARGV...`; returns what it prints and the trace's columns by name
/// (time, rate_cmd, omega, omega_meas, u_cmd, current, amp_saturated).
#[pyfunction]
fn simulate_traced(py: Python<'_>, argv: Vec<String>) -> PyResult<(String, Columns)> {
    let (text, trace) = py
        .detach(|| gimbal_cli::simulate_with_trace(argv))
        .map_err(GimbalError::new_err)?;
    let saturated = trace
        .amp_saturated
        .iter()
        .map(|s| *s as u8 as f64)
        .collect();
    let columns = vec![
        ("time".to_string(), trace.time),
        ("rate_cmd".to_string(), trace.rate_cmd),
        ("omega".to_string(), trace.omega),
        ("omega_meas".to_string(), trace.omega_meas),
        ("u_cmd".to_string(), trace.u_cmd),
        ("current".to_string(), trace.current),
        ("amp_saturated".to_string(), saturated),
    ];
    Ok((text, columns))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_traced, m)?)?;
    m.add("GimbalError", m.py().get_type::<GimbalError>())?;
    Ok(())
}

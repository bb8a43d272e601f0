//! `gimbal_fmi._native`: the `gimbal` command line's commands in-process, for the Python
//! package. Each function takes the command's settings as typed keyword arguments, builds the
//! command's arguments ([`gimbal_cli::SimulateArgs`], ...) from them with the command line's own
//! readers of names and values (so every number is the same as `gimbal ...` prints), and calls
//! the command's function; results are the library's typed results as Python objects (no text
//! read back); errors name the keyword arguments, not the flags; the FMUs stay loaded between
//! calls. Python's `gimbal_fmi` wraps these functions with documented signatures and result
//! types; its study code reads the FMUs' start values and the law names through them, the
//! command line's own vocabulary.

use std::path::PathBuf;

use gimbal_cli::args::{
    assignment, choice, parse_filterset, parse_law, parse_method, parse_rate_command, FmuDirArg,
    LawArgs, RecordLayoutArgs,
};
use gimbal_cli::Wording;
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

/// A choice as Python gives it: one of its names, or its value.
#[derive(FromPyObject)]
enum Spelled {
    Value(i64),
    Name(String),
}

impl Spelled {
    fn text(&self) -> String {
        match self {
            Spelled::Value(v) => v.to_string(),
            Spelled::Name(n) => n.clone(),
        }
    }
}

/// A parameter's value as Python gives it: a flag, a number, or a word (a choice's name).
#[derive(FromPyObject)]
enum ParamValue {
    Flag(bool),
    Number(f64),
    Word(String),
}

/// `params` as the command's assignments (NAME, VALUE in SI units).
fn assignments(params: Vec<(String, ParamValue)>) -> Result<Vec<(String, f64)>, String> {
    params
        .into_iter()
        .map(|(name, value)| match value {
            ParamValue::Flag(on) => Ok((name, f64::from(u8::from(on)))),
            ParamValue::Number(v) => Ok((name, v)),
            ParamValue::Word(word) => assignment(&name, &word),
        })
        .collect()
}

/// The value of the keyword argument `keyword` read by `read`, its refusal naming it.
fn read<T>(
    keyword: &str,
    text: &str,
    read: impl Fn(&str) -> Result<T, String>,
) -> Result<T, String> {
    read(text).map_err(|e| format!("{keyword}={text:?}: {e}"))
}

/// `law` and `filterset` as the command's law arguments.
fn law_args(law: Option<Spelled>, filterset: Option<Spelled>) -> Result<LawArgs, String> {
    Ok(LawArgs {
        law: law.map(|l| read("law", &l.text(), parse_law)).transpose()?,
        filterset: filterset
            .map(|f| read("filterset", &f.text(), parse_filterset))
            .transpose()?,
    })
}

/// Run `call` without the GIL, its errors worded by keyword and raised as `GimbalError`.
fn keyworded<T: Send>(
    py: Python<'_>,
    call: impl FnOnce() -> Result<T, String> + Send,
) -> PyResult<T> {
    py.detach(|| gimbal_cli::worded(Wording::Keywords, call))
        .map_err(GimbalError::new_err)
}

/// `gimbal simulate`: the run's figures as `--json` has them and, with `trace`, the trace's
/// columns by name (time, rate_cmd, omega, omega_meas, u_cmd, current, amp_saturated). The
/// simulation runs without the GIL.
#[pyfunction]
#[pyo3(signature = (*, law, filterset, params, params_file, step, rate_cmd, duration, step_size, master, model_exchange, tolerance, redesign, margins, fmu_dir, trace))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `gimbal_fmi.simulate`
fn simulate(
    py: Python<'_>,
    law: Option<Spelled>,
    filterset: Option<Spelled>,
    params: Vec<(String, ParamValue)>,
    params_file: Option<PathBuf>,
    step: f64,
    rate_cmd: Option<String>,
    duration: f64,
    step_size: Option<f64>,
    master: String,
    model_exchange: bool,
    tolerance: f64,
    redesign: bool,
    margins: bool,
    fmu_dir: PathBuf,
    trace: bool,
) -> PyResult<(Py<PyAny>, Option<Columns>)> {
    let run = keyworded(py, || {
        let args = gimbal_cli::SimulateArgs {
            law: law_args(law, filterset)?,
            step,
            rate_cmd: rate_cmd.as_deref().map(parse_rate_command).transpose()?,
            duration,
            step_size,
            master: read("master", &master, choice)?,
            model_exchange,
            tolerance,
            set: assignments(params)?,
            redesign,
            params: params_file,
            mount: None,
            mount_set: Vec::new(),
            output: None,
            plot: None,
            fmu_dir: FmuDirArg {
                given: Some(fmu_dir),
            },
            margins,
            json: false,
        };
        gimbal_cli::simulation(&args)
    })?;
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

/// `gimbal design`'s design, typed, as Python objects; a setting left `None` is the command's
/// default.
#[pyfunction]
#[pyo3(signature = (*, model, method, poles_hz, q, r, observer_hz, params, write_params))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `gimbal_fmi.design`
fn design(
    py: Python<'_>,
    model: String,
    method: Spelled,
    poles_hz: Option<Vec<f64>>,
    q: Option<Vec<f64>>,
    r: Option<Spelled>,
    observer_hz: Option<Vec<f64>>,
    params: Vec<(String, ParamValue)>,
    write_params: Option<PathBuf>,
) -> PyResult<Py<PyAny>> {
    let design = keyworded(py, || {
        let defaults = gimbal_cli::DesignArgs::default();
        let args = gimbal_cli::DesignArgs {
            model,
            method: read("method", &method.text(), parse_method)?,
            poles_hz: poles_hz.unwrap_or(defaults.poles_hz),
            q: q.unwrap_or(defaults.q),
            r: r.map_or(defaults.r, |r| r.text()),
            observer_hz: observer_hz.unwrap_or(defaults.observer_hz),
            set: assignments(params)?,
            json: false,
            write_params,
        };
        gimbal_cli::design(&args)
    })?;
    objects(py, &design)
}

/// `gimbal diagnose`'s diagnosis, typed, as Python objects; `invocation` is the call as the
/// report page cites it.
#[pyfunction]
#[pyo3(signature = (*, measured, law, params, validate, rerun_fmu, write_params, columns, sample_time, segments, report, fmu_dir, invocation))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `gimbal_fmi.diagnose`
fn diagnose(
    py: Python<'_>,
    measured: Vec<PathBuf>,
    law: Option<Spelled>,
    params: Vec<(String, ParamValue)>,
    validate: Option<PathBuf>,
    rerun_fmu: bool,
    write_params: Option<PathBuf>,
    columns: Option<String>,
    sample_time: Option<f64>,
    segments: Option<f64>,
    report: Option<PathBuf>,
    fmu_dir: PathBuf,
    invocation: String,
) -> PyResult<Py<PyAny>> {
    let diagnosis = keyworded(py, || {
        let args = gimbal_cli::DiagnoseArgs {
            measured,
            layout: RecordLayoutArgs {
                columns,
                sample_time,
            },
            validate,
            segments,
            law: law_args(law, None)?,
            set: assignments(params)?,
            params: None,
            json: false,
            units: Default::default(),
            plot: None,
            write_params,
            report,
            rerun_fmu,
            fmu_dir: FmuDirArg {
                given: Some(fmu_dir),
            },
            invocation,
        };
        gimbal_cli::diagnosis(&args)
    })?;
    objects(py, &diagnosis)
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

/// `gimbal frf`'s response, typed: its input and output names and its columns.
#[pyfunction]
#[pyo3(signature = (*, from_hz, to_hz, points, method, signal, params, fmu_dir))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `gimbal_fmi.frf`
fn frf(
    py: Python<'_>,
    from_hz: f64,
    to_hz: f64,
    points: usize,
    method: String,
    signal: String,
    params: Vec<(String, ParamValue)>,
    fmu_dir: PathBuf,
) -> PyResult<(String, String, Columns)> {
    let r = keyworded(py, || {
        let args = gimbal_cli::FrfArgs {
            set: assignments(params)?,
            params: None,
            from_hz,
            to_hz,
            points,
            method: read("method", &method, choice)?,
            signal,
            output: None,
            fmu_dir: FmuDirArg {
                given: Some(fmu_dir),
            },
        };
        gimbal_cli::response(&args)
    })?;
    let columns = response_columns(r.freq_hz, r.mag_db, r.phase_deg, r.coherence);
    Ok((r.input, r.output, columns))
}

/// `gimbal frf-estimate`'s estimate, typed: its input and output names, how it was estimated,
/// and its columns with the spectra (pxx, pyy, pxy_re, pxy_im).
#[pyfunction]
#[pyo3(signature = (*, record, input, output, columns, sample_time, differentiate, window, segment, overlap, periodic, points, from_hz, to_hz))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `gimbal_fmi.frf_estimate`
fn frf_estimate(
    py: Python<'_>,
    record: PathBuf,
    input: String,
    output: String,
    columns: Option<String>,
    sample_time: Option<f64>,
    differentiate: bool,
    window: String,
    segment: Option<usize>,
    overlap: Option<usize>,
    periodic: Spelled,
    points: Spelled,
    from_hz: Option<f64>,
    to_hz: Option<f64>,
) -> PyResult<(String, String, String, Columns)> {
    let e = keyworded(py, || {
        let args = gimbal_cli::FrfEstimateArgs {
            record,
            input,
            output,
            layout: RecordLayoutArgs {
                columns,
                sample_time,
            },
            differentiate,
            window: read("window", &window, choice)?,
            segment,
            overlap,
            detrend: Default::default(),
            periodic: periodic.text(),
            points: points.text(),
            from_hz,
            to_hz,
            spectra: true,
            output_file: None,
        };
        gimbal_cli::frf_estimate(&args)
    })?;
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

/// Both FMUs' parameters as their models declare them (model, id, name, kind, choices, unit,
/// display_unit, min, max, doc), the plant's first.
#[pyfunction]
fn parameters(py: Python<'_>) -> PyResult<Py<PyAny>> {
    objects(py, &gimbal_cli::declared_parameters())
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
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add("GimbalError", m.py().get_type::<GimbalError>())?;
    Ok(())
}

//! `gimbal analyze`, `gimbal step-info`, `gimbal c2d`: the analysis functions of the design
//! library on a model file or a recorded response, for scripts and for checking against other
//! tools.

use std::path::{Path, PathBuf};

use control_design::{
    bandwidth, c2d, is_controllable, is_observable, margin, poles, step_info, Discretization,
};
use serde_json::{json, Value};

use crate::models::{self, rows};

/// Arguments of `gimbal analyze`.
#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {
    /// Model: thesis-linear, plant, or a JSON file with A, B, C, D (SISO).
    #[arg(long)]
    pub model: String,
    /// Plant parameter overrides for `--model plant`.
    #[arg(long = "set", value_parser = models::parse_assignment)]
    pub set: Vec<(String, f64)>,
}

/// Poles, DC gain, rank tests, margins (the model read as a loop transfer) and −3 dB bandwidth.
pub fn analyze(args: &AnalyzeArgs) -> Result<Value, String> {
    let m = models::load(&args.model, &args.set)?;
    let ss = &m.ss;
    if !ss.is_siso() {
        return Err(format!(
            "--model {}: analysis needs one input and one output",
            args.model
        ));
    }
    let margins = margin(ss);
    let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    Ok(json!({
        "model": m.name,
        "poles": poles(&ss.a).iter().map(|p| [p.re, p.im]).collect::<Vec<_>>(),
        "dcgain": finite(ss.dcgain()),
        "controllable": is_controllable(&ss.a, &ss.b).full_rank,
        "observable": is_observable(&ss.a, &ss.c).full_rank,
        "gain_margin": finite(margins.gain_margin),
        "phase_margin_deg": finite(margins.phase_margin_deg),
        "phase_crossover_rad_s": finite(margins.phase_crossover),
        "gain_crossover_rad_s": finite(margins.gain_crossover),
        "bandwidth_rad_s": finite(bandwidth(ss, -3.0)),
    }))
}

/// Arguments of `gimbal step-info`.
#[derive(clap::Args, Debug)]
pub struct StepInfoArgs {
    /// CSV file with a header row.
    pub csv: PathBuf,
    /// Column with the time (s).
    #[arg(long, default_value = "time")]
    pub time: String,
    /// Column with the response.
    #[arg(long, default_value = "y")]
    pub signal: String,
    /// Final value to measure against (default: the last sample).
    #[arg(long = "final", allow_hyphen_values = true)]
    pub final_value: Option<f64>,
}

/// Read two named columns of a CSV file; errors name the file, line and column.
pub fn read_columns(path: &Path, time: &str, signal: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let headers = reader
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .clone();
    let index = |name: &str| {
        headers
            .iter()
            .position(|h| h.trim() == name)
            .ok_or_else(|| {
                format!(
                    "{}: no column {name:?} (columns: {})",
                    path.display(),
                    headers.iter().collect::<Vec<_>>().join(", ")
                )
            })
    };
    let (it, iy) = (index(time)?, index(signal)?);
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| format!("{}: line {line}: {e}", path.display()))?;
        let cell = |i: usize, name: &str| -> Result<f64, String> {
            let text = record.get(i).unwrap_or("").trim();
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{}: line {line}, column {name}: {text:?} is not a finite number",
                        path.display()
                    )
                })
        };
        let (tv, yv) = (cell(it, time)?, cell(iy, signal)?);
        if t.last().is_some_and(|&last| tv <= last) {
            return Err(format!(
                "{}: line {line}, column {time}: time {tv} does not increase",
                path.display()
            ));
        }
        t.push(tv);
        y.push(yv);
    }
    if t.len() < 2 {
        return Err(format!("{}: fewer than two samples", path.display()));
    }
    Ok((t, y))
}

/// Rise time, settling time, overshoot and peak of a recorded step response.
pub fn step_info_of(args: &StepInfoArgs) -> Result<Value, String> {
    let (t, y) = read_columns(&args.csv, &args.time, &args.signal)?;
    let info = step_info(&t, &y, args.final_value).ok_or_else(|| {
        format!(
            "{}: the final value is zero or not finite",
            args.csv.display()
        )
    })?;
    Ok(json!({
        "rise_time_s": info.rise_time,
        "settling_time_s": info.settling_time,
        "overshoot_percent": info.overshoot_percent,
        "peak": info.peak,
        "peak_time_s": info.peak_time,
        "steady_state": info.steady_state,
    }))
}

/// Discretisation methods on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Zero-order hold.
    Zoh,
    /// Tustin (bilinear), optionally pre-warped.
    Tustin,
}

/// Arguments of `gimbal c2d`.
#[derive(clap::Args, Debug)]
pub struct C2dArgs {
    /// Model: thesis-linear, plant, or a JSON file with A, B, C, D.
    #[arg(long)]
    pub model: String,
    /// Sample time (s).
    #[arg(long)]
    pub ts: f64,
    /// Method.
    #[arg(long, value_enum, default_value = "zoh")]
    pub method: Method,
    /// Tustin pre-warp frequency (Hz).
    #[arg(long)]
    pub prewarp_hz: Option<f64>,
}

/// The discretised matrices.
pub fn c2d_of(args: &C2dArgs) -> Result<Value, String> {
    let m = models::load(&args.model, &[])?;
    let method = match args.method {
        Method::Zoh => Discretization::Zoh,
        Method::Tustin => Discretization::Tustin {
            prewarp: args.prewarp_hz.map(|f| std::f64::consts::TAU * f),
        },
    };
    let d = c2d(&m.ss, args.ts, method).map_err(|e| format!("--ts/--prewarp-hz: {e}"))?;
    Ok(json!({"A": rows(&d.a), "B": rows(&d.b), "C": rows(&d.c), "D": rows(&d.d), "dt": args.ts}))
}

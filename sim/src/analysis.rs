//! The design library's analysis functions on a model or a recorded response, with typed
//! results: poles, DC gain, rank tests, margins and bandwidth; step metrics of a recorded
//! response; discretisation.

use std::path::Path;

use control_design::{
    bandwidth, c2d, is_controllable, is_observable, margin, poles, step_info, Discretization,
};
use serde::Serialize;

use crate::design_model::{self, rows, ModelFile};
use crate::error::{Error, Result, Setting};

/// What `gimbal analyze` reports of a SISO model (non-finite values as `None`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The model's description.
    pub model: String,
    /// Eigenvalues as `[re, im]` (rad/s).
    pub poles: Vec<[f64; 2]>,
    /// DC gain.
    pub dcgain: Option<f64>,
    /// PBH controllability.
    pub controllable: bool,
    /// PBH observability.
    pub observable: bool,
    /// Gain margin of the model read as a loop transfer (1).
    pub gain_margin: Option<f64>,
    /// Phase margin (deg).
    pub phase_margin_deg: Option<f64>,
    /// Where the phase crosses −180° (rad/s).
    pub phase_crossover_rad_s: Option<f64>,
    /// Where the gain crosses 1 (rad/s).
    pub gain_crossover_rad_s: Option<f64>,
    /// −3 dB bandwidth (rad/s).
    pub bandwidth_rad_s: Option<f64>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// Analyse `model` (`thesis-linear`, `plant` with `set`, or a JSON model file).
pub fn analyze(model: &str, set: &[(String, f64)]) -> Result<Analysis> {
    let m = design_model::load(model, set)?;
    let ss = &m.ss;
    if !ss.is_siso() {
        return Err(Error::setting(
            Setting::Model,
            format!("{model}: analysis needs one input and one output"),
        ));
    }
    let margins = margin(ss);
    Ok(Analysis {
        model: m.name,
        poles: poles(&ss.a).iter().map(|p| [p.re, p.im]).collect(),
        dcgain: finite(ss.dcgain()),
        controllable: is_controllable(&ss.a, &ss.b).full_rank,
        observable: is_observable(&ss.a, &ss.c).full_rank,
        gain_margin: finite(margins.gain_margin),
        phase_margin_deg: finite(margins.phase_margin_deg),
        phase_crossover_rad_s: finite(margins.phase_crossover),
        gain_crossover_rad_s: finite(margins.gain_crossover),
        bandwidth_rad_s: finite(bandwidth(ss, -3.0)),
    })
}

/// Step metrics of a recorded response.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepMetrics {
    /// 10–90 % rise time (s).
    pub rise_time_s: f64,
    /// 2 % settling time (s).
    pub settling_time_s: f64,
    /// Overshoot (%).
    pub overshoot_percent: f64,
    /// Peak value.
    pub peak: f64,
    /// Time of the peak (s).
    pub peak_time_s: f64,
    /// The final value measured against.
    pub steady_state: f64,
}

/// Read the columns `time` and `signal` of a record (CSV or MATLAB, read as every record is:
/// finite numbers, one length, a time that increases); errors name the file, line and column.
pub fn read_columns(path: &Path, time: &str, signal: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let source = measured::Source::read(path).map_err(|e| e.to_string())?;
    let map =
        measured::ColumnMap::parse(&format!("time={time},signal={signal}"), &["time", "signal"])
            .map_err(|e| format!("{}: {e}", path.display()))?;
    let signals = map.select(&source, None).map_err(|e| e.to_string())?;
    if signals.time.len() < 2 {
        return Err(format!("{}: fewer than two samples", path.display()).into());
    }
    let values = signals.column("signal").expect("mapped").to_vec();
    Ok((signals.time, values))
}

/// Rise time, settling time, overshoot and peak of the response in columns `time` and `signal`
/// of `csv`, against `final_value` (the last sample when `None`).
pub fn step_metrics(
    csv: &Path,
    time: &str,
    signal: &str,
    final_value: Option<f64>,
) -> Result<StepMetrics> {
    let (t, y) = read_columns(csv, time, signal)?;
    let info = step_info(&t, &y, final_value)
        .ok_or_else(|| format!("{}: the final value is zero or not finite", csv.display()))?;
    Ok(StepMetrics {
        rise_time_s: info.rise_time,
        settling_time_s: info.settling_time,
        overshoot_percent: info.overshoot_percent,
        peak: info.peak,
        peak_time_s: info.peak_time,
        steady_state: info.steady_state,
    })
}

/// A discretisation method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum C2dMethod {
    /// Zero-order hold.
    Zoh,
    /// Tustin (bilinear), optionally pre-warped.
    Tustin,
}

/// A discretised model: rows of its matrices, as a model file has them, and the sample time.
#[derive(Serialize)]
pub struct Discretised {
    /// The matrices.
    #[serde(flatten)]
    pub matrices: ModelFile,
    /// Sample time (s).
    pub dt: f64,
}

/// `model` discretised at `ts` seconds by `method` (Tustin pre-warped at `prewarp_hz`).
pub fn discretise(
    model: &str,
    ts: f64,
    method: C2dMethod,
    prewarp_hz: Option<f64>,
) -> Result<Discretised> {
    let m = design_model::load(model, &[])?;
    let method = match method {
        C2dMethod::Zoh => Discretization::Zoh,
        C2dMethod::Tustin => Discretization::Tustin {
            prewarp: prewarp_hz.map(|f| std::f64::consts::TAU * f),
        },
    };
    let d = c2d(&m.ss, ts, method)
        .map_err(|e| Error::setting(Setting::Discretisation, format!(": {e}")))?;
    Ok(Discretised {
        matrices: ModelFile {
            a: rows(&d.a),
            b: rows(&d.b),
            c: rows(&d.c),
            d: Some(rows(&d.d)),
        },
        dt: ts,
    })
}

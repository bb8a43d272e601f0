//! Time records in `gimbal diagnose`: replay the recorded command through the plant FMU, measure
//! what the simulation gets wrong per signal (NRMSE, fit %, where in time), and analyse a
//! breakaway ramp the thesis's way (Fig. 2.11, eq. 2.2–2.3).

use std::path::Path;

use identify::record::{breakaway, nrmse, TimeRecord};
use serde_json::{json, Map, Value};

use crate::master::{Fmu, Slave};

/// Signals the plant FMU outputs that a record may hold.
const SIGNALS: &[&str] = &["theta", "omega", "omega_meas", "current"];
/// A breakaway ramp changes the command slowly: at most this (V/s), 1.2 A/s of commanded current.
const MAX_RAMP_RATE: f64 = 0.33;
/// Angle a breakaway must exceed to count as motion (rad): about 20 counts of a 2^16 encoder.
const MOTION_THRESHOLD: f64 = 2e-3;

/// The plant's response to the record's `u_cmd`, sampled at the record's times.
fn replay(
    fmu: &Fmu,
    assignments: &[(String, f64)],
    record: &TimeRecord,
    u: &[f64],
) -> Result<Vec<Vec<f64>>, String> {
    let mut plant = Slave::new(fmu, "replay")?;
    plant.enter_initialization(record.time[0])?;
    for (name, value) in assignments {
        plant.set(name, *value)?;
    }
    plant.exit_initialization()?;
    let wanted: Vec<&str> = SIGNALS
        .iter()
        .copied()
        .filter(|s| record.column(s).is_some())
        .collect();
    let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(record.time.len()); wanted.len()];
    let mut sample = |plant: &Slave| -> Result<(), String> {
        for (series, name) in out.iter_mut().zip(&wanted) {
            series.push(plant.get(name)?);
        }
        Ok(())
    };
    plant.set("u_cmd", u[0])?;
    sample(&plant)?;
    for (window, &uk) in record.time.windows(2).zip(u) {
        plant.set("u_cmd", uk)?;
        plant.do_step(window[0], window[1] - window[0])?;
        sample(&plant)?;
    }
    Ok(out)
}

/// Time of the largest error and the window holding the central 80 % of the squared error.
fn where_in_time(time: &[f64], measured: &[f64], simulated: &[f64]) -> (f64, (f64, f64)) {
    let e: Vec<f64> = measured
        .iter()
        .zip(simulated)
        .map(|(y, s)| (y - s).powi(2))
        .collect();
    let total: f64 = e.iter().sum();
    let worst = e
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(k, _)| k);
    let (mut acc, mut lo, mut hi) = (0.0, 0, time.len() - 1);
    for (k, v) in e.iter().enumerate() {
        let before = acc;
        acc += v;
        if before < 0.1 * total && acc >= 0.1 * total {
            lo = k;
        }
        if before < 0.9 * total && acc >= 0.9 * total {
            hi = k;
        }
    }
    (time[worst], (time[lo], time[hi]))
}

/// Diagnose a time record; returns the JSON object.
pub fn diagnose_record(
    path: &Path,
    assignments: &[(String, f64)],
    fmu_dir: &Path,
    params: &gimbal_physics::DriveParams,
) -> Result<Value, String> {
    let (kt, amp_gain, resistance) = (params.kt, params.amp_gain, params.resistance);
    let record = TimeRecord::read(path).map_err(|e| e.to_string())?;
    let u = record.column("u_cmd").ok_or_else(|| {
        format!(
            "{}: no u_cmd column (closed-loop records with rate_cmd are not replayed yet)",
            path.display()
        )
    })?;
    let fmu = Fmu::load(&fmu_dir.join("GimbalAzimuthPlant.fmu"))?;
    let simulated = replay(&fmu, assignments, &record, u)?;
    let measured_names: Vec<&str> = SIGNALS
        .iter()
        .copied()
        .filter(|s| record.column(s).is_some())
        .collect();
    if measured_names.is_empty() {
        return Err(format!(
            "{}: no measured signal (theta, omega, omega_meas or current)",
            path.display()
        ));
    }
    let mut signals = Map::new();
    for (name, sim) in measured_names.iter().zip(&simulated) {
        let measured = record.column(name).expect("listed");
        let (n, fit) = nrmse(measured, sim);
        let (worst, window) = where_in_time(&record.time, measured, sim);
        signals.insert(
            name.to_string(),
            json!({"nrmse": n, "fit_percent": fit, "worst_time_s": worst, "error_window_s": [window.0, window.1]}),
        );
    }
    // The thesis's breakaway analysis uses the commanded current (u_cmd·Ka/R): a current-loop
    // bias shifts the command at which the load moves, both ways alike.
    let mut breakaway_json: Option<Value> = None;
    let both_ways = u.iter().any(|v| *v > 0.0) && u.iter().any(|v| *v < 0.0);
    let slope = record
        .time
        .windows(2)
        .zip(u.windows(2))
        .map(|(t, v)| ((v[1] - v[0]) / (t[1] - t[0])).abs())
        .fold(0.0, f64::max);
    if let (Some(theta), true) = (record.column("theta"), both_ways && slope < MAX_RAMP_RATE) {
        let commanded: Vec<f64> = u.iter().map(|v| v * amp_gain / resistance).collect();
        let analyse = |th: &[f64]| {
            breakaway(th, &commanded, MOTION_THRESHOLD).map(|b| {
                json!({"current_positive_a": b.current_positive, "current_negative_a": b.current_negative,
                       "breakaway_current_a": b.current, "bias_a": -b.offset, "static_torque_n_m": kt * b.current})
            })
        };
        if let Some(measured) = analyse(theta) {
            let index = measured_names
                .iter()
                .position(|m| *m == "theta")
                .expect("present");
            breakaway_json =
                Some(json!({"measured": measured, "model": analyse(&simulated[index])}));
        }
    }
    // A breakaway ramp measures the current-loop bias directly (thesis eq. 2.2): a clear bias
    // seeds the fit, which then looks for what else is off.
    let mut base = assignments.to_vec();
    let mut seeded: Vec<Value> = Vec::new();
    if let Some(b) = &breakaway_json {
        let bias = b["measured"]["bias_a"].as_f64().unwrap_or(0.0)
            - b["model"]["bias_a"].as_f64().unwrap_or(0.0);
        let i_c = b["measured"]["breakaway_current_a"]
            .as_f64()
            .unwrap_or(f64::INFINITY);
        if bias.abs() > 0.02 && bias.abs() > 0.05 * i_c {
            let value = params.current_bias + bias;
            base.push(("current.bias".to_string(), value));
            seeded.push(json!({"effect": "parameter", "name": "current.bias", "value": value,
                "baseline": params.current_bias, "source": "breakaway analysis (thesis eq. 2.2)",
                "cause": "a current-loop bias: an offset current at standstill (thesis Fig. 2.11)"}));
        }
    }
    eprintln!("fitting the plant FMU to the record (repeated replays)...");
    let cost = crate::record_fit::replay_cost(&fmu, &record, u, &measured_names, replay);
    let mut seeded_params = *params;
    for (name, value) in &base[assignments.len()..] {
        seeded_params.set(name, *value).map_err(|e| e.to_string())?;
    }
    let findings = crate::record_fit::search(
        &base,
        &seeded_params,
        record.time.len() * measured_names.len(),
        crate::record_fit::noise_floor(&record, &measured_names),
        &cost,
    )?;
    let mut extended_assignments = base.clone();
    extended_assignments.extend(findings.iter().map(|f| (f.name.to_string(), f.value)));
    let extended = replay(&fmu, &extended_assignments, &record, u)?;
    let mut extended_signals = Map::new();
    for (name, sim) in measured_names.iter().zip(&extended) {
        let (n, fit) = nrmse(record.column(name).expect("listed"), sim);
        extended_signals.insert(name.to_string(), json!({"nrmse": n, "fit_percent": fit}));
    }
    // The fit refines a seeded bias; report it once, against the user's baseline.
    let refined_bias = findings.iter().any(|f| f.name == "current.bias");
    let findings_json: Vec<Value> = seeded
        .into_iter()
        .filter(|_| !refined_bias)
        .chain(findings.iter().map(|f| {
            let baseline = if f.name == "current.bias" {
                params.current_bias
            } else {
                f.baseline
            };
            json!({"effect": "parameter", "name": f.name, "value": f.value, "baseline": baseline,
                   "cause": f.cause, "delta_bic": f.delta_bic, "source": "fit"})
        }))
        .collect();
    let mut result = json!({
        "kind": "time",
        "file": path.display().to_string(),
        "points": record.time.len(),
        "duration_s": record.time[record.time.len() - 1] - record.time[0],
        "signals": signals,
        "findings": findings_json,
        "extended": extended_signals,
    });
    if let Some(b) = breakaway_json {
        result["breakaway"] = b;
    }
    Ok(result)
}

/// The human-readable report.
pub fn report(v: &Value) -> String {
    let mut out = format!(
        "{} (time record, {} samples, {:.2} s), replayed through the plant FMU\n",
        v["file"].as_str().unwrap_or(""),
        v["points"],
        v["duration_s"].as_f64().unwrap_or(f64::NAN)
    );
    if let Some(signals) = v["signals"].as_object() {
        for (name, s) in signals {
            out += &format!(
                "  {name:11}  fit {:6.1} %  NRMSE {:.3}  worst at {:.3} s, 80 % of the error in [{:.3}, {:.3}] s\n",
                s["fit_percent"].as_f64().unwrap_or(f64::NAN),
                s["nrmse"].as_f64().unwrap_or(f64::NAN),
                s["worst_time_s"].as_f64().unwrap_or(f64::NAN),
                s["error_window_s"][0].as_f64().unwrap_or(f64::NAN),
                s["error_window_s"][1].as_f64().unwrap_or(f64::NAN),
            );
        }
    }
    let findings = v["findings"].as_array().cloned().unwrap_or_default();
    if findings.is_empty() {
        out += "  findings     none: the model explains the record to its noise\n";
    }
    for f in &findings {
        out += &format!(
            "  finding: {} = {:.5} (baseline {:.5}): {}\n",
            f["name"].as_str().unwrap_or(""),
            f["value"].as_f64().unwrap_or(f64::NAN),
            f["baseline"].as_f64().unwrap_or(f64::NAN),
            f["cause"].as_str().unwrap_or("")
        );
    }
    if let Some(ext) = v["extended"].as_object() {
        for (name, s) in ext {
            out += &format!(
                "  extended {name:11} fit {:6.1} %\n",
                s["fit_percent"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    if let Some(b) = v.get("breakaway") {
        for (label, x) in [("measured", &b["measured"]), ("model", &b["model"])] {
            if x.is_null() {
                continue;
            }
            out += &format!(
                "  breakaway ({label:8}) commanded I_pos {:+.3} A, I_neg {:+.3} A: I_c {:.3} A, bias {:+.3} A, static torque {:.4} N.m\n",
                x["current_positive_a"].as_f64().unwrap_or(f64::NAN),
                x["current_negative_a"].as_f64().unwrap_or(f64::NAN),
                x["breakaway_current_a"].as_f64().unwrap_or(f64::NAN),
                x["bias_a"].as_f64().unwrap_or(f64::NAN),
                x["static_torque_n_m"].as_f64().unwrap_or(f64::NAN),
            );
        }
    }
    out
}

//! Time records in `gimbal diagnose`: replay the recorded input through the FMUs, measure what
//! the simulation gets wrong per signal (NRMSE, fit %, where in time), analyse a breakaway ramp
//! the thesis's way (Fig. 2.11, eq. 2.2–2.3), name the effects by fitting the FMU to the records,
//! and measure the gain in-sample and on a record the fit never saw.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use gimbal_physics::DriveParams;
use identify::record::{breakaway, nrmse};
use identify::timefit::{self, Settings};
use serde_json::{json, Map, Value};

use crate::master::Fmu;
use crate::plot::{self, Panel, Series};
use crate::record_fit::{finding_json, vocabulary};
use crate::replay::{Experiment, Loop, Rig};
use crate::ssp;

/// A breakaway ramp changes the command slowly: at most this (V/s), 1.2 A/s of commanded current.
const MAX_RAMP_RATE: f64 = 0.33;
/// Angle a breakaway must exceed to count as motion (rad): about 20 counts of a 2^16 encoder.
const MOTION_THRESHOLD: f64 = 2e-3;

/// What `gimbal diagnose` was asked to do with time records.
pub struct RecordJob<'a> {
    /// The records the fit calibrates on.
    pub records: &'a [PathBuf],
    /// A record held out of the fit, to measure the gain on.
    pub validate: Option<&'a Path>,
    /// Baseline plant parameters (the user's `--params`/`--set`).
    pub plant: &'a [(String, f64)],
    /// The controller that ran the closed-loop records: law, filterset, parameters.
    pub controller: &'a [(String, f64)],
    /// Folder with the FMUs.
    pub fmu_dir: &'a Path,
    /// Draw measured, baseline and extended responses here.
    pub plot: Option<&'a Path>,
    /// Write the calibrated plant parameters here.
    pub write_params: Option<&'a Path>,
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

/// Per-signal fit of a replay, with where the error sits.
fn signals_json(e: &Experiment, simulated: &[Vec<f64>]) -> Value {
    let mut signals = Map::new();
    for (name, sim) in e.signals.iter().zip(simulated) {
        let measured = e.measured(name);
        let (n, fit) = nrmse(measured, sim);
        let (worst, window) = where_in_time(&e.record.time, measured, sim);
        signals.insert(
            name.to_string(),
            json!({"nrmse": n, "fit_percent": fit, "worst_time_s": worst, "error_window_s": [window.0, window.1]}),
        );
    }
    Value::Object(signals)
}

/// Mean fit % over a record's signals.
fn mean_fit(signals: &Value) -> f64 {
    let fits: Vec<f64> = signals
        .as_object()
        .map(|m| {
            m.values()
                .filter_map(|s| s["fit_percent"].as_f64())
                .collect()
        })
        .unwrap_or_default();
    fits.iter().sum::<f64>() / fits.len().max(1) as f64
}

/// The thesis's breakaway analysis of an open-loop ramp, on the commanded current (u_cmd·Ka/R):
/// a current-loop bias shifts the command at which the load moves, both ways alike.
fn breakaway_json(e: &Experiment, simulated: &[Vec<f64>], params: &DriveParams) -> Option<Value> {
    let u = e.command();
    let both_ways = u.iter().any(|v| *v > 0.0) && u.iter().any(|v| *v < 0.0);
    let slope = e
        .record
        .time
        .windows(2)
        .zip(u.windows(2))
        .map(|(t, v)| ((v[1] - v[0]) / (t[1] - t[0])).abs())
        .fold(0.0, f64::max);
    let angle = ["theta", "theta_meas"]
        .into_iter()
        .find(|s| e.signals.contains(s))?;
    if e.kind != Loop::Open || !both_ways || slope >= MAX_RAMP_RATE {
        return None;
    }
    let commanded: Vec<f64> = u
        .iter()
        .map(|v| v * params.amp_gain / params.resistance)
        .collect();
    let analyse = |th: &[f64]| {
        breakaway(th, &commanded, MOTION_THRESHOLD).map(|b| {
            json!({"current_positive_a": b.current_positive, "current_negative_a": b.current_negative,
                   "breakaway_current_a": b.current, "bias_a": -b.offset, "static_torque_n_m": params.kt * b.current})
        })
    };
    let index = e.signals.iter().position(|s| *s == angle)?;
    let measured = analyse(e.measured(angle))?;
    Some(json!({"signal": angle, "measured": measured, "model": analyse(&simulated[index])}))
}

/// A clear bias in a breakaway (thesis eq. 2.2) seeds the fit, which then looks for what else is
/// off; returns the seeded bias (A).
fn seeded_bias(breakaway: &Value, params: &DriveParams) -> Option<f64> {
    let bias = breakaway["measured"]["bias_a"].as_f64()? - breakaway["model"]["bias_a"].as_f64()?;
    let i_c = breakaway["measured"]["breakaway_current_a"].as_f64()?;
    (bias.abs() > 0.02 && bias.abs() > 0.05 * i_c).then_some(params.current_bias + bias)
}

/// Replays of every experiment with `assignments`.
fn replay_all(
    experiments: &[Experiment],
    rig: &Rig,
    assignments: &[(String, f64)],
) -> Result<Vec<Vec<Vec<f64>>>, String> {
    experiments
        .iter()
        .map(|e| e.replay(rig, assignments))
        .collect()
}

/// Diagnose time records; returns the JSON object.
pub fn diagnose_records(job: &RecordJob) -> Result<Value, String> {
    let params = crate::models::plant_params(job.plant)?;
    let experiments: Vec<Experiment> = job
        .records
        .iter()
        .map(|p| Experiment::read(p))
        .collect::<Result<_, _>>()?;
    let held_out = job.validate.map(Experiment::read).transpose()?;
    for e in experiments.iter().chain(held_out.iter()) {
        for g in e.record.gaps() {
            eprintln!(
                "{}: line {}: no samples from {} s to {} s; the replay holds the command across the gap",
                e.path.display(),
                g.line,
                g.from,
                g.to
            );
        }
    }
    let plant_fmu = Fmu::load(&job.fmu_dir.join("GimbalAzimuthPlant.fmu"))?;
    let closed = experiments
        .iter()
        .chain(held_out.iter())
        .any(|e| e.kind == Loop::Closed);
    let controller_fmu = if closed {
        Some(Fmu::load(&job.fmu_dir.join("GimbalRateController.fmu"))?)
    } else {
        None
    };
    let rig = Rig {
        plant: &plant_fmu,
        controller: controller_fmu.as_ref(),
        controller_settings: job.controller,
    };
    let baseline = replay_all(&experiments, &rig, job.plant)?;
    let breakaways: Vec<Option<Value>> = experiments
        .iter()
        .zip(&baseline)
        .map(|(e, sim)| breakaway_json(e, sim, &params))
        .collect();

    let mut base = job.plant.to_vec();
    let mut seeded_params = params;
    let seed = breakaways
        .iter()
        .flatten()
        .find_map(|b| seeded_bias(b, &params));
    if let Some(bias) = seed {
        base.push(("current.bias".to_string(), bias));
        seeded_params.current_bias = bias;
    }
    let seeded: &[&str] = if seed.is_some() {
        &["current.bias"]
    } else {
        &[]
    };
    let vocabulary = vocabulary(&seeded_params, &experiments, seeded);
    let replays = AtomicUsize::new(0);
    let cost = |extra: &[(String, f64)]| -> Result<f64, String> {
        replays.fetch_add(1, Ordering::Relaxed);
        let mut a = base.clone();
        a.extend_from_slice(extra);
        experiments
            .iter()
            .map(|e| e.replay(&rig, &a).map(|sim| e.cost(&sim)))
            .sum()
    };
    let samples: usize = experiments.iter().map(Experiment::residuals).sum();
    let noise: f64 = experiments.iter().map(Experiment::noise_floor).sum();
    eprintln!(
        "fitting the plant FMU to {} record(s): {} candidate effects, repeated replays on {} threads...",
        experiments.len(),
        vocabulary.candidates.len(),
        rayon::current_num_threads()
    );
    let fit = timefit::search(
        &vocabulary.candidates,
        &cost,
        samples,
        noise,
        &Settings::default(),
    )?;
    let mut extended_assignments = base.clone();
    extended_assignments.extend(fit.assignments());
    let extended_assignments = last_wins(extended_assignments);
    let extended = replay_all(&experiments, &rig, &extended_assignments)?;

    let refined_bias = fit.assignments().iter().any(|(n, _)| n == "current.bias");
    let mut findings: Vec<Value> = Vec::new();
    if let (Some(bias), false) = (seed, refined_bias) {
        findings.push(
            json!({"effect": "parameter", "name": "current.bias", "value": bias,
            "baseline": params.current_bias, "source": "breakaway analysis (thesis eq. 2.2)",
            "cause": "a current-loop bias: an offset current at standstill (thesis Fig. 2.11)"}),
        );
    }
    for f in &fit.findings {
        let mut v = finding_json(
            vocabulary.meanings[f.candidate],
            &f.assignments,
            &params,
            f.delta_bic,
        );
        v["source"] = json!("fit");
        findings.push(v);
    }

    let records: Vec<Value> = experiments
        .iter()
        .zip(&baseline)
        .zip(&extended)
        .zip(&breakaways)
        .map(|(((e, b), x), brk)| {
            let mut r = record_json(e, b, x);
            if let Some(brk) = brk {
                r["breakaway"] = brk.clone();
            }
            r
        })
        .collect();
    let in_sample = gain_json(&records);
    let validation = match &held_out {
        Some(e) => {
            let b = e.replay(&rig, job.plant)?;
            let x = e.replay(&rig, &extended_assignments)?;
            Some((record_json(e, &b, &x), b, x))
        }
        None => None,
    };
    if let Some(path) = job.write_params {
        ssp::write_ssv(
            path,
            "GimbalAzimuthPlant",
            &ssp::plant_values(&extended_assignments),
        )?;
    }
    if let Some(path) = job.plot {
        let mut shown: Vec<Shown> = experiments
            .iter()
            .zip(&baseline)
            .zip(&extended)
            .map(|((experiment, baseline), extended)| Shown {
                experiment,
                baseline,
                extended,
                held_out: false,
            })
            .collect();
        if let (Some(experiment), Some((_, baseline, extended))) = (&held_out, &validation) {
            shown.push(Shown {
                experiment,
                baseline,
                extended,
                held_out: true,
            });
        }
        draw(path, &shown)?;
    }
    let calibrated: Map<String, Value> = extended_assignments
        .iter()
        .map(|(n, v)| (n.clone(), json!(v)))
        .collect();
    let mut result = json!({
        "kind": "time",
        "records": records,
        "findings": findings,
        "calibrated_parameters": calibrated,
        "gain": {"in_sample": in_sample},
        "noise_floor_cost": noise,
        "fit_replays": replays.load(Ordering::Relaxed),
        "cost": {"baseline": fit.baseline_cost, "extended": fit.cost},
    });
    if let Some((v, _, _)) = validation {
        result["gain"]["held_out"] = gain_json(std::slice::from_ref(&v));
        result["validation"] = v;
    }
    Ok(result)
}

/// Assignments with each name once, at its first place, with its last value (a refined
/// finding replaces the value it was seeded with).
fn last_wins(assignments: Vec<(String, f64)>) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = Vec::with_capacity(assignments.len());
    for (name, value) in assignments {
        match out.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = value,
            None => out.push((name, value)),
        }
    }
    out
}

fn record_json(e: &Experiment, baseline: &[Vec<f64>], extended: &[Vec<f64>]) -> Value {
    let t = &e.record.time;
    let gaps: Vec<Value> = e
        .record
        .gaps()
        .iter()
        .map(|g| json!({"line": g.line, "from_s": g.from, "to_s": g.to}))
        .collect();
    json!({
        "gaps": gaps,
        "file": e.path.display().to_string(),
        "loop": if e.kind == Loop::Open { "open" } else { "closed" },
        "points": t.len(),
        "duration_s": t[t.len() - 1] - t[0],
        "signals": signals_json(e, baseline),
        "extended": signals_json(e, extended),
    })
}

/// Mean fit % over the records' signals, baseline and extended, and the difference.
fn gain_json(records: &[Value]) -> Value {
    let mean = |key: &str| {
        records.iter().map(|r| mean_fit(&r[key])).sum::<f64>() / records.len().max(1) as f64
    };
    let (before, after) = (mean("signals"), mean("extended"));
    json!({"baseline_fit_percent": before, "extended_fit_percent": after, "gain_points": after - before})
}

/// One record on the plot.
struct Shown<'a> {
    experiment: &'a Experiment,
    baseline: &'a [Vec<f64>],
    extended: &'a [Vec<f64>],
    held_out: bool,
}

/// Measured, baseline and extended responses, a panel per signal and record.
fn draw(path: &Path, shown: &[Shown]) -> Result<(), String> {
    let labels: Vec<String> = shown
        .iter()
        .flat_map(|s| {
            let file = s
                .experiment
                .path
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
            let held = if s.held_out { ", held out" } else { "" };
            s.experiment
                .signals
                .iter()
                .map(move |name| format!("{name} ({file}{held})"))
        })
        .collect();
    let mut panels = Vec::new();
    let mut label = labels.iter();
    for s in shown {
        let e = s.experiment;
        let pts = |y: &[f64]| {
            e.record
                .time
                .iter()
                .copied()
                .zip(y.iter().copied())
                .collect()
        };
        for (k, name) in e.signals.iter().enumerate() {
            panels.push(Panel {
                y_label: label.next().expect("one per signal"),
                series: vec![
                    Series {
                        label: "baseline model",
                        points: pts(&s.baseline[k]),
                    },
                    Series {
                        label: "extended model",
                        points: pts(&s.extended[k]),
                    },
                    Series {
                        label: "measured",
                        points: pts(e.measured(name)),
                    },
                ],
                log_x: false,
            });
        }
    }
    plot::panels(path, "Measured against the model", "time (s)", &panels)
}

/// The human-readable report.
pub fn report(v: &Value) -> String {
    let mut out = String::new();
    let records = v["records"].as_array().cloned().unwrap_or_default();
    for r in records.iter().chain(v.get("validation")) {
        out += &record_report(r, v.get("validation") == Some(r));
    }
    let findings = v["findings"].as_array().cloned().unwrap_or_default();
    if findings.is_empty() {
        out += "  findings: none, the model explains the records to their noise\n";
    }
    for f in &findings {
        out += &if f["effect"] == "parameter" {
            format!(
                "  finding: {} = {:.5} (baseline {:.5}): {}\n",
                f["name"].as_str().unwrap_or(""),
                f["value"].as_f64().unwrap_or(f64::NAN),
                f["baseline"].as_f64().unwrap_or(f64::NAN),
                f["cause"].as_str().unwrap_or("")
            )
        } else {
            format!(
                "  finding: {} {}: {}\n",
                f["effect"].as_str().unwrap_or(""),
                f["params"],
                f["cause"].as_str().unwrap_or("")
            )
        };
    }
    let gain = |g: &Value, what: &str| {
        format!(
            "  gain {what}: mean fit {:.1} % -> {:.1} % ({:+.1} points)\n",
            g["baseline_fit_percent"].as_f64().unwrap_or(f64::NAN),
            g["extended_fit_percent"].as_f64().unwrap_or(f64::NAN),
            g["gain_points"].as_f64().unwrap_or(f64::NAN)
        )
    };
    out += &gain(&v["gain"]["in_sample"], "in-sample ");
    if !v["gain"]["held_out"].is_null() {
        out += &gain(&v["gain"]["held_out"], "held-out  ");
    }
    out
}

fn record_report(r: &Value, held_out: bool) -> String {
    let mut out = format!(
        "{} ({}-loop time record{}, {} samples, {:.2} s), replayed through the FMUs\n",
        r["file"].as_str().unwrap_or(""),
        r["loop"].as_str().unwrap_or(""),
        if held_out {
            ", held out of the fit"
        } else {
            ""
        },
        r["points"],
        r["duration_s"].as_f64().unwrap_or(f64::NAN)
    );
    if let Some(signals) = r["signals"].as_object() {
        for (name, s) in signals {
            out += &format!(
                "  {name:11} fit {:6.1} % -> {:6.1} % extended   (baseline NRMSE {:.3}, worst at {:.3} s, 80 % of the error in [{:.3}, {:.3}] s)\n",
                s["fit_percent"].as_f64().unwrap_or(f64::NAN),
                r["extended"][name]["fit_percent"].as_f64().unwrap_or(f64::NAN),
                s["nrmse"].as_f64().unwrap_or(f64::NAN),
                s["worst_time_s"].as_f64().unwrap_or(f64::NAN),
                s["error_window_s"][0].as_f64().unwrap_or(f64::NAN),
                s["error_window_s"][1].as_f64().unwrap_or(f64::NAN),
            );
        }
    }
    for g in r["gaps"].as_array().into_iter().flatten() {
        out += &format!(
            "  gap: no samples from {:.3} s to {:.3} s (line {}), the command held across it\n",
            g["from_s"].as_f64().unwrap_or(f64::NAN),
            g["to_s"].as_f64().unwrap_or(f64::NAN),
            g["line"]
        );
    }
    if let Some(b) = r.get("breakaway") {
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

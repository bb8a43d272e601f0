//! The report and the plot of a time-record diagnosis.

use std::path::Path;

use gimbal_diagnose::records::data::DataFinding;
use gimbal_diagnose::records::experiment::Unexplained;
use gimbal_diagnose::records::shooting::Replay;
use gimbal_diagnose::records::uncertainty::Uncertainty;
use gimbal_diagnose::records::{
    Beside, Gain, GapReport, RecordDiagnosis, RecordFinding, RecordReport, Replayed, SignalFit,
};

use crate::plot::{self, Panel, Series};

/// The human-readable report.
pub fn report(d: &RecordDiagnosis) -> String {
    let mut out = String::new();
    for r in &d.records {
        out += &record_report(r, false);
    }
    if let Some(v) = &d.validation {
        out += &record_report(v, true);
    }
    let all_explained = d
        .records
        .iter()
        .chain(&d.validation)
        .all(|r| r.unexplained.is_none());
    if d.findings.is_empty() {
        out += if all_explained {
            "  findings: none, the model explains the records to their noise\n"
        } else {
            "  findings: none of the vocabulary\n"
        };
    }
    for f in &d.findings {
        out += &match f {
            RecordFinding::Parameter(p) => format!(
                "  finding: {} = {} (baseline {}) from the {}: {}\n",
                p.name,
                number(p.value),
                number(p.baseline),
                p.source,
                p.cause
            ),
            RecordFinding::Structural(s) => format!(
                "  finding: {} {}: {}\n",
                s.effect,
                serde_json::to_string(&s.params).expect("numbers serialise"),
                s.cause
            ),
        };
    }
    if !all_explained && !d.findings.is_empty() {
        out += "  with errors left above the noise, the findings are the vocabulary's closest approximation, not identified causes\n";
    }
    if let Some(r) = &d.rigid_body {
        out += &format!(
            "  rigid body by inverse dynamics ({} sliding samples; the equation explains {:.1} % of the commanded torque{}):\n",
            r.samples,
            r.equation_fit_percent,
            if r.fit_starts_here {
                "; the baseline was beyond the fit's reach, so the fit started here"
            } else {
                ""
            }
        );
        out += &intervals(&r.estimate);
        for name in &r.not_physical {
            out += &format!(
                "    {name}: negative beyond its interval, which no drive is: the rigid body's equation lacks what moves this drive (inside a loop, the lag of a filtered rate; compliance; a delay), so the value is not used\n"
            );
        }
    }
    if let Some(u) = &d.uncertainty {
        out += "  calibrated parameters with 95 % intervals (the fit's Jacobian; the residual's colour counted):\n";
        out += &intervals(u);
    }
    let gain = |g: &Gain, what: &str| {
        format!(
            "  gain {what}: mean fit {:.1} % -> {:.1} % ({:+.1} points)\n",
            g.baseline_fit_percent, g.extended_fit_percent, g.gain_points
        )
    };
    out += &gain(&d.gain.in_sample, "in-sample ");
    if let Some(held_out) = &d.gain.held_out {
        out += &gain(held_out, "held-out  ");
    }
    out
}

/// A value to four significant figures, in the notation that reads best at its size.
pub(crate) fn number(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4e}")
    } else {
        format!("{v:.5}")
    }
}

/// Each value ± its 95 % half-width, what the data cannot determine, and the condition.
pub(crate) fn intervals(u: &Uncertainty) -> String {
    let mut out = String::new();
    for q in &u.parameters {
        out += &format!(
            "    {:24} {} +/- {}{}\n",
            q.name,
            number(q.value),
            number(1.96 * q.std),
            if q.identifiable {
                ""
            } else {
                "   (not identifiable from this data)"
            }
        );
    }
    for n in &u.not_identifiable {
        out += &format!("    {n}\n");
    }
    out += &format!(
        "    condition number {:.1}; the residual carries one independent sample in {:.0}\n",
        u.condition_number, u.residual_correlation_samples
    );
    out
}

/// A free run's drift: the extended model fits its records this many points better over
/// segments than in one run.
const DRIFT_POINTS: f64 = 10.0;

/// The fits replayed the other way, and a drifting free run named.
fn beside(r: &RecordReport, b: &Beside) -> String {
    let mut out = String::new();
    for (name, s) in &b.signals {
        out += &format!(
            "  {name:11} fit {:6.1} % -> {:6.1} % extended   over {}\n",
            s.fit_percent,
            b.extended[name].fit_percent,
            b.replay.describe()
        );
    }
    let mean = |fits: &std::collections::BTreeMap<String, SignalFit>| {
        fits.values().map(|f| f.fit_percent).sum::<f64>() / fits.len().max(1) as f64
    };
    let (free, segments) = match b.replay {
        Replay::Segments { seconds, .. } => (mean(&r.extended), Some((mean(&b.extended), seconds))),
        Replay::FreeRun => (mean(&b.extended), None),
    };
    if let Some((over_segments, seconds)) = segments {
        if over_segments - free > DRIFT_POINTS {
            out += &format!(
                "  the free run drifts: the extended model fits {over_segments:.1} % over segments, {free:.1} % run free; a drive held by a loop? --segments {seconds} fits it in segments from the measured motion\n"
            );
        }
    }
    out
}

fn record_report(r: &RecordReport, held_out: bool) -> String {
    let mut out = format!(
        "{} ({}-loop time record{}, {} samples, {:.2} s), replayed through the FMUs{}\n",
        r.file,
        r.kind.as_str(),
        if held_out {
            ", held out of the fit"
        } else {
            ""
        },
        r.points,
        r.duration_s,
        match r.replay {
            Replay::FreeRun => String::new(),
            other => format!(" in {}", other.describe()),
        }
    );
    for (name, s) in &r.signals {
        out += &format!(
            "  {name:11} fit {:6.1} % -> {:6.1} % extended   (baseline NRMSE {:.3}, worst at {:.3} s, 80 % of the error in [{:.3}, {:.3}] s)\n",
            s.fit_percent,
            r.extended[name].fit_percent,
            s.nrmse,
            s.worst_time_s,
            s.error_window_s[0],
            s.error_window_s[1],
        );
    }
    if let Some(b) = &r.beside {
        out += &beside(r, b);
    }
    if let Some(rows) = &r.row_convention {
        out += &format!("  rows: {}\n", rows.why);
    }
    for (name, u) in r.unexplained.iter().flatten() {
        out += &format!("  {}\n", unexplained_sentence(name, u));
    }
    for sentence in r.data_findings.iter().filter_map(data_sentence) {
        out += &format!("  data: {sentence}\n");
    }
    for g in &r.gaps {
        out += &format!("  {}\n", gap_sentence(g));
    }
    if let Some(b) = &r.breakaway {
        for (label, x) in [("measured", Some(&b.measured)), ("model", b.model.as_ref())] {
            let Some(x) = x else { continue };
            out += &format!(
                "  breakaway ({label:8}) commanded I_pos {:+.3} A, I_neg {:+.3} A: I_c {:.3} A, bias {:+.3} A, static torque {:.4} N.m\n",
                x.current_positive_a,
                x.current_negative_a,
                x.breakaway_current_a,
                x.bias_a,
                x.static_torque_n_m,
            );
        }
    }
    out
}

/// What the extended model leaves of a signal, in words.
pub(crate) fn unexplained_sentence(name: &str, u: &Unexplained) -> String {
    format!(
        "not explained by any effect: {name} {:.3e} RMS against a noise of {:.3e}, mostly in [{:.3}, {:.3}] s (worst at {:.3} s)",
        u.rms, u.noise, u.window_s[0], u.window_s[1], u.worst_time_s
    )
}

/// A hole in the sampling, in words.
pub(crate) fn gap_sentence(g: &GapReport) -> String {
    format!(
        "gap: no samples from {:.3} s to {:.3} s (line {}), the command bridged by a straight line",
        g.from_s, g.to_s, g.line
    )
}

/// A fault of a record, in words (a gap: [`gap_sentence`], from the record's gaps).
pub(crate) fn data_sentence(f: &DataFinding) -> Option<String> {
    Some(match f {
        DataFinding::Misaligned {
            signal,
            lag_s,
            samples,
        } => format!(
            "{signal} logged {samples} sample(s) ({:.3} ms) late, the response leading it: shifted back before the fit",
            lag_s * 1e3
        ),
        DataFinding::Clipped {
            signal,
            limit,
            limits,
            samples,
        } => {
            let at = match (limit, limits) {
                (Some(l), _) => format!("+/-{l:.4}"),
                (None, Some([lo, hi])) => format!(
                    "[{}, {}]",
                    lo.map_or("-".into(), |v| format!("{v:.4}")),
                    hi.map_or("-".into(), |v| format!("{v:.4}"))
                ),
                (None, None) => String::new(),
            };
            format!("{signal} clipped at {at}: {samples} samples left out of the fit")
        }
        DataFinding::Quantized { signal, step } => {
            format!("{signal} quantized in steps of {step:.4e}")
        }
        DataFinding::Gap { .. } => return None,
    })
}

/// Measured, baseline and extended responses, a panel per signal and record.
pub fn draw(path: &Path, replayed: &[Replayed]) -> Result<(), String> {
    let titles: Vec<(String, Vec<String>)> = replayed
        .iter()
        .map(|s| {
            let file = s
                .experiment
                .path
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
            let held = if s.held_out { ", held out" } else { "" };
            let labels = s
                .experiment
                .signals
                .iter()
                .map(|name| format!("{name} ({})", unit_of(name)))
                .collect();
            (format!("time (s), {file}{held}"), labels)
        })
        .collect();
    let columns: Vec<Vec<Panel>> = replayed
        .iter()
        .zip(&titles)
        .map(|(s, (_, labels))| {
            let e = &s.experiment;
            let pts = |y: &[f64]| {
                e.record
                    .time
                    .iter()
                    .copied()
                    .zip(y.iter().copied())
                    .collect()
            };
            e.signals
                .iter()
                .enumerate()
                .map(|(k, name)| Panel {
                    y_label: &labels[k],
                    series: vec![
                        Series {
                            label: "measured",
                            points: pts(e.measured(name)),
                        },
                        Series {
                            label: "baseline model",
                            points: pts(&s.baseline[k]),
                        },
                        Series {
                            label: "extended model",
                            points: pts(&s.extended[k]),
                        },
                    ],
                    ..Default::default()
                })
                .collect()
        })
        .collect();
    let grid: Vec<(&str, &[Panel])> = titles
        .iter()
        .zip(&columns)
        .map(|((x, _), panels)| (x.as_str(), panels.as_slice()))
        .collect();
    plot::grid(
        path,
        "Measured against the model, one column per record",
        &grid,
    )
}

/// The SI unit of a record's signal, for its axis.
pub(crate) fn unit_of(signal: &str) -> &'static str {
    match signal {
        "omega" | "omega_meas" | "rate_cmd" | "omega_inertial" | "omega_gyro" => "rad/s",
        "current" => "A",
        "u_cmd" | "v_motor" => "V",
        "theta" | "theta_meas" => "rad",
        _ => "1",
    }
}

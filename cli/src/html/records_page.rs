//! The page of a time-record diagnosis: per record its command and each signal measured,
//! replayed by the baseline and by the extended model, the error windows shaded and the data's
//! faults marked; the findings, the rigid body, the calibrated values and the gains.

use gimbal_diagnose::records::data::DataFinding;
use gimbal_diagnose::records::experiment::Loop;
use gimbal_diagnose::records::{
    RecordDiagnosis, RecordFinding, RecordOutcome, RecordReport, Replayed,
};

use super::chart::{Axis, Band, BandKind, Chart, Dots, Level, Line, Panel};
use super::{escape, table, uncertainty, value, with_interval, Download, Page, Provenance};
use crate::records_report::{data_sentence, gap_sentence, unexplained_sentence, unit_of};

/// Heights of a signal's panel and of the command's.
const SIGNAL_HEIGHT: f64 = 170.0;
const COMMAND_HEIGHT: f64 = 110.0;

/// The page of `outcome`, made by `from`, with its downloads.
pub fn records_page(outcome: &RecordOutcome, from: &Provenance, downloads: &[Download]) -> Page {
    let d = &outcome.diagnosis;
    let reports: Vec<&RecordReport> = d.records.iter().chain(&d.validation).collect();
    let title = match reports.as_slice() {
        [one] => format!("Diagnosis of {}", one.file),
        many => format!("Diagnosis of {} time records", many.len()),
    };
    let mut page = Page::new(&title);
    page.paragraph(&summary(d));
    let explained = reports.iter().all(|r| r.unexplained.is_none());
    if !explained && !d.findings.is_empty() {
        page.alert(
            "warning",
            "With errors left above the noise, the findings are the vocabulary's closest approximation, not identified causes.",
        );
    }
    for (k, (replayed, report)) in outcome.replayed.iter().zip(&reports).enumerate() {
        page.push(&record_chart(k + 1, replayed, report).render());
    }
    page.heading("Findings");
    page.push(&findings_table(d, explained));
    if let Some(r) = &d.rigid_body {
        page.heading("Rigid body by inverse dynamics");
        page.paragraph(&format!(
            "{} sliding samples; the equation explains {:.1} % of the commanded torque{}.",
            r.samples,
            r.equation_fit_percent,
            if r.fit_starts_here {
                "; the baseline was beyond the fit's reach, so the fit started here"
            } else {
                ""
            }
        ));
        page.push(&uncertainty(&r.estimate));
        for name in &r.not_physical {
            page.alert("warning", &format!("{name}: negative beyond its interval, which no drive is; the rigid body's equation lacks what moves this drive, so the value is not used."));
        }
    }
    page.heading("Calibrated parameters");
    match &d.uncertainty {
        Some(u) => page.push(&uncertainty(u)),
        None => page.paragraph("The output-error fit calibrated nothing: the baseline stands."),
    }
    page.heading("What the extension gains");
    page.push(&gain_table(d));
    page.push(&fit_table(&reports));
    page.heading("What is not explained");
    let unexplained: Vec<String> = reports
        .iter()
        .flat_map(|r| {
            r.unexplained
                .iter()
                .flatten()
                .map(|(name, u)| format!("{}: {}", r.file, unexplained_sentence(name, u)))
        })
        .collect();
    page.list(
        "unexplained",
        &unexplained,
        "Nothing: the extended model explains every signal of every record to its noise.",
    );
    page.heading("The data");
    let data: Vec<String> = reports
        .iter()
        .flat_map(|r| {
            r.data_findings
                .iter()
                .filter_map(data_sentence)
                .chain(r.gaps.iter().map(gap_sentence))
                .map(move |s| format!("{}: {s}", r.file))
        })
        .collect();
    page.list(
        "data-findings",
        &data,
        "No fault of the data found: no late column, no clipped or quantised signal, no gap.",
    );
    page.provenance(from, downloads);
    page
}

fn summary(d: &RecordDiagnosis) -> String {
    let g = &d.gain.in_sample;
    let mut out = format!(
        "Mean fit over the records' signals {:.1} % with the baseline, {:.1} % extended ({:+.1} points)",
        g.baseline_fit_percent, g.extended_fit_percent, g.gain_points
    );
    if let Some(h) = &d.gain.held_out {
        out += &format!(
            "; on the held-out record {:.1} % → {:.1} % ({:+.1} points)",
            h.baseline_fit_percent, h.extended_fit_percent, h.gain_points
        );
    }
    out + &format!("; {} replays through the FMUs.", d.fit_replays)
}

/// One record: the command on top, then each signal measured and replayed.
fn record_chart(index: usize, replayed: &Replayed, report: &RecordReport) -> Chart {
    let e = &replayed.experiment;
    let gaps: Vec<Band> = report
        .gaps
        .iter()
        .map(|g| Band {
            label: format!("gap in the sampling (line {})", g.line),
            from: g.from_s,
            to: g.to_s,
            kind: BandKind::Data,
        })
        .collect();
    let command_name = match e.kind {
        Loop::Open => "u_cmd",
        Loop::Closed => "rate_cmd",
    };
    let mut command = Panel::new(
        Axis::linear(command_name, unit_of(command_name)),
        COMMAND_HEIGHT,
        vec![Line {
            label: "recorded command".into(),
            points: along(&e.record.time, e.command()),
        }],
    );
    command.bands.extend(gaps.iter().cloned());
    let mut panels = vec![command];
    for k in 0..e.signals.len() {
        panels.push(signal_panel(replayed, report, k, &gaps));
    }
    for finding in &report.data_findings {
        mark_data_finding(finding, command_name, &e.signals, &mut panels);
    }
    let held = if replayed.held_out {
        ", held out of the fit"
    } else {
        ""
    };
    Chart {
        id: format!("record-{index}"),
        title: format!("Figure {index}. {}{held}", report.file),
        caption: format!(
            "Figure {index}: {}-loop record, {} samples over {:.2} s, replayed through the FMUs ({}); shaded: where the baseline's error lies, what is left unexplained, gaps; dots: samples the fit left out.",
            report.kind.as_str(),
            report.points,
            report.duration_s,
            escape(&report.replay.describe())
        ),
        x: Axis::linear("time", "s"),
        panels,
    }
}

/// The points of `y` over `time`.
fn along(time: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    time.iter().copied().zip(y.iter().copied()).collect()
}

/// The panel of the record's signal `k`: measured, baseline and extended, the windows of the
/// baseline's error and of what is left unexplained, the `gaps`, the samples left out.
fn signal_panel(replayed: &Replayed, report: &RecordReport, k: usize, gaps: &[Band]) -> Panel {
    let e = &replayed.experiment;
    let time = &e.record.time;
    let name = e.signals[k];
    let mut panel = Panel::new(
        Axis::linear(name, unit_of(name)),
        SIGNAL_HEIGHT,
        vec![
            Line {
                label: "measured".into(),
                points: along(time, e.measured(name)),
            },
            Line {
                label: "baseline model".into(),
                points: along(time, &replayed.baseline[k]),
            },
            Line {
                label: "extended model".into(),
                points: along(time, &replayed.extended[k]),
            },
        ],
    );
    if let Some(fit) = report.signals.get(name) {
        panel.bands.push(Band {
            label: "80 % of the baseline's squared error".into(),
            from: fit.error_window_s[0],
            to: fit.error_window_s[1],
            kind: BandKind::Error,
        });
    }
    if let Some(u) = report.unexplained.as_ref().and_then(|u| u.get(name)) {
        panel.bands.push(Band {
            label: "80 % of what the extended model leaves unexplained".into(),
            from: u.window_s[0],
            to: u.window_s[1],
            kind: BandKind::Unexplained,
        });
    }
    panel.bands.extend(gaps.iter().cloned());
    let excluded: Vec<(f64, f64)> = time
        .iter()
        .zip(e.measured(name))
        .zip(e.included(k))
        .filter(|(_, used)| !**used)
        .map(|((t, v), _)| (*t, *v))
        .collect();
    if !excluded.is_empty() {
        panel.dots.push(Dots {
            label: "clipped samples, left out of the fit".into(),
            points: excluded,
        });
    }
    panel
}

/// A fault of the data marked on its signal's panel: a late column's note, a clip's limits,
/// a quantisation's step. `panels` are the command's, then the signals' in order.
fn mark_data_finding(finding: &DataFinding, command: &str, signals: &[&str], panels: &mut [Panel]) {
    let panel_of = |signal: &str| {
        if signal == command {
            Some(0)
        } else {
            signals.iter().position(|s| *s == signal).map(|k| k + 1)
        }
    };
    let Some(sentence) = data_sentence(finding) else {
        return;
    };
    let (signal, levels) = match finding {
        DataFinding::Misaligned { signal, .. } | DataFinding::Quantized { signal, .. } => {
            (signal, Vec::new())
        }
        DataFinding::Clipped {
            signal,
            limit,
            limits,
            ..
        } => {
            let at: Vec<f64> = match (limit, limits) {
                (Some(l), _) => vec![-l, *l],
                (None, Some([lo, hi])) => lo.iter().chain(hi).copied().collect(),
                (None, None) => Vec::new(),
            };
            (signal, at)
        }
        DataFinding::Gap { .. } => return,
    };
    let Some(k) = panel_of(signal) else { return };
    panels[k].notes.push(sentence);
    for at in levels {
        panels[k].levels.push(Level {
            label: format!("{signal} clips here"),
            at,
        });
    }
}

/// A row per finding: effect, values with intervals, band, cause, what it adds.
fn findings_table(d: &RecordDiagnosis, explained: bool) -> String {
    if d.findings.is_empty() {
        let why = if explained {
            "None: the model explains the records to their noise."
        } else {
            "None of the vocabulary explains what the baseline leaves."
        };
        return format!(r#"<p class="no-findings">{why}</p>"#);
    }
    let u = d.uncertainty.as_ref();
    let rows: Vec<Vec<String>> = d
        .findings
        .iter()
        .map(|f| match f {
            RecordFinding::Parameter(p) => vec![
                format!(r#"<span class="effect">{}</span>"#, escape(p.effect)),
                format!(
                    "<code>{}</code> = {}",
                    escape(p.name.name()),
                    with_interval(p.name.name(), p.value, u)
                ),
                format!("baseline {}", value("baseline", p.baseline)),
                "a parameter: no band".into(),
                escape(p.cause),
                match p.delta_bic {
                    Some(b) => format!("ΔBIC {b:.1} ({})", escape(p.source)),
                    None => format!("from the {}", escape(p.source)),
                },
            ],
            RecordFinding::Structural(s) => vec![
                format!(r#"<span class="effect">{}</span>"#, escape(s.effect)),
                s.params
                    .iter()
                    .map(|(n, v)| format!("{n} = {}", value(n, *v)))
                    .collect::<Vec<_>>()
                    .join("<br>"),
                s.plant_parameters
                    .iter()
                    .map(|(n, v)| {
                        format!("<code>{}</code> = {}", escape(n), with_interval(n, *v, u))
                    })
                    .collect::<Vec<_>>()
                    .join("<br>"),
                if s.within_band {
                    "within the records' band"
                } else {
                    "bounded (outside the records' band)"
                }
                .into(),
                escape(&s.cause),
                format!("ΔBIC {:.1}", s.delta_bic),
            ],
        })
        .collect();
    table(
        "findings",
        &[
            "effect",
            "values (95 % interval)",
            "baseline or plant parameters",
            "band",
            "cause",
            "adds to the fit",
        ],
        &rows,
    )
}

/// The mean fit before and after, in-sample and held out.
fn gain_table(d: &RecordDiagnosis) -> String {
    let row = |what: &str, g: &gimbal_diagnose::records::Gain| {
        vec![
            what.to_string(),
            format!("{:.1}", g.baseline_fit_percent),
            format!("{:.1}", g.extended_fit_percent),
            format!("{:+.1}", g.gain_points),
        ]
    };
    let mut rows = vec![row(
        "in-sample (the records the fit saw)",
        &d.gain.in_sample,
    )];
    match &d.gain.held_out {
        Some(h) => rows.push(row("held out (a record the fit never saw)", h)),
        None => rows.push(vec![
            "held out".into(),
            "—".into(),
            "—".into(),
            "no record held out (--validate)".into(),
        ]),
    }
    table(
        "gain",
        &["", "baseline fit (%)", "extended fit (%)", "gain (points)"],
        &rows,
    )
}

/// Each record's fit per signal.
fn fit_table(reports: &[&RecordReport]) -> String {
    let rows: Vec<Vec<String>> = reports
        .iter()
        .flat_map(|r| {
            r.signals.iter().map(move |(name, s)| {
                vec![
                    escape(&r.file),
                    format!("<code>{}</code>", escape(name)),
                    format!("{:.1}", s.fit_percent),
                    format!("{:.1}", r.extended[name].fit_percent),
                    format!("{:.3}", s.worst_time_s),
                ]
            })
        })
        .collect();
    table(
        "fits",
        &[
            "record",
            "signal",
            "baseline fit (%)",
            "extended fit (%)",
            "baseline's worst error at (s)",
        ],
        &rows,
    )
}

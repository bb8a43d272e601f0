//! The page of a frequency-response diagnosis: the response measured, modelled and extended
//! with the noise, the unexplained band, the doubtful points and each finding where it acts;
//! the findings, the calibrated values and the gain.

use gimbal_diagnose::frf_diagnosis::{FrfDataFinding, FrfDiagnosis, FrfFinding, FrfOutcome};
use identify::frf::Frf;

use super::chart::{Axis, Band, BandKind, Chart, Dots, Level, Line, Mark, Panel};
use super::{escape, table, uncertainty, value, with_interval, Download, Page, Provenance};
use crate::diagnose_cmd::{frf_data_sentence, frf_unexplained_sentences};
use crate::records_report::number;

/// Coherence below which a point is marked (as the diagnosis weights it down).
const LOW_COHERENCE: f64 = 0.8;
/// A delay is marked where its phase lag reaches this (deg).
const DELAY_MARK_DEG: f64 = 30.0;

/// The page of `outcome`, made by `from`, with its calibrated `.ssv` and JSON for download.
pub fn frf_page(outcome: &FrfOutcome, from: &Provenance, downloads: &[Download]) -> Page {
    let d = &outcome.diagnosis;
    let mut page = Page::new(&format!("Diagnosis of {}", d.file));
    page.paragraph(&summary(d));
    if d.unexplained.is_some() && !d.findings.is_empty() {
        page.alert(
            "warning",
            "With errors left above the noise, the findings are the vocabulary's closest approximation, not identified causes.",
        );
    }
    page.push(&response_chart(outcome).render());
    page.heading("Findings");
    page.push(&findings_table(d));
    page.heading("Calibrated parameters");
    match &d.uncertainty {
        Some(u) => page.push(&uncertainty(u)),
        None => page.paragraph("Nothing was calibrated: the baseline stands."),
    }
    page.heading("What the extension gains");
    page.push(&gain_table(d));
    page.paragraph("A frequency response is diagnosed alone: there is no held-out gain; time records with --validate give one.");
    page.heading("What is not explained");
    page.list("unexplained", &frf_unexplained_sentences(d), "");
    page.heading("The data");
    let data: Vec<String> = d.data_findings.iter().map(frf_data_sentence).collect();
    page.list(
        "data-findings",
        &data,
        "No fault of the measurement found (no coherence below 0.8, or none measured).",
    );
    page.provenance(from, downloads);
    page
}

fn summary(d: &FrfDiagnosis) -> String {
    format!(
        "{} points, u_cmd to {}. Baseline model error {:.3} dB, {:.2}° RMS; extended {:.3} dB, {:.2}° RMS; the measurement's noise {:.3} dB, {:.2}°.",
        d.points,
        d.output,
        d.baseline.mag_rms_db,
        d.baseline.phase_rms_deg,
        d.extended.mag_rms_db,
        d.extended.phase_rms_deg,
        d.noise.mag_db,
        d.noise.phase_deg
    )
}

/// Gain and phase of the measurement and the two models, and the coherence where measured.
fn response_chart(outcome: &FrfOutcome) -> Chart {
    let d = &outcome.diagnosis;
    let measured = &outcome.measured;
    let f = &measured.freq_hz;
    let baseline = Frf::from_complex(f.clone(), &outcome.model, "", "");
    let extended = Frf::from_complex(f.clone(), &outcome.extended_model, "", "");
    let curves = |pick: fn(&Frf) -> &Vec<f64>| {
        [
            ("measured", measured),
            ("baseline model", &baseline),
            ("extended model", &extended),
        ]
        .into_iter()
        .map(|(label, frf)| Line {
            label: label.to_string(),
            points: f.iter().copied().zip(pick(frf).iter().copied()).collect(),
        })
        .collect::<Vec<_>>()
    };
    let mut gain = Panel::new(Axis::linear("gain", "dB"), 230.0, curves(|r| &r.mag_db));
    let mut phase = Panel::new(
        Axis::linear("phase", "deg"),
        230.0,
        curves(|r| &r.phase_deg),
    );
    gain.envelopes
        .push(noise_band(measured, &measured.mag_db, d.noise.mag_db, "dB"));
    phase.envelopes.push(noise_band(
        measured,
        &measured.phase_deg,
        d.noise.phase_deg,
        "deg",
    ));
    for panel in [&mut gain, &mut phase] {
        panel.bands.extend(doubtful_bands(d));
    }
    gain.dots
        .extend(low_coherence_dots(measured, &measured.mag_db));
    phase
        .dots
        .extend(low_coherence_dots(measured, &measured.phase_deg));
    for finding in &d.findings {
        mark_finding(finding, &mut gain, &mut phase);
    }
    let mut panels = vec![gain, phase];
    if let Some(c) = &measured.coherence {
        let mut panel = Panel::new(
            Axis::linear("coherence", "1"),
            120.0,
            vec![Line {
                label: "coherence".into(),
                points: f.iter().copied().zip(c.iter().copied()).collect(),
            }],
        );
        panel.levels.push(Level {
            label: format!("coherence {LOW_COHERENCE}: points below are weighted down"),
            at: LOW_COHERENCE,
        });
        panel.dots.extend(low_coherence_dots(measured, c));
        panel.bands.extend(doubtful_bands(d));
        panels.push(panel);
    }
    Chart {
        id: "frf".into(),
        title: "Figure 1. Measured, baseline and extended response".into(),
        caption: format!(
            "Figure 1: {} → {} of {}; the grey band about the measurement is ± its noise (one standard deviation, from the data's roughness); shaded ranges are what no effect explains and bands of low coherence; dashed blue lines are where the findings act.",
            escape(&measured.input),
            escape(&d.output),
            escape(&d.file)
        ),
        x: Axis::log("frequency", "Hz"),
        panels,
    }
}

/// ± one noise deviation about the measurement.
fn noise_band(measured: &Frf, y: &[f64], noise: f64, unit: &str) -> super::chart::Envelope {
    super::chart::Envelope {
        label: format!("measurement ± noise ({noise:.3} {unit})"),
        points: measured
            .freq_hz
            .iter()
            .zip(y)
            .map(|(f, v)| (*f, v - noise, v + noise))
            .collect(),
    }
}

/// The band the extended model leaves unexplained, and the bands of low coherence.
fn doubtful_bands(d: &FrfDiagnosis) -> Vec<Band> {
    let unexplained = d.unexplained.iter().map(|u| Band {
        label: format!(
            "not explained: {:.2} dB, {:.1}° RMS, mostly here",
            u.mag_rms_db, u.phase_rms_deg
        ),
        from: u.band_hz[0],
        to: u.band_hz[1],
        kind: BandKind::Unexplained,
    });
    let coherence = d.data_findings.iter().map(
        |FrfDataFinding::LowCoherence {
             band_hz,
             min_coherence,
             ..
         }| Band {
            label: format!("low coherence ({min_coherence:.2} at worst)"),
            from: band_hz[0],
            to: band_hz[1],
            kind: BandKind::Data,
        },
    );
    unexplained.chain(coherence).collect()
}

/// The measured points of low coherence, on the curve `y`.
fn low_coherence_dots(measured: &Frf, y: &[f64]) -> Option<Dots> {
    let c = measured.coherence.as_ref()?;
    let points: Vec<(f64, f64)> = measured
        .freq_hz
        .iter()
        .zip(y)
        .zip(c)
        .filter(|(_, c)| **c < LOW_COHERENCE)
        .map(|((f, v), _)| (*f, *v))
        .collect();
    (!points.is_empty()).then(|| Dots {
        label: format!("coherence below {LOW_COHERENCE}"),
        points,
    })
}

/// A finding marked where it acts: its frequencies on the gain, a delay on the phase.
fn mark_finding(finding: &FrfFinding, gain: &mut Panel, phase: &mut Panel) {
    let bounded = if finding.within_band {
        ""
    } else {
        " (bounded)"
    };
    for (name, v) in &finding.params {
        if let Some(what) = name.strip_suffix("_hz") {
            let label = format!("{} {what} {} Hz{bounded}", finding.effect, number(*v));
            gain.marks.push(Mark {
                label: label.clone(),
                at: *v,
            });
            phase.marks.push(Mark { label, at: *v });
        }
    }
    if let Some(delay) = finding.params.get("delay_s") {
        let at = DELAY_MARK_DEG / (360.0 * delay);
        phase.marks.push(Mark {
            label: format!(
                "delay {} ms: {DELAY_MARK_DEG}° lag here{bounded}",
                number(delay * 1e3)
            ),
            at,
        });
        phase
            .notes
            .push(format!("time delay {} ms{bounded}", number(delay * 1e3)));
    }
    if let Some(factor) = finding.params.get("factor") {
        gain.notes
            .push(format!("gain × {}{bounded}", number(*factor)));
    }
}

/// A row per finding: effect, values with intervals, band, cause, what it adds.
fn findings_table(d: &FrfDiagnosis) -> String {
    if d.findings.is_empty() {
        let why = if d.unexplained.is_none() {
            "None: what the baseline leaves is noise."
        } else {
            "None of the vocabulary explains what the baseline leaves."
        };
        return format!(r#"<p class="no-findings">{why}</p>"#);
    }
    let rows: Vec<Vec<String>> = d
        .findings
        .iter()
        .map(|f| {
            let own: Vec<String> = f
                .params
                .iter()
                .map(|(n, v)| format!("{n} = {}", value(n, *v)))
                .collect();
            let plant: Vec<String> = f
                .plant_parameters
                .iter()
                .map(|(n, v)| {
                    format!(
                        "<code>{}</code> = {}",
                        escape(n.name()),
                        with_interval(n.name(), *v, d.uncertainty.as_ref())
                    )
                })
                .collect();
            vec![
                format!(r#"<span class="effect">{}</span>"#, escape(f.effect)),
                own.join("<br>"),
                if plant.is_empty() {
                    "outside the plant: a factor on the response".into()
                } else {
                    plant.join("<br>")
                },
                if f.within_band {
                    "within the band"
                } else {
                    "bounded (outside the band)"
                }
                .into(),
                escape(&f.cause),
                format!(
                    "error after {:.3} dB, {:.2}° RMS; ΔBIC {:.1}",
                    f.mag_rms_db_after, f.phase_rms_deg_after, f.delta_bic
                ),
            ]
        })
        .collect();
    table(
        "findings",
        &[
            "effect",
            "values",
            "plant parameters (95 % interval)",
            "band",
            "cause",
            "adds to the fit",
        ],
        &rows,
    )
}

/// Errors of the baseline, the extension and the rerun FMU against the noise.
fn gain_table(d: &FrfDiagnosis) -> String {
    let row = |what: &str, mag: f64, phase: f64| {
        vec![what.to_string(), format!("{mag:.3}"), format!("{phase:.2}")]
    };
    let mut rows = vec![
        row("measurement noise", d.noise.mag_db, d.noise.phase_deg),
        row(
            "baseline model",
            d.baseline.mag_rms_db,
            d.baseline.phase_rms_deg,
        ),
        row(
            "extended model",
            d.extended.mag_rms_db,
            d.extended.phase_rms_deg,
        ),
    ];
    if let Some(fmu) = &d.extended_fmu {
        rows.push(row(
            "calibrated plant FMU, stepped sines",
            fmu.mag_rms_db,
            fmu.phase_rms_deg,
        ));
    }
    table(
        "gain",
        &["", "gain error, RMS (dB)", "phase error, RMS (deg)"],
        &rows,
    )
}

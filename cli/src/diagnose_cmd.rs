//! `gimbal diagnose`: the arguments, the choice between a frequency response and time records,
//! the frequency-response report and its plot (records: [`crate::records_report`]).

use std::path::{Path, PathBuf};

use control_design::Complex;
use gimbal_diagnose::frf_diagnosis::{
    diagnose_frf, ErrorReport, FrfDataFinding, FrfDiagnosis, FrfOutcome,
};
use gimbal_diagnose::records::{diagnose_records, Layout, RecordJob, RecordOutcome};
use gimbal_diagnose::Diagnosis;
use gimbal_sim::parameters::{split_plant_controller, with_file};
use gimbal_sim::simulate::controller_settings;
use gimbal_sim::ssp;
use gimbal_sim::PlantParam;
use identify::frf::Frf;

use crate::args::{parse_assignment, FmuDirArg, LawArgs, RecordLayoutArgs};
use crate::frf_cmd::sine_progress;
use crate::html;
use crate::plot::{self, Panel, Series};
use crate::progress::Progress;
use crate::records_report;

/// Arguments of `gimbal diagnose`.
#[derive(clap::Args, Debug)]
pub struct DiagnoseArgs {
    /// A measured frequency response (CSV: freq_hz,mag_db,phase_deg[,coherence]), or one or
    /// more time records (CSV with a `time` column: open loop with `u_cmd`, closed loop with
    /// `rate_cmd`) that the fit calibrates on together.
    #[arg(required = true)]
    pub measured: Vec<PathBuf>,
    /// Where the signals are in the record files (CSV or MATLAB).
    #[command(flatten)]
    pub layout: RecordLayoutArgs,
    /// A time record held out of the fit: the gain is measured on it too.
    #[arg(long)]
    pub validate: Option<PathBuf>,
    /// Replay open-loop records in segments of this many seconds, each started from the motion
    /// measured at its start (multiple shooting), instead of one free run: for a drive held by
    /// a position or rate loop, whose free run drifts away whatever the parameters.
    #[arg(long, value_name = "SECONDS")]
    pub segments: Option<f64>,
    /// The control law and filterset that ran a closed-loop record.
    #[command(flatten)]
    pub law: LawArgs,
    /// Plant parameters of the baseline model (NAME=VALUE, repeatable); for time records a
    /// name only the controller has sets the controller that ran.
    #[arg(long = "set", value_parser = parse_assignment)]
    pub set: Vec<(String, f64)>,
    /// Plant parameters from an SSP parameter-value file (.ssv); `--set` overrides them.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    pub json: bool,
    /// Units of the text report: `rotary` (rad, N.m, kg.m2) or `linear`, for a linear axis
    /// modelled as its rotary equivalent (m, N, kg). The numbers are the same SI values; JSON
    /// and .ssv files keep the rotary names.
    #[arg(long, value_enum, default_value_t)]
    pub units: Units,
    /// Draw measured, baseline and extended responses (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write the calibrated plant parameters (SSP parameter values, .ssv).
    #[arg(long)]
    pub write_params: Option<PathBuf>,
    /// Write the diagnosis as one self-contained HTML page: plots to read values off and zoom,
    /// the findings and calibrated values with intervals, the files and command it came from.
    /// Written also when the data are refused, saying why.
    #[arg(long, value_name = "REPORT.html")]
    pub report: Option<PathBuf>,
    /// Also rerun the plant FMU with the calibrated parameters, measured by stepped sines at the
    /// data's frequencies (friction's nonlinear part off, as a linear test), and report its error.
    #[arg(long)]
    pub rerun_fmu: bool,
    /// Where the FMUs are.
    #[command(flatten)]
    pub fmu_dir: FmuDirArg,
    /// The command line as given, for the report to cite.
    #[arg(skip)]
    pub invocation: String,
}

/// Write the calibrated plant parameters, if asked to.
fn write_params(path: Option<&Path>, calibrated: &[(PlantParam, f64)]) -> Result<(), String> {
    match path {
        Some(path) => ssp::write_ssv(path, "GimbalAzimuthPlant", &ssp::plant_values(calibrated)),
        None => Ok(()),
    }
}

/// The units a text report is printed in.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Units {
    /// rad, rad/s, N.m, kg.m2.
    #[default]
    Rotary,
    /// m, m/s, N, kg: a linear axis as its rotary equivalent.
    Linear,
}

/// Rotary units and their linear counterparts, longest first so that `N.m.s/rad` is read
/// before `N.m`.
const LINEAR_UNITS: &[(&str, &str)] = &[
    ("N.m.s/rad", "N.s/m"),
    ("N.m/rad", "N/m"),
    ("kg.m2", "kg"),
    ("rad/s2", "m/s2"),
    ("rad/s", "m/s"),
    ("N.m", "N"),
    ("mrad", "mm"),
    ("rad", "m"),
];

/// `text` with every rotary unit that stands as a word (after a digit, a space or a bracket,
/// not inside a name) in its linear form.
pub(crate) fn in_linear_units(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    'scan: while !rest.is_empty() {
        let before = out.chars().last();
        let starts_a_word = before.is_none_or(|c| !c.is_ascii_alphabetic() && c != '_' && c != '.');
        if starts_a_word {
            for (rotary, linear) in LINEAR_UNITS {
                if let Some(after) = rest.strip_prefix(rotary) {
                    let ends_a_word = after
                        .chars()
                        .next()
                        .is_none_or(|c| !c.is_ascii_alphanumeric() && c != '_');
                    if ends_a_word {
                        out.push_str(linear);
                        rest = after;
                        continue 'scan;
                    }
                }
            }
        }
        let c = rest.chars().next().expect("not empty");
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// Run `gimbal diagnose`; returns the text to print. With `--report`, the page is written last,
/// whether the command succeeded or failed (then it says why: a refused input, or a parameter
/// file or plot that could not be written), so no page of success stands beside a failure.
pub fn run(args: &DiagnoseArgs) -> Result<String, String> {
    let diagnosis = diagnosis(args)?;
    if args.json {
        return Ok(serde_json::to_string_pretty(&diagnosis).expect("diagnoses serialise"));
    }
    let text = match &diagnosis {
        Diagnosis::Frf(d) => report(d),
        Diagnosis::Time(d) => records_report::report(d),
    };
    Ok(match args.units {
        Units::Rotary => text,
        Units::Linear => in_linear_units(&text),
    })
}

/// Diagnose as `args` say, writing the files asked for, the report page last.
pub fn diagnosis(args: &DiagnoseArgs) -> Result<Diagnosis, String> {
    let outcome = diagnose(args).map_err(html::Failure::Refused);
    let outcome = outcome.and_then(|o| match write_files(args, &o) {
        Ok(()) => Ok(o),
        Err(message) => Err(html::Failure::Unwritten(message)),
    });
    if let Some(path) = &args.report {
        html::write(path, &page(args, &outcome))?;
    }
    let outcome = outcome.map_err(|(html::Failure::Refused(m) | html::Failure::Unwritten(m))| m)?;
    Ok(outcome.into_diagnosis())
}

/// The calibrated parameters (`--write-params`) and the plot (`--plot`), where asked for.
fn write_files(args: &DiagnoseArgs, outcome: &Outcome) -> Result<(), String> {
    write_params(args.write_params.as_deref(), outcome.calibrated())?;
    match (&args.plot, outcome) {
        (Some(path), Outcome::Frf(o)) => draw(path, &o.measured, &o.model, &o.extended_model),
        (Some(path), Outcome::Records(o)) => records_report::draw(path, &o.replayed),
        (None, _) => Ok(()),
    }
}

/// A diagnosis with what its page and plot show.
enum Outcome {
    Frf(Box<FrfOutcome>),
    Records(Box<RecordOutcome>),
}

impl Outcome {
    fn calibrated(&self) -> &[(PlantParam, f64)] {
        match self {
            Outcome::Frf(o) => &o.calibrated,
            Outcome::Records(o) => &o.calibrated,
        }
    }

    fn into_diagnosis(self) -> Diagnosis {
        match self {
            Outcome::Frf(o) => Diagnosis::Frf(Box::new(o.diagnosis)),
            Outcome::Records(o) => Diagnosis::Time(Box::new(o.diagnosis)),
        }
    }
}

/// The report page of `outcome`, or the page that says why the diagnosis was refused.
fn page(args: &DiagnoseArgs, outcome: &Result<Outcome, html::Failure>) -> String {
    let files = args
        .measured
        .iter()
        .chain(&args.validate)
        .chain(&args.params)
        .cloned()
        .collect();
    let from = html::Provenance {
        files,
        command: args.invocation.clone(),
    };
    let outcome = match outcome {
        Ok(o) => o,
        Err(failure) => return html::refusal_page(&from, failure),
    };
    let ssv = html::Download {
        name: "calibrated_plant.ssv".into(),
        media_type: "application/xml",
        what: "the calibrated plant parameters (SSP parameter values), to load with --params or in a master".into(),
        bytes: ssp::parameter_set("GimbalAzimuthPlant", &ssp::plant_values(outcome.calibrated())).into_bytes(),
    };
    let json = |diagnosis: Diagnosis| html::Download {
        name: "diagnosis.json".into(),
        media_type: "application/json",
        what: "the diagnosis as `gimbal diagnose --json` prints it".into(),
        bytes: serde_json::to_vec_pretty(&diagnosis).expect("diagnoses serialise"),
    };
    let page = match outcome {
        Outcome::Frf(o) => {
            let downloads = [ssv, json(Diagnosis::Frf(Box::new(o.diagnosis.clone())))];
            html::frf_page(o, &from, &downloads)
        }
        Outcome::Records(o) => {
            let downloads = [ssv, json(Diagnosis::Time(Box::new(o.diagnosis.clone())))];
            html::records_page(o, &from, &downloads)
        }
    };
    page.finish(args.units == Units::Linear)
}

/// Diagnose a frequency response or, when the files have a `time` column, time records.
fn diagnose(args: &DiagnoseArgs) -> Result<Outcome, String> {
    let first = &args.measured[0];
    let contents = std::fs::read(first).map_err(|e| format!("{}: {e}", first.display()))?;
    let parameters = with_file(args.params.as_deref(), &args.set).map_err(crate::said)?;
    let is_frf = !args.layout.given()
        && std::str::from_utf8(&contents)
            .is_ok_and(|t| !identify::record::TimeRecord::looks_like(t));
    if is_frf {
        if args.measured.len() > 1 || args.validate.is_some() {
            return Err(format!(
                "{}: a frequency response is diagnosed alone (several files and --validate are for time records)",
                first.display()
            ));
        }
        let fmu_dir = args.fmu_dir.resolve()?;
        let rerun = args.rerun_fmu.then_some(fmu_dir.as_path());
        let progress = Progress::on_stderr();
        let outcome = diagnose_frf(
            first,
            &parameters,
            rerun,
            &sine_progress(&progress, "rerunning the calibrated FMU"),
        )
        .map_err(crate::said)?;
        return Ok(Outcome::Frf(Box::new(outcome)));
    }
    if args.rerun_fmu {
        return Err(format!(
            "{}: --rerun-fmu is for frequency responses; a time record is always replayed through the FMUs",
            first.display()
        ));
    }
    let (plant, controller) = split_plant_controller(&parameters);
    let (law, filterset) = args.law.resolve(&controller)?;
    let settings = controller_settings(law, filterset, &controller);
    let columns = args.layout.column_map()?;
    let fmu_dir = args.fmu_dir.resolve()?;
    let bar = Progress::on_stderr();
    let progress = |done: usize, total: usize, stage: &str| {
        bar.update(done, total, &format!("fitting: {stage}"), "")
    };
    let outcome = diagnose_records(&RecordJob {
        records: &args.measured,
        validate: args.validate.as_deref(),
        plant: &plant,
        controller: &settings,
        fmu_dir: &fmu_dir,
        layout: Layout {
            columns: columns.as_ref(),
            sample_time: args.layout.sample_time,
        },
        progress: &progress,
        segments: args.segments,
    })
    .map_err(crate::said)?;
    Ok(Outcome::Records(Box::new(outcome)))
}

/// The plot of `--plot`: gain and phase of the measured response against the baseline `model`
/// and the `extended` one, then the gain residuals.
fn draw(
    path: &std::path::Path,
    measured: &Frf,
    model: &[Complex<f64>],
    extended: &[Complex<f64>],
) -> Result<(), String> {
    let f = &measured.freq_hz;
    let baseline = Frf::from_complex(f.clone(), model, "", "");
    let ext = Frf::from_complex(f.clone(), extended, "", "");
    let pts = |y: &[f64]| f.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>();
    let phase = |y: &[f64]| pts(&plot::unwrapped(y));
    let residual = |model: &Frf| -> Vec<f64> {
        let gains = measured.mag_db.iter().zip(&model.mag_db);
        gains.map(|(m, b)| m - b).collect()
    };
    let three = |y_label, measured, baseline, extended| Panel {
        y_label,
        series: vec![
            Series {
                label: "measured",
                points: measured,
            },
            Series {
                label: "baseline model",
                points: baseline,
            },
            Series {
                label: "extended model",
                points: extended,
            },
        ],
        log_x: true,
        ..Default::default()
    };
    let residuals = Panel {
        y_label: "residual gain (dB)",
        series: vec![
            Series {
                label: "measured - baseline",
                points: pts(&residual(&baseline)),
            },
            Series {
                label: "measured - extended",
                points: pts(&residual(&ext)),
            },
        ],
        log_x: true,
        ..Default::default()
    };
    let gain = three(
        "gain (dB)",
        pts(&measured.mag_db),
        pts(&baseline.mag_db),
        pts(&ext.mag_db),
    );
    let phases = three(
        "phase, unwrapped (deg)",
        phase(&measured.phase_deg),
        phase(&baseline.phase_deg),
        phase(&ext.phase_deg),
    );
    let title = "Measured against the model";
    plot::panels(path, title, "frequency (Hz)", &[gain, phases, residuals])
}

fn errors(e: &ErrorReport) -> String {
    format!("{:.3} dB, {:.2} deg RMS", e.mag_rms_db, e.phase_rms_deg)
}

fn json_of<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string(value).expect("maps of numbers serialise")
}

/// What the extended model leaves, in words: noise, or what no effect explains and what that
/// means for the findings.
pub(crate) fn frf_unexplained_sentences(d: &FrfDiagnosis) -> Vec<String> {
    let Some(u) = &d.unexplained else {
        return vec!["what remains is noise".into()];
    };
    let mut out = vec![format!(
        "not explained by any effect: {:.2} dB, {:.1} deg RMS, mostly between {:.3} and {:.1} Hz (worst at {:.2} Hz)",
        u.mag_rms_db, u.phase_rms_deg, u.band_hz[0], u.band_hz[1], u.worst_hz
    )];
    if !d.findings.is_empty() {
        out.push("with that left, the findings are the vocabulary's closest approximation, not identified causes".into());
    }
    out
}

/// A fault of the measured response, in words.
pub(crate) fn frf_data_sentence(f: &FrfDataFinding) -> String {
    let FrfDataFinding::LowCoherence {
        band_hz,
        min_coherence,
        points,
        ..
    } = f;
    format!(
        "low coherence ({min_coherence:.2} at worst) at {points} point(s) from {:.3} to {:.3} Hz, weighted down",
        band_hz[0], band_hz[1]
    )
}

/// The human-readable report.
pub fn report(d: &FrfDiagnosis) -> String {
    let mut out = format!(
        "{} ({} points, u_cmd -> {})\n  measurement noise      {:.3} dB, {:.2} deg (from the roughness of the data)\n  baseline model error   {} (worst at {:.2} Hz)\n",
        d.file,
        d.points,
        d.output,
        d.noise.mag_db,
        d.noise.phase_deg,
        errors(&d.baseline),
        d.baseline.worst_hz
    );
    if d.findings.is_empty() {
        out += match d.unexplained {
            None => "  findings               none: the residual is noise\n",
            Some(_) => "  findings               none of the vocabulary\n",
        };
    }
    for f in &d.findings {
        out += &format!(
            "  finding: {} {}\n    cause: {}\n    error after: {:.3} dB, {:.2} deg RMS\n",
            f.effect,
            json_of(&f.params),
            f.cause,
            f.mag_rms_db_after,
            f.phase_rms_deg_after
        );
    }
    out += &format!("  extended model error   {}\n", errors(&d.extended));
    for sentence in frf_unexplained_sentences(d) {
        out += &format!("  {sentence}\n");
    }
    if let Some(fmu) = &d.extended_fmu {
        out += &format!("  rerun FMU error        {}\n", errors(fmu));
    }
    for f in &d.data_findings {
        out += &format!("  data: {}\n", frf_data_sentence(f));
    }
    out += &format!(
        "  calibrated parameters  {}\n",
        json_of(&d.extended_parameters)
    );
    if let Some(u) = &d.uncertainty {
        out += "  with 95 % intervals (the Jacobian of the extended plant's weighted errors; their colour counted):\n";
        out += &records_report::intervals(u);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::in_linear_units;

    #[test]
    fn linear_units_replace_units_not_names() {
        assert_eq!(
            in_linear_units(
                "0.36 + 0.29 kg.m2 and 1599 N.m/rad, 3 N.m.s/rad, 2 rad/s, omega_rad 5 mrad"
            ),
            "0.36 + 0.29 kg and 1599 N/m, 3 N.s/m, 2 m/s, omega_rad 5 mm"
        );
        assert_eq!(in_linear_units("radius 2 rad"), "radius 2 m");
    }
}

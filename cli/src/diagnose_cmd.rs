//! `gimbal diagnose`: a measured frequency response against the plant model — what the
//! simulation gets wrong, the named causes, the extended model and the gain.

use std::f64::consts::TAU;
use std::path::PathBuf;

use control_design::Complex;
use gimbal_physics::DriveParams;
use identify::diagnose::{search, Errors, Finding, Residual};
use identify::effects::{Effect, Kind};
use identify::frf::Frf;
use identify::timefit::Assignments;
use serde_json::{json, Map, Value};

use crate::frf_cmd::{analytic, output_index, sine_point};
use crate::master::Fmu;
use crate::models;
use crate::plot::{self, Panel, Series};
use crate::simulate_cmd::{FiltersetArg, LawArg};
use crate::ssp;

/// Arguments of `gimbal diagnose`.
#[derive(clap::Args, Debug)]
pub struct DiagnoseArgs {
    /// A measured frequency response (CSV: freq_hz,mag_db,phase_deg[,coherence]), or one or
    /// more time records (CSV with a `time` column: open loop with `u_cmd`, closed loop with
    /// `rate_cmd`) that the fit calibrates on together.
    #[arg(required = true)]
    pub measured: Vec<PathBuf>,
    /// A time record held out of the fit: the gain is measured on it too.
    #[arg(long)]
    pub validate: Option<PathBuf>,
    /// The control law that ran a closed-loop record.
    #[arg(long, value_enum, default_value = "classical")]
    pub law: LawArg,
    /// The classical law's filterset in a closed-loop record.
    #[arg(long, value_enum, default_value = "gimbal")]
    pub filterset: FiltersetArg,
    /// Plant parameters of the baseline model (NAME=VALUE, repeatable); for time records a
    /// name only the controller has sets the controller that ran.
    #[arg(long = "set", value_parser = models::parse_assignment)]
    pub set: Vec<(String, f64)>,
    /// Plant parameters from an SSP parameter-value file (.ssv); `--set` overrides them.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    pub json: bool,
    /// Draw measured, baseline and extended Bode curves and the residual (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write the calibrated plant parameters (SSP parameter values, .ssv).
    #[arg(long)]
    pub write_params: Option<PathBuf>,
    /// Also rerun the plant FMU with the calibrated parameters, measured by stepped sines at the
    /// data's frequencies (friction's nonlinear part off, as a linear test), and report its error.
    #[arg(long)]
    pub rerun_fmu: bool,
    /// Folder with GimbalAzimuthPlant.fmu (for --rerun-fmu).
    #[arg(long, default_value = "build/fmus")]
    pub fmu_dir: PathBuf,
}

/// What a finding means physically, and the plant parameters that model it (if any).
fn interpret(effect: &Effect, base: &DriveParams) -> (String, Vec<(&'static str, f64)>) {
    let p = &effect.params;
    match effect.kind {
        Kind::ResonancePair => {
            let ratio = (p[2] / p[0]).powi(2);
            let j_motor = base.inertia / ratio;
            let j_load = base.inertia - j_motor;
            let stiffness = (TAU * p[0]).powi(2) * j_load;
            let cause = format!(
                "drive or structure compliance: a two-mass drive with total/motor-side inertia ratio {ratio:.1} \
                 ({j_motor:.4} + {j_load:.4} kg.m2) and torsional stiffness {stiffness:.0} N.m/rad"
            );
            let params = if base.compliance.enabled {
                Vec::new()
            } else {
                vec![
                    ("compliance.enabled", 1.0),
                    ("compliance.zero_freq", p[0]),
                    ("compliance.zero_damping", p[1]),
                    ("compliance.pole_freq", p[2]),
                    ("compliance.pole_damping", p[3]),
                ]
            };
            (cause, params)
        }
        Kind::RealPole if base.inductance == 0.0 && (20.0..5000.0).contains(&p[0]) => {
            let inductance = base.resistance / (TAU * p[0]);
            (
                format!(
                    "the motor's electrical pole R/(2 pi L) at {:.1} Hz: winding inductance {:.3} mH",
                    p[0],
                    inductance * 1e3
                ),
                vec![("motor.inductance", inductance)],
            )
        }
        Kind::RealPole => (
            format!("an unmodelled first-order lag at {:.1} Hz (a filter or the current loop)", p[0]),
            if base.extension.lag_enabled {
                Vec::new()
            } else {
                vec![("extension.lag_enabled", 1.0), ("extension.lag_freq", p[0])]
            },
        ),
        Kind::ComplexPole => (
            format!("a lone lightly damped mode or a 2nd-order filter at {:.1} Hz, damping {:.3}", p[0], p[1]),
            if base.extension.mode_enabled {
                Vec::new()
            } else {
                vec![("extension.mode_enabled", 1.0), ("extension.mode_freq", p[0]), ("extension.mode_damping", p[1])]
            },
        ),
        Kind::TimeDelay => (
            format!("sampling and computation latency of {:.3} ms", p[0] * 1e3),
            if base.extension.delay == 0.0 { vec![("extension.delay", p[0])] } else { Vec::new() },
        ),
        Kind::Gain => (
            format!(
                "a gain error: the drive's Ka*Kt/J is {:.3} times the model's (amplifier gain, torque constant or inertia)",
                p[0]
            ),
            vec![("amp.gain", base.amp_gain * p[0])],
        ),
    }
}

fn errors_json(e: &Errors) -> Value {
    json!({"mag_rms_db": e.mag_rms_db, "phase_rms_deg": e.phase_rms_deg, "worst_hz": e.worst_hz, "band_hz": [e.band_hz.0, e.band_hz.1]})
}

/// Diagnose a frequency response or, when the files have a `time` column, time records.
pub fn run(args: &DiagnoseArgs) -> Result<Value, String> {
    let first = &args.measured[0];
    let text = std::fs::read_to_string(first).map_err(|e| format!("{}: {e}", first.display()))?;
    if !identify::record::TimeRecord::looks_like(&text) {
        if args.measured.len() > 1 || args.validate.is_some() {
            return Err(format!(
                "{}: a frequency response is diagnosed alone (several files and --validate are for time records)",
                first.display()
            ));
        }
        return diagnose(args);
    }
    if args.rerun_fmu {
        return Err(format!(
            "{}: --rerun-fmu is for frequency responses; a time record is always replayed through the FMUs",
            first.display()
        ));
    }
    let (plant, controller) =
        split_plant_controller(&models::with_file(args.params.as_deref(), &args.set)?);
    let mut settings = vec![
        ("law".to_string(), args.law as i32 as f64),
        (
            "classical.filterset".to_string(),
            args.filterset as i32 as f64,
        ),
    ];
    settings.extend(controller);
    crate::replay_cmd::diagnose_records(&crate::replay_cmd::RecordJob {
        records: &args.measured,
        validate: args.validate.as_deref(),
        plant: &plant,
        controller: &settings,
        fmu_dir: &args.fmu_dir,
        plot: args.plot.as_deref(),
        write_params: args.write_params.as_deref(),
    })
}

/// Plant parameters, and the rest: parameters of the controller that ran (its FMU refuses, by
/// name, what it does not have).
fn split_plant_controller(all: &[(String, f64)]) -> (Assignments, Assignments) {
    all.iter()
        .cloned()
        .partition(|(name, _)| DriveParams::NAMES.contains(&name.as_str()))
}

/// Run the frequency-response diagnosis; returns the JSON object (the report is rendered from it).
pub fn diagnose(args: &DiagnoseArgs) -> Result<Value, String> {
    let path = &args.measured[0];
    let measured = Frf::read(path).map_err(|e| e.to_string())?;
    if measured.input != "u_cmd" {
        return Err(format!(
            "{}: input {:?}: only u_cmd is modelled",
            path.display(),
            measured.input
        ));
    }
    let output = output_index(&measured.output).map_err(|e| format!("{}: {e}", path.display()))?;
    let base = models::plant_params(&models::with_file(args.params.as_deref(), &args.set)?)?;
    let model = analytic(&base, output, &measured.freq_hz)?;
    let residual = Residual::new(&measured, &model);
    let baseline = residual.errors();
    let findings: Vec<Finding> = search(&residual);

    let mut extended = base;
    let mut unmapped: Vec<Effect> = Vec::new();
    let mut mapped = Map::new();
    let mut findings_json = Vec::new();
    for f in &findings {
        let (cause, params) = interpret(&f.effect, &base);
        if params.is_empty() {
            unmapped.push(f.effect.clone());
        }
        for (name, value) in &params {
            extended.set(name, *value).map_err(|e| e.to_string())?;
            mapped.insert(name.to_string(), json!(value));
        }
        let values: Map<String, Value> = f
            .effect
            .kind
            .param_names()
            .iter()
            .zip(&f.effect.params)
            .map(|(n, v)| (n.to_string(), json!(v)))
            .collect();
        findings_json.push(json!({
            "effect": f.effect.kind.name(),
            "params": values,
            "cause": cause,
            "plant_parameters": params.iter().map(|(n, v)| (n.to_string(), json!(v))).collect::<Map<String, Value>>(),
            "mag_rms_db_after": f.after.mag_rms_db,
            "phase_rms_deg_after": f.after.phase_rms_deg,
            "delta_bic": f.delta_bic,
        }));
    }
    let extended_model: Vec<Complex<f64>> = analytic(&extended, output, &measured.freq_hz)?
        .iter()
        .zip(&measured.freq_hz)
        .map(|(h, &f)| unmapped.iter().fold(*h, |acc, e| acc * e.response(f)))
        .collect();
    let after = Residual::new(&measured, &extended_model).errors();
    let fmu_after = if args.rerun_fmu {
        let mut assignments = models::with_file(args.params.as_deref(), &args.set)?;
        assignments.extend(
            mapped
                .iter()
                .map(|(n, v)| (n.clone(), v.as_f64().unwrap_or(f64::NAN))),
        );
        assignments.push(("friction.static".into(), 0.0));
        assignments.push(("friction.coulomb".into(), 0.0));
        let fmu = Fmu::load(&args.fmu_dir.join("GimbalAzimuthPlant.fmu"))?;
        let mut h = Vec::with_capacity(measured.freq_hz.len());
        for (k, &f) in measured.freq_hz.iter().enumerate() {
            if k % 20 == 0 || k + 1 == measured.freq_hz.len() {
                eprintln!(
                    "[{}/{}] rerunning the FMU at {f:.3} Hz",
                    k + 1,
                    measured.freq_hz.len()
                );
            }
            let response = sine_point(&fmu, &assignments, &measured.output, f)?;
            h.push(unmapped.iter().fold(response, |acc, e| acc * e.response(f)));
        }
        Some(errors_json(&Residual::new(&measured, &h).errors()))
    } else {
        None
    };
    if let Some(path) = &args.write_params {
        let values: Vec<(String, f64)> = mapped
            .iter()
            .map(|(n, v)| (n.clone(), v.as_f64().unwrap_or(f64::NAN)))
            .collect();
        ssp::write_ssv(path, "GimbalAzimuthPlant", &ssp::plant_values(&values))?;
    }
    if let Some(path) = &args.plot {
        draw(path, &measured, &model, &extended_model)?;
    }
    Ok(json!({
        "kind": "frf",
        "file": path.display().to_string(),
        "output": measured.output,
        "points": measured.freq_hz.len(),
        "baseline": errors_json(&baseline),
        "findings": findings_json,
        "extended": errors_json(&after),
        "extended_fmu": fmu_after,
        "extended_parameters": mapped,
        "extension_effects": unmapped.iter().map(|e| e.kind.name()).collect::<Vec<_>>(),
    }))
}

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
    let residual: Vec<f64> = measured
        .mag_db
        .iter()
        .zip(&baseline.mag_db)
        .map(|(m, b)| m - b)
        .collect();
    let residual_ext: Vec<f64> = measured
        .mag_db
        .iter()
        .zip(&ext.mag_db)
        .map(|(m, b)| m - b)
        .collect();
    plot::panels(
        path,
        "Measured against the model",
        "frequency (Hz)",
        &[
            Panel {
                y_label: "gain (dB)",
                series: vec![
                    Series {
                        label: "measured",
                        points: pts(&measured.mag_db),
                    },
                    Series {
                        label: "baseline model",
                        points: pts(&baseline.mag_db),
                    },
                    Series {
                        label: "extended model",
                        points: pts(&ext.mag_db),
                    },
                ],
                log_x: true,
            },
            Panel {
                y_label: "phase (deg)",
                series: vec![
                    Series {
                        label: "measured",
                        points: pts(&measured.phase_deg),
                    },
                    Series {
                        label: "baseline model",
                        points: pts(&baseline.phase_deg),
                    },
                    Series {
                        label: "extended model",
                        points: pts(&ext.phase_deg),
                    },
                ],
                log_x: true,
            },
            Panel {
                y_label: "residual gain (dB)",
                series: vec![
                    Series {
                        label: "measured - baseline",
                        points: pts(&residual),
                    },
                    Series {
                        label: "measured - extended",
                        points: pts(&residual_ext),
                    },
                ],
                log_x: true,
            },
        ],
    )
}

/// The human-readable report.
pub fn report(v: &Value) -> String {
    let e = |x: &Value| {
        format!(
            "{:.3} dB, {:.2} deg RMS",
            x["mag_rms_db"].as_f64().unwrap_or(f64::NAN),
            x["phase_rms_deg"].as_f64().unwrap_or(f64::NAN)
        )
    };
    let mut out = format!(
        "{} ({} points, u_cmd -> {})\n  baseline model error   {} (worst at {:.2} Hz)\n",
        v["file"].as_str().unwrap_or(""),
        v["points"],
        v["output"].as_str().unwrap_or(""),
        e(&v["baseline"]),
        v["baseline"]["worst_hz"].as_f64().unwrap_or(f64::NAN)
    );
    let findings = v["findings"].as_array().cloned().unwrap_or_default();
    if findings.is_empty() {
        out += "  findings               none: the residual is noise\n";
    }
    for f in &findings {
        out += &format!(
            "  finding: {} {}\n    cause: {}\n    error after: {}\n",
            f["effect"].as_str().unwrap_or(""),
            f["params"],
            f["cause"].as_str().unwrap_or(""),
            e(
                &json!({"mag_rms_db": f["mag_rms_db_after"], "phase_rms_deg": f["phase_rms_deg_after"]})
            )
        );
    }
    out += &format!("  extended model error   {}\n", e(&v["extended"]));
    if !v["extended_fmu"].is_null() {
        out += &format!("  rerun FMU error        {}\n", e(&v["extended_fmu"]));
    }
    out += &format!("  calibrated parameters  {}\n", v["extended_parameters"]);
    out
}

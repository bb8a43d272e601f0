//! `gimbal reproduce`: the arguments, and the files of the reproduction of the thesis's
//! Tables 3.2 and 3.3: tables.md, tables.json and the Bode and step plots.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gimbal_diagnose::frf_diagnosis::published_plant;
use gimbal_sim::cosim::Fmus;
use gimbal_sim::reproduce::{reproduce, Curve, Row, SearchResult, StepOutcome, Tables, STEPS};

use crate::plot::{self, Panel, Reference, Series};
use crate::progress::Progress;

/// Arguments of `gimbal reproduce`.
#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Folder for tables.md, tables.json and the plots.
    #[arg(
        short = 'o',
        long,
        visible_alias = "out",
        default_value = "out/reproduce"
    )]
    pub output: PathBuf,
    /// Where the FMUs are.
    #[command(flatten)]
    pub fmu_dir: crate::args::FmuDirArg,
}

fn fmt_cell(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| {
        if v.abs() >= 100.0 {
            format!("{v:.0}")
        } else {
            format!("{v:.3}")
        }
    })
}

fn table(rows: &[Row]) -> String {
    let mut out = String::from(
        "| case | thesis bw (Hz) | PM (°) | rise (s) | OS (%) | linear bw | PM | rise | OS | plant FMU bw | PM | rise | OS | final (rad/s) | calibrated plant rise | OS | final | unfiltered rate: rise | OS | final | why they differ |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let cells: Vec<String> = r
            .thesis
            .iter()
            .chain(&r.linear)
            .chain(&r.plant)
            .map(|v| fmt_cell(*v))
            .collect();
        let outcome = |o: &StepOutcome| {
            format!(
                "{} | {} | {:.3}",
                fmt_cell(o.rise_s),
                fmt_cell(o.overshoot_percent),
                o.final_rate
            )
        };
        let _ = writeln!(
            out,
            "| {} | {} | {:.3} | {} | {} | {} |",
            r.case,
            cells.join(" | "),
            r.plant_final,
            outcome(&r.calibrated),
            outcome(&r.calibrated_unfiltered),
            r.note
        );
    }
    out
}

/// Run the reproduction, write the files, return the report.
pub fn run(args: &ReproduceArgs) -> Result<String, String> {
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let fmus = Fmus::load(&args.fmu_dir.resolve()?, true).map_err(crate::said)?;
    let progress = Progress::on_stderr();
    let step = |done: usize, total: usize, what: &str| {
        progress.update(done - 1, total, "reproducing the thesis's tables:", what)
    };
    let published = published_plant().map_err(crate::said)?;
    let r = reproduce(&fmus, &published, &step).map_err(crate::said)?;
    step(STEPS, STEPS, "plots");
    plot_bode(&args.output.join("bode_classical.png"), &r.bode)?;
    plot_steps(&args.output, &r.linear_steps, &r.plant_steps)?;
    let mut md = markdown(&r.tables);
    gimbal_sim::output::write_file(&args.output.join("tables.md"), &md)?;
    gimbal_sim::output::write_file(
        &args.output.join("tables.json"),
        serde_json::to_string_pretty(&r.tables).expect("tables serialise"),
    )?;
    md += &format!(
        "\nwrote {}/tables.md, tables.json, bode_classical.png, step_linear.png, step_plant.png\n",
        args.output.display()
    );
    Ok(md)
}

/// The open-loop Bode plot of the classical cases (`bode`: label, gain in dB and phase in
/// degrees against Hz), each crossover and its phase margin marked, to `path`.
fn plot_bode(path: &Path, bode: &[(String, Curve, Curve)]) -> Result<(), String> {
    let phases: Vec<Vec<(f64, f64)>> = bode
        .iter()
        .map(|(_, _, p)| {
            let unwrapped = plot::unwrapped(&p.iter().map(|q| q.1).collect::<Vec<_>>());
            p.iter().zip(unwrapped).map(|(q, u)| (q.0, u)).collect()
        })
        .collect();
    let margins: Vec<(f64, String)> = bode
        .iter()
        .zip(&phases)
        .filter_map(|((l, m, _), p)| {
            let (f, phase) = gain_crossover(m, p)?;
            Some((
                f,
                format!(
                    "{l}: crossover {f:.2} Hz, phase margin {:.0} deg",
                    180.0 + phase
                ),
            ))
        })
        .collect();
    let crossovers = || {
        margins.iter().map(|(f, label)| Reference {
            label,
            at: *f,
            vertical: true,
        })
    };
    let bode_panels = [
        Panel {
            y_label: "|L| (dB)",
            series: labelled(bode.iter().map(|(l, m, _)| (l, m))),
            log_x: true,
            references: crossovers().collect(),
        },
        Panel {
            y_label: "phase L, unwrapped (deg)",
            series: labelled(bode.iter().zip(&phases).map(|((l, _, _), p)| (l, p))),
            log_x: true,
            references: crossovers()
                .chain([Reference {
                    label: "-180 deg",
                    at: -180.0,
                    vertical: false,
                }])
                .collect(),
        },
    ];
    plot::panels(
        path,
        "Open-loop Bode, classical law on the thesis's model",
        "frequency (Hz)",
        &bode_panels,
    )
}

/// Each curve as a series under its label.
fn labelled<'a>(curves: impl Iterator<Item = (&'a String, &'a Curve)>) -> Vec<Series<'a>> {
    curves
        .map(|(label, points)| Series {
            label,
            points: points.clone(),
        })
        .collect()
}

/// The rate steps on the published linear model and on the plant FMU, in `output`.
fn plot_steps(
    output: &Path,
    linear: &[(String, Curve)],
    plant: &[(String, Curve)],
) -> Result<(), String> {
    fn step_panel<'a>(curves: &'a [(String, Curve)], label: &'a str) -> Panel<'a> {
        Panel {
            y_label: label,
            series: labelled(curves.iter().map(|(l, p)| (l, p))),
            log_x: false,
            ..Default::default()
        }
    }
    plot::panels(
        &output.join("step_linear.png"),
        "Rate step, published linear model",
        "time (s)",
        &[step_panel(linear, "rate (rad/s)")],
    )?;
    plot::panels(
        &output.join("step_plant.png"),
        "Rate step, nonlinear plant FMU",
        "time (s)",
        &[step_panel(plant, "rate (rad/s)")],
    )
}

/// The tables and the pole-placement search in Markdown.
fn markdown(tables: &Tables) -> String {
    let mut md = String::from("# Thesis Tables 3.2 and 3.3, reproduced\n\nCommand: `gimbal reproduce`. Columns: bandwidth (closed loop, −3 dB), phase margin, 10–90 % rise time, overshoot against the 1 rad/s command. `linear`: the published 3-state model (docs/MODEL.md §3) with the continuous laws; `plant FMU`: the nonlinear GimbalAzimuthPlant with the sampled GimbalRateController (1 ms, output limit 1.5 V), bandwidth and margin from the plant's own linearisation.\n\n");
    md += &table(&tables.rows);
    let search = |r: &Option<SearchResult>| {
        r.as_ref().map_or("none".into(), |r| {
            format!(
                "{:?} Hz: rise {:.4} s, overshoot {:.1} %",
                r.poles_hz, r.rise_time_s, r.overshoot_percent
            )
        })
    };
    let _ = write!(
        md,
        "\n## Pole-placement search\n\n{} designs (three distinct poles from −5 to −50 Hz in 5 Hz steps) on the published model.\n\n- fastest: {}\n- fastest without overshoot (< 0.5 %): {}\n- thesis's choices: (−30, −35, −40) Hz with overshoot, (−10, −15, −20) Hz without.\n",
        tables.search.designs,
        search(&tables.search.fastest),
        search(&tables.search.fastest_without_overshoot)
    );
    md
}

/// The first frequency (Hz) where the gain `mag` (dB) falls through 0 dB, interpolated on the
/// log-frequency axis, and the phase (deg) there.
fn gain_crossover(mag: &[(f64, f64)], phase: &[(f64, f64)]) -> Option<(f64, f64)> {
    let k = mag.windows(2).position(|w| w[0].1 >= 0.0 && w[1].1 < 0.0)?;
    let ((f0, m0), (f1, m1)) = (mag[k], mag[k + 1]);
    let s = m0 / (m0 - m1);
    let f = (f0.ln() + s * (f1.ln() - f0.ln())).exp();
    let p = phase[k].1 + s * (phase[k + 1].1 - phase[k].1);
    Some((f, p))
}

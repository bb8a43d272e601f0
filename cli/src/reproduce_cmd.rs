//! `gimbal reproduce`: the arguments, and the files of the reproduction of the thesis's
//! Tables 3.2 and 3.3: tables.md, tables.json and the Bode and step plots.

use std::fmt::Write as _;
use std::path::PathBuf;

use gimbal_sim::cosim::Fmus;
use gimbal_sim::reproduce::{reproduce, Row, SearchResult, STEPS};

use crate::plot::{self, Panel, Series};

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
    /// Folder with the FMUs.
    #[arg(long, default_value = "build/fmus")]
    pub fmu_dir: PathBuf,
}

fn progress(step: usize, total: usize, what: &str) {
    eprintln!("[{step}/{total}] {what}");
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
        "| case | thesis bw (Hz) | PM (°) | rise (s) | OS (%) | linear bw | PM | rise | OS | plant FMU bw | PM | rise | OS | final (rad/s) | why they differ |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let cells: Vec<String> = r
            .thesis
            .iter()
            .chain(&r.linear)
            .chain(&r.plant)
            .map(|v| fmt_cell(*v))
            .collect();
        let _ = writeln!(
            out,
            "| {} | {} | {:.3} | {} |",
            r.case,
            cells.join(" | "),
            r.plant_final,
            r.note
        );
    }
    out
}

/// Run the reproduction, write the files, return the report.
pub fn run(args: &ReproduceArgs) -> Result<String, String> {
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let fmus = Fmus::load(&args.fmu_dir, true).map_err(|e| e.to_string())?;
    let r = reproduce(&fmus, &progress).map_err(|e| e.to_string())?;
    progress(STEPS, STEPS, "plots");
    let (bode, linear_curves, plant_curves) = (&r.bode, &r.linear_steps, &r.plant_steps);
    let rows = &r.tables.rows;
    let results_len = r.tables.search.designs;
    let (with_os, without_os) = (
        &r.tables.search.fastest,
        &r.tables.search.fastest_without_overshoot,
    );
    let bode_panels = [
        Panel {
            y_label: "|L| (dB)",
            series: bode
                .iter()
                .map(|(l, m, _)| Series {
                    label: l,
                    points: m.clone(),
                })
                .collect(),
            log_x: true,
        },
        Panel {
            y_label: "phase L (deg)",
            series: bode
                .iter()
                .map(|(l, _, p)| Series {
                    label: l,
                    points: p.clone(),
                })
                .collect(),
            log_x: true,
        },
    ];
    plot::panels(
        &args.output.join("bode_classical.png"),
        "Open-loop Bode, classical law on the thesis's model",
        "frequency (Hz)",
        &bode_panels,
    )?;
    fn step_panel<'a>(curves: &'a [(String, Vec<(f64, f64)>)], label: &'a str) -> Panel<'a> {
        Panel {
            y_label: label,
            series: curves
                .iter()
                .map(|(l, p)| Series {
                    label: l,
                    points: p.clone(),
                })
                .collect(),
            log_x: false,
        }
    }
    plot::panels(
        &args.output.join("step_linear.png"),
        "Rate step, published linear model",
        "time (s)",
        &[step_panel(linear_curves, "rate (rad/s)")],
    )?;
    plot::panels(
        &args.output.join("step_plant.png"),
        "Rate step, nonlinear plant FMU",
        "time (s)",
        &[step_panel(plant_curves, "rate (rad/s)")],
    )?;

    let mut md = String::from("# Thesis Tables 3.2 and 3.3, reproduced\n\nCommand: `gimbal reproduce`. Columns: bandwidth (closed loop, −3 dB), phase margin, 10–90 % rise time, overshoot against the 1 rad/s command. `linear`: the published 3-state model (docs/MODEL.md §3) with the continuous laws; `plant FMU`: the nonlinear GimbalAzimuthPlant with the sampled GimbalRateController (1 ms, output limit 1.5 V), bandwidth and margin from the plant's own linearisation.\n\n");
    md += &table(rows);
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
        results_len,
        search(with_os),
        search(without_os)
    );
    std::fs::write(args.output.join("tables.md"), &md).map_err(|e| e.to_string())?;
    std::fs::write(
        args.output.join("tables.json"),
        serde_json::to_string_pretty(&r.tables).expect("tables serialise"),
    )
    .map_err(|e| e.to_string())?;
    md += &format!(
        "\nwrote {}/tables.md, tables.json, bode_classical.png, step_linear.png, step_plant.png\n",
        args.output.display()
    );
    Ok(md)
}

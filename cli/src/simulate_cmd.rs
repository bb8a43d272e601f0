//! `gimbal simulate`: the arguments, the CSV and PNG of the trace, and the report.

use std::path::{Path, PathBuf};

use gimbal_sim::cosim::{Fmus, Order};
use gimbal_sim::simulate::{Filterset, Law, Metrics, StepTest, Trace};

use crate::args::parse_assignment;
use crate::plot::{self, Panel, Series};

/// Arguments of `gimbal simulate`.
#[derive(clap::Args, Debug, Clone)]
pub struct SimulateArgs {
    /// Control law.
    #[arg(long, value_enum, default_value = "classical")]
    pub law: Law,
    /// Filterset of the classical law.
    #[arg(long, value_enum, default_value = "gimbal")]
    pub filterset: Filterset,
    /// Rate step commanded at t = 0 (rad/s).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub step: f64,
    /// Simulated time (s).
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Communication step (s); the controller's sample time by default.
    #[arg(long)]
    pub step_size: Option<f64>,
    /// The master's stepping order.
    #[arg(long, value_enum, default_value = "gauss-seidel")]
    pub master: Order,
    /// Parameter of the plant or the controller (NAME=VALUE, repeatable; the plant's name wins).
    #[arg(long = "set", value_parser = parse_assignment)]
    pub set: Vec<(String, f64)>,
    /// Write the time series here (CSV).
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// Draw the response here (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Folder with GimbalAzimuthPlant.fmu and GimbalRateController.fmu.
    #[arg(long, default_value = "build/fmus")]
    pub fmu_dir: PathBuf,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    pub json: bool,
}

impl SimulateArgs {
    /// The test the arguments ask for.
    pub fn test(&self) -> StepTest {
        StepTest {
            law: self.law,
            filterset: self.filterset,
            step: self.step,
            duration: self.duration,
            step_size: self.step_size,
            set: self.set.clone(),
            order: self.master,
        }
    }
}

/// Run `gimbal simulate`; returns the text to print.
pub fn run(args: &SimulateArgs) -> Result<String, String> {
    let fmus = Fmus::load(&args.fmu_dir, true).map_err(|e| e.to_string())?;
    let test = args.test();
    let trace = gimbal_sim::simulate::run(&fmus, &test).map_err(|e| e.to_string())?;
    let metrics = gimbal_sim::simulate::metrics(&test, &trace).map_err(|e| e.to_string())?;
    if let Some(path) = &args.output {
        write_csv(path, &trace)?;
    }
    if let Some(path) = &args.plot {
        draw(
            path,
            &format!("Rate step response, {:?} law", args.law),
            &trace,
        )?;
    }
    Ok(if args.json {
        serde_json::to_string_pretty(&metrics).expect("metrics serialise")
    } else {
        report(&metrics)
    })
}

/// Write the trace as CSV.
pub fn write_csv(path: &Path, trace: &Trace) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
    w.write_record([
        "time",
        "rate_cmd",
        "omega",
        "omega_meas",
        "u_cmd",
        "current",
        "amp_saturated",
    ])
    .map_err(|e| err(&e))?;
    for k in 0..trace.time.len() {
        let row = [
            trace.time[k],
            trace.rate_cmd[k],
            trace.omega[k],
            trace.omega_meas[k],
            trace.u_cmd[k],
            trace.current[k],
            trace.amp_saturated[k] as u8 as f64,
        ];
        w.write_record(row.iter().map(|v| v.to_string()))
            .map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))
}

/// Draw rate and command.
pub fn draw(path: &Path, title: &str, trace: &Trace) -> Result<(), String> {
    let pts = |y: &[f64]| trace.time.iter().copied().zip(y.iter().copied()).collect();
    plot::panels(
        path,
        title,
        "time (s)",
        &[
            Panel {
                y_label: "rate (rad/s)",
                series: vec![
                    Series {
                        label: "rate_cmd",
                        points: pts(&trace.rate_cmd),
                    },
                    Series {
                        label: "omega",
                        points: pts(&trace.omega),
                    },
                    Series {
                        label: "omega_meas",
                        points: pts(&trace.omega_meas),
                    },
                ],
                log_x: false,
            },
            Panel {
                y_label: "u_cmd (V)",
                series: vec![Series {
                    label: "u_cmd",
                    points: pts(&trace.u_cmd),
                }],
                log_x: false,
            },
        ],
    )
}

/// The human-readable report.
pub fn report(m: &Metrics) -> String {
    format!(
        "law {:?}{}: step {} rad/s\n  rise time (10-90 %)  {:.4} s\n  overshoot            {:.2} %\n  settling time (2 %)  {:.4} s\n  peak current         {:.3} A\n  amplifier saturated  {}\n  final rate           {:.4} rad/s",
        m.law,
        m.filterset.map(|f| format!(" ({f:?} filterset)")).unwrap_or_default(),
        m.step_rad_s,
        m.rise_time_s,
        m.overshoot_percent,
        m.settling_time_s,
        m.peak_current_a,
        m.saturated,
        m.final_rate_rad_s
    )
}

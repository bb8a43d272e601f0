//! `gimbal simulate`: the plant and controller FMUs in closed loop, run by the project's own
//! master, with the step-response metrics.

use std::path::{Path, PathBuf};

use control_design::step_info;
use serde::Serialize;

use crate::master::{Fmu, Slave};
use crate::models;
use crate::plot::{self, Panel, Series};

/// Control laws (values of the controller FMU's `law` enumeration).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LawArg {
    /// PI, lead and low-pass filterset.
    Classical = 1,
    /// Observer-based state feedback by pole placement.
    PolePlacement = 2,
    /// Observer-based state feedback by LQR.
    Lqr = 3,
}

/// Classical filtersets (values of `classical.filterset`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FiltersetArg {
    /// Table 3.1 "gimbal", K = 5.
    Gimbal = 1,
    /// Table 3.1 "model", K = 9.
    Model = 2,
}

/// Arguments of `gimbal simulate`.
#[derive(clap::Args, Debug, Clone)]
pub struct SimulateArgs {
    /// Control law.
    #[arg(long, value_enum, default_value = "classical")]
    pub law: LawArg,
    /// Filterset of the classical law.
    #[arg(long, value_enum, default_value = "gimbal")]
    pub filterset: FiltersetArg,
    /// Rate step commanded at t = 0 (rad/s).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub step: f64,
    /// Simulated time (s).
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Communication step (s); the controller's sample time by default.
    #[arg(long)]
    pub step_size: Option<f64>,
    /// Parameter of the plant or the controller (NAME=VALUE, repeatable; the plant's name wins).
    #[arg(long = "set", value_parser = models::parse_assignment)]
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

/// The recorded closed-loop response.
pub struct Trace {
    /// Time (s).
    pub time: Vec<f64>,
    /// Commanded rate (rad/s).
    pub rate_cmd: Vec<f64>,
    /// True rate (rad/s).
    pub omega: Vec<f64>,
    /// Measured rate (rad/s).
    pub omega_meas: Vec<f64>,
    /// Controller output (V).
    pub u_cmd: Vec<f64>,
    /// Winding current (A).
    pub current: Vec<f64>,
    /// Amplifier at the bus voltage.
    pub amp_saturated: Vec<bool>,
}

/// Metrics of a run, as `--json` prints them.
#[derive(Serialize, Debug)]
pub struct Metrics {
    /// Law that ran.
    pub law: LawArg,
    /// Filterset (classical law only).
    pub filterset: Option<FiltersetArg>,
    /// Commanded step (rad/s).
    pub step_rad_s: f64,
    /// 10-90 % rise time against the command (s).
    pub rise_time_s: f64,
    /// Overshoot above the command (%).
    pub overshoot_percent: f64,
    /// 2 % settling time against the command (s).
    pub settling_time_s: f64,
    /// Largest |current| (A).
    pub peak_current_a: f64,
    /// Whether the amplifier reached the bus voltage.
    pub saturated: bool,
    /// Rate at the end (rad/s).
    pub final_rate_rad_s: f64,
}

/// Communication steps a run records (each row holds seven numbers).
const MAX_RECORDED_STEPS: f64 = 2e7;

/// Run plant and controller in closed loop (Gauss-Seidel: the controller steps first, the plant
/// then sees the command computed at the sample instant).
pub fn run(args: &SimulateArgs) -> Result<Trace, String> {
    let plant_fmu = Fmu::load(&args.fmu_dir.join("GimbalAzimuthPlant.fmu"))?;
    let ctl_fmu = Fmu::load(&args.fmu_dir.join("GimbalRateController.fmu"))?;
    let mut plant = Slave::new(&plant_fmu, "plant")?;
    let mut ctl = Slave::new(&ctl_fmu, "controller")?;
    plant.enter_initialization(0.0)?;
    ctl.enter_initialization(0.0)?;
    ctl.set("law", args.law as i32 as f64)?;
    ctl.set("classical.filterset", args.filterset as i32 as f64)?;
    for (name, value) in &args.set {
        match (plant.has(name), ctl.has(name)) {
            (true, _) => plant.set(name, *value)?,
            (false, true) => ctl.set(name, *value)?,
            _ => {
                return Err(format!(
                    "--set {name}: neither FMU has a variable of that name"
                ))
            }
        }
    }
    plant.exit_initialization()?;
    ctl.exit_initialization()?;
    let h = match args.step_size {
        Some(h) => h,
        None => ctl.get("sample_time")?,
    };
    if !(h.is_finite() && h > 0.0 && args.duration.is_finite() && args.duration > 0.0) {
        return Err(format!(
            "--step-size {h} and --duration {} must be positive",
            args.duration
        ));
    }
    let steps = (args.duration / h).round();
    if steps > MAX_RECORDED_STEPS {
        return Err(format!(
            "--duration {} s at --step-size {h} s is {steps:e} steps; at most {MAX_RECORDED_STEPS:e} are recorded",
            args.duration
        ));
    }
    let steps = steps as usize;
    let mut trace = Trace {
        time: Vec::with_capacity(steps + 1),
        rate_cmd: Vec::with_capacity(steps + 1),
        omega: Vec::with_capacity(steps + 1),
        omega_meas: Vec::with_capacity(steps + 1),
        u_cmd: Vec::with_capacity(steps + 1),
        current: Vec::with_capacity(steps + 1),
        amp_saturated: Vec::with_capacity(steps + 1),
    };
    let mut record = |t: f64, plant: &Slave, ctl: &Slave| -> Result<(), String> {
        trace.time.push(t);
        trace.rate_cmd.push(args.step);
        trace.omega.push(plant.get("omega")?);
        trace.omega_meas.push(plant.get("omega_meas")?);
        trace.u_cmd.push(ctl.get("u_cmd")?);
        trace.current.push(plant.get("current")?);
        trace.amp_saturated.push(plant.get("saturated")? != 0.0);
        Ok(())
    };
    record(0.0, &plant, &ctl)?;
    for k in 0..steps {
        let t = k as f64 * h;
        ctl.set("rate_cmd", args.step)?;
        ctl.set("omega_meas", plant.get("omega_meas")?)?;
        ctl.set("theta", plant.get("theta")?)?;
        ctl.do_step(t, h)?;
        plant.set("u_cmd", ctl.get("u_cmd")?)?;
        plant.do_step(t, h)?;
        record((k + 1) as f64 * h, &plant, &ctl)?;
    }
    Ok(trace)
}

/// Step metrics of a trace, measured against the command.
pub fn metrics(args: &SimulateArgs, trace: &Trace) -> Result<Metrics, String> {
    let info = step_info(&trace.time, &trace.omega, Some(args.step))
        .ok_or("--step must be a non-zero rate")?;
    Ok(Metrics {
        law: args.law,
        filterset: (args.law == LawArg::Classical).then_some(args.filterset),
        step_rad_s: args.step,
        rise_time_s: info.rise_time,
        overshoot_percent: info.overshoot_percent,
        settling_time_s: info.settling_time,
        peak_current_a: trace.current.iter().map(|c| c.abs()).fold(0.0, f64::max),
        saturated: trace.amp_saturated.iter().any(|s| *s),
        final_rate_rad_s: *trace.omega.last().unwrap_or(&f64::NAN),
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

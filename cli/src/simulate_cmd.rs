//! `gimbal simulate`: the arguments, the CSV and PNG of the trace, and the report.

use std::path::{Path, PathBuf};

use gimbal_sim::cosim::{Order, PlantInterface};
use gimbal_sim::parameters::{last_value, plant_params, split_plant_controller, with_file};
use gimbal_sim::simulate::{
    design_mismatch, loop_metrics, redesigned, run_mounted, ControllerParam, ControllerParams,
    LoopMetrics, Metrics, MountSetup, RateCommand, StepTest, Trace,
};

use crate::args::{parse_assignment, parse_rate_command, LawArgs};
use crate::plot::{self, Panel, Reference, Series};

/// Arguments of `gimbal simulate`.
#[derive(clap::Args, Debug, Clone)]
pub struct SimulateArgs {
    /// The law and its filterset.
    #[command(flatten)]
    pub law: LawArgs,
    /// Rate step commanded at t = 0 (rad/s).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub step: f64,
    /// Another rate command instead of the step: `sine:AMPLITUDE:FREQ_HZ`, `ramp:SLOPE`
    /// (rad/s, Hz, rad/s²), `step:RATE`, or a CSV file with `time` and `rate_cmd` columns
    /// (interpolated linearly). The step metrics are then absent; the tracking error is given.
    #[arg(long, value_parser = parse_rate_command, conflicts_with = "step")]
    pub rate_cmd: Option<RateCommand>,
    /// Simulated time (s).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Communication step (s); the controller's sample time by default.
    #[arg(long, allow_negative_numbers = true)]
    pub step_size: Option<f64>,
    /// The master's stepping order.
    #[arg(long, value_enum, default_value = "gauss-seidel")]
    pub master: Order,
    /// Run the plant FMU's Model Exchange interface, integrated by the master (Dormand–Prince
    /// 5(4), stick-slip located as state events) with the command held over each step, instead
    /// of its co-simulation steps.
    #[arg(long)]
    pub model_exchange: bool,
    /// The integrator's relative tolerance with `--model-exchange`; each state's absolute one is
    /// this times its nominal.
    #[arg(long, default_value_t = 1e-8, requires = "model_exchange")]
    pub tolerance: f64,
    /// Parameter of the plant or the controller (NAME=VALUE, repeatable; the plant's name wins).
    #[arg(long = "set", value_parser = parse_assignment)]
    pub set: Vec<(String, f64)>,
    /// Design the state-feedback law on the plant it drives: every plant parameter set here
    /// that the design model mirrors (`design.plant.NAME`) is set there too.
    #[arg(long)]
    pub redesign: bool,
    /// Parameters of the plant and the controller from an SSP parameter-value file (.ssv), as
    /// `gimbal design --write-params` and `gimbal diagnose --write-params` write them; `--set`
    /// overrides them.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Put the gimbal's base on this structural FMU, of any exporter and FMI 2.0 or 3.0
    /// co-simulation: its Real input `tau` takes the plant's `tau_base` (the drive's reaction
    /// torque on the base, N·m) and its Real output `rate` gives the plant's `omega_base` (the
    /// base's inertial rate, rad/s), exchanged at each communication point, the two stepping
    /// from the same instant. The CSV then has `omega_base` and `omega_inertial` columns.
    #[arg(long)]
    pub mount: Option<PathBuf>,
    /// Parameter of the mount (NAME=VALUE, repeatable), set during its initialisation.
    #[arg(long = "mount-set", value_parser = parse_assignment, requires = "mount")]
    pub mount_set: Vec<(String, f64)>,
    /// Write the time series here (CSV).
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// Draw the response here (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Where the FMUs are.
    #[command(flatten)]
    pub fmu_dir: crate::args::FmuDirArg,
    /// Add the loop's linear figures: phase and gain margins at the plant input and the
    /// closed-loop bandwidth of the sampled law on the plant's linearisation with these
    /// parameters.
    #[arg(long)]
    pub margins: bool,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    pub json: bool,
}

impl SimulateArgs {
    /// The test the arguments ask for.
    pub fn test(&self) -> Result<StepTest, String> {
        let set = with_file(self.params.as_deref(), &self.set).map_err(crate::said)?;
        let (law, filterset) = self.law.resolve(&set)?;
        Ok(StepTest {
            law,
            filterset,
            command: self
                .rate_cmd
                .clone()
                .unwrap_or(RateCommand::Step(self.step)),
            duration: self.duration,
            step_size: self.step_size,
            set,
            order: self.master,
            plant_interface: match self.model_exchange {
                false => PlantInterface::CoSimulation,
                true => PlantInterface::ModelExchange {
                    tolerance: self.tolerance,
                },
            },
        })
    }
}

/// Run `gimbal simulate`; returns the text to print.
pub fn run(args: &SimulateArgs) -> Result<String, String> {
    let simulation = simulation(args)?;
    if args.json {
        return Ok(serde_json::to_string_pretty(&simulation).expect("metrics serialise"));
    }
    let mut text = report(&simulation.metrics);
    if let Some(l) = &simulation.linear {
        text += &loop_report(l);
    }
    if !simulation.design_model_differs.is_empty() {
        text += &format!(
            "\nnote: the controller designs on its own plant model (design.plant.*), which keeps \
             {} at other values than the plant runs with; --redesign designs on the plant as set",
            simulation.design_model_differs.join(", ")
        );
    }
    Ok(text)
}

/// A run of `gimbal simulate`, typed: what `--json` prints (the metrics, the plant parameters
/// the design model does not share, with `--margins` the loop's linear figures) and the trace.
#[derive(serde::Serialize, Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The step-response metrics of the run.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// The plant parameters set that the state-feedback laws' design model keeps at other
    /// values (see [`design_mismatch`]).
    pub design_model_differs: Vec<String>,
    /// With `--margins`: the loop's linear figures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub linear: Option<LoopMetrics>,
    /// The recorded run.
    #[serde(skip)]
    pub trace: Trace,
}

/// Run `args`, writing the trace (`-o`) and the plot (`--plot`) where asked for.
pub fn simulation(args: &SimulateArgs) -> Result<Simulation, String> {
    let fmus = crate::fmu_cache::closed_loop(&args.fmu_dir.resolve()?)?;
    let fmus = fmus.as_ref();
    let mut test = args.test()?;
    if args.redesign {
        test = redesigned(fmus, &test);
    }
    let design_model_differs = design_mismatch(fmus, &test);
    let mount = args
        .mount
        .as_deref()
        .map(|path| {
            fmi_master::Fmu::load(path).map_err(|e| format!("{}: {e}", crate::said_flag("--mount")))
        })
        .transpose()?;
    let setup = mount.as_ref().map(|fmu| MountSetup {
        fmu,
        settings: &args.mount_set,
    });
    let trace = run_mounted(fmus, &test, setup).map_err(crate::said)?;
    let metrics = gimbal_sim::simulate::metrics(&test, &trace).map_err(crate::said)?;
    let linear = match args.margins {
        true => Some(loop_metrics(fmus, &test).map_err(crate::said)?),
        false => None,
    };
    if let Some(path) = &args.output {
        write_csv(path, &trace)?;
    }
    if let Some(path) = &args.plot {
        draw(
            path,
            &format!("Rate response, {} law", test.law.name()),
            &trace,
            &Limits::of(&test.set)?,
        )?;
    }
    Ok(Simulation {
        metrics,
        design_model_differs,
        linear,
        trace,
    })
}

/// The loop's linear figures, as lines of the report.
fn loop_report(l: &LoopMetrics) -> String {
    let or = |v: f64, unit: &str, none: &str| match v.is_finite() {
        true => format!("{v:.2} {unit}"),
        false => none.to_string(),
    };
    format!(
        "\n  linearised loop (sampled law, plant at rest, no saturation):\n    phase margin       {} at {}\n    gain margin        {}\n    bandwidth (-3 dB)  {}",
        or(l.phase_margin_deg, "deg", "none (no gain crossover)"),
        or(l.crossover_hz, "Hz", "-"),
        or(l.gain_margin_db, "dB", "none (no phase crossover)"),
        or(l.bandwidth_hz, "Hz", "not reached"),
    )
}

/// Write the trace as CSV.
pub fn write_csv(path: &Path, trace: &Trace) -> Result<(), String> {
    gimbal_sim::output::write_atomically(path, |partial| write_trace(partial, path, trace))
}

/// [`write_csv`] into the file `partial`, errors naming `path`.
fn write_trace(partial: &Path, path: &Path, trace: &Trace) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut w = csv::Writer::from_path(partial).map_err(|e| err(&e))?;
    let mut header = vec![
        "time",
        "rate_cmd",
        "omega",
        "omega_meas",
        "u_cmd",
        "current",
        "amp_saturated",
    ];
    if trace.base.is_some() {
        header.extend(["omega_base", "omega_inertial"]);
    }
    w.write_record(&header).map_err(|e| err(&e))?;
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
        let base = trace
            .base
            .iter()
            .flat_map(|b| [b.omega_base[k], b.omega_inertial[k]]);
        w.write_record(row.into_iter().chain(base).map(|v| v.to_string()))
            .map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))
}

/// Draw rate and command.
pub fn draw(path: &Path, title: &str, trace: &Trace, limits: &Limits) -> Result<(), String> {
    let pts = |y: &[f64]| trace.time.iter().copied().zip(y.iter().copied()).collect();
    let bounds = |label, limit: f64| {
        [limit, -limit].map(|at| Reference {
            label,
            at,
            vertical: false,
        })
    };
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
                ..Default::default()
            },
            Panel {
                y_label: "current (A)",
                series: vec![Series {
                    label: "winding current",
                    points: pts(&trace.current),
                }],
                references: bounds("bus limit +/- bus voltage / R", limits.current_a).into(),
                ..Default::default()
            },
            Panel {
                y_label: "u_cmd (V)",
                series: vec![Series {
                    label: "u_cmd",
                    points: pts(&trace.u_cmd),
                }],
                references: bounds("DSP output limit", limits.output_v).into(),
                ..Default::default()
            },
        ],
    )
}

/// The limits a closed-loop plot marks: the current the bus can drive through the winding at
/// standstill (A) and the controller's output limit (V).
pub struct Limits {
    /// Bus voltage over winding resistance (A).
    pub current_a: f64,
    /// The controller's `output.limit` (V).
    pub output_v: f64,
}

impl Limits {
    /// The limits of a run with the parameters `set`.
    pub fn of(set: &[(String, f64)]) -> Result<Self, String> {
        let (plant, controller) = split_plant_controller(set);
        let output_v = last_value(&controller, ControllerParam::OutputLimit.name())
            .unwrap_or(ControllerParams::default().output_limit);
        Ok(Self {
            current_a: plant_params(&plant).map_err(crate::said)?.max_current(),
            output_v,
        })
    }
}

/// The human-readable report.
pub fn report(m: &Metrics) -> String {
    let law = format!(
        "law {}{}",
        m.law.name(),
        m.filterset
            .map(|f| format!(" ({} filterset)", f.name()))
            .unwrap_or_default()
    );
    let common = format!(
        "  peak current         {:.3} A\n  amplifier saturated  {}\n  final rate           {:.4} rad/s",
        m.peak_current_a, m.saturated, m.final_rate_rad_s
    );
    if m.step_rad_s.is_nan() {
        return format!(
            "{law}: rate command\n  tracking error       {:.4} rad/s RMS, {:.4} rad/s at most\n{common}",
            m.tracking_error_rms_rad_s, m.tracking_error_max_rad_s
        );
    }
    format!(
        "{law}: step {} rad/s\n  rise time (10-90 %)  {}\n  overshoot            {:.2} %\n  settling time (2 %)  {}\n{common}",
        m.step_rad_s,
        seconds(m.rise_time_s, "not reached"),
        m.overshoot_percent,
        seconds(m.settling_time_s, "not settled"),
    )
}

/// A time in seconds, or `missing` when the response never got there (NaN).
fn seconds(value: f64, missing: &str) -> String {
    if value.is_finite() {
        format!("{value:.4} s")
    } else {
        missing.to_string()
    }
}

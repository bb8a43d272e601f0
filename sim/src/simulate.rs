//! A rate step through the closed loop of both FMUs, recorded, with its step-response metrics.

use std::f64::consts::TAU;

use control_design::{bandwidth_on, margin_on, step_info};
use gimbal_controller::DESIGN_PLANT_PREFIX;
use gimbal_physics::PlantParam;
use serde::Serialize;

use crate::cosim::{record, Coupling, Exchange, Fmus, Order, PlantInterface, Probe, Rig};
use crate::error::{Error, Result, Setting};
use crate::parameters::{last_value, split_plant_controller, Assignments};

pub use gimbal_controller::{choice_value, ControllerParam, ControllerParams, Filterset, Law};

/// A choice serialised by the one name the project reports it by.
fn by_name<S: serde::Serializer>(law: &Law, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(law.name())
}

/// [`by_name`] for the filterset, absent unless the classical law runs.
fn filterset_by_name<S: serde::Serializer>(
    filterset: &Option<Filterset>,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    match filterset {
        Some(f) => s.serialize_str(f.name()),
        None => s.serialize_none(),
    }
}

/// The controller settings for `law` and `filterset`, then `extra` (which win).
pub fn controller_settings(law: Law, filterset: Filterset, extra: &[(String, f64)]) -> Assignments {
    let mut settings = vec![
        (ControllerParam::Law.name().to_string(), law as i32 as f64),
        (
            ControllerParam::Filterset.name().to_string(),
            filterset as i32 as f64,
        ),
    ];
    settings.extend_from_slice(extra);
    settings
}

/// The rate command of a run (rad/s, from t = 0).
#[derive(Clone, Debug, PartialEq)]
pub enum RateCommand {
    /// A step to this rate at t = 0 (rad/s).
    Step(f64),
    /// `amplitude · sin(2π freq_hz t)`: amplitude (rad/s) and frequency (Hz).
    Sine {
        /// Amplitude (rad/s).
        amplitude: f64,
        /// Frequency (Hz).
        freq_hz: f64,
    },
    /// `slope · t` from rest (slope in rad/s²).
    Ramp {
        /// Slope (rad/s²).
        slope: f64,
    },
    /// A time series, interpolated linearly and held beyond its ends: times (s), rising, and
    /// rates (rad/s).
    Series {
        /// Times (s).
        time: Vec<f64>,
        /// Rates (rad/s).
        rate: Vec<f64>,
    },
}

impl RateCommand {
    /// The commanded rate at `t` (s).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            RateCommand::Step(rate) => *rate,
            RateCommand::Sine { amplitude, freq_hz } => {
                amplitude * (std::f64::consts::TAU * freq_hz * t).sin()
            }
            RateCommand::Ramp { slope } => slope * t,
            RateCommand::Series { time, rate } => {
                let k = time.partition_point(|x| *x <= t);
                match k {
                    0 => rate[0],
                    k if k == time.len() => rate[k - 1],
                    k => {
                        let (t0, t1) = (time[k - 1], time[k]);
                        rate[k - 1] + (rate[k] - rate[k - 1]) * (t - t0) / (t1 - t0)
                    }
                }
            }
        }
    }

    /// The step's rate, when the command is a step (its response has step metrics).
    pub fn step(&self) -> Option<f64> {
        match self {
            RateCommand::Step(rate) => Some(*rate),
            _ => None,
        }
    }
}

/// A rate step test of the closed loop.
#[derive(Clone, Debug)]
pub struct StepTest {
    /// Control law.
    pub law: Law,
    /// Filterset of the classical law.
    pub filterset: Filterset,
    /// The rate command.
    pub command: RateCommand,
    /// Simulated time (s).
    pub duration: f64,
    /// Communication step (s); the controller's sample time when `None`.
    pub step_size: Option<f64>,
    /// Parameters of the plant or the controller by name (the plant's name wins).
    pub set: Assignments,
    /// Stepping order of the master.
    pub order: Order,
    /// How the plant FMU runs: co-simulation, or Model Exchange under the master's integrator.
    pub plant_interface: PlantInterface,
}

impl StepTest {
    /// A 1 rad/s step of `law` for `duration` seconds at the sample time, Gauss-Seidel, with
    /// the default parameters.
    pub fn new(law: Law, filterset: Filterset, duration: f64) -> Self {
        Self {
            law,
            filterset,
            command: RateCommand::Step(1.0),
            duration,
            step_size: None,
            set: Vec::new(),
            order: Order::GaussSeidel,
            plant_interface: PlantInterface::CoSimulation,
        }
    }
}

/// The recorded closed-loop response: row k at `time[k]`, the plant's outputs there and the
/// command applied from there on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Time (s).
    pub time: Vec<f64>,
    /// Commanded rate (rad/s).
    pub rate_cmd: Vec<f64>,
    /// True rate (rad/s).
    pub omega: Vec<f64>,
    /// Measured rate (rad/s).
    pub omega_meas: Vec<f64>,
    /// Controller output applied from this time on (V).
    pub u_cmd: Vec<f64>,
    /// Winding current (A).
    pub current: Vec<f64>,
    /// Amplifier at the bus voltage.
    pub amp_saturated: Vec<bool>,
    /// On a mount: how the base and the load turn in space.
    pub base: Option<BaseMotion>,
}

/// How the base and the load turned in space, in a run on a mount FMU.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BaseMotion {
    /// The base's inertial rate, the mount's `rate` (rad/s).
    pub omega_base: Vec<f64>,
    /// The load's inertial rate, the base's plus the drive's (rad/s).
    pub omega_inertial: Vec<f64>,
}

/// A structural FMU the gimbal's base rests on (see [`crate::cosim::MOUNT_PORTS`]), with the
/// values its parameters are set to.
#[derive(Clone, Copy)]
pub struct MountSetup<'a> {
    /// The mount, loaded.
    pub fmu: &'a fmi_master::Fmu,
    /// Its parameters by name.
    pub settings: &'a [(String, f64)],
}

/// Step-response metrics of a run, as `gimbal simulate --json` prints them.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct Metrics {
    /// Law that ran.
    #[serde(serialize_with = "by_name")]
    pub law: Law,
    /// Filterset (classical law only).
    #[serde(serialize_with = "filterset_by_name")]
    pub filterset: Option<Filterset>,
    /// Stepping order of the master.
    pub master: Order,
    /// Commanded step (rad/s); NaN (null) for other commands, and so are the step metrics.
    pub step_rad_s: f64,
    /// 10-90 % rise time against the command (s).
    pub rise_time_s: f64,
    /// Overshoot above the command (%).
    pub overshoot_percent: f64,
    /// 2 % settling time against the command (s).
    pub settling_time_s: f64,
    /// RMS of the rate's error against the command over the run (rad/s).
    pub tracking_error_rms_rad_s: f64,
    /// Largest |rate − command| over the run (rad/s).
    pub tracking_error_max_rad_s: f64,
    /// Largest |current| (A).
    pub peak_current_a: f64,
    /// Whether the amplifier reached the bus voltage.
    pub saturated: bool,
    /// Rate at the end (rad/s).
    pub final_rate_rad_s: f64,
}

/// The plant parameters `test` sets that the state-feedback laws' design model mirrors
/// (`design.plant.NAME`) at another value: the controller then designs on a plant other than
/// the one it drives. Empty for the classical law, which has no design model.
pub fn design_mismatch(fmus: &Fmus, test: &StepTest) -> Vec<String> {
    if fmus.controller.is_none() || test.law == Law::Classical {
        return Vec::new();
    }
    let defaults = gimbal_physics::DriveParams::default();
    let value_of = |name: &str| last_value(&test.set, name);
    let mut names: Vec<String> = Vec::new();
    for (name, _) in &test.set {
        let Some(param) = PlantParam::named(name).filter(|p| p.in_design_model()) else {
            continue;
        };
        if names.contains(name) {
            continue;
        }
        let designed =
            value_of(&format!("{DESIGN_PLANT_PREFIX}{name}")).unwrap_or(defaults.get(param));
        if value_of(name) != Some(designed) {
            names.push(name.clone());
        }
    }
    names
}

/// `test` with the design model set to the plant it drives: `design.plant.NAME` for every name
/// of [`design_mismatch`].
pub fn redesigned(fmus: &Fmus, test: &StepTest) -> StepTest {
    let mut out = test.clone();
    for name in design_mismatch(fmus, test) {
        let value = last_value(&test.set, &name).expect("a name of the set");
        out.set
            .push((format!("{DESIGN_PLANT_PREFIX}{name}"), value));
    }
    out
}

/// Communication steps a run records (each row holds seven numbers).
const MAX_RECORDED_STEPS: f64 = 2e7;

/// The plant's and the controller's assignments of `set`: each name goes to the plant if it
/// has the variable, else to the controller.
fn route(fmus: &Fmus, set: &[(String, f64)]) -> Result<(Assignments, Assignments)> {
    let controller = fmus
        .controller
        .as_ref()
        .ok_or("a closed loop needs the controller FMU")?;
    let (plant, ctl) = split_plant_controller(set);
    if let Some((name, _)) = ctl.iter().find(|(n, _)| !controller.description().has(n)) {
        let mut closest = fmi_master::closest(name, PlantParam::names());
        closest.extend(controller.description().closest(name));
        let hint = match closest.is_empty() {
            true => String::new(),
            false => format!("; did you mean {}?", closest.join(", ")),
        };
        return Err(Error::setting(
            Setting::Set,
            format!("{name}: neither FMU has a variable of that name{hint}"),
        ));
    }
    Ok((plant, ctl))
}

/// Run `test` on `fmus` (loaded with the controller).
pub fn run(fmus: &Fmus, test: &StepTest) -> Result<Trace> {
    run_mounted(fmus, test, None)
}

/// [`run`] with the base on `mount` when given.
pub fn run_mounted(fmus: &Fmus, test: &StepTest, mount: Option<MountSetup>) -> Result<Trace> {
    let (plant, extra) = route(fmus, &test.set)?;
    let settings = controller_settings(test.law, test.filterset, &extra);
    let coupling = Coupling {
        order: test.order,
        exchange: Exchange::AtCommunicationPoints,
    };
    let interface = test.plant_interface;
    let mut rig = Rig::closed_loop_as(fmus, &plant, &settings, coupling, 0.0, interface)?;
    if let Some(mount) = mount {
        rig = rig.mounted(mount.fmu, mount.settings, 0.0)?;
    }
    let h = match test.step_size {
        Some(h) => h,
        None => rig.sample_time().expect("a closed loop"),
    };
    let d = test.duration;
    let positive_duration = d.is_finite() && d > 0.0;
    if !(h.is_finite() && h > 0.0 && (h <= d || !positive_duration)) {
        return Err(Error::setting(
            Setting::StepSize,
            format!("{h} s must be in (0, {d}] s (the duration)"),
        ));
    }
    let longest = MAX_RECORDED_STEPS * h;
    if !(positive_duration && d <= longest) {
        return Err(Error::setting(
            Setting::Duration,
            format!(
                "{d} s must be in (0, {longest:e}] s: at most {MAX_RECORDED_STEPS:e} steps of {h} s are recorded"
            ),
        ));
    }
    let steps = (d / h).round();
    let time: Vec<f64> = (0..=steps as usize).map(|k| k as f64 * h).collect();
    let mut probes = vec![
        Probe::Real(rig.plant_real("omega")?),
        Probe::Real(rig.plant_real("omega_meas")?),
        Probe::Real(rig.plant_real("current")?),
        Probe::Boolean(rig.plant_boolean("saturated")?),
    ];
    if mount.is_some() {
        probes.extend([
            Probe::BaseRate,
            Probe::Real(rig.plant_real("omega_inertial")?),
        ]);
    }
    let rate_cmd: Vec<f64> = time.iter().map(|t| test.command.at(*t)).collect();
    let recording = record(&mut rig, &time, |k| rate_cmd[k], &probes)?;
    let mut columns = recording.columns.into_iter();
    let mut next = || columns.next().expect("one column per probe");
    let (omega, omega_meas, current, saturated) = (next(), next(), next(), next());
    let base = mount.map(|_| BaseMotion {
        omega_base: next(),
        omega_inertial: next(),
    });
    Ok(Trace {
        rate_cmd,
        time,
        omega,
        omega_meas,
        u_cmd: recording.u_cmd,
        current,
        amp_saturated: saturated.iter().map(|s| *s != 0.0).collect(),
        base,
    })
}

/// Metrics of `trace`: the tracking error against the command, and for a step the step
/// response's (NaN for other commands).
pub fn metrics(test: &StepTest, trace: &Trace) -> Result<Metrics> {
    let (step, rise, overshoot, settling) = match test.command.step() {
        Some(step) => {
            let info = step_info(&trace.time, &trace.omega, Some(step))
                .ok_or_else(|| Error::setting(Setting::Step, "must be a non-zero rate"))?;
            (
                step,
                info.rise_time,
                info.overshoot_percent,
                info.settling_time,
            )
        }
        None => (f64::NAN, f64::NAN, f64::NAN, f64::NAN),
    };
    let errors: Vec<f64> = trace
        .omega
        .iter()
        .zip(&trace.rate_cmd)
        .map(|(w, r)| w - r)
        .collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    Ok(Metrics {
        law: test.law,
        filterset: (test.law == Law::Classical).then_some(test.filterset),
        master: test.order,
        step_rad_s: step,
        rise_time_s: rise,
        overshoot_percent: overshoot,
        settling_time_s: settling,
        tracking_error_rms_rad_s: rms,
        tracking_error_max_rad_s: errors.iter().map(|e| e.abs()).fold(0.0, f64::max),
        peak_current_a: trace.current.iter().map(|c| c.abs()).fold(0.0, f64::max),
        saturated: trace.amp_saturated.iter().any(|s| *s),
        final_rate_rad_s: *trace.omega.last().unwrap_or(&f64::NAN),
    })
}

/// The loop's linear figures: margins of the sampled loop broken at the plant input and the
/// closed loop's bandwidth, on the plant's linearisation at rest with the run's parameters
/// (`gimbal simulate --margins`). Not the nonlinear run's: saturation and friction are absent.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct LoopMetrics {
    /// Phase margin (deg) at the gain crossover; null when the loop gain never crosses 1.
    pub phase_margin_deg: f64,
    /// Gain margin (dB) at the phase crossover; null when the phase never crosses −180°.
    pub gain_margin_db: f64,
    /// Gain crossover (Hz).
    pub crossover_hz: f64,
    /// −3 dB bandwidth of the closed loop from rate command to measured rate (Hz).
    pub bandwidth_hz: f64,
}

/// Frequencies searched for the loop's crossings before they are refined to full precision:
/// enough for the plant's modes (checked against the fine grid of `margin` in the tests), and
/// a few milliseconds per run in a study.
pub const LOOP_GRID_POINTS: usize = 1000;

/// [`LoopMetrics`] of `test`: the controller the FMU would run with its settings, on the plant
/// with its parameters.
pub fn loop_metrics(fmus: &Fmus, test: &StepTest) -> Result<LoopMetrics> {
    let (plant, extra) = route(fmus, &test.set)?;
    let settings = controller_settings(test.law, test.filterset, &extra);
    let controller = gimbal_controller::RateController::with_settings(&settings)?;
    let sampled = controller
        .sampled_loop(&crate::parameters::plant_params(&plant)?)
        .map_err(|e| Error::setting(Setting::Margins, format!(": {e}")))?;
    let m = margin_on(&sampled.loop_transfer, LOOP_GRID_POINTS);
    Ok(LoopMetrics {
        phase_margin_deg: m.phase_margin_deg,
        gain_margin_db: 20.0 * m.gain_margin.log10(),
        crossover_hz: m.gain_crossover / TAU,
        bandwidth_hz: bandwidth_on(&sampled.closed_loop, -3.0, LOOP_GRID_POINTS) / TAU,
    })
}

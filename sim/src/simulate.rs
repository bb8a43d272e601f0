//! A rate step through the closed loop of both FMUs, recorded, with its step-response metrics.

use control_design::step_info;
use serde::Serialize;

use crate::cosim::{record, Coupling, Exchange, Fmus, Order, Probe, Rig};
use crate::error::Result;
use crate::parameters::Assignments;

/// The controller FMU's control laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Law {
    /// PI, lead and low-pass filterset.
    Classical,
    /// Observer-based state feedback by pole placement.
    PolePlacement,
    /// Observer-based state feedback by LQR.
    Lqr,
}

impl Law {
    /// The value of the controller FMU's `law` choice.
    pub fn code(self) -> i32 {
        use gimbal_controller::Law as L;
        match self {
            Law::Classical => L::Classical as i32,
            Law::PolePlacement => L::PolePlacement as i32,
            Law::Lqr => L::Lqr as i32,
        }
    }
}

/// The classical law's filtersets of the thesis's Table 3.1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Filterset {
    /// Table 3.1 "gimbal", K = 5.
    Gimbal,
    /// Table 3.1 "model", K = 9.
    Model,
}

impl Filterset {
    /// The value of the controller FMU's `classical.filterset` choice.
    pub fn code(self) -> i32 {
        use gimbal_controller::Filterset as F;
        match self {
            Filterset::Gimbal => F::Gimbal as i32,
            Filterset::Model => F::Model as i32,
        }
    }
}

/// The controller settings for `law` and `filterset`, then `extra` (which win).
pub fn controller_settings(law: Law, filterset: Filterset, extra: &[(String, f64)]) -> Assignments {
    let mut settings = vec![
        ("law".to_string(), law.code() as f64),
        ("classical.filterset".to_string(), filterset.code() as f64),
    ];
    settings.extend_from_slice(extra);
    settings
}

/// A rate step test of the closed loop.
#[derive(Clone, Debug)]
pub struct StepTest {
    /// Control law.
    pub law: Law,
    /// Filterset of the classical law.
    pub filterset: Filterset,
    /// Rate commanded from t = 0 (rad/s).
    pub step: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Communication step (s); the controller's sample time when `None`.
    pub step_size: Option<f64>,
    /// Parameters of the plant or the controller by name (the plant's name wins).
    pub set: Assignments,
    /// Stepping order of the master.
    pub order: Order,
}

impl StepTest {
    /// A 1 rad/s step of `law` for `duration` seconds at the sample time, Gauss-Seidel, with
    /// the default parameters.
    pub fn new(law: Law, filterset: Filterset, duration: f64) -> Self {
        Self {
            law,
            filterset,
            step: 1.0,
            duration,
            step_size: None,
            set: Vec::new(),
            order: Order::GaussSeidel,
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
}

/// Step-response metrics of a run, as `gimbal simulate --json` prints them.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct Metrics {
    /// Law that ran.
    pub law: Law,
    /// Filterset (classical law only).
    pub filterset: Option<Filterset>,
    /// Stepping order of the master.
    pub master: Order,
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

/// The plant's and the controller's assignments of `set`: each name goes to the plant if it
/// has the variable, else to the controller.
fn route(fmus: &Fmus, set: &[(String, f64)]) -> Result<(Assignments, Assignments)> {
    let controller = fmus
        .controller
        .as_ref()
        .ok_or("a closed loop needs the controller FMU")?;
    let (mut plant, mut ctl) = (Vec::new(), Vec::new());
    for (name, value) in set {
        if fmus.plant.description().has(name) {
            plant.push((name.clone(), *value));
        } else if controller.description().has(name) {
            ctl.push((name.clone(), *value));
        } else {
            return Err(format!("--set {name}: neither FMU has a variable of that name").into());
        }
    }
    Ok((plant, ctl))
}

/// Run `test` on `fmus` (loaded with the controller).
pub fn run(fmus: &Fmus, test: &StepTest) -> Result<Trace> {
    let (plant, extra) = route(fmus, &test.set)?;
    let settings = controller_settings(test.law, test.filterset, &extra);
    let coupling = Coupling {
        order: test.order,
        exchange: Exchange::AtCommunicationPoints,
    };
    let mut rig = Rig::closed_loop(fmus, &plant, &settings, coupling, 0.0)?;
    let h = match test.step_size {
        Some(h) => h,
        None => rig.sample_time().expect("a closed loop"),
    };
    if !(h.is_finite() && h > 0.0 && test.duration.is_finite() && test.duration > 0.0) {
        return Err(format!(
            "--step-size {h} and --duration {} must be positive",
            test.duration
        )
        .into());
    }
    let steps = (test.duration / h).round();
    if steps > MAX_RECORDED_STEPS {
        return Err(format!(
            "--duration {} s at --step-size {h} s is {steps:e} steps; at most {MAX_RECORDED_STEPS:e} are recorded",
            test.duration
        )
        .into());
    }
    let time: Vec<f64> = (0..=steps as usize).map(|k| k as f64 * h).collect();
    let probes = [
        Probe::Real(rig.plant_real("omega")?),
        Probe::Real(rig.plant_real("omega_meas")?),
        Probe::Real(rig.plant_real("current")?),
        Probe::Boolean(rig.plant_boolean("saturated")?),
    ];
    let recording = record(&mut rig, &time, |_| test.step, &probes)?;
    let mut columns = recording.columns.into_iter();
    let mut next = || columns.next().expect("one column per probe");
    let (omega, omega_meas, current, saturated) = (next(), next(), next(), next());
    Ok(Trace {
        rate_cmd: vec![test.step; time.len()],
        time,
        omega,
        omega_meas,
        u_cmd: recording.u_cmd,
        current,
        amp_saturated: saturated.iter().map(|s| *s != 0.0).collect(),
    })
}

/// Step metrics of `trace`, measured against the command.
pub fn metrics(test: &StepTest, trace: &Trace) -> Result<Metrics> {
    let info = step_info(&trace.time, &trace.omega, Some(test.step))
        .ok_or("--step must be a non-zero rate")?;
    Ok(Metrics {
        law: test.law,
        filterset: (test.law == Law::Classical).then_some(test.filterset),
        master: test.order,
        step_rad_s: test.step,
        rise_time_s: info.rise_time,
        overshoot_percent: info.overshoot_percent,
        settling_time_s: info.settling_time,
        peak_current_a: trace.current.iter().map(|c| c.abs()).fold(0.0, f64::max),
        saturated: trace.amp_saturated.iter().any(|s| *s),
        final_rate_rad_s: *trace.omega.last().unwrap_or(&f64::NAN),
    })
}

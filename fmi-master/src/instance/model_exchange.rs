//! A Model Exchange instance stepped like a co-simulation one: over each communication step the
//! master integrates the FMU's continuous states with its inputs held, and handles every event
//! where it falls: a state event (an indicator's zero crossing, located by the integrator), a
//! time event (`nextEventTime`), a step event (`fmi2CompletedIntegratorStep`), and at the start
//! of a step an indicator the master's new inputs moved across zero (the input event a held
//! input makes). Each event is the standard's iteration: fmi2EnterEventMode, fmi2NewDiscreteStates
//! until no new discrete states are needed, fmi2EnterContinuousTimeMode, the integrator restarted.

use fmi_sys::fmi2::*;
use fmu_src::FmiVersion;

use super::Instance;
use crate::error::{Error, Status};
use crate::fmu::{Fmu, Functions, ModelExchangeApi};
use crate::integrate::{crossed, Integrator, Reached, System};

/// Event iterations at one instant before the master gives up (an FMU that always asks for
/// new discrete states would otherwise loop).
const MAX_EVENT_ITERATIONS: usize = 100;

/// What the master keeps of a Model Exchange instance between steps.
pub(crate) struct Continuous {
    integrator: Integrator,
    x: Vec<f64>,
    z: Vec<f64>,
    z_now: Vec<f64>,
    time: f64,
    next_event: Option<f64>,
    /// Restored from a saved state: the next step starts with an event iteration, which reads
    /// the states, the indicators and the next time event afresh.
    restored: bool,
    /// The FMU asked to terminate (`terminateSimulation`).
    ended: bool,
}

impl Continuous {
    /// The time the integration reached (s).
    pub(crate) fn time(&self) -> f64 {
        self.time
    }

    /// Whether the FMU ended the run.
    pub(crate) fn ended(&self) -> bool {
        self.ended
    }

    /// After fmi2SetFMUstate.
    pub(crate) fn restored(&mut self) {
        self.restored = true;
    }
}

/// The FMU as the integrator sees it.
struct Evaluation<'i, 'a> {
    inst: &'i Instance<'a>,
    api: &'a ModelExchangeApi,
}

impl Evaluation<'_, '_> {
    /// fmi2SetTime.
    fn set_time(&self, t: f64) -> Result<(), Error> {
        let c = self.inst.component;
        // SAFETY: a live component.
        self.inst.call(
            "fmi2SetTime",
            || unsafe { (self.api.set_time)(c, t) },
            || format!("t = {t}"),
        )
    }

    /// fmi2SetTime and fmi2SetContinuousStates.
    fn put(&self, t: f64, x: &[f64]) -> Result<(), Error> {
        let c = self.inst.component;
        self.set_time(t)?;
        // SAFETY: a live component; `x` holds the FMU's number of states.
        self.inst.call(
            "fmi2SetContinuousStates",
            || unsafe { (self.api.set_continuous_states)(c, x.as_ptr(), x.len()) },
            || format!("t = {t}"),
        )
    }
}

impl System for Evaluation<'_, '_> {
    type Error = Error;

    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Error> {
        self.put(t, x)?;
        self.inst
            .vector("fmi2GetDerivatives", self.api.get_derivatives, dx)
    }

    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Error> {
        self.put(t, x)?;
        self.inst
            .vector("fmi2GetEventIndicators", self.api.get_event_indicators, z)
    }

    fn step_too_small(&mut self, t: f64, h: f64) -> Error {
        Error::Call {
            instance: self.inst.name.clone(),
            function: self.inst.version().named("fmi2GetDerivatives"),
            context: format!(
                "the integrator's step fell to {h:e} s at t = {t}: derivatives that are not finite, or a model too stiff for an explicit method"
            ),
            status: Status::Error,
            message: None,
        }
    }
}

impl<'a> Instance<'a> {
    /// A Model Exchange instance integrated at relative tolerance `tolerance`.
    pub(crate) fn new_model_exchange(
        fmu: &'a Fmu,
        name: &str,
        tolerance: f64,
    ) -> Result<Self, Error> {
        let instantiate = match fmu.description().version {
            FmiVersion::V2 => "fmi2Instantiate",
            FmiVersion::V3 => "fmi3InstantiateModelExchange",
        };
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(Error::Instantiate {
                instance: name.to_string(),
                function: instantiate,
                message: Some(format!(
                    "the integrator's relative tolerance {tolerance} is not a finite positive number"
                )),
            });
        }
        if fmu.api.model_exchange.is_none() {
            return Err(Error::Instantiate {
                instance: name.to_string(),
                function: instantiate,
                message: Some(format!(
                    "{} has no Model Exchange interface in its co-simulation library",
                    fmu.path().display()
                )),
            });
        }
        let mut inst = Self::create(fmu, name, fmi2Type_fmi2ModelExchange)?;
        let md = fmu.description();
        let (n, m) = (md.structure.derivatives.len(), md.event_indicators);
        inst.continuous = Some(Box::new(Continuous {
            integrator: Integrator::new(n, m, tolerance, vec![tolerance; n]),
            x: vec![0.0; n],
            z: vec![0.0; m],
            z_now: vec![0.0; m],
            time: 0.0,
            next_event: None,
            restored: false,
            ended: false,
        }));
        Ok(inst)
    }

    fn me_api(&self) -> &'a ModelExchangeApi {
        self.fmu
            .api
            .model_exchange
            .as_ref()
            .expect("a Model Exchange instance has the interface")
    }

    /// A get-vector call (`function`) into `out`.
    fn vector(
        &self,
        function: &'static str,
        get: crate::fmu::GetVector,
        out: &mut [f64],
    ) -> Result<(), Error> {
        let c = self.component;
        // SAFETY: a live component; `out` holds the FMU's number of elements.
        self.call(
            function,
            || unsafe { get(c, out.as_mut_ptr(), out.len()) },
            String::new,
        )
    }

    /// Right after fmi2ExitInitializationMode (in Event Mode): the first event, then
    /// Continuous-Time Mode with the states, nominals and indicators read.
    pub(super) fn start_continuous_time(&mut self) -> Result<(), Error> {
        let mut c = self.continuous.take().expect("a Model Exchange instance");
        let outcome = self.event_iteration(&mut c, false);
        self.continuous = Some(c);
        outcome
    }

    /// An event at the instance's present time: the iteration, Continuous-Time Mode, and the
    /// states, indicators and tolerances read again (`enter`: fmi2EnterEventMode first).
    fn event_iteration(&self, c: &mut Continuous, enter: bool) -> Result<(), Error> {
        let api = self.me_api();
        let component = self.component;
        let at = || format!("t = {}", c.time);
        if enter {
            // SAFETY: a live component in Continuous-Time Mode.
            self.call(
                "fmi2EnterEventMode",
                || unsafe { (api.enter_event_mode)(component) },
                at,
            )?;
        }
        let mut info = fmi2EventInfo::default();
        let mut iterations = 0;
        loop {
            self.call(
                "fmi2NewDiscreteStates",
                || self.new_discrete_states(&mut info),
                at,
            )?;
            if info.terminateSimulation != 0 {
                return Err(self.ended_by_the_fmu(c, "fmi2NewDiscreteStates"));
            }
            iterations += 1;
            if info.newDiscreteStatesNeeded == 0 {
                break;
            }
            if iterations == MAX_EVENT_ITERATIONS {
                return Err(Error::Call {
                    instance: self.name.clone(),
                    function: self.version().named("fmi2NewDiscreteStates"),
                    context: format!(
                        "still asks for new discrete states after {MAX_EVENT_ITERATIONS} iterations at t = {}",
                        c.time
                    ),
                    status: Status::Error,
                    message: None,
                });
            }
        }
        c.next_event = (info.nextEventTimeDefined != 0).then_some(info.nextEventTime);
        // SAFETY: a live component in Event Mode.
        self.call(
            "fmi2EnterContinuousTimeMode",
            || unsafe { (api.enter_continuous_time_mode)(component) },
            at,
        )?;
        self.vector(
            "fmi2GetContinuousStates",
            api.get_continuous_states,
            &mut c.x,
        )?;
        let mut nominals = std::mem::take(&mut c.integrator.absolute);
        self.vector(
            "fmi2GetNominalsOfContinuousStates",
            api.get_nominals,
            &mut nominals,
        )?;
        let relative = c.integrator.relative;
        nominals.iter_mut().for_each(|v| *v = relative * v.abs());
        c.integrator.absolute = nominals;
        self.vector("fmi2GetEventIndicators", api.get_event_indicators, &mut c.z)?;
        c.integrator.restart();
        Ok(())
    }

    /// fmi2NewDiscreteStates, or fmi3UpdateDiscreteStates with its flags into `info`.
    fn new_discrete_states(&self, info: &mut fmi2EventInfo) -> fmi2Status {
        let c = self.component;
        match &self.fmu.api.functions {
            Functions::V2(api) => {
                let me = api
                    .model_exchange
                    .as_ref()
                    .expect("resolved with the interface");
                // SAFETY: a live component in Event Mode and a slot for the event's outcome.
                unsafe { (me.new_discrete_states)(c, info) }
            }
            Functions::V3(api) => {
                let me = api
                    .model_exchange
                    .as_ref()
                    .expect("resolved with the interface");
                let mut flags = [false; 5];
                let [update, terminate, nominals, values, defined] = &mut flags;
                let mut next = 0.0;
                // SAFETY: a live instance in Event Mode and six output slots.
                let status = unsafe {
                    (me.update_discrete_states)(
                        c, update, terminate, nominals, values, defined, &mut next,
                    )
                };
                let [update, terminate, nominals, values, defined] = flags.map(fmi2Boolean::from);
                *info = fmi2EventInfo {
                    newDiscreteStatesNeeded: update,
                    terminateSimulation: terminate,
                    nominalsOfContinuousStatesChanged: nominals,
                    valuesOfContinuousStatesChanged: values,
                    nextEventTimeDefined: defined,
                    nextEventTime: next,
                };
                status
            }
        }
    }

    /// [`Instance::do_step`] of a Model Exchange instance: integrate from `time` over `step`.
    pub(super) fn integrate(&mut self, time: f64, step: f64) -> Result<(), Error> {
        let mut c = self.continuous.take().expect("a Model Exchange instance");
        let outcome = self.integrate_span(&mut c, time, time + step);
        if outcome.is_err() {
            self.running = false;
        }
        self.continuous = Some(c);
        outcome
    }

    fn integrate_span(&self, c: &mut Continuous, time: f64, end: f64) -> Result<(), Error> {
        let api = self.me_api();
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
        c.time = time;
        let mut evaluation = Evaluation { inst: self, api };
        if std::mem::take(&mut c.restored) {
            // The restored FMU holds its states: the event iteration reads them.
            evaluation.set_time(time)?;
            self.event_iteration(c, true)?;
        }
        // The inputs set since the last step may have moved an indicator across zero.
        evaluation.indicators(time, &c.x, &mut c.z_now)?;
        if crossed(&c.z, &c.z_now) {
            self.event_iteration(c, true)?;
        } else {
            c.z.copy_from_slice(&c.z_now);
        }
        while !near(c.time, end) && c.time < end {
            let target = match c.next_event {
                Some(event) if event < end && !near(event, end) => event,
                _ => end,
            };
            let (t, reached) =
                c.integrator
                    .advance(&mut evaluation, c.time, &mut c.x, &mut c.z, target)?;
            c.time = t;
            evaluation.put(t, &c.x)?;
            let step_event = self.completed_integrator_step(c)?;
            let time_event = c.next_event.is_some_and(|event| near(event, t));
            if matches!(reached, Reached::Event(_)) || time_event || step_event {
                self.event_iteration(c, true)?;
            }
        }
        Ok(())
    }

    /// fmi2CompletedIntegratorStep, where the FMU needs it: whether it asks for an event.
    fn completed_integrator_step(&self, c: &mut Continuous) -> Result<bool, Error> {
        let needed = self
            .fmu
            .description()
            .model_exchange
            .as_ref()
            .is_some_and(|me| me.needs_completed_integrator_step);
        if !needed {
            return Ok(false);
        }
        let component = self.component;
        let (mut enter, mut terminate): (fmi2Boolean, fmi2Boolean) = (0, 0);
        let (mut enter3, mut terminate3) = (false, false);
        self.call(
            "fmi2CompletedIntegratorStep",
            || match &self.fmu.api.functions {
                Functions::V2(api) => {
                    let me = api
                        .model_exchange
                        .as_ref()
                        .expect("resolved with the interface");
                    // SAFETY: a live component in Continuous-Time Mode and two flag slots.
                    unsafe {
                        (me.completed_integrator_step)(component, 1, &mut enter, &mut terminate)
                    }
                }
                Functions::V3(api) => {
                    let me = api
                        .model_exchange
                        .as_ref()
                        .expect("resolved with the interface");
                    // SAFETY: as above.
                    unsafe {
                        (me.completed_integrator_step)(
                            component,
                            true,
                            &mut enter3,
                            &mut terminate3,
                        )
                    }
                }
            },
            String::new,
        )?;
        if terminate != 0 || terminate3 {
            return Err(self.ended_by_the_fmu(c, "fmi2CompletedIntegratorStep"));
        }
        Ok(enter != 0 || enter3)
    }

    /// The FMU asked to end the simulation: reported as fmi2Discard, the run ended at
    /// [`Continuous::time`] ([`Instance::terminated`] says so).
    fn ended_by_the_fmu(&self, c: &mut Continuous, function: &'static str) -> Error {
        c.ended = true;
        Error::Call {
            instance: self.name.clone(),
            function: self.version().named(function),
            context: format!("the FMU ends the simulation at t = {}", c.time),
            status: Status::Discard,
            message: None,
        }
    }
}

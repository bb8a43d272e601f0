//! One FMU instance: the state machines of Model Exchange and co-simulation in FMI 2.0 and 3.0,
//! argument checks, logging, and the typed access to the model's variable table (the Model
//! Exchange calls in [`continuous`]). Pure Rust; `ffi` and `ffi3` turn C calls into calls on this
//! type.

use std::ffi::{CStr, CString};

use fmi_sys::fmi2::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status,
    fmi2Status_fmi2Error, fmi2Status_fmi2Fatal, fmi2Status_fmi2OK, fmi2Status_fmi2Warning,
};
use fmi_sys::fmi3::fmi3LogMessageCallback;

use crate::model::{time_reference, Accessor, BaseType, Causality, FmuModel, Role, Variable};
use crate::state::{self, StateError, StateReader, StateWriter};
use crate::version::FmiVersion;

mod continuous;

pub use continuous::{count, rows, Kind};

/// Log categories every FMU of this layer offers (listed in `<LogCategories>`).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusError",
        "Errors: illegal calls, bad arguments, invalid parameters, refused states",
    ),
    ("logStatusWarning", "Warnings"),
    (
        "logStatusFatal",
        "Fatal errors: an internal fault; the instance is unusable",
    ),
    ("logCalls", "Every FMI function call with its arguments"),
];

const CAT_ERROR: usize = 0;
const CAT_WARNING: usize = 1;
const CAT_FATAL: usize = 2;
const CAT_CALLS: usize = 3;

/// The interface an instance was made for (`fmuType` of fmi2Instantiate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// The master integrates the model's continuous states (fmi2ModelExchange).
    ModelExchange,
    /// The model steps itself between communication points (fmi2CoSimulation).
    CoSimulation,
}

/// States of the FMI 2.0 state machines of both interfaces (synchronous slaves only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After fmi2Instantiate or fmi2Reset.
    Instantiated = 1 << 0,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    InitializationMode = 1 << 1,
    /// Co-simulation: ready for fmi2DoStep.
    StepComplete = 1 << 2,
    /// Model Exchange: discrete states may change (fmi2NewDiscreteStates).
    EventMode = 1 << 3,
    /// After fmi2Terminate.
    Terminated = 1 << 4,
    /// After any call that returned fmi2Error.
    Error = 1 << 5,
    /// After a fatal fault (a caught panic): only fmi2FreeInstance is allowed.
    Fatal = 1 << 6,
    /// Model Exchange: the master integrates; relations are frozen.
    ContinuousTimeMode = 1 << 7,
}

impl Phase {
    /// How `version` names the phase in messages.
    pub fn name(self, version: FmiVersion) -> &'static str {
        match (self, version) {
            (Phase::StepComplete, FmiVersion::V3) => "StepMode",
            (Phase::Instantiated, _) => "Instantiated",
            (Phase::InitializationMode, _) => "InitializationMode",
            (Phase::StepComplete, _) => "StepComplete",
            (Phase::EventMode, _) => "EventMode",
            (Phase::Terminated, _) => "Terminated",
            (Phase::Error, _) => "Error",
            (Phase::Fatal, _) => "Fatal",
            (Phase::ContinuousTimeMode, _) => "ContinuousTimeMode",
        }
    }

    fn from_u8(v: u8) -> Option<Phase> {
        [
            Phase::Instantiated,
            Phase::InitializationMode,
            Phase::StepComplete,
            Phase::EventMode,
            Phase::Terminated,
            Phase::Error,
            Phase::ContinuousTimeMode,
        ]
        .into_iter()
        .find(|p| *p as u8 == v)
    }
}

/// The FMI functions that act on an instance, for the state-machine table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializeFmuState,
    DeserializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominals,
    /// FMI 3.0: fmi3EnterStepMode (from Event Mode, which a co-simulation instance without
    /// event mode never enters).
    EnterStepMode,
    /// FMI 3.0: fmi3EvaluateDiscreteStates.
    EvaluateDiscreteStates,
    /// FMI 3.0: what the FMU is (numbers of states and indicators, variable dependencies).
    Inquiry,
    /// FMI 3.0: a capability the modelDescription declares absent (clocks, configuration
    /// mode, output derivatives): refused with its reason in any live phase.
    Capability,
}

const INST: u8 = Phase::Instantiated as u8;
const INIT: u8 = Phase::InitializationMode as u8;
const DONE: u8 = Phase::StepComplete as u8;
const TERM: u8 = Phase::Terminated as u8;
const EVENT: u8 = Phase::EventMode as u8;
const CT: u8 = Phase::ContinuousTimeMode as u8;
const ERR: u8 = Phase::Error as u8;
const FATAL: u8 = Phase::Fatal as u8;

impl Call {
    /// The phases in which the call is legal (FMI 2.0 standard, sections 3.2.3 and 4.2.4; a
    /// co-simulation instance never enters Event or Continuous-Time Mode, a Model Exchange
    /// one never Step Complete, so one table serves both).
    pub const fn allowed(self) -> u8 {
        const LIVE: u8 = INST | INIT | DONE | EVENT | CT | TERM | ERR;
        match self {
            Call::SetDebugLogging | Call::Reset => LIVE,
            Call::FreeInstance => LIVE | FATAL,
            Call::SetupExperiment | Call::EnterInitializationMode => INST,
            Call::ExitInitializationMode => INIT,
            Call::Terminate => DONE | EVENT | CT,
            Call::Get | Call::GetDirectionalDerivative => INIT | DONE | EVENT | CT | TERM | ERR,
            Call::Set => INST | INIT | DONE | EVENT | CT,
            Call::SetRealInputDerivatives => INST | INIT | DONE,
            Call::GetFmuState
            | Call::SetFmuState
            | Call::FreeFmuState
            | Call::SerializeFmuState
            | Call::DeserializeFmuState => LIVE,
            Call::GetRealOutputDerivatives => DONE | TERM | ERR,
            Call::DoStep => DONE,
            Call::CancelStep => 0,
            Call::GetStatus => DONE | TERM,
            Call::EnterEventMode | Call::SetTime => EVENT | CT,
            Call::NewDiscreteStates | Call::EnterContinuousTimeMode => EVENT,
            Call::CompletedIntegratorStep | Call::SetContinuousStates => CT,
            Call::GetDerivatives => EVENT | CT | TERM | ERR,
            Call::GetEventIndicators | Call::GetContinuousStates => INIT | EVENT | CT | TERM | ERR,
            Call::GetNominals => INST | EVENT | CT | TERM | ERR,
            Call::EnterStepMode => EVENT,
            Call::EvaluateDiscreteStates => EVENT,
            Call::Inquiry | Call::Capability => LIVE,
        }
    }

    /// Whether, in `version`, the call belongs to a co-simulation instance's Event Mode (FMI
    /// 3.0 only: entering it, updating the discrete states there, leaving it for Step Mode).
    pub const fn in_co_simulation_event_mode(self, version: FmiVersion) -> bool {
        matches!(version, FmiVersion::V3)
            && matches!(
                self,
                Call::EnterEventMode
                    | Call::NewDiscreteStates
                    | Call::EvaluateDiscreteStates
                    | Call::EnterStepMode
            )
    }

    /// The phases in which the call is legal in `version` (FMI 3.0, section 3.2 and 4.2: the
    /// state vectors may be read in Initialization Mode, Event Mode is entered only from
    /// Continuous-Time Mode).
    pub const fn allowed_in(self, version: FmiVersion) -> u8 {
        match (version, self) {
            (FmiVersion::V3, Call::GetDerivatives | Call::GetNominals) => {
                INST | INIT | EVENT | CT | TERM | ERR
            }
            (FmiVersion::V3, Call::EnterEventMode) => CT,
            _ => self.allowed(),
        }
    }
}

impl Call {
    /// The interface a call belongs to, if only one (the rest are common to both).
    pub const fn interface(self) -> Option<Interface> {
        match self {
            Call::EnterEventMode
            | Call::NewDiscreteStates
            | Call::EnterContinuousTimeMode
            | Call::CompletedIntegratorStep
            | Call::SetTime
            | Call::SetContinuousStates
            | Call::GetDerivatives
            | Call::GetEventIndicators
            | Call::GetContinuousStates
            | Call::GetNominals => Some(Interface::ModelExchange),
            Call::EnterStepMode => Some(Interface::CoSimulation),
            Call::SetRealInputDerivatives
            | Call::GetRealOutputDerivatives
            | Call::DoStep
            | Call::CancelStep
            | Call::GetStatus => Some(Interface::CoSimulation),
            _ => None,
        }
    }
}

impl Interface {
    /// How messages name it.
    pub fn as_str(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "co-simulation",
        }
    }
}

/// A failed call: the message that goes to the logger and the status returned.
#[derive(Debug)]
pub struct Failure {
    /// fmi2Error or fmi2Fatal.
    pub status: fmi2Status,
    /// What went wrong, naming the offending value.
    pub message: String,
}

impl Failure {
    /// An fmi2Error with `message`.
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            status: fmi2Status_fmi2Error,
            message: message.into(),
        }
    }
}

/// Writes a Real variable of a model.
type RealSetter<M> = fn(&mut M, f64);

/// Result of an instance operation.
pub type CallResult<T = ()> = Result<T, Failure>;

/// A snapshot for fmi2GetFMUstate: plain data, no pointers into the instance.
#[derive(Clone)]
pub struct Snapshot<M> {
    model: M,
    time: f64,
    phase: Phase,
}

impl<M> Snapshot<M> {
    /// The model as it was when the snapshot was taken.
    pub fn model(&self) -> &M {
        &self.model
    }
}

/// The master's logging callback, as the FMI version it instantiated the FMU with has it.
#[derive(Clone, Copy, Debug)]
pub enum Logger {
    /// fmi2CallbackLogger (printf-style, with the instance name).
    V2(fmi2CallbackLogger),
    /// fmi3LogMessageCallback (the message as it is).
    V3(fmi3LogMessageCallback),
}

impl Logger {
    /// Send `message` (worded with FMI 2.0 function names) in `category`, in the words of the
    /// logger's version.
    ///
    /// # Safety
    /// The logger and `environment` must be what the master passed to fmiXInstantiate.
    pub unsafe fn send(
        self,
        environment: fmi2ComponentEnvironment,
        instance_name: &CStr,
        status: fmi2Status,
        category: &str,
        message: &str,
    ) {
        let message = self.version().worded(message);
        // SAFETY: per the contract.
        unsafe {
            match self {
                Logger::V2(logger) => send_log(
                    logger,
                    environment,
                    instance_name,
                    status,
                    category,
                    &message,
                ),
                Logger::V3(logger) => send_log3(logger, environment, status, category, &message),
            }
        }
    }

    /// The FMI version of the instance that logs through it.
    pub fn version(self) -> FmiVersion {
        match self {
            Logger::V2(_) => FmiVersion::V2,
            Logger::V3(_) => FmiVersion::V3,
        }
    }
}

/// One instance of an FMU wrapping model `M`.
pub struct Instance<M: FmuModel> {
    name: CString,
    guid: &'static str,
    logger: Logger,
    environment: fmi2ComponentEnvironment,
    enabled_categories: [bool; LOG_CATEGORIES.len()],
    interface: Interface,
    phase: Phase,
    time: f64,
    stop_time: Option<f64>,
    model: M,
    /// Whether anything changed since the model last updated its outputs.
    outputs_stale: bool,
    /// How an FMI 3.0 co-simulation instance meets its events (none for FMI 2.0).
    events: CoSimulationEvents,
}

/// What an FMI 3.0 co-simulation master asked for at fmi3InstantiateCoSimulation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CoSimulationEvents {
    /// `eventModeUsed`: the instance enters Event Mode after initialisation and when a step
    /// asks for it.
    pub event_mode: bool,
    /// `earlyReturnAllowed` (with event mode and a model that can): a step stops at its first
    /// event.
    pub early_return: bool,
}

/// Where an fmi3DoStep ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepEnd {
    /// The instance's time now (s): the step's end, or the event it stopped at.
    pub time: f64,
    /// Whether it stopped before the step's end, at an event that needs Event Mode.
    pub early: bool,
}

impl<M: FmuModel> Instance<M> {
    /// Create a co-simulation instance; `callbacks` must carry a logger (checked by the caller).
    pub fn new(
        name: CString,
        guid: &'static str,
        callbacks: &fmi2CallbackFunctions,
        logging_on: bool,
    ) -> Self {
        Self::for_interface(Interface::CoSimulation, name, guid, callbacks, logging_on)
    }

    /// Create an instance for `interface` (see [`Instance::new`]).
    pub fn for_interface(
        interface: Interface,
        name: CString,
        guid: &'static str,
        callbacks: &fmi2CallbackFunctions,
        logging_on: bool,
    ) -> Self {
        let logger = Logger::V2(callbacks.logger);
        Self::with_logger(
            interface,
            name,
            guid,
            (logger, callbacks.componentEnvironment),
            logging_on,
        )
    }

    /// Create an instance for `interface` that logs through `logger` with its `environment`
    /// (the version of the logger is the version of the instance); `guid` is the GUID or
    /// instantiation token of that version's modelDescription.
    pub fn with_logger(
        interface: Interface,
        name: CString,
        guid: &'static str,
        (logger, environment): (Logger, fmi2ComponentEnvironment),
        logging_on: bool,
    ) -> Self {
        Self {
            name,
            guid,
            logger,
            environment,
            enabled_categories: [logging_on; LOG_CATEGORIES.len()],
            interface,
            phase: Phase::Instantiated,
            time: 0.0,
            stop_time: None,
            model: M::new(),
            outputs_stale: true,
            events: CoSimulationEvents::default(),
        }
    }

    /// Meet events as an FMI 3.0 co-simulation master asked (see [`CoSimulationEvents`]);
    /// early return only where the model can.
    pub fn use_events(&mut self, events: CoSimulationEvents) {
        self.events = CoSimulationEvents {
            early_return: events.event_mode && events.early_return && M::info().early_return,
            ..events
        };
    }

    /// The FMI version the instance was made with.
    pub fn version(&self) -> FmiVersion {
        self.logger.version()
    }

    /// The interface the instance was made for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The current phase of the state machine.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Communication time reached (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Whether the master enabled `logCalls`, so callers can skip formatting otherwise.
    pub fn logs_calls(&self) -> bool {
        self.enabled_categories[CAT_CALLS]
    }

    /// Send `message` to the master's logger if `category` is enabled.
    fn log(&self, category: usize, status: fmi2Status, message: &str) {
        if !self.enabled_categories[category] {
            return;
        }
        // SAFETY: both came from the master's fmiXInstantiate call.
        unsafe {
            self.logger.send(
                self.environment,
                &self.name,
                status,
                LOG_CATEGORIES[category].0,
                message,
            )
        };
    }

    /// Log an FMI call (only formats when `logCalls` is enabled).
    pub fn log_call(&self, text: impl FnOnce() -> String) {
        if self.logs_calls() {
            self.log(CAT_CALLS, fmi2Status_fmi2OK, &text());
        }
    }

    /// Check the state machine for `call` (named `function` in messages).
    pub fn check_phase(&self, call: Call, function: &str) -> CallResult {
        if self.interface == Interface::CoSimulation
            && call.in_co_simulation_event_mode(self.version())
        {
            return self.check_co_simulation_event(call, function);
        }
        let interface = call.interface().unwrap_or(self.interface);
        if interface == self.interface && call.allowed_in(self.version()) & self.phase as u8 != 0 {
            return Ok(());
        }
        Err(self.illegal(interface, function))
    }

    /// The calls of an FMI 3.0 co-simulation instance's Event Mode: legal only if the master
    /// asked for event mode, in the phases FMI 3.0 gives them.
    fn check_co_simulation_event(&self, call: Call, function: &str) -> CallResult {
        if !self.events.event_mode {
            return Err(Failure::error(format!(
                "{function}: eventModeUsed was false at fmi3InstantiateCoSimulation, so this instance has no Event Mode"
            )));
        }
        let allowed = match call {
            Call::EnterEventMode => DONE,
            _ => EVENT,
        };
        if allowed & self.phase as u8 != 0 {
            return Ok(());
        }
        Err(self.illegal(Interface::CoSimulation, function))
    }

    /// Why a call is illegal now (out of line, as [`Instance::wrong_reference`]).
    #[cold]
    #[inline(never)]
    fn illegal(&self, interface: Interface, function: &str) -> Failure {
        if interface != self.interface {
            return Failure::error(format!(
                "{function} is a {} function; this instance was made for {} (fmuType of fmi2Instantiate)",
                interface.as_str(),
                self.interface.as_str()
            ));
        }
        Failure::error(format!(
            "{function}: illegal call in state {}",
            self.phase.name(self.version())
        ))
    }

    /// Record a failure: log it and move to the error (or fatal) state.
    pub fn fail(&mut self, failure: &Failure) -> fmi2Status {
        if failure.status == fmi2Status_fmi2Fatal {
            self.phase = Phase::Fatal;
            self.log(CAT_FATAL, failure.status, &failure.message);
        } else {
            if self.phase != Phase::Fatal {
                self.phase = Phase::Error;
            }
            self.log(CAT_ERROR, failure.status, &failure.message);
        }
        failure.status
    }

    /// Log a warning (status fmi2Warning).
    pub fn warn(&self, message: &str) -> fmi2Status {
        self.log(CAT_WARNING, fmi2Status_fmi2Warning, message);
        fmi2Status_fmi2Warning
    }

    /// fmi2SetDebugLogging: enable or disable categories (all of them when `categories` is empty).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&CStr]) -> CallResult {
        if categories.is_empty() {
            self.enabled_categories = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        let mut indices = Vec::with_capacity(categories.len());
        for cat in categories {
            let name = cat.to_string_lossy();
            let index = LOG_CATEGORIES
                .iter()
                .position(|(n, _)| *n == name)
                .ok_or_else(|| {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    Failure::error(format!(
                        "fmi2SetDebugLogging: unknown log category {name:?} (known: {})",
                        known.join(", ")
                    ))
                })?;
            indices.push(index);
        }
        indices
            .into_iter()
            .for_each(|i| self.enabled_categories[i] = on);
        Ok(())
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> CallResult {
        if !start.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetupExperiment: startTime {start} is not finite"
            )));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(Failure::error(format!(
                    "fmi2SetupExperiment: stopTime {stop} is not a finite time at or after startTime {start}"
                )));
            }
        }
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) {
        self.phase = Phase::InitializationMode;
    }

    /// fmi2ExitInitializationMode: the model checks its parameters and prepares; a Model
    /// Exchange instance then enters Event Mode, where its first event is.
    pub fn exit_initialization(&mut self) -> CallResult {
        self.outputs_stale = true;
        let refused = |e: String| Failure::error(format!("fmi2ExitInitializationMode: {e}"));
        self.model.initialize().map_err(refused)?;
        self.phase = match self.interface {
            Interface::CoSimulation if self.events.event_mode => Phase::EventMode,
            Interface::CoSimulation => Phase::StepComplete,
            Interface::ModelExchange => {
                self.model.start_continuous_time().map_err(refused)?;
                Phase::EventMode
            }
        };
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) {
        self.phase = Phase::Terminated;
    }

    /// fmi2Reset: back to the state after fmi2Instantiate, logging settings kept.
    pub fn reset(&mut self) {
        self.model = M::new();
        self.time = 0.0;
        self.stop_time = None;
        self.phase = Phase::Instantiated;
        self.outputs_stale = true;
    }

    /// fmi2DoStep: advance by `step` from `current` (which must be the instance's time).
    pub fn do_step(&mut self, current: f64, step: f64) -> CallResult {
        self.check_step(current, step)?;
        self.outputs_stale = true;
        self.model
            .do_step(current, step)
            .map_err(|e| Failure::error(format!("fmi2DoStep at t = {current}: {e}")))?;
        self.time = current + step;
        Ok(())
    }

    /// fmi3DoStep: [`Instance::do_step`], stopping at the model's first event inside the step
    /// when the master allowed early return.
    pub fn step_to_event(&mut self, current: f64, step: f64) -> CallResult<StepEnd> {
        if !self.events.early_return {
            self.do_step(current, step)?;
            return Ok(StepEnd {
                time: self.time,
                early: false,
            });
        }
        self.check_step(current, step)?;
        self.outputs_stale = true;
        let reached = self
            .model
            .step_to_event(current, step)
            .map_err(|e| Failure::error(format!("fmi3DoStep at t = {current}: {e}")))?;
        let early = reached < step;
        self.time = if early {
            current + reached
        } else {
            current + step
        };
        Ok(StepEnd {
            time: self.time,
            early,
        })
    }

    /// Why a step of `step` from `current` cannot be taken, if it cannot.
    fn check_step(&self, current: f64, step: f64) -> CallResult {
        if !(step.is_finite() && step > 0.0) {
            return Err(Failure::error(format!(
                "fmi2DoStep: communicationStepSize {step} must be a finite positive number"
            )));
        }
        let tolerance = 1e-9 * self.time.abs().max(step).max(1.0);
        if !current.is_finite() || (current - self.time).abs() > tolerance {
            return Err(Failure::error(format!(
                "fmi2DoStep: currentCommunicationPoint {current} is not the instance's time {}",
                self.time
            )));
        }
        if let Some(stop) = self.stop_time {
            if current + step > stop + tolerance {
                return Err(Failure::error(format!(
                    "fmi2DoStep: step to {} goes past stopTime {stop}",
                    current + step
                )));
            }
        }
        Ok(())
    }

    #[inline]
    fn variable(
        &self,
        vr: u32,
        expected: BaseType,
        function: &str,
    ) -> CallResult<&'static Variable<M>> {
        match M::variables().get(vr as usize) {
            Some(var) if var.base_type() == expected => Ok(var),
            _ => Err(self.wrong_reference(vr, expected, function)),
        }
    }

    /// Why `vr` is not a variable of type `expected` (kept out of line: the read and write
    /// paths only branch to it).
    #[cold]
    #[inline(never)]
    fn wrong_reference(&self, vr: u32, expected: BaseType, function: &str) -> Failure {
        let vars = M::variables();
        match vars.get(vr as usize) {
            None if self.version() == FmiVersion::V3 && vr == time_reference::<M>() => {
                Failure::error(format!(
                    "{function}: value reference {vr} is time, the independent variable: a Float64 the master reads and does not set"
                ))
            }
            None => Failure::error(format!(
                "{function}: unknown value reference {vr} (this FMU has 0..{})",
                vars.len().saturating_sub(1)
            )),
            Some(var) => {
                let (found, wanted) = match self.version() {
                    FmiVersion::V2 => (var.base_type().as_str(), expected.as_str()),
                    FmiVersion::V3 => (crate::xml3::element_of(var), expected.as_str3()),
                };
                Failure::error(format!(
                    "{function}: value reference {vr} ({}) is {}, not {}",
                    var.name,
                    with_article(found),
                    with_article(wanted)
                ))
            }
        }
    }

    /// Whether `var` may be written now (FMI 2.0: parameters before initialisation ends,
    /// inputs at any time).
    fn check_settable(&self, var: &Variable<M>, vr: u32, function: &str) -> CallResult {
        let allowed = var.causality == Causality::Input
            || (var.causality == Causality::Parameter
                && matches!(self.phase, Phase::Instantiated | Phase::InitializationMode));
        if allowed {
            return Ok(());
        }
        Err(self.not_settable(var, vr, function))
    }

    /// Why `var` cannot be written now (out of line, as [`Instance::wrong_reference`]).
    #[cold]
    #[inline(never)]
    fn not_settable(&self, var: &Variable<M>, vr: u32, function: &str) -> Failure {
        Failure::error(format!(
            "{function}: {} {} (value reference {vr}) cannot be set in state {}",
            var.causality.as_str(),
            var.name,
            self.phase.name(self.version())
        ))
    }

    /// Let the model update its outputs if anything changed since it last did.
    fn refresh(&mut self) {
        if self.outputs_stale {
            self.model.update_outputs();
            self.outputs_stale = false;
        }
    }

    /// fmi2GetReal for one value reference (and, in FMI 3.0, the independent variable's).
    pub fn get_real(&mut self, vr: u32) -> CallResult<f64> {
        if self.version() == FmiVersion::V3 && vr == time_reference::<M>() {
            return Ok(self.time);
        }
        self.refresh();
        match &self.variable(vr, BaseType::Real, "fmi2GetReal")?.accessor {
            Accessor::Real { get, .. } => Ok(get(&self.model)),
            _ => unreachable!("base type checked"),
        }
    }

    /// fmi2GetInteger for one value reference.
    pub fn get_integer(&mut self, vr: u32) -> CallResult<i32> {
        self.refresh();
        match &self
            .variable(vr, BaseType::Integer, "fmi2GetInteger")?
            .accessor
        {
            Accessor::Integer { get, .. } => Ok(get(&self.model)),
            _ => unreachable!("base type checked"),
        }
    }

    /// fmi2GetBoolean for one value reference.
    pub fn get_boolean(&mut self, vr: u32) -> CallResult<bool> {
        self.refresh();
        match &self
            .variable(vr, BaseType::Boolean, "fmi2GetBoolean")?
            .accessor
        {
            Accessor::Boolean { get, .. } => Ok(get(&self.model)),
            _ => unreachable!("base type checked"),
        }
    }

    /// fmi2GetString / fmi2SetString: this layer's models have no String variables.
    pub fn no_string(&self, vr: u32, function: &str) -> CallResult {
        self.variable(vr, BaseType::String, function).map(|_| ())
    }

    /// An FMI 3.0 get or set of a type no variable has (Float32, Int8, …, String, Binary):
    /// the reference is refused with the type it has.
    pub fn absent_type(&self, vr: u32, type_name: &str, function: &str) -> Failure {
        match M::variables().get(vr as usize) {
            Some(var) => Failure::error(format!(
                "{function}: value reference {vr} ({}) is {}, not {}",
                var.name,
                with_article(crate::xml3::element_of(var)),
                with_article(type_name)
            )),
            None => self.wrong_reference(vr, BaseType::Real, function),
        }
    }

    /// fmi2SetReal for one value reference: finite, within min/max, settable now.
    pub fn set_real(&mut self, vr: u32, value: f64) -> CallResult {
        let var = self.variable(vr, BaseType::Real, "fmi2SetReal")?;
        self.check_settable(var, vr, "fmi2SetReal")?;
        let Accessor::Real { min, max, set, .. } = &var.accessor else {
            unreachable!("base type checked")
        };
        if !value.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetReal: {} (value reference {vr}) = {value} is not a finite number",
                var.name
            )));
        }
        check_bounds(var.name, vr, value, *min, *max)?;
        let set = set.expect("settable variables have setters");
        set(&mut self.model, value);
        self.outputs_stale = true;
        Ok(())
    }

    /// fmi2SetInteger for one value reference.
    pub fn set_integer(&mut self, vr: u32, value: i32) -> CallResult {
        let var = self.variable(vr, BaseType::Integer, "fmi2SetInteger")?;
        self.check_settable(var, vr, "fmi2SetInteger")?;
        let Accessor::Integer { min, max, set, .. } = &var.accessor else {
            unreachable!("base type checked")
        };
        check_bounds(var.name, vr, value, *min, *max)?;
        let set = set.expect("settable variables have setters");
        set(&mut self.model, value);
        self.outputs_stale = true;
        Ok(())
    }

    /// fmi2SetBoolean for one value reference.
    pub fn set_boolean(&mut self, vr: u32, value: bool) -> CallResult {
        let var = self.variable(vr, BaseType::Boolean, "fmi2SetBoolean")?;
        self.check_settable(var, vr, "fmi2SetBoolean")?;
        let Accessor::Boolean { set, .. } = &var.accessor else {
            unreachable!("base type checked")
        };
        let set = set.expect("settable variables have setters");
        set(&mut self.model, value);
        self.outputs_stale = true;
        Ok(())
    }

    /// fmi2GetDirectionalDerivative: `dv_unknown = (∂unknowns/∂knowns) · dv_known` at the
    /// current state, by a central difference along the seed direction on copies of the model
    /// (the models here are piecewise linear in their inputs and states, so this is exact but
    /// for rounding away from the kinks of saturation and friction). Unknowns are Real outputs
    /// or state derivatives, knowns Real inputs or continuous states.
    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        result: &mut [f64],
    ) -> CallResult {
        const F: &str = "fmi2GetDirectionalDerivative";
        let setters: Vec<(RealSetter<M>, f64)> = knowns
            .iter()
            .zip(seed)
            .map(|(&vr, &dv)| {
                let var = self.variable(vr, BaseType::Real, F)?;
                match (&var.accessor, var.causality, &var.role) {
                    (Accessor::Real { get, set: Some(set), .. }, Causality::Input, _)
                    | (Accessor::Real { get, .. }, _, Role::State { set, .. })
                        if dv.is_finite() =>
                    {
                        Ok((*set, get(&self.model)))
                    }
                    _ => Err(Failure::error(format!(
                        "{F}: known {} (value reference {vr}) must be a Real input or a continuous state with a finite seed",
                        var.name
                    ))),
                }
            })
            .collect::<CallResult<_>>()?;
        let getters: Vec<fn(&M) -> f64> = unknowns
            .iter()
            .map(|&vr| {
                let var = self.variable(vr, BaseType::Real, F)?;
                match (&var.accessor, var.causality, var.role) {
                    (Accessor::Real { get, .. }, Causality::Output, _)
                    | (Accessor::Real { get, .. }, _, Role::Derivative(_)) => Ok(*get),
                    _ => Err(Failure::error(format!(
                        "{F}: unknown {} (value reference {vr}) must be a Real output or a state derivative",
                        var.name
                    ))),
                }
            })
            .collect::<CallResult<_>>()?;
        let scale = setters.iter().map(|(_, u)| u.abs()).fold(1.0, f64::max);
        let delta = 1e-6 * scale;
        let perturbed = |sign: f64| {
            let mut model = self.model.clone();
            for ((set, u), dv) in setters.iter().zip(seed) {
                set(&mut model, u + sign * delta * dv);
            }
            model.update_outputs();
            model
        };
        let (plus, minus) = (perturbed(1.0), perturbed(-1.0));
        for (out, get) in result.iter_mut().zip(&getters) {
            *out = (get(&plus) - get(&minus)) / (2.0 * delta);
        }
        Ok(())
    }

    /// fmi3GetAdjointDerivative: `sensitivity = seedᵀ · (∂unknowns/∂knowns)`, one
    /// directional derivative per known (see [`Instance::directional_derivative`]).
    pub fn adjoint_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> CallResult {
        let mut column = vec![0.0; unknowns.len()];
        for (k, known) in knowns.iter().enumerate() {
            self.directional_derivative(
                unknowns,
                std::slice::from_ref(known),
                &[1.0],
                &mut column,
            )?;
            sensitivity[k] = seed.iter().zip(&column).map(|(s, j)| s * j).sum();
        }
        Ok(())
    }

    /// fmi2GetFMUstate: a copy of everything that determines the future.
    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            time: self.time,
            phase: self.phase,
        }
    }

    /// fmi2SetFMUstate.
    pub fn restore(&mut self, snapshot: &Snapshot<M>) {
        self.model.clone_from(&snapshot.model);
        self.time = snapshot.time;
        self.phase = snapshot.phase;
        self.outputs_stale = true;
    }

    /// fmi2SerializeFMUstate: the sealed byte form of a snapshot.
    pub fn serialize(&self, snapshot: &Snapshot<M>) -> Vec<u8> {
        let mut w = StateWriter::default();
        w.f64(snapshot.time);
        w.u8(snapshot.phase as u8);
        write_settable(&snapshot.model, &mut w);
        snapshot.model.write_state(&mut w);
        state::seal(self.guid, M::info().state_version, &w.into_bytes())
    }

    /// fmi2DeSerializeFMUstate: check the header and rebuild a snapshot.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, StateError> {
        let payload = state::unseal(self.guid, M::info().state_version, bytes)?;
        let mut r = StateReader::new(payload);
        let time = r.f64("time")?;
        let phase = Phase::from_u8(r.u8("phase")?).ok_or(StateError::Invalid("phase"))?;
        let mut model = M::new();
        read_settable(&mut model, &mut r)?;
        model.read_state(&mut r)?;
        if r.remaining() != 0 {
            return Err(StateError::TrailingBytes(r.remaining()));
        }
        Ok(Snapshot { model, time, phase })
    }
}

/// Write every parameter and input through the variable table, in table order.
fn write_settable<M: FmuModel>(model: &M, w: &mut StateWriter) {
    for var in M::variables() {
        match &var.accessor {
            Accessor::Real {
                get, set: Some(_), ..
            } => w.f64(get(model)),
            Accessor::Integer {
                get, set: Some(_), ..
            } => w.i32(get(model)),
            Accessor::Boolean { get, set: Some(_) } => w.bool(get(model)),
            _ => {}
        }
    }
}

/// Read what [`write_settable`] wrote, through the table's setters.
fn read_settable<M: FmuModel>(model: &mut M, r: &mut StateReader<'_>) -> Result<(), StateError> {
    for var in M::variables() {
        match &var.accessor {
            Accessor::Real { set: Some(set), .. } => set(model, r.f64(var.name)?),
            Accessor::Integer {
                min,
                max,
                set: Some(set),
                ..
            } => {
                let v = r.i32(var.name)?;
                check_bounds(var.name, 0, v, *min, *max)
                    .map_err(|_| StateError::Invalid(var.name))?;
                set(model, v)
            }
            Accessor::Boolean { set: Some(set), .. } => set(model, r.bool(var.name)?),
            _ => {}
        }
    }
    Ok(())
}

fn check_bounds<T: PartialOrd + std::fmt::Display + Copy>(
    name: &str,
    vr: u32,
    value: T,
    min: Option<T>,
    max: Option<T>,
) -> CallResult {
    let below = min.is_some_and(|m| value < m);
    let above = max.is_some_and(|m| value > m);
    if below || above {
        return Err(out_of_bounds(name, vr, value, min, max));
    }
    Ok(())
}

/// Why `value` is refused by [`check_bounds`] (out of line: the write path only branches to it).
#[cold]
#[inline(never)]
fn out_of_bounds<T: std::fmt::Display>(
    name: &str,
    vr: u32,
    value: T,
    min: Option<T>,
    max: Option<T>,
) -> Failure {
    let range = |b: Option<T>| b.map(|v| v.to_string()).unwrap_or_else(|| "-".into());
    Failure::error(format!(
        "{name} (value reference {vr}) = {value} is outside [{}, {}]",
        range(min),
        range(max)
    ))
}

/// Call an FMI 3.0 master's logger with `message` as it is.
///
/// # Safety
/// `logger` and `environment` must be what the master passed to fmi3Instantiate*.
unsafe fn send_log3(
    logger: fmi3LogMessageCallback,
    environment: fmi2ComponentEnvironment,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let text = CString::new(message.replace('\0', " ")).expect("interior NULs were replaced");
    let category = CString::new(category).expect("category names have no NUL");
    // SAFETY: per the contract; both strings are NUL-terminated and outlive the call.
    unsafe { logger(environment, status, category.as_ptr(), text.as_ptr()) };
}

/// Call the master's logger. The message is passed as the format string with `%` doubled,
/// so printf-style loggers print it verbatim and masters that ignore the varargs (fmpy) too.
///
/// # Safety
/// `logger` and `environment` must be what the master passed to fmi2Instantiate.
pub unsafe fn send_log(
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: &CStr,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let text = CString::new(message.replace('%', "%%").replace('\0', " "))
        .expect("interior NULs were replaced");
    let category = CString::new(category).expect("category names have no NUL");
    // SAFETY: per the contract; all strings are NUL-terminated and outlive the call.
    unsafe {
        logger(
            environment,
            instance_name.as_ptr(),
            status,
            category.as_ptr(),
            text.as_ptr(),
        );
    }
}

/// A type's name with its article, for messages ("an Int32", "a Float64").
fn with_article(name: &str) -> String {
    let vowel = name.starts_with(['A', 'E', 'I', 'O', 'U']);
    format!("{} {name}", if vowel { "an" } else { "a" })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Doubler;

    #[test]
    fn type_names_take_their_article() {
        assert_eq!(with_article("Int32"), "an Int32");
        assert_eq!(with_article("Float64"), "a Float64");
        assert_eq!(with_article("Integer"), "an Integer");
    }

    fn doubler() -> Instance<Doubler> {
        // SAFETY: an all-NULL callback struct is valid (no logger: nothing is logged).
        let callbacks: fmi_sys::fmi2::fmi2CallbackFunctions = unsafe { std::mem::zeroed() };
        let mut inst = Instance::new(c"test".into(), "{guid}", &callbacks, false);
        inst.enter_initialization();
        inst.exit_initialization().unwrap();
        inst
    }

    #[test]
    fn outputs_are_updated_once_per_change_and_never_stale() {
        let mut inst = doubler();
        let reads =
            |inst: &mut Instance<Doubler>| (inst.get_real(1).unwrap(), inst.get_real(2).unwrap());
        assert_eq!(reads(&mut inst), (0.0, 0.0));
        assert_eq!(reads(&mut inst), (0.0, 0.0));
        assert_eq!(inst.model.updates, 1, "four reads, one update");
        inst.set_real(0, 1.5).unwrap();
        assert_eq!(reads(&mut inst), (3.0, 3.0), "a set input is seen at once");
        assert_eq!(inst.model.updates, 2);
        inst.do_step(0.0, 1e-3).unwrap();
        inst.get_real(1).unwrap();
        assert_eq!(inst.model.updates, 3, "a step makes the outputs stale");
        let snapshot = inst.snapshot();
        inst.set_real(0, -1.0).unwrap();
        assert_eq!(inst.get_real(1).unwrap(), -2.0);
        inst.restore(&snapshot);
        assert_eq!(
            inst.get_real(1).unwrap(),
            3.0,
            "a restored state is seen at once"
        );
        let mut dv = [0.0];
        inst.directional_derivative(&[1], &[0], &[1.0], &mut dv)
            .unwrap();
        assert!(
            (dv[0] - 2.0).abs() < 1e-9,
            "derivative on updated copies: {}",
            dv[0]
        );
    }

    #[test]
    fn states_can_be_saved_and_restored_before_initialisation() {
        for call in [
            Call::GetFmuState,
            Call::SetFmuState,
            Call::SerializeFmuState,
        ] {
            assert_ne!(call.allowed() & INST, 0, "{call:?} in Instantiated");
        }
    }

    #[test]
    fn do_step_is_legal_only_after_initialisation() {
        let allowed = Call::DoStep.allowed();
        assert_eq!(allowed, Phase::StepComplete as u8);
        assert_eq!(Call::FreeInstance.allowed() & Phase::Fatal as u8, FATAL);
        assert_eq!(Call::Get.allowed() & Phase::Instantiated as u8, 0);
    }

    #[test]
    fn bounds_are_checked_with_a_message_naming_the_variable() {
        let e = check_bounds("motor.resistance", 4, -1.0, Some(0.0), None).unwrap_err();
        assert!(e.message.contains("motor.resistance"), "{}", e.message);
        assert!(e.message.contains("-1"), "{}", e.message);
        assert!(check_bounds("x", 0, 1.0, Some(0.0), Some(2.0)).is_ok());
    }
}

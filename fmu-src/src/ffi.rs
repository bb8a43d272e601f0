//! The C boundary: one generic function per FMI 2.0 call. [`crate::export_fmu!`] defines the
//! `#[no_mangle]` symbols that forward here. Every function checks its pointers, runs the body
//! under `catch_unwind` and turns failures into a logged status, so no panic reaches the host.

use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use fmi_sys::fmi2::*;

use crate::instance::{
    Call, CallResult, CoSimulationEvents, Failure, Instance, Interface, Logger, Snapshot,
};
use crate::model::FmuModel;

/// fmi2GetTypesPlatform.
pub fn types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// fmi2GetVersion.
pub fn version() -> *const c_char {
    c"2.0".as_ptr()
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Run `body` on the instance behind `c` after the state-machine check for `call`.
///
/// # Safety
/// `c` must be null or a pointer returned by [`instantiate`] for the same `M` and not freed.
pub(crate) unsafe fn with_instance<M: FmuModel>(
    c: fmi2Component,
    call: Call,
    function: &str,
    body: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status_fmi2Error;
    }
    let instance = c as *mut Instance<M>;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per the function contract `c` is a live instance, used by one thread at a time.
        let inst = unsafe { &mut *instance };
        inst.log_call(|| format!("{function} (t = {})", inst.time()));
        inst.check_phase(call, function)?;
        body(inst)
    }));
    // SAFETY: as above; the closure has returned, so no other borrow is alive.
    let inst = unsafe { &mut *instance };
    match outcome {
        Ok(Ok(())) => fmi2Status_fmi2OK,
        Ok(Err(failure)) => inst.fail(&failure),
        Err(payload) => inst.fail(&Failure {
            status: fmi2Status_fmi2Fatal,
            message: format!("{function}: internal error: {}", panic_message(&*payload)),
        }),
    }
}

/// A slice from a C array, refusing a null pointer with a non-zero length.
///
/// # Safety
/// A non-null `ptr` must point to `len` valid elements.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, len: usize, what: &str) -> CallResult<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(Failure::error(format!(
            "{what} is NULL but its length is {len}"
        )));
    }
    // SAFETY: non-null and, per the caller's contract, `len` elements long.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// A mutable slice from a C array (see [`slice`]).
///
/// # Safety
/// A non-null `ptr` must point to `len` writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    len: usize,
    what: &str,
) -> CallResult<&'a mut [T]> {
    if len == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(Failure::error(format!(
            "{what} is NULL but its length is {len}"
        )));
    }
    // SAFETY: non-null and, per the caller's contract, `len` writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// A non-null output pointer.
fn out<'a, T>(ptr: *mut T, what: &str) -> CallResult<&'a mut T> {
    // SAFETY: the master passes a valid pointer or NULL; NULL is refused.
    unsafe { ptr.as_mut() }.ok_or_else(|| Failure::error(format!("{what} is NULL")))
}

/// The interface `fmuType` asks for, if the model has it.
fn interface_of<M: FmuModel>(fmu_type: fmi2Type) -> Result<Interface, String> {
    let identifier = M::info().model_identifier;
    match fmu_type {
        t if t == fmi2Type_fmi2CoSimulation => Ok(Interface::CoSimulation),
        t if t == fmi2Type_fmi2ModelExchange && M::info().model_exchange => {
            Ok(Interface::ModelExchange)
        }
        t if t == fmi2Type_fmi2ModelExchange => Err(format!(
            "fmuType fmi2ModelExchange: {identifier} supports co-simulation only"
        )),
        t => Err(format!(
            "fmuType {t} is neither fmi2ModelExchange nor fmi2CoSimulation"
        )),
    }
}

/// fmi2Instantiate. `guid` gives this build's GUID; it renders the modelDescription the first
/// time, so it runs inside the panic guard like everything else.
///
/// # Safety
/// String arguments must be NULL or NUL-terminated; `functions` NULL or valid.
pub unsafe fn instantiate<M: FmuModel>(
    guid: fn() -> &'static str,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let identifier = M::info().model_identifier;
    // SAFETY: NULL or valid, per the contract.
    let Some(callbacks) = (unsafe { functions.as_ref() }).filter(|f| f.logger.is_some()) else {
        eprintln!(
            "{identifier}: fmi2Instantiate: no logger callback given; refusing to instantiate"
        );
        return std::ptr::null_mut();
    };
    let request = Request {
        function: "fmi2Instantiate",
        interface: interface_of::<M>(fmu_type),
        name: instance_name,
        token: guid,
        given_token: fmu_guid,
        logger: (Logger::V2(callbacks.logger), callbacks.componentEnvironment),
        logging_on: logging_on != 0,
        events: CoSimulationEvents::default(),
    };
    // SAFETY: the strings per the contract.
    unsafe { request.instantiate::<M>() }
}

/// What an fmiXInstantiate call asks for, checked by [`Request::instantiate`].
pub struct Request {
    /// The C function, for messages.
    pub function: &'static str,
    /// The interface asked for, or why the FMU cannot give it.
    pub interface: Result<Interface, String>,
    /// `instanceName`.
    pub name: *const c_char,
    /// This build's GUID or instantiation token (rendered on first use, inside the guard).
    pub token: fn() -> &'static str,
    /// The GUID or token the master read from the modelDescription.
    pub given_token: *const c_char,
    /// The master's logger and its environment.
    pub logger: (Logger, *mut std::ffi::c_void),
    /// `loggingOn`.
    pub logging_on: bool,
    /// How an FMI 3.0 co-simulation instance meets its events (the default for the rest).
    pub events: CoSimulationEvents,
}

impl Request {
    /// A new instance, or NULL with the reason logged (an empty name, an interface the FMU does
    /// not have, a token of another build); no panic escapes.
    ///
    /// # Safety
    /// `name` and `given_token` must be NULL or NUL-terminated.
    pub unsafe fn instantiate<M: FmuModel>(self) -> *mut std::ffi::c_void {
        let function = self.function;
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let name = if self.name.is_null() {
                CString::default()
            } else {
                // SAFETY: non-null and NUL-terminated per the contract.
                unsafe { CStr::from_ptr(self.name) }.to_owned()
            };
            let (logger, environment) = self.logger;
            let refuse = |message: String| {
                // SAFETY: logger and environment are the master's own.
                unsafe {
                    logger.send(
                        environment,
                        &name,
                        fmi2Status_fmi2Error,
                        "logStatusError",
                        &format!("{function}: {message}"),
                    )
                };
                std::ptr::null_mut()
            };
            if name.is_empty() {
                return refuse("instanceName is NULL or empty".into());
            }
            let interface = match self.interface {
                Ok(interface) => interface,
                Err(message) => return refuse(message),
            };
            let token = (self.token)();
            let given = if self.given_token.is_null() {
                String::from("NULL")
            } else {
                // SAFETY: non-null and NUL-terminated per the contract.
                unsafe { CStr::from_ptr(self.given_token) }
                    .to_string_lossy()
                    .into_owned()
            };
            if given != token {
                return refuse(format!(
                    "fmuGUID {given} does not match this FMU's GUID {token}: the modelDescription.xml \
                     and the binary come from different builds"
                ));
            }
            let mut instance =
                Instance::<M>::with_logger(interface, name, token, self.logger, self.logging_on);
            instance.use_events(self.events);
            Box::into_raw(Box::new(instance)) as *mut std::ffi::c_void
        }));
        outcome.unwrap_or_else(|payload| {
            eprintln!(
                "{}: {function}: internal error: {}",
                M::info().model_identifier,
                panic_message(&*payload)
            );
            std::ptr::null_mut()
        })
    }
}

/// fmi2FreeInstance.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`; it is invalid afterwards.
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: created by Box::into_raw in `instantiate` and not freed before.
    let instance = unsafe { Box::from_raw(c as *mut Instance<M>) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(instance)));
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// See [`with_instance`]; `categories` must hold `n` valid strings.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::SetDebugLogging, "fmi2SetDebugLogging", |inst| {
            let raw = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(raw.len());
            for &p in raw {
                if p.is_null() {
                    return Err(Failure::error("fmi2SetDebugLogging: a category is NULL"));
                }
                names.push(CStr::from_ptr(p));
            }
            inst.set_debug_logging(on != 0, &names)
        })
    }
}

/// fmi2SetupExperiment (the tolerance is not needed: the models integrate exactly).
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::SetupExperiment, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(start, (stop_defined != 0).then_some(stop))
        })
    }
}

/// The calls that take only the instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lifecycle {
    /// fmi2EnterInitializationMode
    EnterInitialization,
    /// fmi2ExitInitializationMode
    ExitInitialization,
    /// fmi2Terminate
    Terminate,
    /// fmi2Reset
    Reset,
}

impl Lifecycle {
    fn call(self) -> (Call, &'static str) {
        match self {
            Lifecycle::EnterInitialization => {
                (Call::EnterInitializationMode, "fmi2EnterInitializationMode")
            }
            Lifecycle::ExitInitialization => {
                (Call::ExitInitializationMode, "fmi2ExitInitializationMode")
            }
            Lifecycle::Terminate => (Call::Terminate, "fmi2Terminate"),
            Lifecycle::Reset => (Call::Reset, "fmi2Reset"),
        }
    }
}

/// fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn lifecycle<M: FmuModel>(c: fmi2Component, which: Lifecycle) -> fmi2Status {
    let (call, function) = which.call();
    unsafe {
        with_instance::<M>(c, call, function, |inst| {
            match which {
                Lifecycle::EnterInitialization => inst.enter_initialization(),
                Lifecycle::ExitInitialization => return inst.exit_initialization(),
                Lifecycle::Terminate => inst.terminate(),
                Lifecycle::Reset => inst.reset(),
            }
            Ok(())
        })
    }
}

/// fmi2GetReal / fmi2GetInteger / fmi2GetBoolean / fmi2GetString: one generic loop.
///
/// # Safety
/// See [`with_instance`]; `vr` and `value` must hold `nvr` elements.
pub unsafe fn get_values<M: FmuModel, T>(
    c: fmi2Component,
    function: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    get_one: impl Fn(&mut Instance<M>, u32) -> CallResult<T>,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::Get, function, |inst| {
            let refs = slice(vr, nvr, "vr")?;
            let values = slice_mut(value, nvr, "value")?;
            for (r, v) in refs.iter().zip(values) {
                *v = get_one(inst, *r)?;
            }
            Ok(())
        })
    }
}

/// fmi2SetReal / fmi2SetInteger / fmi2SetBoolean / fmi2SetString: one generic loop.
///
/// # Safety
/// See [`with_instance`]; `vr` and `value` must hold `nvr` elements.
pub unsafe fn set_values<M: FmuModel, T: Copy>(
    c: fmi2Component,
    function: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    set_one: impl Fn(&mut Instance<M>, u32, T) -> CallResult,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::Set, function, |inst| {
            let refs = slice(vr, nvr, "vr")?;
            let values = slice(value, nvr, "value")?;
            for (r, v) in refs.iter().zip(values) {
                set_one(inst, *r, *v)?;
            }
            Ok(())
        })
    }
}

/// fmi2GetString: no String variables exist, so any reference is refused with its reason.
pub fn get_string<M: FmuModel>(inst: &mut Instance<M>, vr: u32) -> CallResult<fmi2String> {
    inst.no_string(vr, "fmi2GetString")
        .map(|_| std::ptr::null())
}

/// fmi2SetString: see [`get_string`].
pub fn set_string<M: FmuModel>(inst: &mut Instance<M>, vr: u32, _: fmi2String) -> CallResult {
    inst.no_string(vr, "fmi2SetString")
}

/// fmi2GetFMUstate: a new snapshot, or the given one overwritten.
///
/// # Safety
/// See [`with_instance`]; `state` must be a valid pointer to NULL or to a snapshot of `M`.
pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::GetFmuState, "fmi2GetFMUstate", |inst| {
            let slot = out(state, "fmi2GetFMUstate: FMUstate")?;
            let snapshot = inst.snapshot();
            match (*slot as *mut Snapshot<M>).as_mut() {
                Some(existing) => *existing = snapshot,
                None => *slot = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate,
            }
            Ok(())
        })
    }
}

/// A snapshot behind an FMUstate handle.
///
/// # Safety
/// `state` must be NULL or a snapshot of `M` made by this FMU.
unsafe fn snapshot_ref<'a, M: FmuModel>(
    state: fmi2FMUstate,
    function: &str,
) -> CallResult<&'a Snapshot<M>> {
    unsafe { (state as *const Snapshot<M>).as_ref() }
        .ok_or_else(|| Failure::error(format!("{function}: FMUstate is NULL")))
}

/// fmi2SetFMUstate.
///
/// # Safety
/// See [`snapshot_ref`].
pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::SetFmuState, "fmi2SetFMUstate", |inst| {
            inst.restore(snapshot_ref::<M>(state, "fmi2SetFMUstate")?);
            Ok(())
        })
    }
}

/// fmi2FreeFMUstate.
///
/// # Safety
/// `state` must be a valid pointer to NULL or to a snapshot of `M`.
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::FreeFmuState, "fmi2FreeFMUstate", |_| {
            let Some(slot) = state.as_mut() else {
                return Ok(());
            };
            if !slot.is_null() {
                drop(Box::from_raw(*slot as *mut Snapshot<M>));
                *slot = std::ptr::null_mut();
            }
            Ok(())
        })
    }
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// See [`snapshot_ref`]; `size` must be valid or NULL.
pub unsafe fn serialized_size<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            Call::SerializeFmuState,
            "fmi2SerializedFMUstateSize",
            |inst| {
                let snapshot = snapshot_ref::<M>(state, "fmi2SerializedFMUstateSize")?;
                *out(size, "fmi2SerializedFMUstateSize: size")? = inst.serialize(snapshot).len();
                Ok(())
            },
        )
    }
}

/// fmi2SerializeFMUstate.
///
/// # Safety
/// See [`snapshot_ref`]; `buffer` must hold `size` bytes.
pub unsafe fn serialize<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buffer: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            Call::SerializeFmuState,
            "fmi2SerializeFMUstate",
            |inst| {
                let bytes = inst.serialize(snapshot_ref::<M>(state, "fmi2SerializeFMUstate")?);
                if bytes.len() != size {
                    return Err(Failure::error(format!(
                        "fmi2SerializeFMUstate: buffer size {size} is not the serialized size {}",
                        bytes.len()
                    )));
                }
                let target = slice_mut(buffer as *mut u8, size, "serializedState")?;
                target.copy_from_slice(&bytes);
                Ok(())
            },
        )
    }
}

/// fmi2DeSerializeFMUstate.
///
/// # Safety
/// `buffer` must hold `size` bytes; `state` as for [`get_fmu_state`].
pub unsafe fn deserialize<M: FmuModel>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            Call::DeserializeFmuState,
            "fmi2DeSerializeFMUstate",
            |inst| {
                let bytes = slice(buffer as *const u8, size, "serializedState")?;
                let snapshot = inst
                    .deserialize(bytes)
                    .map_err(|e| Failure::error(format!("fmi2DeSerializeFMUstate: {e}")))?;
                let slot = out(state, "fmi2DeSerializeFMUstate: FMUstate")?;
                match (*slot as *mut Snapshot<M>).as_mut() {
                    Some(existing) => *existing = snapshot,
                    None => *slot = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate,
                }
                Ok(())
            },
        )
    }
}

/// Calls for capabilities the modelDescription declares absent: a clear error, never a crash.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn unsupported<M: FmuModel>(
    c: fmi2Component,
    call: Call,
    function: &str,
    reason: &str,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, call, function, |_| {
            Err(Failure::error(format!("{function}: {reason}")))
        })
    }
}

/// fmi2EnterEventMode, fmi2EnterContinuousTimeMode: a change of Model Exchange phase.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn enter_mode<M: FmuModel>(c: fmi2Component, event_mode: bool) -> fmi2Status {
    let (call, function) = if event_mode {
        (Call::EnterEventMode, "fmi2EnterEventMode")
    } else {
        (Call::EnterContinuousTimeMode, "fmi2EnterContinuousTimeMode")
    };
    unsafe {
        with_instance::<M>(c, call, function, |inst| {
            if event_mode {
                inst.enter_event_mode()
            } else {
                inst.enter_continuous_time_mode()
            }
            Ok(())
        })
    }
}

/// fmi2NewDiscreteStates: the model's event, reported in `info`.
///
/// # Safety
/// See [`with_instance`]; `info` valid or NULL.
pub unsafe fn new_discrete_states<M: FmuModel>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            Call::NewDiscreteStates,
            "fmi2NewDiscreteStates",
            |inst| {
                let info = out(info, "fmi2NewDiscreteStates: eventInfo")?;
                let update = inst.new_discrete_states()?;
                *info = fmi2EventInfo {
                    valuesOfContinuousStatesChanged: update.states_changed as fmi2Boolean,
                    nextEventTimeDefined: update.next_event_time.is_some() as fmi2Boolean,
                    nextEventTime: update.next_event_time.unwrap_or(0.0),
                    ..fmi2EventInfo::default()
                };
                Ok(())
            },
        )
    }
}

/// fmi2CompletedIntegratorStep: an event at the step's end when an indicator was crossed unseen
/// (see [`Instance::completed_integrator_step`]); the models here never ask to terminate.
///
/// # Safety
/// See [`with_instance`]; the flags valid or NULL.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi2Component,
    enter_event_mode: *mut fmi2Boolean,
    terminate: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2CompletedIntegratorStep";
    unsafe {
        with_instance::<M>(c, Call::CompletedIntegratorStep, F, |inst| {
            let event = inst.completed_integrator_step();
            *out(
                enter_event_mode,
                "fmi2CompletedIntegratorStep: enterEventMode",
            )? = event as fmi2Boolean;
            *out(
                terminate,
                "fmi2CompletedIntegratorStep: terminateSimulation",
            )? = 0;
            Ok(())
        })
    }
}

/// fmi2SetTime.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn set_time<M: FmuModel>(c: fmi2Component, time: f64) -> fmi2Status {
    unsafe { with_instance::<M>(c, Call::SetTime, "fmi2SetTime", |inst| inst.set_time(time)) }
}

/// fmi2SetContinuousStates.
///
/// # Safety
/// See [`with_instance`]; `x` must hold `nx` elements.
pub unsafe fn set_continuous_states<M: FmuModel>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    const F: &str = "fmi2SetContinuousStates";
    unsafe {
        with_instance::<M>(c, Call::SetContinuousStates, F, |inst| {
            inst.set_continuous_states(slice(x, nx, "x")?)
        })
    }
}

/// fmi2GetDerivatives, fmi2GetEventIndicators, fmi2GetContinuousStates and
/// fmi2GetNominalsOfContinuousStates: a vector of `n` values filled by `read`.
///
/// # Safety
/// See [`with_instance`]; `values` must hold `n` elements.
pub unsafe fn get_vector<M: FmuModel>(
    c: fmi2Component,
    call: Call,
    function: &str,
    values: *mut fmi2Real,
    n: usize,
    read: impl FnOnce(&mut Instance<M>, &mut [f64]) -> CallResult,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, call, function, |inst| {
            read(inst, slice_mut(values, n, "the vector")?)
        })
    }
}

/// fmi2GetDirectionalDerivative.
///
/// # Safety
/// See [`with_instance`]; the arrays must hold the given numbers of elements.
pub unsafe fn directional_derivative<M: FmuModel>(
    c: fmi2Component,
    unknown: *const fmi2ValueReference,
    n_unknown: usize,
    known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            Call::GetDirectionalDerivative,
            "fmi2GetDirectionalDerivative",
            |inst| {
                let unknowns = slice(unknown, n_unknown, "vUnknown_ref")?;
                let knowns = slice(known, n_known, "vKnown_ref")?;
                let seed = slice(dv_known, n_known, "dvKnown")?;
                let result = slice_mut(dv_unknown, n_unknown, "dvUnknown")?;
                inst.directional_derivative(unknowns, knowns, seed, result)
            },
        )
    }
}

/// fmi2DoStep.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn do_step<M: FmuModel>(c: fmi2Component, current: f64, step: f64) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::DoStep, "fmi2DoStep", |inst| {
            inst.do_step(current, step)
        })
    }
}

/// fmi2GetRealStatus: only fmi2LastSuccessfulTime is defined for a synchronous slave.
///
/// # Safety
/// See [`with_instance`]; `value` valid or NULL.
pub unsafe fn get_real_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut f64,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::GetStatus, "fmi2GetRealStatus", |inst| {
            if kind != fmi2StatusKind_fmi2LastSuccessfulTime {
                return Err(Failure::error(format!(
                    "fmi2GetRealStatus: status kind {kind} has no Real value (use fmi2LastSuccessfulTime)"
                )));
            }
            *out(value, "fmi2GetRealStatus: value")? = inst.time();
            Ok(())
        })
    }
}

/// fmi2GetBooleanStatus: only fmi2Terminated is defined; these models never ask to stop.
///
/// # Safety
/// See [`with_instance`]; `value` valid or NULL.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Call::GetStatus, "fmi2GetBooleanStatus", |_| {
            if kind != fmi2StatusKind_fmi2Terminated {
                return Err(Failure::error(format!(
                    "fmi2GetBooleanStatus: status kind {kind} has no Boolean value (use fmi2Terminated)"
                )));
            }
            *out(value, "fmi2GetBooleanStatus: value")? = 0;
            Ok(())
        })
    }
}

/// Define the 44 FMI 2.0 functions of both interfaces for a model type, each checked at compile time against the standard header's `fmi2XxxTYPE`. Invoke
/// once, in the model's cdylib.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        mod fmi2_exports {
            use super::*;
            use std::ffi::c_char;
            use $crate::ffi as rt;
            use $crate::fmi2::*;
            use $crate::instance::Call;

            type M = $model;

            fn guid() -> &'static str {
                static GUID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
                GUID.get_or_init(|| $crate::xml::guid::<M>())
            }

            const NO_INTERPOLATION: &str =
                "canInterpolateInputs is false and maxOutputDerivativeOrder is 0";
            const SYNCHRONOUS: &str = "this FMU steps synchronously; there is no pending step";

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                rt::types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                rt::version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                unsafe { rt::set_debug_logging::<M>(c, on, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                fmu_type: fmi2Type,
                fmu_guid: fmi2String,
                _resource_location: fmi2String,
                functions: *const fmi2CallbackFunctions,
                _visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                unsafe {
                    rt::instantiate::<M>(guid, name, fmu_type, fmu_guid, functions, logging_on)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { rt::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                _tolerance_defined: fmi2Boolean,
                _tolerance: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { rt::setup_experiment::<M>(c, start, stop_defined, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { rt::lifecycle::<M>(c, rt::Lifecycle::EnterInitialization) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { rt::lifecycle::<M>(c, rt::Lifecycle::ExitInitialization) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { rt::lifecycle::<M>(c, rt::Lifecycle::Terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { rt::lifecycle::<M>(c, rt::Lifecycle::Reset) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    rt::get_values::<M, _>(c, "fmi2GetReal", vr, nvr, value, |i, r| i.get_real(r))
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe {
                    rt::get_values::<M, _>(c, "fmi2GetInteger", vr, nvr, value, |i, r| {
                        i.get_integer(r)
                    })
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    rt::get_values::<M, _>(c, "fmi2GetBoolean", vr, nvr, value, |i, r| {
                        i.get_boolean(r).map(fmi2Boolean::from)
                    })
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                unsafe {
                    rt::get_values::<M, _>(c, "fmi2GetString", vr, nvr, value, rt::get_string::<M>)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    rt::set_values::<M, _>(c, "fmi2SetReal", vr, nvr, value, |i, r, v| {
                        i.set_real(r, v)
                    })
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe {
                    rt::set_values::<M, _>(c, "fmi2SetInteger", vr, nvr, value, |i, r, v| {
                        i.set_integer(r, v)
                    })
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    rt::set_values::<M, _>(c, "fmi2SetBoolean", vr, nvr, value, |i, r, v| {
                        i.set_boolean(r, v != 0)
                    })
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                unsafe {
                    rt::set_values::<M, _>(c, "fmi2SetString", vr, nvr, value, rt::set_string::<M>)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { rt::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { rt::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { rt::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { rt::serialized_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                buffer: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { rt::serialize::<M>(c, s, buffer, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                buffer: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { rt::deserialize::<M>(c, buffer, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                unknown: *const fmi2ValueReference,
                n_unknown: usize,
                known: *const fmi2ValueReference,
                n_known: usize,
                dv_known: *const fmi2Real,
                dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    rt::directional_derivative::<M>(
                        c, unknown, n_unknown, known, n_known, dv_known, dv_unknown,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    rt::unsupported::<M>(
                        c,
                        Call::SetRealInputDerivatives,
                        "fmi2SetRealInputDerivatives",
                        NO_INTERPOLATION,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    rt::unsupported::<M>(
                        c,
                        Call::GetRealOutputDerivatives,
                        "fmi2GetRealOutputDerivatives",
                        NO_INTERPOLATION,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                current: fmi2Real,
                step: fmi2Real,
                _no_set_prior: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { rt::do_step::<M>(c, current, step) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { rt::unsupported::<M>(c, Call::CancelStep, "fmi2CancelStep", SYNCHRONOUS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                _kind: fmi2StatusKind,
                _value: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { rt::unsupported::<M>(c, Call::GetStatus, "fmi2GetStatus", SYNCHRONOUS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { rt::get_real_status::<M>(c, kind, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                _kind: fmi2StatusKind,
                _value: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe {
                    rt::unsupported::<M>(
                        c,
                        Call::GetStatus,
                        "fmi2GetIntegerStatus",
                        "no status kind has an Integer value",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { rt::get_boolean_status::<M>(c, kind, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                _kind: fmi2StatusKind,
                _value: *mut fmi2String,
            ) -> fmi2Status {
                unsafe {
                    rt::unsupported::<M>(c, Call::GetStatus, "fmi2GetStringStatus", SYNCHRONOUS)
                }
            }
            // The Model Exchange functions (a co-simulation instance never reaches their
            // phases, so the state machine refuses them there with its reason).
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                unsafe { rt::enter_mode::<M>(c, true) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                info: *mut fmi2EventInfo,
            ) -> fmi2Status {
                unsafe { rt::new_discrete_states::<M>(c, info) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                unsafe { rt::enter_mode::<M>(c, false) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                _no_set_fmu_state_prior: fmi2Boolean,
                enter_event_mode: *mut fmi2Boolean,
                terminate: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { rt::completed_integrator_step::<M>(c, enter_event_mode, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
                unsafe { rt::set_time::<M>(c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                x: *const fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { rt::set_continuous_states::<M>(c, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                derivatives: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetDerivatives,
                        "fmi2GetDerivatives",
                        derivatives,
                        nx,
                        |i, v| i.derivatives(v),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                indicators: *mut fmi2Real,
                ni: usize,
            ) -> fmi2Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetEventIndicators,
                        "fmi2GetEventIndicators",
                        indicators,
                        ni,
                        |i, v| i.event_indicators(v),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetContinuousStates,
                        "fmi2GetContinuousStates",
                        x,
                        nx,
                        |i, v| i.continuous_states(v),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                nominals: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetNominals,
                        "fmi2GetNominalsOfContinuousStates",
                        nominals,
                        nx,
                        |i, v| i.nominals(v),
                    )
                }
            }

            // Compile-time check of every signature against the standard header's typedefs.
            const _: [(); 44] = [
                {
                    let _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
                },
                {
                    let _: fmi2GetVersionTYPE = Some(fmi2GetVersion);
                },
                {
                    let _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
                },
                {
                    let _: fmi2InstantiateTYPE = Some(fmi2Instantiate);
                },
                {
                    let _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
                },
                {
                    let _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
                },
                {
                    let _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
                },
                {
                    let _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
                },
                {
                    let _: fmi2TerminateTYPE = Some(fmi2Terminate);
                },
                {
                    let _: fmi2ResetTYPE = Some(fmi2Reset);
                },
                {
                    let _: fmi2GetRealTYPE = Some(fmi2GetReal);
                },
                {
                    let _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);
                },
                {
                    let _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
                },
                {
                    let _: fmi2GetStringTYPE = Some(fmi2GetString);
                },
                {
                    let _: fmi2SetRealTYPE = Some(fmi2SetReal);
                },
                {
                    let _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);
                },
                {
                    let _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
                },
                {
                    let _: fmi2SetStringTYPE = Some(fmi2SetString);
                },
                {
                    let _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
                },
                {
                    let _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
                },
                {
                    let _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
                },
                {
                    let _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
                },
                {
                    let _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
                },
                {
                    let _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
                },
                {
                    let _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
                },
                {
                    let _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
                },
                {
                    let _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
                },
                {
                    let _: fmi2DoStepTYPE = Some(fmi2DoStep);
                },
                {
                    let _: fmi2CancelStepTYPE = Some(fmi2CancelStep);
                },
                {
                    let _: fmi2GetStatusTYPE = Some(fmi2GetStatus);
                },
                {
                    let _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
                },
                {
                    let _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
                },
                {
                    let _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
                },
                {
                    let _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
                },
                {
                    let _: fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
                },
                {
                    let _: fmi2NewDiscreteStatesTYPE = Some(fmi2NewDiscreteStates);
                },
                {
                    let _: fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
                },
                {
                    let _: fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
                },
                {
                    let _: fmi2SetTimeTYPE = Some(fmi2SetTime);
                },
                {
                    let _: fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
                },
                {
                    let _: fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
                },
                {
                    let _: fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
                },
                {
                    let _: fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
                },
                {
                    let _: fmi2GetNominalsOfContinuousStatesTYPE =
                        Some(fmi2GetNominalsOfContinuousStates);
                },
            ];
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Doubler, PANIC_ABOVE};

    fn callbacks() -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        }
    }

    fn doubler_guid() -> &'static str {
        static GUID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
        GUID.get_or_init(crate::xml::guid::<Doubler>)
    }

    #[test]
    fn a_panic_in_the_model_becomes_fmi2_fatal_and_the_instance_stays_freeable() {
        let guid_c = CString::new(doubler_guid()).unwrap();
        let cb = callbacks();
        let c = unsafe {
            instantiate::<Doubler>(
                doubler_guid,
                c"doubler".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid_c.as_ptr(),
                &cb,
                1,
            )
        };
        assert!(!c.is_null());
        unsafe {
            assert_eq!(
                lifecycle::<Doubler>(c, Lifecycle::EnterInitialization),
                fmi2Status_fmi2OK
            );
            assert_eq!(
                lifecycle::<Doubler>(c, Lifecycle::ExitInitialization),
                fmi2Status_fmi2OK
            );
            assert_eq!(do_step::<Doubler>(c, 0.0, 1e-3), fmi2Status_fmi2OK);
            let vr = [0u32];
            let one = [2.0 * PANIC_ABOVE];
            let set = set_values::<Doubler, f64>(
                c,
                "fmi2SetReal",
                vr.as_ptr(),
                1,
                one.as_ptr(),
                |i, r, v| i.set_real(r, v),
            );
            assert_eq!(set, fmi2Status_fmi2OK);
            assert_eq!(do_step::<Doubler>(c, 1e-3, 1e-3), fmi2Status_fmi2Fatal);
            assert_eq!(do_step::<Doubler>(c, 1e-3, 1e-3), fmi2Status_fmi2Error);
            assert_eq!(
                lifecycle::<Doubler>(c, Lifecycle::Reset),
                fmi2Status_fmi2Error
            );
            free_instance::<Doubler>(c);
        }
    }

    #[test]
    fn a_panic_while_rendering_the_guid_is_refused_not_an_abort() {
        let cb = callbacks();
        let c = unsafe {
            instantiate::<Doubler>(
                || panic!("the modelDescription cannot be rendered"),
                c"x".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                c"{a}".as_ptr(),
                &cb,
                1,
            )
        };
        assert!(c.is_null());
    }

    #[test]
    fn null_instances_and_wrong_guids_are_refused() {
        let cb = callbacks();
        let c = unsafe {
            instantiate::<Doubler>(
                || "{a}",
                c"x".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                c"{b}".as_ptr(),
                &cb,
                1,
            )
        };
        assert!(c.is_null());
        unsafe {
            assert_eq!(
                do_step::<Doubler>(std::ptr::null_mut(), 0.0, 1e-3),
                fmi2Status_fmi2Error
            );
            free_instance::<Doubler>(std::ptr::null_mut());
        }
    }
}

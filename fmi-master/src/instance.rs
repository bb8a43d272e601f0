//! One instance of a loaded FMU: initialisation, typed get and set by resolved value
//! reference, steps (a Model Exchange instance integrated by the master, `model_exchange`), and
//! saved or serialized states. Freed (and terminated if running) on drop.

use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

use fmi_sys::fmi2::*;

use crate::description::{BooleanRef, IntegerRef, Kind, RealRef, ScalarVariable, StringRef, Value};
use crate::error::{Error, Status};
use crate::fmu::{allocator, Fmu, GetStatus, StateApi};

mod model_exchange;

use model_exchange::Continuous;

/// The standard's names for the log categories of warnings and errors; the master enables
/// those an FMU declares (and no others: `logCalls` would format a message per call).
const STATUS_CATEGORIES: &[&str] = &[
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
];

/// Where an instance's log messages go: warnings to stderr, the last error kept for the
/// [`Error`] of the call that failed.
struct Sink {
    last_error: Mutex<Option<String>>,
}

unsafe extern "C" {
    /// src/logger.c: formats the printf-style message, then calls [`fmi_master_log`].
    fn fmi_master_logger(
        environment: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

/// Receives every formatted message (from src/logger.c). Never panics: it is called from C.
#[unsafe(no_mangle)]
extern "C" fn fmi_master_log(
    environment: *mut c_void,
    instance: *const c_char,
    status: fmi2Status,
    _category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: a NUL-terminated string from the FMU or from logger.c.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let message = text(message);
    // SAFETY: the environment is the Sink this master gave the instance, alive until it is freed.
    let sink = unsafe { (environment as *const Sink).as_ref() };
    match (Status::of(status), sink) {
        (None, _) if status == fmi2Status_fmi2Warning => {
            eprintln!("[warning] {}: {message}", text(instance))
        }
        (None, _) => {}
        (Some(_), Some(sink)) => {
            if let Ok(mut last) = sink.last_error.lock() {
                *last = Some(message);
            }
        }
        (Some(status), None) => eprintln!("[{status}] {}: {message}", text(instance)),
    }
}

/// A state saved by [`Instance::save_state`] or read by [`Instance::deserialize_state`]; it
/// belongs to that instance and is freed with it.
#[derive(Debug)]
pub struct SavedState {
    owner: fmi2Component,
    index: usize,
}

/// One co-simulation instance.
pub struct Instance<'a> {
    fmu: &'a Fmu,
    component: fmi2Component,
    name: String,
    /// Between fmi2ExitInitializationMode and a failure or fmi2Terminate: fmi2Terminate is due.
    running: bool,
    /// A call returned fmi2Fatal: nothing but fmi2FreeInstance may follow.
    fatal: std::cell::Cell<bool>,
    states: Vec<fmi2FMUstate>,
    /// For a Model Exchange instance: the master's integrator and what it keeps between steps.
    continuous: Option<Box<Continuous>>,
    /// Kept alive for the FMU, which may hold pointers to them until it is freed.
    _callbacks: Box<fmi2CallbackFunctions>,
    sink: Box<Sink>,
}

impl<'a> Instance<'a> {
    pub(crate) fn new(fmu: &'a Fmu, name: &str) -> Result<Self, Error> {
        Self::create(fmu, name, fmi2Type_fmi2CoSimulation)
    }

    /// An instance of `fmuType` `kind`.
    fn create(fmu: &'a Fmu, name: &str, kind: fmi2Type) -> Result<Self, Error> {
        let sink = Box::new(Sink {
            last_error: Mutex::new(None),
        });
        let (allocate, free) = allocator();
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(fmi_master_logger),
            allocateMemory: allocate,
            freeMemory: free,
            stepFinished: None,
            componentEnvironment: &*sink as *const Sink as *mut c_void,
        });
        let instance_name = CString::new(name).map_err(|_| Error::Instantiate {
            instance: name.to_string(),
            message: Some("the instance name has a NUL byte".into()),
        })?;
        let md = fmu.description();
        let guid = CString::new(md.guid.as_str()).map_err(|_| Error::Instantiate {
            instance: name.to_string(),
            message: Some("the GUID has a NUL byte".into()),
        })?;
        // SAFETY: NUL-terminated strings and callbacks that outlive the instance.
        let component = unsafe {
            (fmu.api.instantiate)(
                instance_name.as_ptr(),
                kind,
                guid.as_ptr(),
                fmu.resource_location.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        if component.is_null() {
            return Err(Error::Instantiate {
                instance: name.to_string(),
                message: sink.last_error.lock().ok().and_then(|mut m| m.take()),
            });
        }
        let instance = Self {
            fmu,
            component,
            name: name.to_string(),
            running: false,
            fatal: std::cell::Cell::new(false),
            states: Vec::new(),
            continuous: None,
            _callbacks: callbacks,
            sink,
        };
        instance.enable_status_logging()?;
        Ok(instance)
    }

    /// Turn on the FMU's warning and error categories, so failures come with their reasons.
    fn enable_status_logging(&self) -> Result<(), Error> {
        let declared = &self.fmu.description().log_categories;
        let names: Vec<CString> = STATUS_CATEGORIES
            .iter()
            .filter(|c| declared.iter().any(|d| d == *c))
            .map(|c| CString::new(*c).expect("category names have no NUL"))
            .collect();
        if names.is_empty() {
            return Ok(());
        }
        let pointers: Vec<fmi2String> = names.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: a live component and an array of NUL-terminated category names.
        self.call(
            "fmi2SetDebugLogging",
            || unsafe {
                (self.fmu.api.set_debug_logging)(
                    self.component,
                    1,
                    pointers.len(),
                    pointers.as_ptr(),
                )
            },
            String::new,
        )
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU it is an instance of.
    pub fn fmu(&self) -> &'a Fmu {
        self.fmu
    }

    /// Call the FMU (`ffi`, the function called `function`) unless an earlier call returned
    /// fmi2Fatal; `Ok` for fmi2OK and fmi2Warning, otherwise the error, with `context`
    /// (computed only then) and what the FMU logged.
    fn call(
        &self,
        function: &'static str,
        ffi: impl FnOnce() -> fmi2Status,
        context: impl FnOnce() -> String,
    ) -> Result<(), Error> {
        if self.fatal.get() {
            return Err(Error::AfterFatal {
                instance: self.name.clone(),
                function,
            });
        }
        match Status::of(ffi()) {
            None => Ok(()),
            Some(status) => Err(self.failed(function, status, context())),
        }
    }

    /// The error of a call that returned `status` (out of line: the calls only branch to it).
    #[cold]
    #[inline(never)]
    fn failed(&self, function: &'static str, status: Status, context: String) -> Error {
        if status == Status::Fatal {
            self.fatal.set(true);
        }
        Error::Call {
            instance: self.name.clone(),
            function,
            context,
            status,
            message: self.sink.last_error.lock().ok().and_then(|mut m| m.take()),
        }
    }

    /// fmi2SetupExperiment (no tolerance) from `start`, to `stop` if given.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        // SAFETY: a live component of this library.
        self.call(
            "fmi2SetupExperiment",
            || unsafe {
                (self.fmu.api.setup_experiment)(
                    self.component,
                    0,
                    0.0,
                    start,
                    stop.is_some() as fmi2Boolean,
                    stop.unwrap_or(0.0),
                )
            },
            || format!("start {start}"),
        )
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component of this library.
        self.call(
            "fmi2EnterInitializationMode",
            || unsafe { (self.fmu.api.enter_initialization_mode)(self.component) },
            String::new,
        )
    }

    /// fmi2ExitInitializationMode: the instance is then ready to step (a Model Exchange one
    /// after its first event, in Continuous-Time Mode).
    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component of this library.
        self.call(
            "fmi2ExitInitializationMode",
            || unsafe { (self.fmu.api.exit_initialization_mode)(self.component) },
            String::new,
        )?;
        self.running = true;
        if self.continuous.is_some() {
            self.start_continuous_time()?;
        }
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), Error> {
        self.running = false;
        // SAFETY: a live component of this library.
        self.call(
            "fmi2Terminate",
            || unsafe { (self.fmu.api.terminate)(self.component) },
            String::new,
        )
    }

    /// fmi2Reset: back to the state after instantiation.
    pub fn reset(&mut self) -> Result<(), Error> {
        self.running = false;
        // SAFETY: a live component of this library.
        self.call(
            "fmi2Reset",
            || unsafe { (self.fmu.api.reset)(self.component) },
            String::new,
        )
    }

    /// fmi2DoStep from `time` by `step`; a Model Exchange instance is integrated over the step
    /// instead, its inputs held, its events handled where they fall.
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), Error> {
        if self.continuous.is_some() {
            return self.integrate(time, step);
        }
        // SAFETY: a live component of this library.
        let outcome = self.call(
            "fmi2DoStep",
            || unsafe { (self.fmu.api.do_step)(self.component, time, step, 1) },
            || format!("t = {time}, step {step}"),
        );
        match outcome {
            Err(Error::Call {
                status: Status::Pending,
                instance,
                function,
                context,
                message,
            }) => {
                // Steps run synchronously here (canRunAsynchronuously is an option this master
                // never asks for): a pending step is cancelled and reported.
                let waiting = self.pending_status().unwrap_or_default();
                // SAFETY: a live component whose step is pending, as fmi2CancelStep requires.
                let _ = self.call(
                    "fmi2CancelStep",
                    || unsafe { (self.fmu.api.cancel_step)(self.component) },
                    String::new,
                );
                self.running = false;
                Err(Error::Call {
                    status: Status::Pending,
                    instance,
                    function,
                    context: format!("{context}; cancelled, the master runs steps synchronously"),
                    message: message.or((!waiting.is_empty()).then_some(waiting)),
                })
            }
            Err(e) => {
                self.running = false;
                Err(e)
            }
            Ok(()) => Ok(()),
        }
    }

    /// The name of the variable with value reference `vr`, for messages.
    fn name_of(&self, vr: u32) -> String {
        self.fmu
            .description()
            .variables
            .iter()
            .find(|v| v.value_reference == vr)
            .map_or_else(|| format!("value reference {vr}"), |v| v.name.clone())
    }

    /// One Real.
    pub fn get_real(&self, r: RealRef) -> Result<f64, Error> {
        let mut value = [0.0];
        self.get_reals(&[r], &mut value)?;
        Ok(value[0])
    }

    /// Several Reals in one call: `values[i]` gets `refs[i]`.
    pub fn get_reals(&self, refs: &[RealRef], values: &mut [f64]) -> Result<(), Error> {
        let n = refs.len().min(values.len());
        // SAFETY: RealRef is a transparent u32; both arrays hold `n` elements.
        self.call(
            "fmi2GetReal",
            || unsafe {
                (self.fmu.api.get_real)(
                    self.component,
                    refs.as_ptr() as *const u32,
                    n,
                    values.as_mut_ptr(),
                )
            },
            || self.names(refs.iter().map(|r| r.0)),
        )
    }

    /// Set one Real.
    pub fn set_real(&mut self, r: RealRef, value: f64) -> Result<(), Error> {
        self.set_reals(&[r], &[value])
    }

    /// Set several Reals in one call.
    pub fn set_reals(&mut self, refs: &[RealRef], values: &[f64]) -> Result<(), Error> {
        let n = refs.len().min(values.len());
        // SAFETY: RealRef is a transparent u32; both arrays hold `n` elements.
        self.call(
            "fmi2SetReal",
            || unsafe {
                (self.fmu.api.set_real)(
                    self.component,
                    refs.as_ptr() as *const u32,
                    n,
                    values.as_ptr(),
                )
            },
            || assignments(refs.iter().map(|r| self.name_of(r.0)), values),
        )
    }

    /// One Integer (or Enumeration).
    pub fn get_integer(&self, r: IntegerRef) -> Result<i32, Error> {
        let mut value = 0;
        // SAFETY: one value reference and one output slot.
        self.call(
            "fmi2GetInteger",
            || unsafe { (self.fmu.api.get_integer)(self.component, &r.0, 1, &mut value) },
            || self.name_of(r.0),
        )?;
        Ok(value)
    }

    /// Set one Integer (or Enumeration).
    pub fn set_integer(&mut self, r: IntegerRef, value: i32) -> Result<(), Error> {
        // SAFETY: one value reference and one value.
        self.call(
            "fmi2SetInteger",
            || unsafe { (self.fmu.api.set_integer)(self.component, &r.0, 1, &value) },
            || format!("{} = {value}", self.name_of(r.0)),
        )
    }

    /// One Boolean.
    pub fn get_boolean(&self, r: BooleanRef) -> Result<bool, Error> {
        let mut value: fmi2Boolean = 0;
        // SAFETY: one value reference and one output slot.
        self.call(
            "fmi2GetBoolean",
            || unsafe { (self.fmu.api.get_boolean)(self.component, &r.0, 1, &mut value) },
            || self.name_of(r.0),
        )?;
        Ok(value != 0)
    }

    /// Set one Boolean.
    pub fn set_boolean(&mut self, r: BooleanRef, value: bool) -> Result<(), Error> {
        let v = value as fmi2Boolean;
        // SAFETY: one value reference and one value.
        self.call(
            "fmi2SetBoolean",
            || unsafe { (self.fmu.api.set_boolean)(self.component, &r.0, 1, &v) },
            || format!("{} = {value}", self.name_of(r.0)),
        )
    }

    /// One String, as UTF-8 (bytes that are not are replaced).
    pub fn get_string(&self, r: StringRef) -> Result<String, Error> {
        let mut value: fmi2String = std::ptr::null();
        self.call(
            "fmi2GetString",
            // SAFETY: one value reference and one output slot.
            || unsafe { (self.fmu.api.get_string)(self.component, &r.0, 1, &mut value) },
            || self.name_of(r.0),
        )?;
        Ok(owned(value))
    }

    /// Set one String (a NUL byte in it is refused).
    pub fn set_string(&mut self, r: StringRef, value: &str) -> Result<(), Error> {
        let text = CString::new(value).map_err(|_| Error::BadText {
            name: self.name_of(r.0),
            value: value.to_string(),
        })?;
        let pointer = text.as_ptr();
        self.call(
            "fmi2SetString",
            // SAFETY: one value reference and one NUL-terminated string, alive for the call.
            || unsafe { (self.fmu.api.set_string)(self.component, &r.0, 1, &pointer) },
            || format!("{} = {value:?}", self.name_of(r.0)),
        )
    }

    /// One value of the fmi2Get*Status family: `get` of status kind `kind` (called `what`).
    fn status_of<T: Copy>(
        &self,
        function: &'static str,
        get: GetStatus<T>,
        kind: fmi2StatusKind,
        what: &'static str,
        mut value: T,
    ) -> Result<T, Error> {
        self.call(
            function,
            // SAFETY: a live component and one output slot of the kind's type.
            || unsafe { get(self.component, kind, &mut value) },
            || what.into(),
        )?;
        Ok(value)
    }

    /// fmi2GetStatus(fmi2DoStepStatus): how the last (asynchronous) step stands.
    pub fn do_step_status(&self) -> Result<Option<Status>, Error> {
        let api = &self.fmu.api;
        let status = self.status_of(
            "fmi2GetStatus",
            api.get_status,
            fmi2StatusKind_fmi2DoStepStatus,
            "fmi2DoStepStatus",
            fmi2Status_fmi2OK,
        )?;
        Ok(Status::of(status))
    }

    /// fmi2GetStringStatus(fmi2PendingStatus): what a pending step waits for.
    pub fn pending_status(&self) -> Result<String, Error> {
        let api = &self.fmu.api;
        let text = self.status_of(
            "fmi2GetStringStatus",
            api.get_string_status,
            fmi2StatusKind_fmi2PendingStatus,
            "fmi2PendingStatus",
            std::ptr::null(),
        )?;
        Ok(owned(text))
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime): where the FMU's last step ended, after a
    /// step it discarded.
    pub fn last_successful_time(&self) -> Result<f64, Error> {
        if let Some(c) = &self.continuous {
            return Ok(c.time());
        }
        let api = &self.fmu.api;
        self.status_of(
            "fmi2GetRealStatus",
            api.get_real_status,
            fmi2StatusKind_fmi2LastSuccessfulTime,
            "fmi2LastSuccessfulTime",
            0.0,
        )
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): whether the FMU ended the simulation (a step it
    /// discarded because it has nothing left to compute, not because the step failed).
    pub fn terminated(&self) -> Result<bool, Error> {
        if let Some(c) = &self.continuous {
            return Ok(c.ended());
        }
        let api = &self.fmu.api;
        let value = self.status_of(
            "fmi2GetBooleanStatus",
            api.get_boolean_status,
            fmi2StatusKind_fmi2Terminated,
            "fmi2Terminated",
            0,
        )?;
        Ok(value != 0)
    }

    /// fmi2GetIntegerStatus of status kind `kind` (as the header numbers it): no kind of FMI
    /// 2.0 is an Integer, so an FMU answers fmi2Discard; here to complete the family.
    pub fn integer_status(&self, kind: fmi2StatusKind) -> Result<i32, Error> {
        let api = &self.fmu.api;
        self.status_of(
            "fmi2GetIntegerStatus",
            api.get_integer_status,
            kind,
            "an Integer status",
            0,
        )
    }

    /// Set `variable` to `value` through the setter of its type (a mismatch is refused).
    pub fn set_value(&mut self, variable: &ScalarVariable, value: Value) -> Result<(), Error> {
        let md = self.fmu.description();
        match value {
            Value::Real(v) => self.set_real(md.real(&variable.name)?, v),
            Value::Integer(v) => self.set_integer(md.integer(&variable.name)?, v),
            Value::Boolean(v) => self.set_boolean(md.boolean(&variable.name)?, v),
            Value::String(v) => self.set_string(md.string(&variable.name)?, &v),
        }
    }

    /// Set the variable called `name` to `number`, converted to its type.
    pub fn set_number(&mut self, name: &str, number: f64) -> Result<(), Error> {
        let variable = self.fmu.description().variable(name)?;
        self.set_value(variable, variable.value_of(number)?)
    }

    /// Read `variable` as a value of its type.
    pub fn get_value(&self, variable: &ScalarVariable) -> Result<Value, Error> {
        let md = self.fmu.description();
        Ok(match variable.kind {
            Kind::Real => Value::Real(self.get_real(md.real(&variable.name)?)?),
            Kind::Boolean => Value::Boolean(self.get_boolean(md.boolean(&variable.name)?)?),
            Kind::String => Value::String(self.get_string(md.string(&variable.name)?)?),
            Kind::Integer | Kind::Enumeration => {
                Value::Integer(self.get_integer(md.integer(&variable.name)?)?)
            }
        })
    }

    fn names(&self, refs: impl Iterator<Item = u32>) -> String {
        refs.map(|vr| self.name_of(vr))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn state_api(&self) -> Result<&'a StateApi, Error> {
        self.fmu.api.states.as_ref().ok_or_else(|| Error::Call {
            instance: self.name.clone(),
            function: "fmi2GetFMUstate",
            context: "the FMU does not declare canGetAndSetFMUstate".into(),
            status: Status::Error,
            message: None,
        })
    }

    fn state(&self, saved: &SavedState) -> Result<fmi2FMUstate, Error> {
        if saved.owner != self.component {
            return Err(Error::ForeignState {
                instance: self.name.clone(),
            });
        }
        Ok(self.states[saved.index])
    }

    /// fmi2GetFMUstate into a new saved state.
    pub fn save_state(&mut self) -> Result<SavedState, Error> {
        let api = self.state_api()?;
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live component and a slot for the new state.
        self.call(
            "fmi2GetFMUstate",
            || unsafe { (api.get)(self.component, &mut state) },
            String::new,
        )?;
        Ok(self.keep(state))
    }

    /// fmi2GetFMUstate over an existing saved state.
    pub fn update_state(&mut self, saved: &SavedState) -> Result<(), Error> {
        let api = self.state_api()?;
        let mut state = self.state(saved)?;
        // SAFETY: a state this instance made, overwritten in place.
        let outcome = self.call(
            "fmi2GetFMUstate",
            || unsafe { (api.get)(self.component, &mut state) },
            String::new,
        );
        self.states[saved.index] = state;
        outcome
    }

    /// fmi2SetFMUstate: the instance continues from `saved`.
    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), Error> {
        let api = self.state_api()?;
        let state = self.state(saved)?;
        // SAFETY: a state this instance made.
        self.call(
            "fmi2SetFMUstate",
            || unsafe { (api.set)(self.component, state) },
            String::new,
        )?;
        if let Some(c) = &mut self.continuous {
            c.restored();
        }
        Ok(())
    }

    /// fmi2SerializedFMUstateSize and fmi2SerializeFMUstate: the state as bytes.
    pub fn serialize_state(&self, saved: &SavedState) -> Result<Vec<u8>, Error> {
        let api = self.state_api()?;
        let state = self.state(saved)?;
        let mut size = 0usize;
        // SAFETY: a state this instance made and a slot for its size.
        self.call(
            "fmi2SerializedFMUstateSize",
            || unsafe { (api.size)(self.component, state, &mut size) },
            String::new,
        )?;
        let mut bytes = vec![0u8; size];
        // SAFETY: a buffer of exactly the size the FMU asked for.
        self.call(
            "fmi2SerializeFMUstate",
            || unsafe {
                (api.serialize)(
                    self.component,
                    state,
                    bytes.as_mut_ptr() as *mut fmi2Byte,
                    size,
                )
            },
            String::new,
        )?;
        Ok(bytes)
    }

    /// fmi2DeSerializeFMUstate: a saved state from bytes (see [`Instance::restore_state`]).
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, Error> {
        let api = self.state_api()?;
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` holds `len` bytes; a slot for the new state.
        self.call(
            "fmi2DeSerializeFMUstate",
            || unsafe {
                (api.deserialize)(
                    self.component,
                    bytes.as_ptr() as *const fmi2Byte,
                    bytes.len(),
                    &mut state,
                )
            },
            || format!("{} bytes", bytes.len()),
        )?;
        Ok(self.keep(state))
    }

    fn keep(&mut self, state: fmi2FMUstate) -> SavedState {
        self.states.push(state);
        SavedState {
            owner: self.component,
            index: self.states.len() - 1,
        }
    }
}

/// A copy of a string the FMU owns (until its next call), empty for NULL, its bytes that are
/// not UTF-8 replaced.
fn owned(text: fmi2String) -> String {
    if text.is_null() {
        return String::new();
    }
    // SAFETY: a NUL-terminated string from the FMU, read before any further call.
    unsafe { CStr::from_ptr(text) }
        .to_string_lossy()
        .into_owned()
}

/// `a = 1, b = 2` for a message.
fn assignments(names: impl Iterator<Item = String>, values: &[f64]) -> String {
    names
        .zip(values)
        .map(|(n, v)| format!("{n} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: the component is live until fmi2FreeInstance, called once, last.
        unsafe {
            // After fmi2Fatal only fmi2FreeInstance is called.
            if self.running && !self.fatal.get() {
                (self.fmu.api.terminate)(self.component);
            }
            if let (Some(api), false) = (&self.fmu.api.states, self.fatal.get()) {
                for state in &mut self.states {
                    (api.free)(self.component, state);
                }
            }
            (self.fmu.api.free_instance)(self.component);
        }
    }
}

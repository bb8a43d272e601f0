//! One co-simulation instance of a loaded FMU: initialisation, typed get and set by resolved
//! value reference, steps, and saved or serialized states. Freed (and terminated if running)
//! on drop.

use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

use fmi_sys::fmi2::*;

use crate::description::{BooleanRef, IntegerRef, RealRef, ScalarVariable, Value};
use crate::error::{Error, Status};
use crate::fmu::{allocator, Fmu, StateApi};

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
    states: Vec<fmi2FMUstate>,
    /// Kept alive for the FMU, which may hold pointers to them until it is freed.
    _callbacks: Box<fmi2CallbackFunctions>,
    sink: Box<Sink>,
}

impl<'a> Instance<'a> {
    pub(crate) fn new(fmu: &'a Fmu, name: &str) -> Result<Self, Error> {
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
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                c"".as_ptr(),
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
            states: Vec::new(),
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
        let status = unsafe {
            (self.fmu.api.set_debug_logging)(self.component, 1, pointers.len(), pointers.as_ptr())
        };
        self.check(status, "fmi2SetDebugLogging", String::new)
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU it is an instance of.
    pub fn fmu(&self) -> &'a Fmu {
        self.fmu
    }

    /// `Ok` for fmi2OK and fmi2Warning; otherwise the error, with `context` (computed only
    /// then) and what the FMU logged.
    fn check(
        &self,
        status: fmi2Status,
        function: &'static str,
        context: impl FnOnce() -> String,
    ) -> Result<(), Error> {
        match Status::of(status) {
            None => Ok(()),
            Some(status) => Err(Error::Call {
                instance: self.name.clone(),
                function,
                context: context(),
                status,
                message: self.sink.last_error.lock().ok().and_then(|mut m| m.take()),
            }),
        }
    }

    /// fmi2SetupExperiment (no tolerance) from `start`, to `stop` if given.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        // SAFETY: a live component of this library.
        let status = unsafe {
            (self.fmu.api.setup_experiment)(
                self.component,
                0,
                0.0,
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        };
        self.check(status, "fmi2SetupExperiment", || format!("start {start}"))
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component of this library.
        let status = unsafe { (self.fmu.api.enter_initialization_mode)(self.component) };
        self.check(status, "fmi2EnterInitializationMode", String::new)
    }

    /// fmi2ExitInitializationMode: the instance is then ready to step.
    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component of this library.
        let status = unsafe { (self.fmu.api.exit_initialization_mode)(self.component) };
        self.check(status, "fmi2ExitInitializationMode", String::new)?;
        self.running = true;
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), Error> {
        self.running = false;
        // SAFETY: a live component of this library.
        let status = unsafe { (self.fmu.api.terminate)(self.component) };
        self.check(status, "fmi2Terminate", String::new)
    }

    /// fmi2Reset: back to the state after instantiation.
    pub fn reset(&mut self) -> Result<(), Error> {
        self.running = false;
        // SAFETY: a live component of this library.
        let status = unsafe { (self.fmu.api.reset)(self.component) };
        self.check(status, "fmi2Reset", String::new)
    }

    /// fmi2DoStep from `time` by `step`.
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), Error> {
        // SAFETY: a live component of this library.
        let status = unsafe { (self.fmu.api.do_step)(self.component, time, step, 1) };
        if status > fmi2Status_fmi2Warning {
            self.running = false;
        }
        self.check(status, "fmi2DoStep", || format!("t = {time}, step {step}"))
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
        let status = unsafe {
            (self.fmu.api.get_real)(
                self.component,
                refs.as_ptr() as *const u32,
                n,
                values.as_mut_ptr(),
            )
        };
        self.check(status, "fmi2GetReal", || {
            self.names(refs.iter().map(|r| r.0))
        })
    }

    /// Set one Real.
    pub fn set_real(&mut self, r: RealRef, value: f64) -> Result<(), Error> {
        self.set_reals(&[r], &[value])
    }

    /// Set several Reals in one call.
    pub fn set_reals(&mut self, refs: &[RealRef], values: &[f64]) -> Result<(), Error> {
        let n = refs.len().min(values.len());
        // SAFETY: RealRef is a transparent u32; both arrays hold `n` elements.
        let status = unsafe {
            (self.fmu.api.set_real)(
                self.component,
                refs.as_ptr() as *const u32,
                n,
                values.as_ptr(),
            )
        };
        self.check(status, "fmi2SetReal", || {
            assignments(refs.iter().map(|r| self.name_of(r.0)), values)
        })
    }

    /// One Integer (or Enumeration).
    pub fn get_integer(&self, r: IntegerRef) -> Result<i32, Error> {
        let mut value = 0;
        // SAFETY: one value reference and one output slot.
        let status = unsafe { (self.fmu.api.get_integer)(self.component, &r.0, 1, &mut value) };
        self.check(status, "fmi2GetInteger", || self.name_of(r.0))?;
        Ok(value)
    }

    /// Set one Integer (or Enumeration).
    pub fn set_integer(&mut self, r: IntegerRef, value: i32) -> Result<(), Error> {
        // SAFETY: one value reference and one value.
        let status = unsafe { (self.fmu.api.set_integer)(self.component, &r.0, 1, &value) };
        self.check(status, "fmi2SetInteger", || {
            format!("{} = {value}", self.name_of(r.0))
        })
    }

    /// One Boolean.
    pub fn get_boolean(&self, r: BooleanRef) -> Result<bool, Error> {
        let mut value: fmi2Boolean = 0;
        // SAFETY: one value reference and one output slot.
        let status = unsafe { (self.fmu.api.get_boolean)(self.component, &r.0, 1, &mut value) };
        self.check(status, "fmi2GetBoolean", || self.name_of(r.0))?;
        Ok(value != 0)
    }

    /// Set one Boolean.
    pub fn set_boolean(&mut self, r: BooleanRef, value: bool) -> Result<(), Error> {
        let v = value as fmi2Boolean;
        // SAFETY: one value reference and one value.
        let status = unsafe { (self.fmu.api.set_boolean)(self.component, &r.0, 1, &v) };
        self.check(status, "fmi2SetBoolean", || {
            format!("{} = {value}", self.name_of(r.0))
        })
    }

    /// Set `variable` to `value` through the setter of its type (a mismatch is refused).
    pub fn set_value(&mut self, variable: &ScalarVariable, value: Value) -> Result<(), Error> {
        let md = self.fmu.description();
        match value {
            Value::Real(v) => self.set_real(md.real(&variable.name)?, v),
            Value::Integer(v) => self.set_integer(md.integer(&variable.name)?, v),
            Value::Boolean(v) => self.set_boolean(md.boolean(&variable.name)?, v),
        }
    }

    /// Set the variable called `name` to `number`, converted to its type.
    pub fn set_number(&mut self, name: &str, number: f64) -> Result<(), Error> {
        let variable = self.fmu.description().variable(name)?;
        self.set_value(variable, variable.value_of(number)?)
    }

    /// Read `variable` as a value of its type (String variables are refused).
    pub fn get_value(&self, variable: &ScalarVariable) -> Result<Value, Error> {
        let md = self.fmu.description();
        Ok(match variable.kind {
            crate::Kind::Real => Value::Real(self.get_real(md.real(&variable.name)?)?),
            crate::Kind::Boolean => Value::Boolean(self.get_boolean(md.boolean(&variable.name)?)?),
            _ => Value::Integer(self.get_integer(md.integer(&variable.name)?)?),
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
        let status = unsafe { (api.get)(self.component, &mut state) };
        self.check(status, "fmi2GetFMUstate", String::new)?;
        Ok(self.keep(state))
    }

    /// fmi2GetFMUstate over an existing saved state.
    pub fn update_state(&mut self, saved: &SavedState) -> Result<(), Error> {
        let api = self.state_api()?;
        let mut state = self.state(saved)?;
        // SAFETY: a state this instance made, overwritten in place.
        let status = unsafe { (api.get)(self.component, &mut state) };
        self.states[saved.index] = state;
        self.check(status, "fmi2GetFMUstate", String::new)
    }

    /// fmi2SetFMUstate: the instance continues from `saved`.
    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), Error> {
        let api = self.state_api()?;
        let state = self.state(saved)?;
        // SAFETY: a state this instance made.
        let status = unsafe { (api.set)(self.component, state) };
        self.check(status, "fmi2SetFMUstate", String::new)
    }

    /// fmi2SerializedFMUstateSize and fmi2SerializeFMUstate: the state as bytes.
    pub fn serialize_state(&self, saved: &SavedState) -> Result<Vec<u8>, Error> {
        let api = self.state_api()?;
        let state = self.state(saved)?;
        let mut size = 0usize;
        // SAFETY: a state this instance made and a slot for its size.
        let status = unsafe { (api.size)(self.component, state, &mut size) };
        self.check(status, "fmi2SerializedFMUstateSize", String::new)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: a buffer of exactly the size the FMU asked for.
        let status = unsafe {
            (api.serialize)(
                self.component,
                state,
                bytes.as_mut_ptr() as *mut fmi2Byte,
                size,
            )
        };
        self.check(status, "fmi2SerializeFMUstate", String::new)?;
        Ok(bytes)
    }

    /// fmi2DeSerializeFMUstate: a saved state from bytes (see [`Instance::restore_state`]).
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, Error> {
        let api = self.state_api()?;
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` holds `len` bytes; a slot for the new state.
        let status = unsafe {
            (api.deserialize)(
                self.component,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut state,
            )
        };
        self.check(status, "fmi2DeSerializeFMUstate", || {
            format!("{} bytes", bytes.len())
        })?;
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
            if self.running {
                (self.fmu.api.terminate)(self.component);
            }
            if let Some(api) = &self.fmu.api.states {
                for state in &mut self.states {
                    (api.free)(self.component, state);
                }
            }
            (self.fmu.api.free_instance)(self.component);
        }
    }
}

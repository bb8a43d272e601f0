//! One instance of a loaded FMU: initialisation, typed get and set by resolved value
//! reference, steps (a Model Exchange instance integrated by the master, `model_exchange`), and
//! saved or serialized states. Freed (and terminated if running) on drop.

use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

use fmi_sys::fmi2::*;
use fmi_sys::fmi3::{fmi3Status, fmi3String};
use fmu_src::FmiVersion;

use crate::description::{BooleanRef, IntegerRef, Kind, RealRef, ScalarVariable, StringRef, Value};
use crate::error::{Error, Status};
use crate::fmi2::GetStatus;
use crate::fmu::{allocator, Fmu, Functions, StateApi};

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
    /// The instance's name, for FMI 3.0's messages (which do not carry it).
    name: CString,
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

/// FMI 3.0's log callback: the message, already formatted, to [`fmi_master_log`].
unsafe extern "C" fn fmi_master_log3(
    environment: *mut c_void,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the environment is the Sink this master gave the instance, alive until it is freed.
    let name = unsafe { (environment as *const Sink).as_ref() }
        .map_or(std::ptr::null(), |sink| sink.name.as_ptr());
    fmi_master_log(environment, name, status, category, message);
}

/// Where an FMI 3.0 co-simulation step ended: `lastSuccessfulTime` and `terminateSimulation`
/// of the last fmi3DoStep (FMI 2.0 has status functions for them instead).
#[derive(Clone, Copy, Debug, Default)]
struct StepEnd {
    time: f64,
    terminated: bool,
}

/// The FMI 2.0 callbacks of an instance whose log goes to the [`Sink`] at `environment`.
fn callbacks2(environment: *mut c_void) -> fmi2CallbackFunctions {
    let (allocate, free) = allocator();
    fmi2CallbackFunctions {
        logger: Some(fmi_master_logger),
        allocateMemory: allocate,
        freeMemory: free,
        stepFinished: None,
        componentEnvironment: environment,
    }
}

/// fmi2Instantiate of `kind` with the instance name, GUID and resource location `strings` and
/// `callbacks` (which the caller keeps alive as long as the instance).
fn instantiate2(
    api: &crate::fmi2::Functions,
    [name, guid, resources]: [*const c_char; 3],
    kind: fmi2Type,
    callbacks: &fmi2CallbackFunctions,
) -> fmi2Component {
    // SAFETY: NUL-terminated strings and callbacks that outlive the instance.
    unsafe { (api.instantiate)(name, kind, guid, resources, callbacks, 0, 0) }
}

/// fmi3InstantiateModelExchange or fmi3InstantiateCoSimulation (no intermediate variables, no
/// event mode, no early return: the master steps synchronously to each communication point)
/// with the instance name, token and resource path `strings`, its log to the [`Sink`] at
/// `environment`; NULL when the FMU lacks the interface.
fn instantiate3(
    api: &crate::fmi3::Functions,
    [name, token, resources]: [*const c_char; 3],
    model_exchange: bool,
    environment: *mut c_void,
) -> fmi2Component {
    let logger = Some(fmi_master_log3 as _);
    match (&api.model_exchange, &api.co_simulation, model_exchange) {
        // SAFETY: NUL-terminated strings and an environment that outlive the instance.
        (Some(me), _, true) => unsafe {
            (me.instantiate)(name, token, resources, false, false, environment, logger)
        },
        // SAFETY: as above.
        (_, Some(cs), false) => unsafe {
            let no_intermediate_variables = std::ptr::null();
            (cs.instantiate)(
                name,
                token,
                resources,
                false,
                false,
                false,
                false,
                no_intermediate_variables,
                0,
                environment,
                logger,
                None,
            )
        },
        _ => std::ptr::null_mut(),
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
    /// `fmi2SetupExperiment`'s start and stop time, which FMI 3.0 takes at
    /// fmi3EnterInitializationMode.
    experiment: (f64, Option<f64>),
    /// FMI 3.0: where the last step ended.
    step_end: std::cell::Cell<StepEnd>,
    /// Kept alive for an FMI 2.0 FMU, which may hold pointers to them until it is freed.
    _callbacks: Option<Box<fmi2CallbackFunctions>>,
    sink: Box<Sink>,
}

impl<'a> Instance<'a> {
    pub(crate) fn new(fmu: &'a Fmu, name: &str) -> Result<Self, Error> {
        Self::create(fmu, name, fmi2Type_fmi2CoSimulation)
    }

    /// An instance of `fmuType` `kind`.
    fn create(fmu: &'a Fmu, name: &str, kind: fmi2Type) -> Result<Self, Error> {
        let md = fmu.description();
        let model_exchange = kind == fmi2Type_fmi2ModelExchange;
        let function = match (md.version, model_exchange) {
            (FmiVersion::V2, _) => "fmi2Instantiate",
            (FmiVersion::V3, true) => "fmi3InstantiateModelExchange",
            (FmiVersion::V3, false) => "fmi3InstantiateCoSimulation",
        };
        let refused = |message: &str| Error::Instantiate {
            instance: name.to_string(),
            function,
            message: Some(message.into()),
        };
        if !model_exchange && !md.co_simulation {
            return Err(refused(
                "the FMU has no <CoSimulation>: instantiate its Model Exchange interface",
            ));
        }
        let instance_name =
            CString::new(name).map_err(|_| refused("the instance name has a NUL byte"))?;
        let guid = CString::new(md.guid.as_str())
            .map_err(|_| refused("the GUID or instantiation token has a NUL byte"))?;
        let sink = Box::new(Sink {
            last_error: Mutex::new(None),
            name: instance_name.clone(),
        });
        let environment = &*sink as *const Sink as *mut c_void;
        let strings = [&instance_name, &guid, &fmu.resource_location].map(|c| c.as_ptr());
        let mut callbacks = None;
        let component = match &fmu.api.functions {
            Functions::V2(api) => {
                let boxed = callbacks.insert(Box::new(callbacks2(environment)));
                instantiate2(api, strings, kind, boxed)
            }
            Functions::V3(api) => instantiate3(api, strings, model_exchange, environment),
        };
        if component.is_null() {
            return Err(Error::Instantiate {
                instance: name.to_string(),
                function,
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
            experiment: (0.0, None),
            step_end: Default::default(),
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
        let (c, n, categories) = (self.component, pointers.len(), pointers.as_ptr());
        // SAFETY: a live component and an array of NUL-terminated category names.
        self.call(
            "fmi2SetDebugLogging",
            || match &self.fmu.api.functions {
                Functions::V2(api) => unsafe { (api.set_debug_logging)(c, 1, n, categories) },
                Functions::V3(api) => unsafe { (api.set_debug_logging)(c, true, n, categories) },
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

    /// The FMI version of its FMU.
    pub fn version(&self) -> FmiVersion {
        self.fmu.description().version
    }

    /// Call the FMU (`ffi`, the function FMI 2.0 calls `function`, reported by its name in the
    /// FMU's version) unless an earlier call returned fmi2Fatal; `Ok` for fmi2OK and
    /// fmi2Warning, otherwise the error, with `context` (computed only then) and what the FMU
    /// logged.
    fn call(
        &self,
        function: &'static str,
        ffi: impl FnOnce() -> fmi2Status,
        context: impl FnOnce() -> String,
    ) -> Result<(), Error> {
        if self.fatal.get() {
            return Err(Error::AfterFatal {
                instance: self.name.clone(),
                function: self.version().named(function),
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
            function: self.version().named(function),
            context,
            status,
            message: self.sink.last_error.lock().ok().and_then(|mut m| m.take()),
        }
    }

    /// fmi2SetupExperiment (no tolerance) from `start`, to `stop` if given; an FMI 3.0 FMU is
    /// given them at [`Instance::enter_initialization_mode`].
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        self.experiment = (start, stop);
        let Functions::V2(api) = &self.fmu.api.functions else {
            return Ok(());
        };
        // SAFETY: a live component of this library.
        self.call(
            "fmi2SetupExperiment",
            || unsafe {
                (api.setup_experiment)(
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

    /// fmi2EnterInitializationMode (fmi3EnterInitializationMode with the experiment's start and
    /// stop time, no tolerance).
    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        let (c, (start, stop)) = (self.component, self.experiment);
        self.call(
            "fmi2EnterInitializationMode",
            || match &self.fmu.api.functions {
                // SAFETY: a live component of this library.
                Functions::V2(api) => unsafe { (api.enter_initialization_mode)(c) },
                // SAFETY: as above.
                Functions::V3(api) => unsafe {
                    (api.enter_initialization_mode)(
                        c,
                        false,
                        0.0,
                        start,
                        stop.is_some(),
                        stop.unwrap_or(0.0),
                    )
                },
            },
            || format!("start {start}"),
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
        let api = match &self.fmu.api.functions {
            Functions::V2(api) => api
                .co_simulation
                .as_ref()
                .expect("a co-simulation instance"),
            Functions::V3(_) => return self.do_step3(time, step),
        };
        // SAFETY: a live component of this library.
        let outcome = self.call(
            "fmi2DoStep",
            || unsafe { (api.do_step)(self.component, time, step, 1) },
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
                    || unsafe { (api.cancel_step)(self.component) },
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

    /// fmi3DoStep from `time` by `step`, where the step ended kept for
    /// [`Instance::last_successful_time`] and [`Instance::terminated`]; an FMU that ends the
    /// simulation is reported as a discarded step.
    fn do_step3(&mut self, time: f64, step: f64) -> Result<(), Error> {
        let Functions::V3(crate::fmi3::Functions {
            co_simulation: Some(api),
            ..
        }) = &self.fmu.api.functions
        else {
            unreachable!("called for an FMI 3.0 co-simulation instance only")
        };
        let (mut event, mut terminate, mut early, mut reached) = (false, false, false, time);
        // SAFETY: a live component of this library and four output slots.
        let outcome = self.call(
            "fmi2DoStep",
            || unsafe {
                (api.do_step)(
                    self.component,
                    time,
                    step,
                    true,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut reached,
                )
            },
            || format!("t = {time}, step {step}"),
        );
        self.step_end.set(StepEnd {
            time: reached,
            terminated: terminate,
        });
        let outcome = outcome.and_then(|()| match terminate {
            false => Ok(()),
            true => Err(Error::Call {
                instance: self.name.clone(),
                function: "fmi3DoStep",
                context: format!(
                    "t = {time}, step {step}: the FMU ends the simulation at t = {reached}"
                ),
                status: Status::Discard,
                message: None,
            }),
        });
        if outcome.is_err() {
            self.running = false;
        }
        outcome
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
        let (c, n) = (self.component, refs.len().min(values.len()));
        let (vrs, out) = (refs.as_ptr() as *const u32, values.as_mut_ptr());
        // SAFETY: RealRef is a transparent u32; both arrays hold `n` elements.
        self.call(
            "fmi2GetReal",
            || match &self.fmu.api.functions {
                Functions::V2(api) => unsafe { (api.get_real)(c, vrs, n, out) },
                Functions::V3(api) => unsafe { (api.get_float64)(c, vrs, n, out, n) },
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
        let (c, n) = (self.component, refs.len().min(values.len()));
        let (vrs, given) = (refs.as_ptr() as *const u32, values.as_ptr());
        // SAFETY: RealRef is a transparent u32; both arrays hold `n` elements.
        self.call(
            "fmi2SetReal",
            || match &self.fmu.api.functions {
                Functions::V2(api) => unsafe { (api.set_real)(c, vrs, n, given) },
                Functions::V3(api) => unsafe { (api.set_float64)(c, vrs, n, given, n) },
            },
            || assignments(refs.iter().map(|r| self.name_of(r.0)), values),
        )
    }

    /// One Integer (or Enumeration; an FMI 3.0 one is an Int64 in a range of whole numbers
    /// this master reads as 32-bit).
    pub fn get_integer(&self, r: IntegerRef) -> Result<i32, Error> {
        let (c, vr) = (self.component, &r.vr);
        let (mut value, mut wide) = (0, 0i64);
        let function = if r.int64 {
            "fmi3GetInt64"
        } else {
            "fmi2GetInteger"
        };
        self.call(
            function,
            || match &self.fmu.api.functions {
                // SAFETY: one value reference and one output slot.
                Functions::V2(api) => unsafe { (api.get_integer)(c, vr, 1, &mut value) },
                // SAFETY: as above.
                Functions::V3(api) if r.int64 => unsafe { (api.get_int64)(c, vr, 1, &mut wide, 1) },
                // SAFETY: as above.
                Functions::V3(api) => unsafe { (api.get_int32)(c, vr, 1, &mut value, 1) },
            },
            || self.name_of(r.vr),
        )?;
        if !r.int64 {
            return Ok(value);
        }
        i32::try_from(wide).map_err(|_| Error::Call {
            instance: self.name.clone(),
            function,
            context: format!(
                "{} = {wide}: beyond the 32-bit range this master reads",
                self.name_of(r.vr)
            ),
            status: Status::Error,
            message: None,
        })
    }

    /// Set one Integer (or Enumeration).
    pub fn set_integer(&mut self, r: IntegerRef, value: i32) -> Result<(), Error> {
        let (c, vr, wide) = (self.component, &r.vr, i64::from(value));
        self.call(
            if r.int64 {
                "fmi3SetInt64"
            } else {
                "fmi2SetInteger"
            },
            || match &self.fmu.api.functions {
                // SAFETY: one value reference and one value.
                Functions::V2(api) => unsafe { (api.set_integer)(c, vr, 1, &value) },
                // SAFETY: as above.
                Functions::V3(api) if r.int64 => unsafe { (api.set_int64)(c, vr, 1, &wide, 1) },
                // SAFETY: as above.
                Functions::V3(api) => unsafe { (api.set_int32)(c, vr, 1, &value, 1) },
            },
            || format!("{} = {value}", self.name_of(r.vr)),
        )
    }

    /// One Boolean.
    pub fn get_boolean(&self, r: BooleanRef) -> Result<bool, Error> {
        let (c, vr) = (self.component, &r.0);
        let (mut two, mut three): (fmi2Boolean, bool) = (0, false);
        self.call(
            "fmi2GetBoolean",
            || match &self.fmu.api.functions {
                // SAFETY: one value reference and one output slot.
                Functions::V2(api) => unsafe { (api.get_boolean)(c, vr, 1, &mut two) },
                // SAFETY: as above.
                Functions::V3(api) => unsafe { (api.get_boolean)(c, vr, 1, &mut three, 1) },
            },
            || self.name_of(r.0),
        )?;
        Ok(two != 0 || three)
    }

    /// Set one Boolean.
    pub fn set_boolean(&mut self, r: BooleanRef, value: bool) -> Result<(), Error> {
        let (c, vr, two) = (self.component, &r.0, value as fmi2Boolean);
        self.call(
            "fmi2SetBoolean",
            || match &self.fmu.api.functions {
                // SAFETY: one value reference and one value.
                Functions::V2(api) => unsafe { (api.set_boolean)(c, vr, 1, &two) },
                // SAFETY: as above.
                Functions::V3(api) => unsafe { (api.set_boolean)(c, vr, 1, &value, 1) },
            },
            || format!("{} = {value}", self.name_of(r.0)),
        )
    }

    /// One String, as UTF-8 (bytes that are not are replaced).
    pub fn get_string(&self, r: StringRef) -> Result<String, Error> {
        let (c, vr) = (self.component, &r.0);
        let mut value: fmi2String = std::ptr::null();
        self.call(
            "fmi2GetString",
            || match &self.fmu.api.functions {
                // SAFETY: one value reference and one output slot.
                Functions::V2(api) => unsafe { (api.get_string)(c, vr, 1, &mut value) },
                // SAFETY: as above.
                Functions::V3(api) => unsafe { (api.get_string)(c, vr, 1, &mut value, 1) },
            },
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
        let (c, vr, pointer) = (self.component, &r.0, text.as_ptr());
        self.call(
            "fmi2SetString",
            || match &self.fmu.api.functions {
                // SAFETY: one value reference and one NUL-terminated string, alive for the call.
                Functions::V2(api) => unsafe { (api.set_string)(c, vr, 1, &pointer) },
                // SAFETY: as above.
                Functions::V3(api) => unsafe { (api.set_string)(c, vr, 1, &pointer, 1) },
            },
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

    /// The FMI 2.0 functions, for the status family FMI 3.0 does not have (its fmi3DoStep
    /// returns what they tell).
    fn status_api(&self, function: &'static str) -> Result<&'a crate::fmi2::CoSimulation, Error> {
        let refused = |context: &str| Error::Call {
            instance: self.name.clone(),
            function,
            context: context.into(),
            status: Status::Error,
            message: None,
        };
        match &self.fmu.api.functions {
            Functions::V2(api) => api.co_simulation.as_ref().ok_or_else(|| {
                refused("a co-simulation function: this FMU has Model Exchange alone")
            }),
            Functions::V3(_) => Err(refused(
                "an FMI 2.0 function: this FMU is FMI 3.0, whose fmi3DoStep returns the step's status",
            )),
        }
    }

    /// fmi2GetStatus(fmi2DoStepStatus): how the last (asynchronous) step stands.
    pub fn do_step_status(&self) -> Result<Option<Status>, Error> {
        let api = self.status_api("fmi2GetStatus")?;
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
        let api = self.status_api("fmi2GetStringStatus")?;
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
    /// step it discarded (FMI 3.0: the `lastSuccessfulTime` of the last fmi3DoStep).
    pub fn last_successful_time(&self) -> Result<f64, Error> {
        if let Some(c) = &self.continuous {
            return Ok(c.time());
        }
        if self.version() == FmiVersion::V3 {
            return Ok(self.step_end.get().time);
        }
        let api = self.status_api("fmi2GetRealStatus")?;
        self.status_of(
            "fmi2GetRealStatus",
            api.get_real_status,
            fmi2StatusKind_fmi2LastSuccessfulTime,
            "fmi2LastSuccessfulTime",
            0.0,
        )
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): whether the FMU ended the simulation (a step it
    /// discarded because it has nothing left to compute, not because the step failed; FMI 3.0:
    /// the `terminateSimulation` of the last fmi3DoStep).
    pub fn terminated(&self) -> Result<bool, Error> {
        if let Some(c) = &self.continuous {
            return Ok(c.ended());
        }
        if self.version() == FmiVersion::V3 {
            return Ok(self.step_end.get().terminated);
        }
        let api = self.status_api("fmi2GetBooleanStatus")?;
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
        let api = self.status_api("fmi2GetIntegerStatus")?;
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
            function: self.version().named("fmi2GetFMUstate"),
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

//! The C boundary of FMI 3.0: the calls whose arguments differ from FMI 2.0's. The rest are
//! the FMI 2.0 functions of [`crate::ffi`] (an `fmi3Instance` is an `fmi2Component`, the status
//! codes are the same numbers); [`crate::export_fmu3!`] defines all of `fmi3Functions.h` in the
//! model's cdylib, beside the FMI 2.0 symbols. The same guard: checked pointers, the body under
//! `catch_unwind`, failures a logged status.

use std::ffi::c_char;

use fmi_sys::fmi3::*;

use crate::ffi::{with_instance, Request};
use crate::instance::{Call, CallResult, CoSimulationEvents, Failure, Instance, Interface, Logger};
use crate::model::FmuModel;
use crate::xml3;

/// fmi3GetVersion.
pub fn version() -> *const c_char {
    c"3.0".as_ptr()
}

/// fmi3InstantiateModelExchange and fmi3InstantiateCoSimulation: what the two share.
pub struct Instantiation {
    /// The interface asked for.
    pub interface: Interface,
    /// `instanceName`.
    pub name: fmi3String,
    /// `instantiationToken`.
    pub token: fmi3String,
    /// `loggingOn`.
    pub logging_on: bool,
    /// `instanceEnvironment`.
    pub environment: fmi3InstanceEnvironment,
    /// `logMessage` (may be NULL: then nothing is logged).
    pub logger: fmi3LogMessageCallback,
}

/// fmi3InstantiateModelExchange / fmi3InstantiateCoSimulation. `events` is how a
/// co-simulation instance meets its events, `refusal` why its arguments cannot be honoured.
///
/// # Safety
/// The strings must be NULL or NUL-terminated.
pub unsafe fn instantiate<M: FmuModel>(
    token: fn() -> &'static str,
    asked: Instantiation,
    events: CoSimulationEvents,
    refusal: Option<String>,
) -> fmi3Instance {
    let (function, interface) = match asked.interface {
        Interface::ModelExchange if !M::info().model_exchange => (
            "fmi3InstantiateModelExchange",
            Err(format!(
                "{} supports co-simulation only",
                M::info().model_identifier
            )),
        ),
        Interface::ModelExchange => ("fmi3InstantiateModelExchange", Ok(Interface::ModelExchange)),
        Interface::CoSimulation => (
            "fmi3InstantiateCoSimulation",
            refusal.map_or(Ok(Interface::CoSimulation), Err),
        ),
    };
    let request = Request {
        function,
        interface,
        name: asked.name,
        token,
        given_token: asked.token,
        logger: (Logger::V3(asked.logger), asked.environment),
        logging_on: asked.logging_on,
        events,
    };
    // SAFETY: the strings per the contract.
    unsafe { request.instantiate::<M>() }
}

/// Why a co-simulation instance cannot be made as asked, if it cannot.
pub fn co_simulation_refusal(n_required: usize) -> Option<String> {
    (n_required != 0).then(|| {
        format!("{n_required} requiredIntermediateVariables given, but providesIntermediateUpdate is false")
    })
}

/// fmi3InstantiateScheduledExecution: the FMU has no scheduled-execution interface.
///
/// # Safety
/// The strings must be NULL or NUL-terminated.
pub unsafe fn instantiate_scheduled<M: FmuModel>(
    token: fn() -> &'static str,
    asked: Instantiation,
) -> fmi3Instance {
    let request = Request {
        function: "fmi3InstantiateScheduledExecution",
        interface: Err(format!(
            "{} has no <ScheduledExecution> interface",
            M::info().model_identifier
        )),
        name: asked.name,
        token,
        given_token: asked.token,
        logger: (Logger::V3(asked.logger), asked.environment),
        logging_on: asked.logging_on,
        events: CoSimulationEvents::default(),
    };
    // SAFETY: the strings per the contract.
    unsafe { request.instantiate::<M>() }
}

/// fmi3EnterInitializationMode: the experiment (fmi2SetupExperiment's arguments), then
/// Initialization Mode.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn enter_initialization<M: FmuModel>(
    c: fmi3Instance,
    start: f64,
    stop: Option<f64>,
) -> fmi3Status {
    const F: &str = "fmi3EnterInitializationMode";
    unsafe {
        with_instance::<M>(c, Call::EnterInitializationMode, F, |inst| {
            inst.setup_experiment(start, stop)?;
            inst.enter_initialization();
            Ok(())
        })
    }
}

/// A non-null output pointer (see `ffi::out`).
fn out<'a, T>(ptr: *mut T, what: &str) -> CallResult<&'a mut T> {
    // SAFETY: the master passes a valid pointer or NULL; NULL is refused.
    unsafe { ptr.as_mut() }.ok_or_else(|| Failure::error(format!("{what} is NULL")))
}

/// Refuse an array argument whose length is not `expected` (FMI 3.0 passes both `nvr` and
/// `nValues`; the layer's variables are scalars, so they must agree).
fn check_count(function: &str, what: &str, given: usize, expected: usize) -> CallResult {
    if given == expected {
        return Ok(());
    }
    Err(Failure::error(format!(
        "{function}: {what} is {given}, but {expected} scalar values are asked for"
    )))
}

/// The getters and setters of the FMI 3.0 types no variable of this layer has: each given
/// reference is refused with the type it has.
///
/// # Safety
/// See [`with_instance`]; `vr` must hold `nvr` elements.
pub unsafe fn absent_type<M: FmuModel>(
    c: fmi3Instance,
    call: Call,
    function: &str,
    type_name: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, call, function, |inst| {
            let refs = crate::ffi::slice(vr, nvr, "valueReferences")?;
            match refs.first() {
                Some(&first) => Err(inst.absent_type(first, type_name, function)),
                None => Ok(()),
            }
        })
    }
}

/// fmi3Get/SetFloat64, Int32, Boolean: `nValues` checked, then the FMI 2.0 loop.
pub fn values_count(function: &str, nvr: usize, n_values: usize) -> CallResult {
    check_count(function, "nValues", n_values, nvr)
}

/// fmi3GetNumberOfContinuousStates / fmi3GetNumberOfEventIndicators.
///
/// # Safety
/// See [`with_instance`]; `n` valid or NULL.
pub unsafe fn number_of<M: FmuModel>(
    c: fmi3Instance,
    function: &str,
    kind: crate::instance::Kind,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, Call::Inquiry, function, |_| {
            *out(n, function)? = crate::instance::count::<M>(kind);
            Ok(())
        })
    }
}

/// The knowns `dependent` depends on, as the modelDescription declares them (all knowns where
/// it lists none), or why the reference is no unknown.
fn declared_dependencies<M: FmuModel>(dependent: u32, function: &str) -> CallResult<Vec<u32>> {
    let var = M::variables().get(dependent as usize).ok_or_else(|| {
        Failure::error(format!("{function}: unknown value reference {dependent}"))
    })?;
    Ok(xml3::dependencies::<M>(var).unwrap_or_else(xml3::all_knowns::<M>))
}

/// fmi3GetNumberOfVariableDependencies.
///
/// # Safety
/// See [`with_instance`]; `n` valid or NULL.
pub unsafe fn number_of_dependencies<M: FmuModel>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    n: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    unsafe {
        with_instance::<M>(c, Call::Inquiry, F, |_| {
            *out(n, F)? = declared_dependencies::<M>(dependent, F)?.len();
            Ok(())
        })
    }
}

/// The arrays fmi3GetVariableDependencies fills, `n` elements each.
pub struct DependencyArrays {
    /// `elementIndicesOfDependent` (0: the variables are scalars).
    pub element_of_dependent: *mut usize,
    /// `independents`.
    pub independents: *mut fmi3ValueReference,
    /// `elementIndicesOfIndependents` (0).
    pub element_of_independents: *mut usize,
    /// `dependencyKinds` (fmi3Dependent: no claim of linearity is made).
    pub kinds: *mut fmi3DependencyKind,
    /// `nDependencies`.
    pub n: usize,
}

/// fmi3GetVariableDependencies.
///
/// # Safety
/// See [`with_instance`]; each array must hold `n` elements.
pub unsafe fn dependencies<M: FmuModel>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    arrays: DependencyArrays,
) -> fmi3Status {
    const F: &str = "fmi3GetVariableDependencies";
    unsafe {
        with_instance::<M>(c, Call::Inquiry, F, |_| {
            let knowns = declared_dependencies::<M>(dependent, F)?;
            check_count(F, "nDependencies", arrays.n, knowns.len())?;
            let n = arrays.n;
            let elements =
                crate::ffi::slice_mut(arrays.element_of_dependent, n, "elementIndicesOfDependent")?;
            let independents = crate::ffi::slice_mut(arrays.independents, n, "independents")?;
            let their_elements = crate::ffi::slice_mut(
                arrays.element_of_independents,
                n,
                "elementIndicesOfIndependents",
            )?;
            let kinds = crate::ffi::slice_mut(arrays.kinds, n, "dependencyKinds")?;
            for (k, known) in knowns.into_iter().enumerate() {
                (elements[k], independents[k], their_elements[k]) = (0, known, 0);
                kinds[k] = fmi3DependencyKind_fmi3Dependent;
            }
            Ok(())
        })
    }
}

/// The arguments of fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative.
pub struct Derivative {
    /// `unknowns`, `nUnknowns`.
    pub unknowns: (*const fmi3ValueReference, usize),
    /// `knowns`, `nKnowns`.
    pub knowns: (*const fmi3ValueReference, usize),
    /// `seed`, `nSeed`.
    pub seed: (*const fmi3Float64, usize),
    /// `sensitivity`, `nSensitivity`.
    pub sensitivity: (*mut fmi3Float64, usize),
}

/// fmi3GetDirectionalDerivative (`adjoint` false: the seed runs over the knowns) and
/// fmi3GetAdjointDerivative (true: over the unknowns).
///
/// # Safety
/// See [`with_instance`]; each array must hold its given number of elements.
pub unsafe fn derivative<M: FmuModel>(c: fmi3Instance, adjoint: bool, d: Derivative) -> fmi3Status {
    let function = if adjoint {
        "fmi3GetAdjointDerivative"
    } else {
        "fmi3GetDirectionalDerivative"
    };
    unsafe {
        with_instance::<M>(c, Call::GetDirectionalDerivative, function, |inst| {
            let (seeded, sensed) = if adjoint {
                (d.unknowns.1, d.knowns.1)
            } else {
                (d.knowns.1, d.unknowns.1)
            };
            check_count(function, "nSeed", d.seed.1, seeded)?;
            check_count(function, "nSensitivity", d.sensitivity.1, sensed)?;
            let unknowns = crate::ffi::slice(d.unknowns.0, d.unknowns.1, "unknowns")?;
            let knowns = crate::ffi::slice(d.knowns.0, d.knowns.1, "knowns")?;
            let seed = crate::ffi::slice(d.seed.0, d.seed.1, "seed")?;
            let sensitivity =
                crate::ffi::slice_mut(d.sensitivity.0, d.sensitivity.1, "sensitivity")?;
            if adjoint {
                inst.adjoint_derivative(unknowns, knowns, seed, sensitivity)
            } else {
                inst.directional_derivative(unknowns, knowns, seed, sensitivity)
            }
        })
    }
}

/// The flags fmi3UpdateDiscreteStates sets.
pub struct DiscreteStateFlags {
    /// `discreteStatesNeedUpdate` (false: one call settles an event).
    pub need_update: *mut fmi3Boolean,
    /// `terminateSimulation` (false: the models never ask to stop).
    pub terminate: *mut fmi3Boolean,
    /// `nominalsOfContinuousStatesChanged` (false: the nominals are constants).
    pub nominals_changed: *mut fmi3Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub values_changed: *mut fmi3Boolean,
    /// `nextEventTimeDefined`.
    pub next_time_defined: *mut fmi3Boolean,
    /// `nextEventTime` (s).
    pub next_time: *mut fmi3Float64,
}

/// fmi3UpdateDiscreteStates: the model's event (fmi2NewDiscreteStates), reported in flags.
///
/// # Safety
/// See [`with_instance`]; each flag valid or NULL.
pub unsafe fn update_discrete_states<M: FmuModel>(
    c: fmi3Instance,
    flags: DiscreteStateFlags,
) -> fmi3Status {
    const F: &str = "fmi3UpdateDiscreteStates";
    unsafe {
        with_instance::<M>(c, Call::NewDiscreteStates, F, |inst| {
            let update = inst.new_discrete_states()?;
            *out(flags.need_update, "discreteStatesNeedUpdate")? = false;
            *out(flags.terminate, "terminateSimulation")? = false;
            *out(flags.nominals_changed, "nominalsOfContinuousStatesChanged")? = false;
            *out(flags.values_changed, "valuesOfContinuousStatesChanged")? = update.states_changed;
            *out(flags.next_time_defined, "nextEventTimeDefined")? =
                update.next_event_time.is_some();
            *out(flags.next_time, "nextEventTime")? = update.next_event_time.unwrap_or(0.0);
            Ok(())
        })
    }
}

/// fmi3CompletedIntegratorStep (see [`Instance::completed_integrator_step`]).
///
/// # Safety
/// See [`with_instance`]; the flags valid or NULL.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi3Instance,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    const F: &str = "fmi3CompletedIntegratorStep";
    unsafe {
        with_instance::<M>(c, Call::CompletedIntegratorStep, F, |inst| {
            *out(enter_event_mode, "enterEventMode")? = inst.completed_integrator_step();
            *out(terminate, "terminateSimulation")? = false;
            Ok(())
        })
    }
}

/// The flags fmi3DoStep sets.
pub struct StepFlags {
    /// `eventHandlingNeeded`: true when the step stopped early at an event (events inside a
    /// step that runs to its end are handled there).
    pub event_handling_needed: *mut fmi3Boolean,
    /// `terminateSimulation` (false).
    pub terminate: *mut fmi3Boolean,
    /// `earlyReturn`: whether the step stopped at an event before its end.
    pub early_return: *mut fmi3Boolean,
    /// `lastSuccessfulTime` (s).
    pub last_successful_time: *mut fmi3Float64,
}

/// fmi3DoStep: fmi2DoStep, stopping at the first event when early return is in use; its
/// outcome in flags.
///
/// # Safety
/// See [`with_instance`]; the flags valid or NULL.
pub unsafe fn do_step<M: FmuModel>(
    c: fmi3Instance,
    current: f64,
    step: f64,
    flags: StepFlags,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, Call::DoStep, "fmi3DoStep", |inst: &mut Instance<M>| {
            let end = inst.step_to_event(current, step);
            let early = end.as_ref().is_ok_and(|end| end.early);
            *out(flags.event_handling_needed, "eventHandlingNeeded")? = early;
            *out(flags.terminate, "terminateSimulation")? = false;
            *out(flags.early_return, "earlyReturn")? = early;
            *out(flags.last_successful_time, "lastSuccessfulTime")? = inst.time();
            end.map(|_| ())
        })
    }
}

/// fmi3EnterStepMode: from a co-simulation instance's Event Mode (which one made without
/// event mode never has: the state machine refuses it with its reason) back to stepping.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn enter_step_mode<M: FmuModel>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, Call::EnterStepMode, "fmi3EnterStepMode", |inst| {
            inst.enter_step_mode();
            Ok(())
        })
    }
}

/// fmi3EvaluateDiscreteStates: the models' discrete states follow from the state and inputs
/// at the next read, so there is nothing to evaluate ahead.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn evaluate_discrete_states<M: FmuModel>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            c,
            Call::EvaluateDiscreteStates,
            "fmi3EvaluateDiscreteStates",
            |_| Ok(()),
        )
    }
}

/// A call for a capability the FMI 3.0 modelDescription declares absent.
///
/// # Safety
/// See [`with_instance`].
pub unsafe fn unsupported<M: FmuModel>(
    c: fmi3Instance,
    function: &str,
    reason: &str,
) -> fmi3Status {
    unsafe { crate::ffi::unsupported::<M>(c, Call::Capability, function, reason) }
}

/// The getter and setter of an FMI 3.0 type the table's variables have, for
/// [`crate::export_fmu3!`]: the FMI 2.0 loop through the instance's typed access, `nValues`
/// checked (the variables are scalars).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_typed {
    ($get:ident, $set:ident, $c_type:ty, $read:ident, $write:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *mut $c_type,
            n_values: usize,
        ) -> fmi3Status {
            unsafe {
                rt::get_values::<M, _>(c, stringify!($get), vr, nvr, values, |i, r| {
                    rt3::values_count(stringify!($get), nvr, n_values)?;
                    i.$read(r)
                })
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *const $c_type,
            n_values: usize,
        ) -> fmi3Status {
            unsafe {
                rt::set_values::<M, _>(c, stringify!($set), vr, nvr, values, |i, r, v| {
                    rt3::values_count(stringify!($set), nvr, n_values)?;
                    i.$write(r, v)
                })
            }
        }
    };
}

/// The getter and setter of an FMI 3.0 type no variable has, for [`crate::export_fmu3!`]: each
/// given reference refused with the type it has.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_absent_type {
    ($get:ident, $set:ident, $c_type:ty, $name:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            _values: *mut $c_type,
            _n_values: usize,
        ) -> fmi3Status {
            unsafe { rt3::absent_type::<M>(c, Call::Get, stringify!($get), $name, vr, nvr) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            _values: *const $c_type,
            _n_values: usize,
        ) -> fmi3Status {
            unsafe { rt3::absent_type::<M>(c, Call::Set, stringify!($set), $name, vr, nvr) }
        }
    };
}

/// Define every function of `fmi3Functions.h` (all 75) for a model type, each checked at
/// compile time against the standard header's `fmi3XxxTYPE`. Invoke once, in the model's cdylib,
/// beside [`crate::export_fmu!`].
#[macro_export]
macro_rules! export_fmu3 {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        mod fmi3_exports {
            use super::*;
            use std::ffi::c_char;
            use $crate::ffi as rt;
            use $crate::ffi3 as rt3;
            use $crate::fmi3::*;
            use $crate::instance::{Call, Interface, Kind};

            type M = $model;

            fn token_of() -> &'static str {
                static TOKEN: std::sync::OnceLock<String> = std::sync::OnceLock::new();
                TOKEN.get_or_init(|| $crate::xml3::instantiation_token::<M>())
            }

            const NO_CLOCKS: &str = "this FMU has no clocks";
            const NO_STRUCTURAL_PARAMETERS: &str =
                "this FMU has no structural parameters, so no Configuration Mode";

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                rt3::version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                categories: *const fmi3String,
            ) -> fmi3Status {
                unsafe { rt::set_debug_logging::<M>(c, on as i32, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: fmi3String,
                token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                environment: fmi3InstanceEnvironment,
                logger: fmi3LogMessageCallback,
            ) -> fmi3Instance {
                let asked = rt3::Instantiation {
                    interface: Interface::ModelExchange,
                    name,
                    token,
                    logging_on,
                    environment,
                    logger,
                };
                let events = $crate::instance::CoSimulationEvents::default();
                unsafe { rt3::instantiate::<M>(token_of, asked, events, None) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                _required: *const fmi3ValueReference,
                n_required: usize,
                environment: fmi3InstanceEnvironment,
                logger: fmi3LogMessageCallback,
                _intermediate_update: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance {
                let asked = rt3::Instantiation {
                    interface: Interface::CoSimulation,
                    name,
                    token,
                    logging_on,
                    environment,
                    logger,
                };
                let events = $crate::instance::CoSimulationEvents {
                    event_mode: event_mode_used,
                    early_return: early_return_allowed,
                };
                let refusal = rt3::co_simulation_refusal(n_required);
                unsafe { rt3::instantiate::<M>(token_of, asked, events, refusal) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: fmi3String,
                token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                environment: fmi3InstanceEnvironment,
                logger: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock: fmi3LockPreemptionCallback,
                _unlock: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                let asked = rt3::Instantiation {
                    interface: Interface::CoSimulation,
                    name,
                    token,
                    logging_on,
                    environment,
                    logger,
                };
                unsafe { rt3::instantiate_scheduled::<M>(token_of, asked) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                unsafe { rt::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                _tolerance_defined: fmi3Boolean,
                _tolerance: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) -> fmi3Status {
                unsafe { rt3::enter_initialization::<M>(c, start, stop_defined.then_some(stop)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { rt::lifecycle::<M>(c, rt::Lifecycle::ExitInitialization) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                unsafe { rt::lifecycle::<M>(c, rt::Lifecycle::Terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                unsafe { rt::lifecycle::<M>(c, rt::Lifecycle::Reset) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
                unsafe { rt::enter_mode::<M>(c, true) }
            }
            $crate::__fmi3_typed!(
                fmi3GetFloat64,
                fmi3SetFloat64,
                fmi3Float64,
                get_real,
                set_real
            );
            $crate::__fmi3_typed!(
                fmi3GetInt32,
                fmi3SetInt32,
                fmi3Int32,
                get_integer,
                set_integer
            );
            $crate::__fmi3_typed!(
                fmi3GetBoolean,
                fmi3SetBoolean,
                fmi3Boolean,
                get_boolean,
                set_boolean
            );
            $crate::__fmi3_absent_type!(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, "Float32");
            $crate::__fmi3_absent_type!(fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8");
            $crate::__fmi3_absent_type!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8");
            $crate::__fmi3_absent_type!(fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16");
            $crate::__fmi3_absent_type!(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, "UInt16");
            $crate::__fmi3_absent_type!(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, "UInt32");
            $crate::__fmi3_absent_type!(fmi3GetInt64, fmi3SetInt64, fmi3Int64, "Int64");
            $crate::__fmi3_absent_type!(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, "UInt64");
            $crate::__fmi3_absent_type!(fmi3GetString, fmi3SetString, fmi3String, "String");
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *mut usize,
                _values: *mut fmi3Binary,
                _n_values: usize,
            ) -> fmi3Status {
                unsafe { rt3::absent_type::<M>(c, Call::Get, "fmi3GetBinary", "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *const usize,
                _values: *const fmi3Binary,
                _n_values: usize,
            ) -> fmi3Status {
                unsafe { rt3::absent_type::<M>(c, Call::Set, "fmi3SetBinary", "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _values: *mut fmi3Clock,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3GetClock", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _values: *const fmi3Clock,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3SetClock", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _intervals: *mut fmi3Float64,
                _qualifiers: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3GetIntervalDecimal", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
                _qualifiers: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3GetIntervalFraction", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _shifts: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3GetShiftDecimal", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3GetShiftFraction", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _intervals: *const fmi3Float64,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3SetIntervalDecimal", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3SetIntervalFraction", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _shifts: *const fmi3Float64,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3SetShiftDecimal", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64,
            ) -> fmi3Status {
                unsafe { rt3::unsupported::<M>(c, "fmi3SetShiftFraction", NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: fmi3Instance,
                vr: fmi3ValueReference,
                n: *mut usize,
            ) -> fmi3Status {
                unsafe { rt3::number_of_dependencies::<M>(c, vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: fmi3Instance,
                dependent: fmi3ValueReference,
                element_of_dependent: *mut usize,
                independents: *mut fmi3ValueReference,
                element_of_independents: *mut usize,
                kinds: *mut fmi3DependencyKind,
                n: usize,
            ) -> fmi3Status {
                let arrays = rt3::DependencyArrays {
                    element_of_dependent,
                    independents,
                    element_of_independents,
                    kinds,
                    n,
                };
                unsafe { rt3::dependencies::<M>(c, dependent, arrays) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { rt::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
            ) -> fmi3Status {
                unsafe { rt::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { rt::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                unsafe { rt::serialized_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                buffer: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                unsafe { rt::serialize::<M>(c, s, buffer.cast(), size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                buffer: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { rt::deserialize::<M>(c, buffer.cast(), size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: fmi3Instance,
                unknowns: *const fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const fmi3ValueReference,
                n_knowns: usize,
                seed: *const fmi3Float64,
                n_seed: usize,
                sensitivity: *mut fmi3Float64,
                n_sensitivity: usize,
            ) -> fmi3Status {
                let d = rt3::Derivative {
                    unknowns: (unknowns, n_unknowns),
                    knowns: (knowns, n_knowns),
                    seed: (seed, n_seed),
                    sensitivity: (sensitivity, n_sensitivity),
                };
                unsafe { rt3::derivative::<M>(c, false, d) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: fmi3Instance,
                unknowns: *const fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const fmi3ValueReference,
                n_knowns: usize,
                seed: *const fmi3Float64,
                n_seed: usize,
                sensitivity: *mut fmi3Float64,
                n_sensitivity: usize,
            ) -> fmi3Status {
                let d = rt3::Derivative {
                    unknowns: (unknowns, n_unknowns),
                    knowns: (knowns, n_knowns),
                    seed: (seed, n_seed),
                    sensitivity: (sensitivity, n_sensitivity),
                };
                unsafe { rt3::derivative::<M>(c, true, d) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
                unsafe {
                    rt3::unsupported::<M>(c, "fmi3EnterConfigurationMode", NO_STRUCTURAL_PARAMETERS)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
                unsafe {
                    rt3::unsupported::<M>(c, "fmi3ExitConfigurationMode", NO_STRUCTURAL_PARAMETERS)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status {
                unsafe { rt3::evaluate_discrete_states::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: fmi3Instance,
                need_update: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                nominals_changed: *mut fmi3Boolean,
                values_changed: *mut fmi3Boolean,
                next_time_defined: *mut fmi3Boolean,
                next_time: *mut fmi3Float64,
            ) -> fmi3Status {
                let flags = rt3::DiscreteStateFlags {
                    need_update,
                    terminate,
                    nominals_changed,
                    values_changed,
                    next_time_defined,
                    next_time,
                };
                unsafe { rt3::update_discrete_states::<M>(c, flags) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
                unsafe { rt::enter_mode::<M>(c, false) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: fmi3Instance,
                _no_set_prior: fmi3Boolean,
                enter_event_mode: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
            ) -> fmi3Status {
                unsafe { rt3::completed_integrator_step::<M>(c, enter_event_mode, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
                unsafe { rt::set_time::<M>(c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: fmi3Instance,
                x: *const fmi3Float64,
                nx: usize,
            ) -> fmi3Status {
                unsafe { rt::set_continuous_states::<M>(c, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetDerivatives,
                        "fmi3GetContinuousStateDerivatives",
                        values,
                        n,
                        |i, v| i.derivatives(v),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetEventIndicators,
                        "fmi3GetEventIndicators",
                        values,
                        n,
                        |i, v| i.event_indicators(v),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetContinuousStates,
                        "fmi3GetContinuousStates",
                        values,
                        n,
                        |i, v| i.continuous_states(v),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe {
                    rt::get_vector::<M>(
                        c,
                        Call::GetNominals,
                        "fmi3GetNominalsOfContinuousStates",
                        values,
                        n,
                        |i, v| i.nominals(v),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: fmi3Instance,
                n: *mut usize,
            ) -> fmi3Status {
                unsafe {
                    rt3::number_of::<M>(
                        c,
                        "fmi3GetNumberOfEventIndicators",
                        Kind::EventIndicator,
                        n,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: fmi3Instance,
                n: *mut usize,
            ) -> fmi3Status {
                unsafe { rt3::number_of::<M>(c, "fmi3GetNumberOfContinuousStates", Kind::State, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
                unsafe { rt3::enter_step_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _orders: *const fmi3Int32,
                _values: *mut fmi3Float64,
                _n_values: usize,
            ) -> fmi3Status {
                unsafe {
                    rt3::unsupported::<M>(
                        c,
                        "fmi3GetOutputDerivatives",
                        "maxOutputDerivativeOrder is 0",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                current: fmi3Float64,
                step: fmi3Float64,
                _no_set_prior: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean,
                last_successful_time: *mut fmi3Float64,
            ) -> fmi3Status {
                let flags = rt3::StepFlags {
                    event_handling_needed,
                    terminate,
                    early_return,
                    last_successful_time,
                };
                unsafe { rt3::do_step::<M>(c, current, step, flags) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                c: fmi3Instance,
                _clock: fmi3ValueReference,
                _time: fmi3Float64,
            ) -> fmi3Status {
                unsafe {
                    rt3::unsupported::<M>(
                        c,
                        "fmi3ActivateModelPartition",
                        "this FMU has no scheduled-execution interface",
                    )
                }
            }

            // Compile-time check of every signature against the standard header's typedefs.
            const _: () = {
                let _: fmi3GetVersionTYPE = Some(fmi3GetVersion);
                let _: fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
                let _: fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
                let _: fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
                let _: fmi3InstantiateScheduledExecutionTYPE =
                    Some(fmi3InstantiateScheduledExecution);
                let _: fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
                let _: fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
                let _: fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
                let _: fmi3TerminateTYPE = Some(fmi3Terminate);
                let _: fmi3ResetTYPE = Some(fmi3Reset);
                let _: fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
                let _: fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
                let _: fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
                let _: fmi3GetInt32TYPE = Some(fmi3GetInt32);
                let _: fmi3SetInt32TYPE = Some(fmi3SetInt32);
                let _: fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
                let _: fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
                let _: fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
                let _: fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
                let _: fmi3GetInt8TYPE = Some(fmi3GetInt8);
                let _: fmi3SetInt8TYPE = Some(fmi3SetInt8);
                let _: fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
                let _: fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
                let _: fmi3GetInt16TYPE = Some(fmi3GetInt16);
                let _: fmi3SetInt16TYPE = Some(fmi3SetInt16);
                let _: fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
                let _: fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
                let _: fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
                let _: fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
                let _: fmi3GetInt64TYPE = Some(fmi3GetInt64);
                let _: fmi3SetInt64TYPE = Some(fmi3SetInt64);
                let _: fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
                let _: fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
                let _: fmi3GetStringTYPE = Some(fmi3GetString);
                let _: fmi3SetStringTYPE = Some(fmi3SetString);
                let _: fmi3GetBinaryTYPE = Some(fmi3GetBinary);
                let _: fmi3SetBinaryTYPE = Some(fmi3SetBinary);
                let _: fmi3GetClockTYPE = Some(fmi3GetClock);
                let _: fmi3SetClockTYPE = Some(fmi3SetClock);
                let _: fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
                let _: fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
                let _: fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
                let _: fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
                let _: fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
                let _: fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
                let _: fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
                let _: fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
                let _: fmi3GetNumberOfVariableDependenciesTYPE =
                    Some(fmi3GetNumberOfVariableDependencies);
                let _: fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
                let _: fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
                let _: fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
                let _: fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
                let _: fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
                let _: fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
                let _: fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
                let _: fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
                let _: fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
                let _: fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
                let _: fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
                let _: fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
                let _: fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
                let _: fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
                let _: fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
                let _: fmi3SetTimeTYPE = Some(fmi3SetTime);
                let _: fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
                let _: fmi3GetContinuousStateDerivativesTYPE =
                    Some(fmi3GetContinuousStateDerivatives);
                let _: fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
                let _: fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
                let _: fmi3GetNominalsOfContinuousStatesTYPE =
                    Some(fmi3GetNominalsOfContinuousStates);
                let _: fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
                let _: fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
                let _: fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
                let _: fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
                let _: fmi3DoStepTYPE = Some(fmi3DoStep);
                let _: fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);
            };
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffi::{lifecycle, set_values, Lifecycle};
    use crate::testing::{Doubler, PANIC_ABOVE};
    use std::ffi::CStr;
    use std::sync::Mutex;

    static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

    unsafe extern "C" fn record(
        _env: fmi3InstanceEnvironment,
        _status: fmi3Status,
        _category: fmi3String,
        message: fmi3String,
    ) {
        // SAFETY: the layer passes a NUL-terminated message.
        let text = unsafe { CStr::from_ptr(message) }
            .to_string_lossy()
            .into_owned();
        MESSAGES
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(text);
    }

    fn token() -> &'static str {
        static TOKEN: std::sync::OnceLock<String> = std::sync::OnceLock::new();
        TOKEN.get_or_init(xml3::instantiation_token::<Doubler>)
    }

    fn asked(name: &CStr, given: &CStr) -> Instantiation {
        Instantiation {
            interface: Interface::CoSimulation,
            name: name.as_ptr(),
            token: given.as_ptr(),
            logging_on: true,
            environment: std::ptr::null_mut(),
            logger: Some(record),
        }
    }

    fn logged(needle: &str) -> bool {
        MESSAGES
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .any(|m| m.contains(needle))
    }

    #[test]
    fn a_wrong_token_is_refused_in_fmi3_words() {
        let c = unsafe {
            instantiate::<Doubler>(
                token,
                asked(c"wrong", c"{b}"),
                CoSimulationEvents::default(),
                None,
            )
        };
        assert!(c.is_null());
        assert!(
            logged("fmi3InstantiateCoSimulation: instantiationToken {b} does not match this FMU's instantiation token"),
            "{:?}",
            MESSAGES.lock().unwrap_or_else(|e| e.into_inner())
        );
        let refusal = co_simulation_refusal(2);
        let given = std::ffi::CString::new(token()).unwrap();
        let none = CoSimulationEvents::default();
        let c = unsafe { instantiate::<Doubler>(token, asked(c"event", &given), none, refusal) };
        assert!(c.is_null() && logged("providesIntermediateUpdate is false"));
    }

    #[test]
    fn a_step_reports_its_flags_and_a_panic_becomes_fatal() {
        let given = std::ffi::CString::new(token()).unwrap();
        let c = unsafe {
            instantiate::<Doubler>(
                token,
                asked(c"stepping", &given),
                CoSimulationEvents::default(),
                None,
            )
        };
        assert!(!c.is_null());
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, -1.0);
        let flags = |e: &mut bool, t: &mut bool, r: &mut bool, l: &mut f64| StepFlags {
            event_handling_needed: e,
            terminate: t,
            early_return: r,
            last_successful_time: l,
        };
        unsafe {
            assert_eq!(
                enter_initialization::<Doubler>(c, 0.0, None),
                fmi3Status_fmi3OK
            );
            assert_eq!(
                lifecycle::<Doubler>(c, Lifecycle::ExitInitialization),
                fmi3Status_fmi3OK
            );
            let status = do_step::<Doubler>(
                c,
                0.0,
                0.5,
                flags(&mut event, &mut terminate, &mut early, &mut last),
            );
            assert_eq!(status, fmi3Status_fmi3OK);
            assert_eq!((event, terminate, early, last), (false, false, false, 0.5));
            let (vr, value) = ([0u32], [2.0 * PANIC_ABOVE]);
            let set = set_values::<Doubler, f64>(
                c,
                "fmi3SetFloat64",
                vr.as_ptr(),
                1,
                value.as_ptr(),
                |i, r, v| i.set_real(r, v),
            );
            assert_eq!(set, fmi3Status_fmi3OK);
            let status = do_step::<Doubler>(
                c,
                0.5,
                0.5,
                flags(&mut event, &mut terminate, &mut early, &mut last),
            );
            assert_eq!(status, fmi3Status_fmi3Fatal);
            assert!(logged("fmi3DoStep: internal error"));
            crate::ffi::free_instance::<Doubler>(c);
        }
    }

    #[test]
    fn with_event_mode_an_instance_starts_in_event_mode_and_steps_from_step_mode() {
        let given = std::ffi::CString::new(token()).unwrap();
        let events = CoSimulationEvents {
            event_mode: true,
            early_return: true,
        };
        let c = unsafe { instantiate::<Doubler>(token, asked(c"events", &given), events, None) };
        assert!(!c.is_null());
        let (mut a, mut b, mut n, mut v, mut d) = (true, true, true, true, true);
        let mut next = -1.0;
        let flags = DiscreteStateFlags {
            need_update: &mut a,
            terminate: &mut b,
            nominals_changed: &mut n,
            values_changed: &mut v,
            next_time_defined: &mut d,
            next_time: &mut next,
        };
        unsafe {
            assert_eq!(
                enter_initialization::<Doubler>(c, 0.0, None),
                fmi3Status_fmi3OK
            );
            assert_eq!(
                lifecycle::<Doubler>(c, Lifecycle::ExitInitialization),
                fmi3Status_fmi3OK
            );
            let inst = &*(c as *const Instance<Doubler>);
            assert_eq!(inst.phase(), crate::instance::Phase::EventMode);
            assert_eq!(
                update_discrete_states::<Doubler>(c, flags),
                fmi3Status_fmi3OK
            );
            assert!(!(a || b || n || v || d), "nothing left to update");
            assert_eq!(enter_step_mode::<Doubler>(c), fmi3Status_fmi3OK);
            assert_eq!(enter_step_mode::<Doubler>(c), fmi3Status_fmi3Error);
            assert!(logged("fmi3EnterStepMode: illegal call in state StepMode"));
            crate::ffi::free_instance::<Doubler>(c);
        }
    }
}

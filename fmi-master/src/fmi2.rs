//! The FMI 2.0 functions whose signatures differ from FMI 3.0's, resolved at load; those the two
//! versions share (lifecycle, states, the Model Exchange vectors) are in `fmu`.

use std::path::Path;

use fmi_sys::fmi2::*;
use libloading::Library;

use crate::error::Error;
use crate::fmu::{resolve, Lifecycle};

pub(crate) type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
pub(crate) type SetDebugLogging =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
pub(crate) type SetupExperiment = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    fmi2Real,
    fmi2Real,
    fmi2Boolean,
    fmi2Real,
) -> fmi2Status;
pub(crate) type Get<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status;
pub(crate) type Set<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const T) -> fmi2Status;
pub(crate) type DoStep =
    unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
pub(crate) type GetStatus<T> =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;
pub(crate) type NewDiscreteStates =
    unsafe extern "C" fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
pub(crate) type CompletedIntegratorStep = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    *mut fmi2Boolean,
    *mut fmi2Boolean,
) -> fmi2Status;

/// The standard header's function types are these signatures (checked at compile time).
const _: () = {
    let _: fn(Instantiate) -> fmi2InstantiateTYPE = Some;
    let _: fn(SetDebugLogging) -> fmi2SetDebugLoggingTYPE = Some;
    let _: fn(SetupExperiment) -> fmi2SetupExperimentTYPE = Some;
    let _: fn(Get<fmi2Real>) -> fmi2GetRealTYPE = Some;
    let _: fn(Get<fmi2Integer>) -> fmi2GetIntegerTYPE = Some;
    let _: fn(Get<fmi2Boolean>) -> fmi2GetBooleanTYPE = Some;
    let _: fn(Set<fmi2Real>) -> fmi2SetRealTYPE = Some;
    let _: fn(Set<fmi2Integer>) -> fmi2SetIntegerTYPE = Some;
    let _: fn(Set<fmi2Boolean>) -> fmi2SetBooleanTYPE = Some;
    let _: fn(Get<fmi2String>) -> fmi2GetStringTYPE = Some;
    let _: fn(Set<fmi2String>) -> fmi2SetStringTYPE = Some;
    let _: fn(DoStep) -> fmi2DoStepTYPE = Some;
    let _: fn(GetStatus<fmi2Status>) -> fmi2GetStatusTYPE = Some;
    let _: fn(GetStatus<fmi2Real>) -> fmi2GetRealStatusTYPE = Some;
    let _: fn(GetStatus<fmi2Integer>) -> fmi2GetIntegerStatusTYPE = Some;
    let _: fn(GetStatus<fmi2Boolean>) -> fmi2GetBooleanStatusTYPE = Some;
    let _: fn(GetStatus<fmi2String>) -> fmi2GetStringStatusTYPE = Some;
    let _: fn(NewDiscreteStates) -> fmi2NewDiscreteStatesTYPE = Some;
    let _: fn(CompletedIntegratorStep) -> fmi2CompletedIntegratorStepTYPE = Some;
};

/// The Model Exchange functions of FMI 2.0 whose signatures are its own.
pub(crate) struct ModelExchange {
    pub new_discrete_states: NewDiscreteStates,
    pub completed_integrator_step: CompletedIntegratorStep,
}

/// The co-simulation functions of FMI 2.0.
pub(crate) struct CoSimulation {
    pub do_step: DoStep,
    pub cancel_step: Lifecycle,
    pub get_status: GetStatus<fmi2Status>,
    pub get_real_status: GetStatus<fmi2Real>,
    pub get_integer_status: GetStatus<fmi2Integer>,
    pub get_boolean_status: GetStatus<fmi2Boolean>,
    pub get_string_status: GetStatus<fmi2String>,
}

/// The FMI 2.0 functions whose signatures are its own.
pub(crate) struct Functions {
    pub instantiate: Instantiate,
    pub set_debug_logging: SetDebugLogging,
    pub setup_experiment: SetupExperiment,
    pub enter_initialization_mode: Lifecycle,
    pub get_real: Get<fmi2Real>,
    pub get_integer: Get<fmi2Integer>,
    pub get_boolean: Get<fmi2Boolean>,
    pub set_real: Set<fmi2Real>,
    pub set_integer: Set<fmi2Integer>,
    pub set_boolean: Set<fmi2Boolean>,
    pub get_string: Get<fmi2String>,
    pub set_string: Set<fmi2String>,
    pub co_simulation: Option<CoSimulation>,
    pub model_exchange: Option<ModelExchange>,
}

impl Functions {
    /// Resolve them in `library` (of the FMU at `path`); the co-simulation ones when
    /// `co_simulation`, the Model Exchange ones when `model_exchange`.
    pub(crate) fn resolve(
        library: &Library,
        path: &Path,
        co_simulation: bool,
        model_exchange: bool,
    ) -> Result<Self, Error> {
        let co_simulation = if co_simulation {
            Some(CoSimulation {
                do_step: resolve(library, path, "fmi2DoStep")?,
                cancel_step: resolve(library, path, "fmi2CancelStep")?,
                get_status: resolve(library, path, "fmi2GetStatus")?,
                get_real_status: resolve(library, path, "fmi2GetRealStatus")?,
                get_integer_status: resolve(library, path, "fmi2GetIntegerStatus")?,
                get_boolean_status: resolve(library, path, "fmi2GetBooleanStatus")?,
                get_string_status: resolve(library, path, "fmi2GetStringStatus")?,
            })
        } else {
            None
        };
        let model_exchange = if model_exchange {
            Some(ModelExchange {
                new_discrete_states: resolve(library, path, "fmi2NewDiscreteStates")?,
                completed_integrator_step: resolve(library, path, "fmi2CompletedIntegratorStep")?,
            })
        } else {
            None
        };
        Ok(Self {
            instantiate: resolve(library, path, "fmi2Instantiate")?,
            set_debug_logging: resolve(library, path, "fmi2SetDebugLogging")?,
            setup_experiment: resolve(library, path, "fmi2SetupExperiment")?,
            enter_initialization_mode: resolve(library, path, "fmi2EnterInitializationMode")?,
            get_real: resolve(library, path, "fmi2GetReal")?,
            get_integer: resolve(library, path, "fmi2GetInteger")?,
            get_boolean: resolve(library, path, "fmi2GetBoolean")?,
            set_real: resolve(library, path, "fmi2SetReal")?,
            set_integer: resolve(library, path, "fmi2SetInteger")?,
            set_boolean: resolve(library, path, "fmi2SetBoolean")?,
            get_string: resolve(library, path, "fmi2GetString")?,
            set_string: resolve(library, path, "fmi2SetString")?,
            co_simulation,
            model_exchange,
        })
    }
}

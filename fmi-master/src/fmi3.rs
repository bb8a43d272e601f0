//! The FMI 3.0 functions whose signatures differ from FMI 2.0's, resolved at load; those the two
//! versions share (lifecycle, states, the Model Exchange vectors) are in `fmu`.

use std::path::Path;

use fmi_sys::fmi3::*;
use libloading::Library;

use crate::error::Error;
use crate::fmu::resolve;

pub(crate) type InstantiateCoSimulation = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *const fmi3ValueReference,
    usize,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3IntermediateUpdateCallback,
) -> fmi3Instance;
pub(crate) type InstantiateModelExchange = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
) -> fmi3Instance;
pub(crate) type SetDebugLogging =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
pub(crate) type EnterInitializationMode = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Boolean,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    fmi3Float64,
) -> fmi3Status;
pub(crate) type Get<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut T,
    usize,
) -> fmi3Status;
pub(crate) type Set<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const T,
    usize,
) -> fmi3Status;
pub(crate) type DoStep = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
pub(crate) type UpdateDiscreteStates = unsafe extern "C" fn(
    fmi3Instance,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
pub(crate) type CompletedIntegratorStep = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
) -> fmi3Status;

/// The standard header's function types are these signatures (checked at compile time).
const _: () = {
    let _: fn(InstantiateCoSimulation) -> fmi3InstantiateCoSimulationTYPE = Some;
    let _: fn(InstantiateModelExchange) -> fmi3InstantiateModelExchangeTYPE = Some;
    let _: fn(SetDebugLogging) -> fmi3SetDebugLoggingTYPE = Some;
    let _: fn(EnterInitializationMode) -> fmi3EnterInitializationModeTYPE = Some;
    let _: fn(Get<fmi3Float64>) -> fmi3GetFloat64TYPE = Some;
    let _: fn(Get<fmi3Int32>) -> fmi3GetInt32TYPE = Some;
    let _: fn(Get<fmi3Int64>) -> fmi3GetInt64TYPE = Some;
    let _: fn(Get<fmi3Boolean>) -> fmi3GetBooleanTYPE = Some;
    let _: fn(Get<fmi3String>) -> fmi3GetStringTYPE = Some;
    let _: fn(Set<fmi3Float64>) -> fmi3SetFloat64TYPE = Some;
    let _: fn(Set<fmi3Int32>) -> fmi3SetInt32TYPE = Some;
    let _: fn(Set<fmi3Int64>) -> fmi3SetInt64TYPE = Some;
    let _: fn(Set<fmi3Boolean>) -> fmi3SetBooleanTYPE = Some;
    let _: fn(Set<fmi3String>) -> fmi3SetStringTYPE = Some;
    let _: fn(DoStep) -> fmi3DoStepTYPE = Some;
    let _: fn(UpdateDiscreteStates) -> fmi3UpdateDiscreteStatesTYPE = Some;
    let _: fn(CompletedIntegratorStep) -> fmi3CompletedIntegratorStepTYPE = Some;
};

/// The Model Exchange functions of FMI 3.0 whose signatures are its own.
pub(crate) struct ModelExchange {
    pub instantiate: InstantiateModelExchange,
    pub update_discrete_states: UpdateDiscreteStates,
    pub completed_integrator_step: CompletedIntegratorStep,
}

/// The co-simulation functions of FMI 3.0 whose signatures are its own.
pub(crate) struct CoSimulation {
    pub instantiate: InstantiateCoSimulation,
    pub do_step: DoStep,
}

/// The FMI 3.0 functions whose signatures are its own.
pub(crate) struct Functions {
    pub set_debug_logging: SetDebugLogging,
    pub enter_initialization_mode: EnterInitializationMode,
    pub get_float64: Get<fmi3Float64>,
    pub get_int32: Get<fmi3Int32>,
    pub get_int64: Get<fmi3Int64>,
    pub get_boolean: Get<fmi3Boolean>,
    pub get_string: Get<fmi3String>,
    pub set_float64: Set<fmi3Float64>,
    pub set_int32: Set<fmi3Int32>,
    pub set_int64: Set<fmi3Int64>,
    pub set_boolean: Set<fmi3Boolean>,
    pub set_string: Set<fmi3String>,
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
                instantiate: resolve(library, path, "fmi3InstantiateCoSimulation")?,
                do_step: resolve(library, path, "fmi3DoStep")?,
            })
        } else {
            None
        };
        let model_exchange = if model_exchange {
            Some(ModelExchange {
                instantiate: resolve(library, path, "fmi3InstantiateModelExchange")?,
                update_discrete_states: resolve(library, path, "fmi3UpdateDiscreteStates")?,
                completed_integrator_step: resolve(library, path, "fmi3CompletedIntegratorStep")?,
            })
        } else {
            None
        };
        Ok(Self {
            set_debug_logging: resolve(library, path, "fmi3SetDebugLogging")?,
            enter_initialization_mode: resolve(library, path, "fmi3EnterInitializationMode")?,
            get_float64: resolve(library, path, "fmi3GetFloat64")?,
            get_int32: resolve(library, path, "fmi3GetInt32")?,
            get_int64: resolve(library, path, "fmi3GetInt64")?,
            get_boolean: resolve(library, path, "fmi3GetBoolean")?,
            get_string: resolve(library, path, "fmi3GetString")?,
            set_float64: resolve(library, path, "fmi3SetFloat64")?,
            set_int32: resolve(library, path, "fmi3SetInt32")?,
            set_int64: resolve(library, path, "fmi3SetInt64")?,
            set_boolean: resolve(library, path, "fmi3SetBoolean")?,
            set_string: resolve(library, path, "fmi3SetString")?,
            co_simulation,
            model_exchange,
        })
    }
}

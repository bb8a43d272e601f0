//! A loaded FMU: the unpacked archive, its model description, and its library with the FMI 2.0
//! functions resolved once.

use std::ffi::{c_void, CString};
use std::fmt::Write;
use std::path::{Path, PathBuf};

use fmi_sys::fmi2::*;
use fmu_src::platform::{self, Platform};
use libloading::Library;

use crate::description::ModelDescription;
use crate::error::Error;
use crate::instance::Instance;

pub(crate) type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
pub(crate) type FreeInstance = unsafe extern "C" fn(fmi2Component);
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
pub(crate) type Lifecycle = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
pub(crate) type Get<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status;
pub(crate) type Set<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const T) -> fmi2Status;
pub(crate) type DoStep =
    unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
pub(crate) type GetStatus<T> =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;
pub(crate) type GetState = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
pub(crate) type SetState = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
pub(crate) type StateSize =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
pub(crate) type Serialize =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
pub(crate) type Deserialize =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;

pub(crate) type SetTime = unsafe extern "C" fn(fmi2Component, fmi2Real) -> fmi2Status;
pub(crate) type GetVector = unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
pub(crate) type SetVector =
    unsafe extern "C" fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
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
    let _: fn(FreeInstance) -> fmi2FreeInstanceTYPE = Some;
    let _: fn(SetDebugLogging) -> fmi2SetDebugLoggingTYPE = Some;
    let _: fn(SetupExperiment) -> fmi2SetupExperimentTYPE = Some;
    let _: fn(Lifecycle) -> fmi2ExitInitializationModeTYPE = Some;
    let _: fn(Get<fmi2Real>) -> fmi2GetRealTYPE = Some;
    let _: fn(Get<fmi2Integer>) -> fmi2GetIntegerTYPE = Some;
    let _: fn(Get<fmi2Boolean>) -> fmi2GetBooleanTYPE = Some;
    let _: fn(Set<fmi2Real>) -> fmi2SetRealTYPE = Some;
    let _: fn(Set<fmi2Integer>) -> fmi2SetIntegerTYPE = Some;
    let _: fn(Set<fmi2Boolean>) -> fmi2SetBooleanTYPE = Some;
    let _: fn(Get<fmi2String>) -> fmi2GetStringTYPE = Some;
    let _: fn(Set<fmi2String>) -> fmi2SetStringTYPE = Some;
    let _: fn(DoStep) -> fmi2DoStepTYPE = Some;
    let _: fn(Lifecycle) -> fmi2CancelStepTYPE = Some;
    let _: fn(GetStatus<fmi2Status>) -> fmi2GetStatusTYPE = Some;
    let _: fn(GetStatus<fmi2Real>) -> fmi2GetRealStatusTYPE = Some;
    let _: fn(GetStatus<fmi2Integer>) -> fmi2GetIntegerStatusTYPE = Some;
    let _: fn(GetStatus<fmi2Boolean>) -> fmi2GetBooleanStatusTYPE = Some;
    let _: fn(GetStatus<fmi2String>) -> fmi2GetStringStatusTYPE = Some;
    let _: fn(GetState) -> fmi2GetFMUstateTYPE = Some;
    let _: fn(SetState) -> fmi2SetFMUstateTYPE = Some;
    let _: fn(GetState) -> fmi2FreeFMUstateTYPE = Some;
    let _: fn(StateSize) -> fmi2SerializedFMUstateSizeTYPE = Some;
    let _: fn(Serialize) -> fmi2SerializeFMUstateTYPE = Some;
    let _: fn(Deserialize) -> fmi2DeSerializeFMUstateTYPE = Some;
    let _: fn(Lifecycle) -> fmi2EnterEventModeTYPE = Some;
    let _: fn(NewDiscreteStates) -> fmi2NewDiscreteStatesTYPE = Some;
    let _: fn(Lifecycle) -> fmi2EnterContinuousTimeModeTYPE = Some;
    let _: fn(CompletedIntegratorStep) -> fmi2CompletedIntegratorStepTYPE = Some;
    let _: fn(SetTime) -> fmi2SetTimeTYPE = Some;
    let _: fn(SetVector) -> fmi2SetContinuousStatesTYPE = Some;
    let _: fn(GetVector) -> fmi2GetDerivativesTYPE = Some;
    let _: fn(GetVector) -> fmi2GetEventIndicatorsTYPE = Some;
    let _: fn(GetVector) -> fmi2GetContinuousStatesTYPE = Some;
    let _: fn(GetVector) -> fmi2GetNominalsOfContinuousStatesTYPE = Some;
};

/// The Model Exchange functions (present when the FMU declares `<ModelExchange>` with the
/// co-simulation's library).
pub(crate) struct ModelExchangeApi {
    pub enter_event_mode: Lifecycle,
    pub new_discrete_states: NewDiscreteStates,
    pub enter_continuous_time_mode: Lifecycle,
    pub completed_integrator_step: CompletedIntegratorStep,
    pub set_time: SetTime,
    pub set_continuous_states: SetVector,
    pub get_derivatives: GetVector,
    pub get_event_indicators: GetVector,
    pub get_continuous_states: GetVector,
    pub get_nominals: GetVector,
}

/// The functions for saving and restoring states (present when the FMU declares them).
pub(crate) struct StateApi {
    pub get: GetState,
    pub set: SetState,
    pub free: GetState,
    pub size: StateSize,
    pub serialize: Serialize,
    pub deserialize: Deserialize,
}

/// The FMI 2.0 functions the master calls, resolved at load.
pub(crate) struct Api {
    pub instantiate: Instantiate,
    pub free_instance: FreeInstance,
    pub set_debug_logging: SetDebugLogging,
    pub setup_experiment: SetupExperiment,
    pub enter_initialization_mode: Lifecycle,
    pub exit_initialization_mode: Lifecycle,
    pub terminate: Lifecycle,
    pub reset: Lifecycle,
    pub get_real: Get<fmi2Real>,
    pub get_integer: Get<fmi2Integer>,
    pub get_boolean: Get<fmi2Boolean>,
    pub set_real: Set<fmi2Real>,
    pub set_integer: Set<fmi2Integer>,
    pub set_boolean: Set<fmi2Boolean>,
    pub get_string: Get<fmi2String>,
    pub set_string: Set<fmi2String>,
    pub do_step: DoStep,
    pub cancel_step: Lifecycle,
    pub get_status: GetStatus<fmi2Status>,
    pub get_real_status: GetStatus<fmi2Real>,
    pub get_integer_status: GetStatus<fmi2Integer>,
    pub get_boolean_status: GetStatus<fmi2Boolean>,
    pub get_string_status: GetStatus<fmi2String>,
    pub states: Option<StateApi>,
    pub model_exchange: Option<ModelExchangeApi>,
}

/// An unpacked, loaded FMU. Instances borrow it.
pub struct Fmu {
    path: PathBuf,
    description: ModelDescription,
    pub(crate) api: Api,
    /// The `file:` URI of the unpacked `resources` folder, for fmi2Instantiate.
    pub(crate) resource_location: CString,
    /// Declared before the folder so that the library is unloaded before the folder goes.
    _library: Library,
    _dir: tempfile::TempDir,
}

/// `path` as a `file:` URI (`file:///…`), each byte outside the unreserved set and `/`
/// percent-encoded (RFC 3986), as the standard asks of `fmuResourceLocation`.
pub fn file_uri(path: &Path) -> String {
    let mut out = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                out.push(b as char)
            }
            _ => {
                let _ = write!(out, "%{b:02X}");
            }
        }
    }
    out
}

fn resolve<T: Copy>(library: &Library, path: &Path, name: &'static str) -> Result<T, Error> {
    // SAFETY: `T` is the standard's signature for `name` (checked against fmi-sys above).
    unsafe { library.get::<T>(name.as_bytes()) }
        .map(|symbol| *symbol)
        .map_err(|_| Error::MissingFunction {
            path: path.to_path_buf(),
            function: name,
        })
}

/// The model description of the FMU at `path`, read from its archive alone (nothing unpacked,
/// no library loaded): for a caller that needs only the variables, such as their start values.
pub fn read_description(path: &Path) -> Result<ModelDescription, Error> {
    let mut archive = open_archive(path)?;
    let mut xml = String::new();
    std::io::Read::read_to_string(
        &mut archive
            .by_name("modelDescription.xml")
            .map_err(|e| archive_fault(path, format!("modelDescription.xml: {e}")))?,
        &mut xml,
    )
    .map_err(|e| archive_fault(path, format!("modelDescription.xml: {e}")))?;
    ModelDescription::parse(&xml).map_err(|message| Error::Description {
        path: path.to_path_buf(),
        message,
    })
}

/// What is wrong with the archive `path`.
fn archive_fault(path: &Path, message: String) -> Error {
    Error::Archive {
        path: path.to_path_buf(),
        message,
    }
}

/// The FMU at `path` opened as a zip archive.
fn open_archive(path: &Path) -> Result<zip::ZipArchive<std::fs::File>, Error> {
    let file = std::fs::File::open(path).map_err(|e| archive_fault(path, e.to_string()))?;
    zip::ZipArchive::new(file).map_err(|e| archive_fault(path, format!("not an FMU: {e}")))
}

impl Fmu {
    /// Unpack `path` into a temporary folder, read its model description, check it, and load
    /// its library for this platform.
    pub fn load(path: &Path) -> Result<Self, Error> {
        Self::load_in(path, &std::env::temp_dir())
    }

    /// [`Fmu::load`], unpacking into a new folder inside `parent` (removed with the `Fmu`).
    pub fn load_in(path: &Path, parent: &Path) -> Result<Self, Error> {
        let archive_error = |message: String| archive_fault(path, message);
        let mut archive = open_archive(path)?;
        let dir = tempfile::Builder::new()
            .prefix("fmi-master")
            .tempdir_in(parent)
            .map_err(|e| archive_error(format!("{}: {e}", parent.display())))?;
        let platforms = unpack(&mut archive, dir.path()).map_err(archive_error)?;
        let description = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
            .map_err(|e| e.to_string())
            .and_then(|xml| ModelDescription::parse(&xml))
            .map_err(|message| Error::Description {
                path: path.to_path_buf(),
                message,
            })?;
        let problems = description.problems();
        if !problems.is_empty() {
            return Err(Error::Invalid {
                path: path.to_path_buf(),
                problems,
            });
        }
        let resource_location = CString::new(file_uri(&dir.path().join("resources")))
            .map_err(|_| archive_error("the unpacked folder's path has a NUL byte".into()))?;
        let library = load_library(path, dir.path(), &description.model_identifier, &platforms)?;
        let states = if description.can_get_and_set_state {
            Some(StateApi {
                get: resolve(&library, path, "fmi2GetFMUstate")?,
                set: resolve(&library, path, "fmi2SetFMUstate")?,
                free: resolve(&library, path, "fmi2FreeFMUstate")?,
                size: resolve(&library, path, "fmi2SerializedFMUstateSize")?,
                serialize: resolve(&library, path, "fmi2SerializeFMUstate")?,
                deserialize: resolve(&library, path, "fmi2DeSerializeFMUstate")?,
            })
        } else {
            None
        };
        let model_exchange = model_exchange_api(&library, path, &description)?;
        let api = Api {
            instantiate: resolve(&library, path, "fmi2Instantiate")?,
            free_instance: resolve(&library, path, "fmi2FreeInstance")?,
            set_debug_logging: resolve(&library, path, "fmi2SetDebugLogging")?,
            setup_experiment: resolve(&library, path, "fmi2SetupExperiment")?,
            enter_initialization_mode: resolve(&library, path, "fmi2EnterInitializationMode")?,
            exit_initialization_mode: resolve(&library, path, "fmi2ExitInitializationMode")?,
            terminate: resolve(&library, path, "fmi2Terminate")?,
            reset: resolve(&library, path, "fmi2Reset")?,
            get_real: resolve(&library, path, "fmi2GetReal")?,
            get_integer: resolve(&library, path, "fmi2GetInteger")?,
            get_boolean: resolve(&library, path, "fmi2GetBoolean")?,
            set_real: resolve(&library, path, "fmi2SetReal")?,
            set_integer: resolve(&library, path, "fmi2SetInteger")?,
            set_boolean: resolve(&library, path, "fmi2SetBoolean")?,
            get_string: resolve(&library, path, "fmi2GetString")?,
            set_string: resolve(&library, path, "fmi2SetString")?,
            do_step: resolve(&library, path, "fmi2DoStep")?,
            cancel_step: resolve(&library, path, "fmi2CancelStep")?,
            get_status: resolve(&library, path, "fmi2GetStatus")?,
            get_real_status: resolve(&library, path, "fmi2GetRealStatus")?,
            get_integer_status: resolve(&library, path, "fmi2GetIntegerStatus")?,
            get_boolean_status: resolve(&library, path, "fmi2GetBooleanStatus")?,
            get_string_status: resolve(&library, path, "fmi2GetStringStatus")?,
            states,
            model_exchange,
        };
        Ok(Self {
            path: path.to_path_buf(),
            description,
            api,
            resource_location,
            _library: library,
            _dir: dir,
        })
    }

    /// The .fmu file it came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its model description.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// A new co-simulation instance called `name`.
    pub fn instantiate(&self, name: &str) -> Result<Instance<'_>, Error> {
        Instance::new(self, name)
    }

    /// A new Model Exchange instance called `name`, stepped like a co-simulation one by the
    /// master's integrator at relative tolerance `tolerance` (see [`Instance::do_step`]).
    pub fn instantiate_model_exchange(
        &self,
        name: &str,
        tolerance: f64,
    ) -> Result<Instance<'_>, Error> {
        Instance::new_model_exchange(self, name, tolerance)
    }
}

/// The Model Exchange functions, when the FMU has that interface in its co-simulation library.
fn model_exchange_api(
    library: &Library,
    path: &Path,
    description: &ModelDescription,
) -> Result<Option<ModelExchangeApi>, Error> {
    match &description.model_exchange {
        Some(me) if me.model_identifier == description.model_identifier => {
            Ok(Some(ModelExchangeApi {
                enter_event_mode: resolve(library, path, "fmi2EnterEventMode")?,
                new_discrete_states: resolve(library, path, "fmi2NewDiscreteStates")?,
                enter_continuous_time_mode: resolve(library, path, "fmi2EnterContinuousTimeMode")?,
                completed_integrator_step: resolve(library, path, "fmi2CompletedIntegratorStep")?,
                set_time: resolve(library, path, "fmi2SetTime")?,
                set_continuous_states: resolve(library, path, "fmi2SetContinuousStates")?,
                get_derivatives: resolve(library, path, "fmi2GetDerivatives")?,
                get_event_indicators: resolve(library, path, "fmi2GetEventIndicators")?,
                get_continuous_states: resolve(library, path, "fmi2GetContinuousStates")?,
                get_nominals: resolve(library, path, "fmi2GetNominalsOfContinuousStates")?,
            }))
        }
        _ => Ok(None),
    }
}

/// Load `binaries/<this platform>/<identifier><suffix>` from the unpacked FMU in `dir`.
/// Unpack `archive` into `dir`, leaving out the binaries of other platforms than this one (a
/// master loads only its own: a win64 DLL is megabytes unzipped for nothing); returns every
/// platform folder the FMU has binaries for, in archive order.
fn unpack(archive: &mut zip::ZipArchive<std::fs::File>, dir: &Path) -> Result<Vec<String>, String> {
    let host = Platform::host().map(|p| p.folder);
    let mut platforms: Vec<String> = Vec::new();
    for index in 0..archive.len() {
        let mut entry = archive.by_index(index).map_err(|e| e.to_string())?;
        let Some(relative) = entry.enclosed_name() else {
            return Err(format!("entry {index}: a path outside the archive"));
        };
        let mut parts = relative
            .components()
            .map(|c| c.as_os_str().to_string_lossy());
        if let (Some(top), Some(folder), Some(_)) = (parts.next(), parts.next(), parts.next()) {
            if top == "binaries" {
                if !platforms.iter().any(|p| *p == folder) {
                    platforms.push(folder.to_string());
                }
                if host != Some(folder.as_ref()) {
                    continue;
                }
            }
        }
        let target = dir.join(&relative);
        if entry.is_dir() {
            std::fs::create_dir_all(&target).map_err(|e| e.to_string())?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
        }
        let mut file =
            std::fs::File::create(&target).map_err(|e| format!("{}: {e}", target.display()))?;
        std::io::copy(&mut entry, &mut file).map_err(|e| format!("{}: {e}", relative.display()))?;
    }
    Ok(platforms)
}

fn load_library(
    fmu: &Path,
    dir: &Path,
    identifier: &str,
    platforms: &[String],
) -> Result<Library, Error> {
    let library_error = |message: String| Error::Library {
        path: fmu.to_path_buf(),
        message,
    };
    let host = Platform::host().ok_or_else(|| library_error(platform::unsupported_host()))?;
    let relative = host.library_path(fmu_src::FmiVersion::V2, identifier);
    let file = dir.join(&relative);
    if !file.is_file() {
        return Err(library_error(format!(
            "no {relative} in the FMU (it has binaries for: {})",
            if platforms.is_empty() {
                "none".to_string()
            } else {
                platforms.join(", ")
            }
        )));
    }
    // SAFETY: loading an FMU's library runs its initialisers; the FMU is trusted code.
    unsafe { Library::new(&file) }.map_err(|e| library_error(format!("{relative}: {e}")))
}

unsafe extern "C" {
    /// The C runtime's allocator, for the FMU's memory callbacks.
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

/// The memory callbacks the standard requires (FMUs may allocate through them).
pub(crate) fn allocator() -> (fmi2CallbackAllocateMemory, fmi2CallbackFreeMemory) {
    (Some(calloc), Some(free))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write as _;

    #[test]
    fn unpacking_leaves_out_other_platforms_binaries_and_names_every_platform() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.fmu");
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        for name in [
            "modelDescription.xml",
            "binaries/win64/m.dll",
            "binaries/linux64/m.so",
            "resources/table.txt",
        ] {
            zip.start_file(name, options).unwrap();
            zip.write_all(name.as_bytes()).unwrap();
        }
        zip.add_directory("documentation", options).unwrap();
        zip.finish().unwrap();
        let out = dir.path().join("out");
        let mut archive = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        let platforms = unpack(&mut archive, &out).unwrap();
        assert_eq!(platforms, ["win64", "linux64"]);
        let host = Platform::host().unwrap().folder;
        for platform in ["win64", "linux64"] {
            let unpacked = out.join("binaries").join(platform).is_dir();
            assert_eq!(unpacked, platform == host, "{platform}");
        }
        let resource = std::fs::read_to_string(out.join("resources/table.txt")).unwrap();
        assert_eq!(resource, "resources/table.txt");
        assert!(out.join("documentation").is_dir());
    }
}

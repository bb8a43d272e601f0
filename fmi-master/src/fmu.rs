//! A loaded FMU: the unpacked archive, its model description, and its library with the FMI 2.0
//! or 3.0 functions resolved once. The functions both versions declare with one C signature
//! are here; those whose signatures differ are in `fmi2` and `fmi3`.

use std::ffi::{c_void, CString};
use std::fmt::Write;
use std::path::{Path, PathBuf};

use fmi_sys::fmi2::*;
use fmi_sys::fmi3::*;
use fmu_src::platform::{self, Platform};
use fmu_src::FmiVersion;
use libloading::Library;

use crate::description::ModelDescription;
use crate::error::Error;
use crate::instance::Instance;
use crate::{fmi2, fmi3};

pub(crate) type FreeInstance = unsafe extern "C" fn(fmi2Component);
pub(crate) type Lifecycle = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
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

/// Both standard headers declare these functions with these signatures (checked at compile
/// time; the serialize pair differs only in its byte type, `char` against `uint8_t`).
const _: () = {
    let _: fn(FreeInstance) -> fmi2FreeInstanceTYPE = Some;
    let _: fn(FreeInstance) -> fmi3FreeInstanceTYPE = Some;
    let _: fn(Lifecycle) -> fmi2ExitInitializationModeTYPE = Some;
    let _: fn(Lifecycle) -> fmi3ExitInitializationModeTYPE = Some;
    let _: fn(Lifecycle) -> fmi3EnterEventModeTYPE = Some;
    let _: fn(Lifecycle) -> fmi3EnterContinuousTimeModeTYPE = Some;
    let _: fn(GetState) -> fmi2GetFMUstateTYPE = Some;
    let _: fn(GetState) -> fmi3GetFMUStateTYPE = Some;
    let _: fn(SetState) -> fmi2SetFMUstateTYPE = Some;
    let _: fn(SetState) -> fmi3SetFMUStateTYPE = Some;
    let _: fn(GetState) -> fmi2FreeFMUstateTYPE = Some;
    let _: fn(GetState) -> fmi3FreeFMUStateTYPE = Some;
    let _: fn(StateSize) -> fmi2SerializedFMUstateSizeTYPE = Some;
    let _: fn(StateSize) -> fmi3SerializedFMUStateSizeTYPE = Some;
    let _: fn(Serialize) -> fmi2SerializeFMUstateTYPE = Some;
    let _: fn(Deserialize) -> fmi2DeSerializeFMUstateTYPE = Some;
    let _: fn(Lifecycle) -> fmi2EnterEventModeTYPE = Some;
    let _: fn(Lifecycle) -> fmi2EnterContinuousTimeModeTYPE = Some;
    let _: fn(SetTime) -> fmi2SetTimeTYPE = Some;
    let _: fn(SetTime) -> fmi3SetTimeTYPE = Some;
    let _: fn(SetVector) -> fmi2SetContinuousStatesTYPE = Some;
    let _: fn(SetVector) -> fmi3SetContinuousStatesTYPE = Some;
    let _: fn(GetVector) -> fmi2GetDerivativesTYPE = Some;
    let _: fn(GetVector) -> fmi3GetContinuousStateDerivativesTYPE = Some;
    let _: fn(GetVector) -> fmi2GetEventIndicatorsTYPE = Some;
    let _: fn(GetVector) -> fmi3GetEventIndicatorsTYPE = Some;
    let _: fn(GetVector) -> fmi2GetContinuousStatesTYPE = Some;
    let _: fn(GetVector) -> fmi3GetContinuousStatesTYPE = Some;
    let _: fn(GetVector) -> fmi2GetNominalsOfContinuousStatesTYPE = Some;
    let _: fn(GetVector) -> fmi3GetNominalsOfContinuousStatesTYPE = Some;
};

/// The Model Exchange functions both versions share (present when the FMU declares
/// `<ModelExchange>` with the co-simulation's library).
pub(crate) struct ModelExchangeApi {
    pub enter_event_mode: Lifecycle,
    pub enter_continuous_time_mode: Lifecycle,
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

/// The functions of one version whose signatures are that version's own.
pub(crate) enum Functions {
    /// FMI 2.0.
    V2(fmi2::Functions),
    /// FMI 3.0.
    V3(fmi3::Functions),
}

/// The functions the master calls, resolved at load.
pub(crate) struct Api {
    pub free_instance: FreeInstance,
    pub exit_initialization_mode: Lifecycle,
    pub terminate: Lifecycle,
    pub reset: Lifecycle,
    pub states: Option<StateApi>,
    pub model_exchange: Option<ModelExchangeApi>,
    pub functions: Functions,
}

impl Api {
    /// Resolve every function the master calls in `library`, of the FMU at `path` described by
    /// `description`.
    fn resolve(
        library: &Library,
        path: &Path,
        description: &ModelDescription,
    ) -> Result<Self, Error> {
        let version = description.version;
        macro_rules! get {
            ($function:literal) => {
                resolve(library, path, version.named($function))
            };
        }
        let states = if description.can_get_and_set_state {
            Some(StateApi {
                get: get!("fmi2GetFMUstate")?,
                set: get!("fmi2SetFMUstate")?,
                free: get!("fmi2FreeFMUstate")?,
                size: get!("fmi2SerializedFMUstateSize")?,
                serialize: get!("fmi2SerializeFMUstate")?,
                deserialize: get!("fmi2DeSerializeFMUstate")?,
            })
        } else {
            None
        };
        let has_model_exchange = description
            .model_exchange
            .as_ref()
            .is_some_and(|me| me.model_identifier == description.model_identifier);
        let model_exchange = if has_model_exchange {
            Some(ModelExchangeApi {
                enter_event_mode: get!("fmi2EnterEventMode")?,
                enter_continuous_time_mode: get!("fmi2EnterContinuousTimeMode")?,
                set_time: get!("fmi2SetTime")?,
                set_continuous_states: get!("fmi2SetContinuousStates")?,
                get_derivatives: get!("fmi2GetDerivatives")?,
                get_event_indicators: get!("fmi2GetEventIndicators")?,
                get_continuous_states: get!("fmi2GetContinuousStates")?,
                get_nominals: get!("fmi2GetNominalsOfContinuousStates")?,
            })
        } else {
            None
        };
        let (cs, me) = (description.co_simulation, has_model_exchange);
        let functions = match version {
            FmiVersion::V2 => Functions::V2(fmi2::Functions::resolve(library, path, cs, me)?),
            FmiVersion::V3 => Functions::V3(fmi3::Functions::resolve(library, path, cs, me)?),
        };
        Ok(Self {
            free_instance: get!("fmi2FreeInstance")?,
            exit_initialization_mode: get!("fmi2ExitInitializationMode")?,
            terminate: get!("fmi2Terminate")?,
            reset: get!("fmi2Reset")?,
            states,
            model_exchange,
            functions,
        })
    }
}

/// An unpacked, loaded FMU. Instances borrow it.
pub struct Fmu {
    path: PathBuf,
    description: ModelDescription,
    pub(crate) api: Api,
    /// The unpacked `resources` folder as fmi2Instantiate takes it (a `file:` URI) or as
    /// fmi3Instantiate* do (a path ending in a separator).
    pub(crate) resource_location: CString,
    /// Declared before the folder so that the library is unloaded before the folder goes;
    /// `None` only while dropped (see [`Fmu`]'s `Drop`).
    library: Option<Library>,
    _dir: tempfile::TempDir,
}

impl Drop for Fmu {
    /// Unloads the library, but that of an FMU that declares `needsExecutionTool`: such a
    /// library embeds the tool it needs (pythonfmu's an interpreter, whose finalisation on
    /// unloading corrupts the host's heap, pythonfmu issues #213 and #228) and stays loaded
    /// until the process ends, as fmpy leaves it.
    fn drop(&mut self) {
        if self.description.needs_execution_tool {
            std::mem::forget(self.library.take());
        }
    }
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

pub(crate) fn resolve<T: Copy>(
    library: &Library,
    path: &Path,
    name: &'static str,
) -> Result<T, Error> {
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
                version: description.version.as_str(),
                problems,
            });
        }
        let resources = dir.path().join("resources");
        let resource_location = match description.version {
            FmiVersion::V2 => file_uri(&resources),
            FmiVersion::V3 => format!("{}{}", resources.display(), std::path::MAIN_SEPARATOR),
        };
        let resource_location = CString::new(resource_location)
            .map_err(|_| archive_error("the unpacked folder's path has a NUL byte".into()))?;
        let library = load_library(path, dir.path(), &description, &platforms)?;
        let api = Api::resolve(&library, path, &description)?;
        Ok(Self {
            path: path.to_path_buf(),
            description,
            api,
            resource_location,
            library: Some(library),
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

/// Unpack `archive` into `dir`, leaving out the binaries of other platforms than this one (a
/// master loads only its own, under either version's folder name: a win64 DLL is megabytes unzipped for nothing); returns every
/// platform folder the FMU has binaries for, in archive order.
fn unpack(archive: &mut zip::ZipArchive<std::fs::File>, dir: &Path) -> Result<Vec<String>, String> {
    let host = Platform::host().map(|p| [p.folder, p.fmi3_folder]);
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
                if !host.is_some_and(|h| h.contains(&folder.as_ref())) {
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

/// Load `binaries/<this platform>/<identifier><suffix>` (the platform's folder of the FMU's
/// version) from the unpacked FMU in `dir`.
fn load_library(
    fmu: &Path,
    dir: &Path,
    description: &ModelDescription,
    platforms: &[String],
) -> Result<Library, Error> {
    let library_error = |message: String| Error::Library {
        path: fmu.to_path_buf(),
        message,
    };
    let host = Platform::host().ok_or_else(|| library_error(platform::unsupported_host()))?;
    let relative = host.library_path(description.version, &description.model_identifier);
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
    unsafe { Library::new(&file) }.map_err(|e| {
        let hint = match description.needs_execution_tool {
            true => "; the FMU declares needsExecutionTool: the tool it embeds must be on this host (for a pythonfmu FMU outside a Python process: Python's shared library preloaded, LD_PRELOAD, and the packages it imports on PYTHONPATH)",
            false => "",
        };
        library_error(format!("{relative}: {e}{hint}"))
    })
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

//! A small FMI 2.0 co-simulation master: unzips an FMU, loads its library with libloading,
//! reads the value references from its modelDescription.xml, and drives an instance. Knows
//! nothing about gimbals.

use std::collections::HashMap;
use std::ffi::{c_char, CString};
use std::path::{Path, PathBuf};

use fmi_sys::fmi2::*;
use libloading::Library;
use quick_xml::events::Event;

/// A variable as the master needs it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    /// fmi2Real
    Real,
    /// fmi2Integer or an Enumeration
    Integer,
    /// fmi2Boolean
    Boolean,
}

/// Variables by name: value reference and type.
type VariableTable = HashMap<String, (u32, VarType)>;

/// An unzipped, loaded FMU.
pub struct Fmu {
    path: PathBuf,
    _dir: tempfile::TempDir,
    library: Library,
    guid: CString,
    variables: VariableTable,
}

fn context(path: &Path) -> impl Fn(String) -> String + '_ {
    move |e| format!("{}: {e}", path.display())
}

/// The value of attribute `key` of an XML element, unescaped.
pub fn attribute(e: &quick_xml::events::BytesStart, key: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == key)
        .and_then(|a| {
            a.normalized_value(quick_xml::XmlVersion::default())
                .ok()
                .map(|v| v.into_owned())
        })
}

/// `guid`, `modelIdentifier` and the variables of a modelDescription.xml.
fn parse_model_description(xml: &str) -> Result<(String, String, VariableTable), String> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let (mut guid, mut identifier) = (None, None);
    let mut variables = HashMap::new();
    let mut current: Option<(String, u32)> = None;
    loop {
        match reader.read_event().map_err(|e| e.to_string())? {
            Event::Start(e) | Event::Empty(e) => {
                let attr = |key: &str| attribute(&e, key);
                match e.name().as_ref() {
                    "fmiModelDescription" => guid = attr("guid"),
                    "CoSimulation" => identifier = attr("modelIdentifier"),
                    "ScalarVariable" => {
                        let name = attr("name").ok_or("a ScalarVariable has no name")?;
                        let vr = attr("valueReference")
                            .and_then(|v| v.parse().ok())
                            .ok_or_else(|| {
                                format!("variable {name} has no valid valueReference")
                            })?;
                        current = Some((name, vr));
                    }
                    kind @ ("Real" | "Integer" | "Enumeration" | "Boolean") => {
                        if let Some((name, vr)) = current.take() {
                            let t = match kind {
                                "Real" => VarType::Real,
                                "Boolean" => VarType::Boolean,
                                _ => VarType::Integer,
                            };
                            variables.insert(name, (vr, t));
                        }
                    }
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Ok((
        guid.ok_or("no guid attribute")?,
        identifier.ok_or("no CoSimulation element: not a co-simulation FMU")?,
        variables,
    ))
}

impl Fmu {
    /// Unzip and load `path`.
    pub fn load(path: &Path) -> Result<Self, String> {
        let err = context(path);
        let file = std::fs::File::open(path)
            .map_err(|e| err(format!("{e} (run scripts/build first?)")))?;
        let mut archive = zip::ZipArchive::new(file).map_err(|e| err(e.to_string()))?;
        let dir = tempfile::Builder::new()
            .prefix("gimbal-fmu")
            .tempdir()
            .map_err(|e| err(e.to_string()))?;
        archive
            .extract(dir.path())
            .map_err(|e| err(e.to_string()))?;
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
            .map_err(|e| err(e.to_string()))?;
        let (guid, identifier, variables) =
            parse_model_description(&xml).map_err(|e| err(format!("modelDescription.xml: {e}")))?;
        let so = dir
            .path()
            .join("binaries/linux64")
            .join(format!("{identifier}{}", std::env::consts::DLL_SUFFIX));
        // SAFETY: loading an FMU's library runs its initialisers; FMUs are trusted code here.
        let library = unsafe { Library::new(&so) }.map_err(|e| err(e.to_string()))?;
        Ok(Self {
            path: path.to_path_buf(),
            _dir: dir,
            library,
            guid: CString::new(guid).map_err(|e| err(e.to_string()))?,
            variables,
        })
    }

    /// Value reference and type of `name`.
    pub fn variable(&self, name: &str) -> Option<(u32, VarType)> {
        self.variables.get(name).copied()
    }

    fn symbol<T: Copy>(&self, name: &str) -> Result<T, String> {
        // SAFETY: the symbol types are the standard's fmi2XxxTYPE for these names.
        unsafe { self.library.get::<T>(name.as_bytes()) }
            .map(|s| *s)
            .map_err(|e| format!("{}: {name}: {e}", self.path.display()))
    }
}

/// Warnings and errors from the FMUs go to stderr (fmi-sys's C logger formats them and
/// forwards them to the `log` crate, fmi2OK messages as Info, which are dropped).
struct StderrLog;

impl log::Log for StderrLog {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }
    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            eprintln!(
                "[{}] {}: {}",
                record.level(),
                record.target(),
                record.args()
            );
        }
    }
    fn flush(&self) {}
}

static LOGGER: StderrLog = StderrLog;

/// The fmi2 functions an instance uses.
struct Api {
    free: fmi2FreeInstanceTYPE,
    setup: fmi2SetupExperimentTYPE,
    enter: fmi2EnterInitializationModeTYPE,
    exit: fmi2ExitInitializationModeTYPE,
    terminate: fmi2TerminateTYPE,
    get_real: fmi2GetRealTYPE,
    set_real: fmi2SetRealTYPE,
    get_boolean: fmi2GetBooleanTYPE,
    set_integer: fmi2SetIntegerTYPE,
    set_boolean: fmi2SetBooleanTYPE,
    do_step: fmi2DoStepTYPE,
}

/// One instance of an FMU, freed on drop.
pub struct Slave<'a> {
    fmu: &'a Fmu,
    api: Api,
    component: fmi2Component,
    name: String,
    /// Whether initialisation finished (only then is fmi2Terminate legal).
    running: bool,
    _callbacks: Box<fmi2CallbackFunctions>,
}

fn call(f: Option<impl Sized>, name: &str) -> Result<(), String> {
    f.map(|_| ())
        .ok_or_else(|| format!("the FMU does not export {name}"))
}

impl<'a> Slave<'a> {
    /// Instantiate `fmu` as `name` (co-simulation, logging errors to stderr).
    pub fn new(fmu: &'a Fmu, name: &str) -> Result<Self, String> {
        let _ = log::set_logger(&LOGGER);
        let api = Api {
            free: fmu.symbol("fmi2FreeInstance")?,
            setup: fmu.symbol("fmi2SetupExperiment")?,
            enter: fmu.symbol("fmi2EnterInitializationMode")?,
            exit: fmu.symbol("fmi2ExitInitializationMode")?,
            terminate: fmu.symbol("fmi2Terminate")?,
            get_real: fmu.symbol("fmi2GetReal")?,
            set_real: fmu.symbol("fmi2SetReal")?,
            get_boolean: fmu.symbol("fmi2GetBoolean")?,
            set_integer: fmu.symbol("fmi2SetInteger")?,
            set_boolean: fmu.symbol("fmi2SetBoolean")?,
            do_step: fmu.symbol("fmi2DoStep")?,
        };
        let debug_logging: fmi2SetDebugLoggingTYPE = fmu.symbol("fmi2SetDebugLogging")?;
        let instantiate: fmi2InstantiateTYPE = fmu.symbol("fmi2Instantiate")?;
        let instantiate = instantiate.ok_or("the FMU does not export fmi2Instantiate")?;
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let instance_name = CString::new(name).map_err(|e| e.to_string())?;
        // SAFETY: valid NUL-terminated strings and callbacks that outlive the instance.
        let component = unsafe {
            instantiate(
                instance_name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                fmu.guid.as_ptr(),
                c"".as_ptr() as *const c_char,
                &*callbacks,
                0,
                1,
            )
        };
        if component.is_null() {
            return Err(format!(
                "{}: fmi2Instantiate failed for {name}",
                fmu.path.display()
            ));
        }
        let slave = Self {
            fmu,
            api,
            component,
            name: name.to_string(),
            running: false,
            _callbacks: callbacks,
        };
        call(slave.api.free, "fmi2FreeInstance")?;
        // loggingOn enables every category, logCalls too, which would format a message per call:
        // keep warnings and errors only.
        let debug_logging = debug_logging.ok_or("the FMU does not export fmi2SetDebugLogging")?;
        let categories = [
            c"logStatusWarning".as_ptr(),
            c"logStatusError".as_ptr(),
            c"logStatusFatal".as_ptr(),
        ];
        // SAFETY: a live component and an array of NUL-terminated category names.
        unsafe {
            slave.check(
                debug_logging(slave.component, 0, 0, std::ptr::null()),
                "fmi2SetDebugLogging",
            )?;
            slave.check(
                debug_logging(slave.component, 1, categories.len(), categories.as_ptr()),
                "fmi2SetDebugLogging",
            )?;
        }
        Ok(slave)
    }

    fn check(&self, status: fmi2Status, what: &str) -> Result<(), String> {
        if status <= fmi2Status_fmi2Warning {
            Ok(())
        } else {
            Err(format!("{}: {what} returned status {status}", self.name))
        }
    }

    fn lookup(&self, name: &str) -> Result<(u32, VarType), String> {
        self.fmu
            .variable(name)
            .ok_or_else(|| format!("{}: no variable {name:?}", self.name))
    }

    /// fmi2SetupExperiment + fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self, start: f64) -> Result<(), String> {
        let (setup, enter) = (
            self.api.setup.ok_or("no fmi2SetupExperiment")?,
            self.api.enter.ok_or("no fmi2EnterInitializationMode")?,
        );
        // SAFETY: a live component of this library.
        self.check(
            unsafe { setup(self.component, 0, 0.0, start, 0, 0.0) },
            "fmi2SetupExperiment",
        )?;
        self.check(
            unsafe { enter(self.component) },
            "fmi2EnterInitializationMode",
        )
    }

    /// fmi2ExitInitializationMode.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        let exit = self.api.exit.ok_or("no fmi2ExitInitializationMode")?;
        // SAFETY: a live component of this library.
        self.check(
            unsafe { exit(self.component) },
            "fmi2ExitInitializationMode",
        )?;
        self.running = true;
        Ok(())
    }

    /// Set a variable by name, converting the value to its type.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        let (vr, t) = self.lookup(name)?;
        let what = format!("setting {name} = {value}");
        // SAFETY: one value reference and one value, both valid for the call.
        let status = unsafe {
            match t {
                VarType::Real => {
                    self.api.set_real.ok_or("no fmi2SetReal")?(self.component, &vr, 1, &value)
                }
                VarType::Integer => {
                    let v = value as fmi2Integer;
                    self.api.set_integer.ok_or("no fmi2SetInteger")?(self.component, &vr, 1, &v)
                }
                VarType::Boolean => {
                    let v = (value != 0.0) as fmi2Boolean;
                    self.api.set_boolean.ok_or("no fmi2SetBoolean")?(self.component, &vr, 1, &v)
                }
            }
        };
        self.check(status, &what)
    }

    /// Whether the FMU has a variable called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.fmu.variable(name).is_some()
    }

    /// A Real or Boolean (as 0/1) variable by name.
    pub fn get(&self, name: &str) -> Result<f64, String> {
        let (vr, t) = self.lookup(name)?;
        // SAFETY: one value reference and one output slot.
        unsafe {
            match t {
                VarType::Boolean => {
                    let mut v: fmi2Boolean = 0;
                    self.check(
                        self.api.get_boolean.ok_or("no fmi2GetBoolean")?(
                            self.component,
                            &vr,
                            1,
                            &mut v,
                        ),
                        name,
                    )?;
                    Ok(v as f64)
                }
                _ => {
                    let mut v = 0.0;
                    self.check(
                        self.api.get_real.ok_or("no fmi2GetReal")?(self.component, &vr, 1, &mut v),
                        name,
                    )?;
                    Ok(v)
                }
            }
        }
    }

    /// fmi2DoStep.
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        let do_step = self.api.do_step.ok_or("no fmi2DoStep")?;
        // SAFETY: a live component of this library.
        let status = unsafe { do_step(self.component, time, step, 1) };
        self.running &= status <= fmi2Status_fmi2Warning;
        self.check(status, &format!("fmi2DoStep at t = {time}"))
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        // SAFETY: the component is live until here and freed once.
        unsafe {
            if let (true, Some(terminate)) = (self.running, self.api.terminate) {
                terminate(self.component);
            }
            if let Some(free) = self.api.free {
                free(self.component);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_committed_model_descriptions() {
        let xml = include_str!("../../modelDescription/GimbalRateController.xml");
        let (guid, id, vars) = parse_model_description(xml).unwrap();
        assert!(guid.starts_with('{'));
        assert_eq!(id, "GimbalRateController");
        assert_eq!(vars["law"].1, VarType::Integer);
        assert_eq!(vars["u_cmd"].1, VarType::Real);
    }
}

//! Why loading, instantiating or calling an FMU failed, naming the file, the instance, the
//! function, the variable and what the FMU itself logged.

use std::fmt;
use std::path::PathBuf;

use crate::description::Kind;

/// An fmi2Status other than fmi2OK and fmi2Warning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// fmi2Discard
    Discard,
    /// fmi2Error
    Error,
    /// fmi2Fatal
    Fatal,
    /// fmi2Pending (never legal for a synchronous call)
    Pending,
    /// A number the standard does not define.
    Unknown(u32),
}

impl Status {
    /// The status for a failed call's return value (`None` for fmi2OK and fmi2Warning).
    pub fn of(status: u32) -> Option<Status> {
        match status {
            0 | 1 => None,
            2 => Some(Status::Discard),
            3 => Some(Status::Error),
            4 => Some(Status::Fatal),
            5 => Some(Status::Pending),
            other => Some(Status::Unknown(other)),
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Discard => write!(f, "fmi2Discard"),
            Status::Error => write!(f, "fmi2Error"),
            Status::Fatal => write!(f, "fmi2Fatal"),
            Status::Pending => write!(f, "fmi2Pending"),
            Status::Unknown(s) => write!(f, "status {s}"),
        }
    }
}

/// What went wrong.
#[derive(Debug)]
pub enum Error {
    /// The FMU file could not be read or unpacked.
    Archive {
        /// The .fmu file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Its modelDescription.xml is missing or malformed.
    Description {
        /// The .fmu file.
        path: PathBuf,
        /// What is wrong, and where.
        message: String,
    },
    /// There is no binary for this platform, or it would not load.
    Library {
        /// The .fmu file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The library lacks a function the master needs.
    MissingFunction {
        /// The .fmu file.
        path: PathBuf,
        /// The function.
        function: &'static str,
    },
    /// No variable has that name.
    UnknownVariable {
        /// The model's name.
        model: String,
        /// The name asked for.
        name: String,
        /// The model's names closest to it, best first (perhaps none).
        closest: Vec<String>,
    },
    /// The variable is of another type than asked for.
    WrongType {
        /// The model's name.
        model: String,
        /// The variable.
        name: String,
        /// The type asked for.
        expected: &'static str,
        /// Its declared type.
        found: Kind,
    },
    /// A number its variable's type cannot hold (1.5 for an Integer).
    BadValue {
        /// The variable.
        name: String,
        /// Its declared type.
        kind: Kind,
        /// The number.
        value: f64,
    },
    /// A saved state that another instance made.
    /// The model description breaks a rule of the standard (each problem names the rule, the
    /// variable and its line).
    Invalid {
        /// The FMU.
        path: PathBuf,
        /// Its FMI version, `2.0` or `3.0`.
        version: &'static str,
        /// What is wrong.
        problems: Vec<String>,
    },
    /// A String to set holds a NUL byte, which C strings cannot.
    BadText {
        /// The variable.
        name: String,
        /// The text.
        value: String,
    },
    /// A call after the instance returned fmi2Fatal: only fmi2FreeInstance may follow.
    AfterFatal {
        /// The instance.
        instance: String,
        /// The function not called.
        function: &'static str,
    },
    ForeignState {
        /// The instance it was given to.
        instance: String,
    },
    /// The instantiate function returned NULL, or was not called.
    Instantiate {
        /// The instance name asked for.
        instance: String,
        /// `fmi2Instantiate`, `fmi3InstantiateCoSimulation` or `fmi3InstantiateModelExchange`.
        function: &'static str,
        /// What the FMU logged, if anything.
        message: Option<String>,
    },
    /// A call returned fmi2Discard, fmi2Error or fmi2Fatal.
    Call {
        /// The instance.
        instance: String,
        /// The function (`fmi2DoStep`).
        function: &'static str,
        /// What it was asked (`law = 7`, `t = 0.5`), empty when nothing more is to say.
        context: String,
        /// What it returned.
        status: Status,
        /// What the FMU logged with it, if anything.
        message: Option<String>,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Archive { path, message } => write!(f, "{}: {message}", path.display()),
            Error::Description { path, message } => {
                write!(f, "{}: modelDescription.xml: {message}", path.display())
            }
            Error::Library { path, message } => write!(f, "{}: {message}", path.display()),
            Error::MissingFunction { path, function } => {
                write!(f, "{}: the FMU does not export {function}", path.display())
            }
            Error::UnknownVariable {
                model,
                name,
                closest,
            } => {
                write!(f, "{model} has no variable {name:?}")?;
                if !closest.is_empty() {
                    write!(f, "; did you mean {}?", closest.join(", "))?;
                }
                Ok(())
            }
            Error::WrongType {
                model,
                name,
                expected,
                found,
            } => write!(
                f,
                "{model}: {name} is {}, not a value of type {expected}",
                found.with_article()
            ),
            Error::BadValue { name, kind, value } => {
                write!(f, "{name} is {}: {value} is not one", kind.with_article())
            }
            Error::Invalid {
                path,
                version,
                problems,
            } => write!(
                f,
                "{}: modelDescription.xml is not valid FMI {version}: {}",
                path.display(),
                problems.join("; ")
            ),
            Error::BadText { name, value } => {
                write!(
                    f,
                    "{name} is a String: {value:?} holds a NUL byte, which it cannot"
                )
            }
            Error::AfterFatal { instance, function } => {
                let v = version_of(function);
                write!(
                    f,
                    "{instance}: {function} not called: the instance returned {v}Fatal before, and only {v}FreeInstance may follow"
                )
            }
            Error::ForeignState { instance } => {
                write!(f, "{instance}: the saved state belongs to another instance")
            }
            Error::Instantiate {
                instance,
                function,
                message,
            } => {
                write!(f, "{instance}: {function} failed")?;
                message.iter().try_for_each(|m| write!(f, ": {m}"))
            }
            Error::Call {
                instance,
                function,
                context,
                status,
                message,
            } => {
                write!(f, "{instance}: {function}")?;
                if !context.is_empty() {
                    write!(f, " ({context})")?;
                }
                match (version_of(function), status) {
                    ("fmi3", Status::Unknown(_)) | ("fmi2", _) => write!(f, " returned {status}")?,
                    (v, _) => write!(f, " returned {}", status.to_string().replacen("fmi2", v, 1))?,
                }
                message.iter().try_for_each(|m| write!(f, ": {m}"))
            }
        }
    }
}

impl std::error::Error for Error {}

/// `fmi2` or `fmi3`, the prefix of `function`'s name.
fn version_of(function: &str) -> &'static str {
    if function.starts_with("fmi3") {
        "fmi3"
    } else {
        "fmi2"
    }
}

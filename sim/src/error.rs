//! Why a request failed: an FMU call (with what the FMU said) or an input that names itself.

use std::fmt;

/// An error of the simulation library.
#[derive(Debug)]
pub enum Error {
    /// Loading, instantiating or calling an FMU failed.
    Fmi(fmi_master::Error),
    /// An input is wrong; the message names it (argument, file, line, parameter).
    Input(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Fmi(e) => e.fmt(f),
            Error::Input(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for Error {}

impl From<fmi_master::Error> for Error {
    fn from(e: fmi_master::Error) -> Self {
        Error::Fmi(e)
    }
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::Input(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Error::Input(message.to_string())
    }
}

/// Result of the simulation library.
pub type Result<T> = std::result::Result<T, Error>;

//! Why a request failed: an FMU call (with what the FMU said) or an input that names itself.

use std::fmt;

/// An error of the simulation library.
#[derive(Debug)]
pub enum Error {
    /// Loading, instantiating or calling an FMU failed.
    Fmi(fmi_master::Error),
    /// An input is wrong; the message names it (file, line, parameter).
    Input(String),
    /// A setting of the request is wrong. The library names the setting by its own name
    /// ([`Setting::name`]); a caller words it its way ([`Error::worded`]: a command-line flag,
    /// a keyword argument).
    Setting {
        /// Where (a file), or empty.
        within: String,
        /// Which setting.
        setting: Setting,
        /// Why: read after the setting's name (a value and a colon, or a verb).
        message: String,
    },
}

/// The settings of the library's requests an error can be about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    /// The design or analysis model.
    Model,
    /// Closed-loop poles (Hz).
    PolesHz,
    /// Observer poles (Hz).
    ObserverHz,
    /// LQR state weights.
    Q,
    /// LQR input weight.
    R,
    /// Both LQR weights.
    Weights,
    /// Controller parameters written from a design.
    WriteParams,
    /// Plant parameter assignments.
    Set,
    /// Discretisation step and pre-warp frequency.
    Discretisation,
    /// Replay in segments (s).
    Segments,
    /// A frequency range and its points.
    FrequencyRange,
    /// Communication step (s).
    StepSize,
    /// Simulated time (s).
    Duration,
    /// A rate step (rad/s).
    Step,
    /// Loop margins.
    Margins,
}

impl Setting {
    /// The library's own name of the setting (its request field).
    pub fn name(self) -> &'static str {
        match self {
            Setting::Model => "model",
            Setting::PolesHz => "poles_hz",
            Setting::ObserverHz => "observer_hz",
            Setting::Q => "q",
            Setting::R => "r",
            Setting::Weights => "q/r",
            Setting::WriteParams => "write_params",
            Setting::Set => "set",
            Setting::Discretisation => "ts/prewarp_hz",
            Setting::Segments => "segments",
            Setting::FrequencyRange => "from_hz/to_hz/points",
            Setting::StepSize => "step_size",
            Setting::Duration => "duration",
            Setting::Step => "step",
            Setting::Margins => "margins",
        }
    }
}

impl Error {
    /// An error about `setting`; `message` reads after its name.
    pub fn setting(setting: Setting, message: impl Into<String>) -> Self {
        Error::Setting {
            within: String::new(),
            setting,
            message: message.into(),
        }
    }

    /// The same error, said to be in `within` (a file).
    pub fn within(self, within: impl Into<String>) -> Self {
        match self {
            Error::Setting {
                setting, message, ..
            } => Error::Setting {
                within: within.into(),
                setting,
                message,
            },
            other => other,
        }
    }

    /// The message with a setting named by `word` (a flag for the command line).
    pub fn worded(&self, word: impl Fn(Setting) -> String) -> String {
        match self {
            Error::Setting {
                within,
                setting,
                message,
            } => {
                let place = if within.is_empty() {
                    String::new()
                } else {
                    format!("{within}: ")
                };
                let gap = if message.starts_with(':') { "" } else { " " };
                format!("{place}{}{gap}{message}", word(*setting))
            }
            other => other.to_string(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Fmi(e) => e.fmt(f),
            Error::Input(message) => f.write_str(message),
            Error::Setting { .. } => f.write_str(&self.worded(|s| s.name().to_string())),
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

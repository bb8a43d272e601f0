//! The two FMI versions the layer exports from one variable table, and what differs between
//! them outside the state machines: the version string, the binaries' folders, the names of the
//! functions in messages.

use std::borrow::Cow;

/// An FMI version of the standard.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0 (`fmi2*` functions, `guid`, `binaries/linux64`).
    V2,
    /// FMI 3.0 (`fmi3*` functions, `instantiationToken`, `binaries/x86_64-linux`).
    V3,
}

/// Every FMI 2.0 function the exporter and the master name that FMI 3.0 has too, with its FMI 3.0
/// name: first those renamed beyond their prefix, then those whose prefix alone changes.
pub const FUNCTION_NAMES: &[(&str, &str)] = &[
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt32"),
    ("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"),
    ("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"),
    ("fmi2GetFMUstate", "fmi3GetFMUState"),
    ("fmi2SetFMUstate", "fmi3SetFMUState"),
    ("fmi2FreeFMUstate", "fmi3FreeFMUState"),
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("fmi2FreeInstance", "fmi3FreeInstance"),
    ("fmi2SetDebugLogging", "fmi3SetDebugLogging"),
    ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
    ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
    ("fmi2Terminate", "fmi3Terminate"),
    ("fmi2Reset", "fmi3Reset"),
    ("fmi2GetBoolean", "fmi3GetBoolean"),
    ("fmi2SetBoolean", "fmi3SetBoolean"),
    ("fmi2GetString", "fmi3GetString"),
    ("fmi2SetString", "fmi3SetString"),
    ("fmi2DoStep", "fmi3DoStep"),
    ("fmi2SetTime", "fmi3SetTime"),
    ("fmi2SetContinuousStates", "fmi3SetContinuousStates"),
    ("fmi2GetEventIndicators", "fmi3GetEventIndicators"),
    ("fmi2GetContinuousStates", "fmi3GetContinuousStates"),
    (
        "fmi2GetNominalsOfContinuousStates",
        "fmi3GetNominalsOfContinuousStates",
    ),
    ("fmi2EnterEventMode", "fmi3EnterEventMode"),
    ("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode"),
    ("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep"),
    (
        "fmi2GetDirectionalDerivative",
        "fmi3GetDirectionalDerivative",
    ),
];

/// The phrases of messages that name an FMI 2.0 function or argument FMI 3.0 has in another form.
const RENAMED_PHRASES: &[(&str, &str)] = &[
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    (
        "fmuType of fmi2Instantiate",
        "the fmi3Instantiate* function called",
    ),
    ("fmuGUID", "instantiationToken"),
    ("this FMU's GUID", "this FMU's instantiation token"),
];

impl FmiVersion {
    /// The `fmiVersion` attribute (and what fmiXGetVersion returns).
    pub fn as_str(self) -> &'static str {
        match self {
            FmiVersion::V2 => "2.0",
            FmiVersion::V3 => "3.0",
        }
    }

    /// The name this version gives the FMI 2.0 function `function` (itself in FMI 2.0, and for a
    /// function FMI 3.0 does not have).
    pub fn named(self, function: &'static str) -> &'static str {
        match self {
            FmiVersion::V2 => function,
            FmiVersion::V3 => FUNCTION_NAMES
                .iter()
                .find(|(two, _)| *two == function)
                .map_or(function, |(_, three)| three),
        }
    }

    /// A message of the layer (written with FMI 2.0 function names) as this version names
    /// them, so an FMI 3.0 master reads `fmi3SetFloat64: …` where an FMI 2.0 one reads
    /// `fmi2SetReal: …`.
    pub fn worded(self, message: &str) -> Cow<'_, str> {
        if self == FmiVersion::V2 {
            return Cow::Borrowed(message);
        }
        let mut text = message.to_string();
        let renamed = FUNCTION_NAMES
            .iter()
            .filter(|(two, three)| two[4..] != three[4..]);
        for (old, new) in renamed.chain(RENAMED_PHRASES) {
            text = text.replace(old, new);
        }
        Cow::Owned(text.replace("fmi2", "fmi3"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_fmi3_message_names_the_fmi3_functions() {
        let v3 = FmiVersion::V3;
        assert_eq!(
            v3.worded("fmi2SetReal: x (value reference 3) cannot be set"),
            "fmi3SetFloat64: x (value reference 3) cannot be set"
        );
        assert_eq!(
            v3.worded("fmi2GetFMUstate: FMUstate is NULL; fmi2DoStep"),
            "fmi3GetFMUState: FMUstate is NULL; fmi3DoStep"
        );
        assert_eq!(
            v3.worded("fmi3InstantiateCoSimulation: fmuGUID {b} does not match this FMU's GUID {a}"),
            "fmi3InstantiateCoSimulation: instantiationToken {b} does not match this FMU's instantiation token {a}"
        );
        assert_eq!(FmiVersion::V2.worded("fmi2SetReal: x"), "fmi2SetReal: x");
    }
}

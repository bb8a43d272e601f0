//! A generic FMI export layer, FMI 2.0 and 3.0, Model Exchange and co-simulation.
//!
//! A model implements [`FmuModel`] (a variable table plus `initialize`/`do_step`, its event
//! update and state encoding); [`export_fmu!`] then defines the 44 `fmi2*` C functions in the
//! model's cdylib and [`export_fmu3!`] the 75 `fmi3*` ones beside them. The table's state,
//! derivative and event-indicator rows ([`Role`]) are the model's continuous-time form: the Model
//! Exchange calls and `<ModelStructure>` follow them; [`xml`] and [`xml3`] write the two
//! modelDescriptions from the one table. The layer enforces the state machines of both versions
//! and interfaces, checks every argument, routes messages through the master's logger in its
//! version's words, and never lets a Rust panic cross the C boundary.

pub mod docs;
pub mod model;
pub mod state;
pub mod structure;
pub mod units;
pub mod version;
pub mod xml;
pub mod xml3;

pub use model::{
    count_present, present, set_by_name, table, Accessor, BaseType, Causality, DefaultExperiment,
    EventUpdate, FmuModel, ModelInfo, Role, Variable,
};
pub use units::{BaseUnit, DisplayUnit, UnitDef};
pub use version::FmiVersion;

pub mod ffi;
pub mod ffi3;
pub mod instance;
pub mod platform;
#[cfg(test)]
mod testing;

/// The FMI 2.0 C types (re-exported for [`export_fmu!`]).
pub use fmi_sys::fmi2;
/// The FMI 3.0 C types (re-exported for [`export_fmu3!`]).
pub use fmi_sys::fmi3;

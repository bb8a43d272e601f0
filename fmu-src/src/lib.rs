//! A generic FMI 2.0 export layer, Model Exchange and co-simulation.
//!
//! A model implements [`FmuModel`] (a variable table plus `initialize`/`do_step`, its event
//! update and state encoding); [`export_fmu!`] then defines the 44 `fmi2*` C functions in the
//! model's cdylib. The table's state, derivative and event-indicator rows ([`Role`]) are the
//! model's continuous-time form: the Model Exchange calls and `<ModelStructure>` follow them.
//! The layer enforces both FMI 2.0 state machines, checks every argument, routes messages through
//! the master's logger, and never lets a Rust panic cross the C boundary.

pub mod docs;
pub mod model;
pub mod state;
pub mod structure;
pub mod units;
pub mod xml;

pub use model::{
    count_present, present, set_by_name, table, Accessor, BaseType, Causality, DefaultExperiment,
    EventUpdate, FmuModel, ModelInfo, Role, Variable,
};
pub use units::{BaseUnit, DisplayUnit, UnitDef};

pub mod ffi;
pub mod instance;
pub mod platform;
#[cfg(test)]
mod testing;

/// The FMI 2.0 C types (re-exported for [`export_fmu!`]).
pub use fmi_sys::fmi2;

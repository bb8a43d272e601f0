//! A small FMI 2.0 master: co-simulation FMUs, and Model Exchange FMUs stepped alike by its own
//! integrator (Dormand–Prince 5(4) with event location, `integrate`).
//!
//! [`Fmu::load`] unpacks an FMU, parses its [`ModelDescription`], refuses one that breaks the
//! standard's rules (naming the rule, the variable and its line), and loads the library for this
//! platform (the folder from `fmu_src::platform`, the same table the packaging writes by).
//! Variables are resolved by name once, into typed references ([`RealRef`], [`IntegerRef`],
//! [`BooleanRef`], [`StringRef`]) that the hot loops then use; an [`Instance`] is given the
//! unpacked `resources` folder as a `file:` URI, initialised, stepped, read and written through
//! them, asked its status after a discarded step (ended, or refused), and can save, restore and
//! serialize its state. Every failure is an [`Error`] naming the file, instance, function and
//! variable, with the message the FMU logged; after fmi2Fatal only fmi2FreeInstance is called.
//! The `fmi-run` binary runs any co-simulation FMU through it. Knows nothing about gimbals.

mod description;
mod error;
mod fmu;
mod instance;
mod integrate;
mod validate;

pub use description::{
    attribute, closest, BooleanRef, Causality, IntegerRef, Kind, ModelDescription, ModelExchange,
    RealRef, ScalarVariable, StringRef, Value,
};
pub use error::{Error, Status};
pub use fmu::{file_uri, read_description, Fmu};
pub use instance::{Instance, SavedState};

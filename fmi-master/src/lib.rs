//! A small FMI 2.0 co-simulation master.
//!
//! [`Fmu::load`] unpacks an FMU, parses its [`ModelDescription`] and loads the library for this
//! platform (the folder from `fmu_src::platform`, the same table the packaging writes by).
//! Variables are resolved by name once, into typed references ([`RealRef`], [`IntegerRef`],
//! [`BooleanRef`]) that the hot loops then use; an [`Instance`] is initialised, stepped, read and
//! written through them, and can save, restore and serialize its state. Every failure is an
//! [`Error`] naming the file, instance, function and variable, with the message the FMU logged.
//! Knows nothing about gimbals.

mod description;
mod error;
mod fmu;
mod instance;

pub use description::{
    attribute, closest, BooleanRef, Causality, IntegerRef, Kind, ModelDescription, RealRef,
    ScalarVariable, Value,
};
pub use error::{Error, Status};
pub use fmu::Fmu;
pub use instance::{Instance, SavedState};

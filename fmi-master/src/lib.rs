//! A small FMI 2.0 and 3.0 master: co-simulation FMUs, and Model Exchange FMUs stepped alike by
//! its own integrator (Dormand–Prince 5(4) with event location, `integrate`).
//!
//! [`Fmu::load`] unpacks an FMU, parses its [`ModelDescription`] (either version: FMI 3.0's
//! ModelStructure by value reference is read into the same indices as FMI 2.0's), refuses one
//! that breaks the standard's rules (naming the rule, the variable and its line), and loads the
//! library for this platform (the folder of its version from `fmu_src::platform`, the same table
//! the packaging writes by). The functions both versions declare alike are resolved once into
//! one table (`fmu`), those whose signatures differ into `fmi2` or `fmi3`; the instance speaks
//! FMI 2.0's names inside and reports each call by the name the FMU's version gives it.
//! Variables are resolved by name once, into typed references ([`RealRef`], [`IntegerRef`],
//! [`BooleanRef`], [`StringRef`]) that the hot loops then use; an [`Instance`] is given the
//! unpacked `resources` folder (a `file:` URI in FMI 2.0, a path in FMI 3.0), initialised,
//! stepped, read and written through them, asked where a discarded step ended (FMI 2.0's status
//! functions, FMI 3.0's fmi3DoStep outputs), and can save, restore and serialize its state.
//! Every failure is an [`Error`] naming the file, instance, function and variable, with the
//! message the FMU logged; after a fatal status only the free-instance function is called.
//! FMI 3.0 variables of the types Float32, the 8-, 16- and 64-bit integers, Binary and Clock,
//! and arrays, are refused at load by name and line. An FMU with `<ModelExchange>` alone loads
//! too; its instances are Model Exchange ones. The `fmi-run` binary runs any
//! co-simulation FMU through it. Knows nothing about gimbals.

mod description;
mod error;
mod fmi2;
mod fmi3;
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

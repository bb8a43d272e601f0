//! The gimbal simulation library: everything the `gimbal` command line does, as functions
//! with typed results, over the project's FMUs and design maths.
//!
//! - [`cosim`]: the one co-simulation engine (the plant alone or the closed loop, Gauss-Seidel
//!   or Jacobi, exchanging at communication points or controller samples, recording);
//! - [`simulate`]: a rate step through the closed loop and its metrics;
//! - [`frf`]: the plant's frequency response, analytic or by stepped sines through the FMU;
//! - [`design_model`], [`design`], [`analysis`]: design models, state-feedback design and
//!   the analysis functions; [`reproduce`]: the thesis's Chapter 3 tables;
//! - [`effects`]: the effects a diagnosis can name, their causes and plant parameters;
//!   [`frf_diagnosis`] and [`records`]: the diagnoses of a measured response and of time records;
//! - [`parameters`] and [`ssp`]: parameter assignments and SSP files; [`output`]: files
//!   written whole or not at all.

pub mod analysis;
pub mod cosim;
pub mod design;
pub mod design_model;
pub mod effects;
pub mod error;
pub mod frf;
pub mod frf_diagnosis;
pub mod output;
pub mod parameters;
pub mod records;
pub mod reproduce;
pub mod simulate;
pub mod ssp;

pub use error::{Error, Result, Setting};
pub use gimbal_physics::PlantParam;

/// A diagnosis of either kind, as `gimbal diagnose --json` prints it (`kind` says which).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind")]
pub enum Diagnosis {
    /// Of a measured frequency response.
    #[serde(rename = "frf")]
    Frf(Box<frf_diagnosis::FrfDiagnosis>),
    /// Of time records.
    #[serde(rename = "time")]
    Time(Box<records::RecordDiagnosis>),
}

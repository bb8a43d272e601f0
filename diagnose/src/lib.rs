//! The diagnoses of a drive's measurements against the plant FMU: what its simulation gets
//! wrong, the physically possible causes, the plant parameters that model them, and how well
//! the data pin those down.
//!
//! - [`effects`]: the effects a diagnosis can name, their causes and the plant parameters
//!   that put them into the model;
//! - [`frf_diagnosis`]: of a measured frequency response (and [`frf_diagnosis::published_plant`],
//!   the thesis's published model read as data);
//! - [`records`]: of time records, by output-error fits that replay the FMUs, with the rigid
//!   body by inverse dynamics and the uncertainty of every calibrated value.

pub mod effects;
pub mod frf_diagnosis;
pub mod records;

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

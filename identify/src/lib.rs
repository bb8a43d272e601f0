//! Diagnosis from measurements: what the simulation gets wrong, named.
//!
//! Frequency responses: [`frf`] reads and writes response files, [`effects`] is the vocabulary of
//! effects, and [`diagnose`] fits them to the measured-over-model residual, keeping only what the
//! data support. Time records: [`record`] reads them and measures fit, and [`timefit`] names
//! effects by fitting a simulation to them through a cost function it knows nothing about;
//! [`estimate`] makes a frequency response from a record.

pub mod diagnose;
pub mod effects;
pub mod estimate;
pub mod frf;
pub mod inverse_dynamics;
pub mod record;
pub mod timefit;
